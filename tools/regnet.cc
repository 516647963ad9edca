#include <cstdio>
#include <cstring>
#include <string>

#include "tools/commands.h"

namespace regnet {
namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

const Command kCommands[] = {
    {"info", RunInfo, "print the pairs, cameras and motion of a dataset"},
    {"convert", RunConvert,
     "convert between DeMoN h5, TUM RGB-D and directories"},
    {"synth", RunSynth, "render synthetic DeMoN-format training pairs"},
    {"register", RunRegister, "register image pairs with one method"},
    {"train", RunTrain, "train RegNet's networks"},
    {"eval", RunEval,
     "evaluate methods with DeMoN's metrics and the convergence study"},
    {"eval-merge", RunEvalMerge, "merge sharded evaluation outputs"},
    {"render", RunRender, "render the qualitative registration figure"},
    {"landscape", RunLandscape,
     "slice the energy landscape around the ground truth"},
    {"view", RunView, "interactive 3-D view of a registered pair"},
};

void PrintUsage(FILE* out) {
  std::fprintf(
      out,
      "usage: regnet <command> [options]\n\n"
      "Direct image-to-image pose registration (RegNet) and its tools.\n\n"
      "commands:\n");
  for (const auto& c : kCommands)
    std::fprintf(out, "  %-11s %s\n", c.name, c.help);
  std::fprintf(out,
               "  %-11s %s\n  %-11s %s\n\n"
               "`regnet <command> --help` describes a command.\n",
               "help", "print this message", "version",
               "print the version, git commit and library versions");
}

}  // namespace

int RunRegnet(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "help" || name == "--help" || name == "-h") {
    PrintUsage(stdout);
    return 0;
  }
  if (name == "version" || name == "--version") {
    return RunVersion(argc - 1, argv + 1);
  }
  for (const auto& c : kCommands) {
    if (name == c.name) return c.run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "regnet: unknown command '%s' (see `regnet help`)\n",
               name.c_str());
  return 2;
}

}  // namespace regnet
