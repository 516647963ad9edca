#pragma once

#include <cstdio>

namespace regnet {

// The library of libregnet_<...>.so a command runs in (tools/CMakeLists.txt):
// the data commands link only the dataset and synthetic-data code, so that
// `info`, `convert` and `synth` load no registration method, renderer or
// network library.
enum class CommandLibrary {
  kData,      // libregnet_data_commands.so
  kCommands,  // libregnet_commands.so
};

// One `regnet` subcommand: its name, one-line help and library.
struct CommandHelp {
  const char* name;
  const char* help;
  CommandLibrary library;
};

// A subcommand's entry point (tools/commands.h).
struct CommandEntry {
  const char* name;
  int (*run)(int argc, char** argv);
};

// The command `arg` names: "version" for "--version", else `arg`.
const char* CommandName(const char* arg);

// Runs the command argv[1] names from `commands` (count entries) with argv
// shifted by one; an unlisted name prints an error and returns 2.
int RunListedCommand(const CommandEntry* commands, int count, int argc,
                     char** argv);

// The subcommands in the order `regnet help` lists them, ending with
// {nullptr, nullptr}. RunRegnet (tools/regnet.cc) runs each of them.
extern const CommandHelp kCommandList[];

// `regnet help`'s text.
void PrintUsage(FILE* out);

// Answers what needs no command: no arguments (usage on stderr, 2), `help`,
// `--help`, `-h` (0) and an unknown command (2).
// Returns -1 when argv[1] names a command to run. The launcher (tools/main.cc)
// answers these before it loads the commands' library.
int AnswerWithoutCommands(int argc, char** argv);

}  // namespace regnet
