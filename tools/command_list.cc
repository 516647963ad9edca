#include "tools/command_list.h"

#include <cstring>

namespace regnet {

constexpr CommandLibrary kData = CommandLibrary::kData;
constexpr CommandLibrary kCommands = CommandLibrary::kCommands;

const CommandHelp kCommandList[] = {
    {"info", "print the pairs, cameras and motion of a dataset", kData},
    {"convert", "convert between DeMoN h5, TUM RGB-D and directories", kData},
    {"synth", "render synthetic DeMoN-format training pairs", kData},
    {"register", "register image pairs with one method", kCommands},
    {"train", "train RegNet's networks", kCommands},
    {"eval", "evaluate methods with DeMoN's metrics and the convergence study",
     kCommands},
    {"eval-merge", "merge sharded evaluation outputs", kCommands},
    {"render", "render the qualitative registration figure", kCommands},
    {"landscape", "slice the energy landscape around the ground truth",
     kCommands},
    {"view", "interactive 3-D view of a registered pair", kCommands},
    {"version", "print the version, git commit and library versions", kData},
    {nullptr, nullptr, kCommands},
};

void PrintUsage(FILE* out) {
  std::fprintf(
      out,
      "usage: regnet <command> [options]\n\n"
      "Direct image-to-image pose registration (RegNet) and its tools.\n\n"
      "commands:\n");
  for (const CommandHelp* c = kCommandList; c->name != nullptr; ++c)
    std::fprintf(out, "  %-11s %s\n", c->name, c->help);
  std::fprintf(out,
               "  %-11s %s\n\n"
               "`regnet <command> --help` describes a command.\n",
               "help", "print this message");
}

const char* CommandName(const char* arg) {
  return std::strcmp(arg, "--version") == 0 ? "version" : arg;
}

int RunListedCommand(const CommandEntry* commands, int count, int argc,
                     char** argv) {
  const char* name = CommandName(argv[1]);
  for (int i = 0; i < count; ++i) {
    if (std::strcmp(name, commands[i].name) == 0)
      return commands[i].run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "regnet: command '%s' is not in this library\n",
               argv[1]);
  return 2;
}

int AnswerWithoutCommands(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const char* name = CommandName(argv[1]);
  auto is = [name](const char* s) { return std::strcmp(name, s) == 0; };
  if (is("help") || is("--help") || is("-h")) {
    PrintUsage(stdout);
    return 0;
  }
  for (const CommandHelp* c = kCommandList; c->name != nullptr; ++c) {
    if (is(c->name)) return -1;
  }
  std::fprintf(stderr, "regnet: unknown command '%s' (see `regnet help`)\n",
               name);
  return 2;
}

}  // namespace regnet
