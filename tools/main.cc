#include "tools/commands.h"

int main(int argc, char** argv) { return regnet::RunRegnet(argc, argv); }
