// The entry point of libregnet_commands.so, which the launcher (main.cc)
// opens to run a command of CommandLibrary::kCommands.
#include <iterator>

#include "tools/command_list.h"
#include "tools/commands.h"

namespace {

const regnet::CommandEntry kCommands[] = {
    {"register", regnet::RunRegister}, {"train", regnet::RunTrain},
    {"eval", regnet::RunEval},         {"eval-merge", regnet::RunEvalMerge},
    {"render", regnet::RunRender},     {"landscape", regnet::RunLandscape},
    {"view", regnet::RunView},
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int RegnetMain(int argc,
                                                                 char** argv) {
  return regnet::RunListedCommand(
      kCommands, static_cast<int>(std::size(kCommands)), argc, argv);
}
