#include <iterator>

#include "tools/command_list.h"
#include "tools/commands.h"

namespace regnet {
namespace {

// Every name of kCommandList (tools/command_list.cc), with its function.
const CommandEntry kCommands[] = {
    {"info", RunInfo},
    {"convert", RunConvert},
    {"synth", RunSynth},
    {"register", RunRegister},
    {"train", RunTrain},
    {"eval", RunEval},
    {"eval-merge", RunEvalMerge},
    {"render", RunRender},
    {"landscape", RunLandscape},
    {"view", RunView},
    {"version", RunVersion},
};

}  // namespace

int RunRegnet(int argc, char** argv) {
  const int answered = AnswerWithoutCommands(argc, argv);
  if (answered >= 0) return answered;
  return RunListedCommand(kCommands, static_cast<int>(std::size(kCommands)),
                          argc, argv);
}

}  // namespace regnet
