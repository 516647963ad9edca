// Subcommands that have not landed yet. Each one is removed from this file when its
// real implementation is added; the file is deleted when it is empty.
#include <cstdio>

#include "tools/commands.h"

namespace regnet {
namespace {
int NotYet(const char* name) {
  std::fprintf(stderr, "regnet %s: not available in this build yet\n", name);
  return 2;
}
}  // namespace

int RunInfo(int, char**) { return NotYet("info"); }
int RunConvert(int, char**) { return NotYet("convert"); }
int RunSynth(int, char**) { return NotYet("synth"); }
int RunRegister(int, char**) { return NotYet("register"); }
int RunTrain(int, char**) { return NotYet("train"); }
int RunEval(int, char**) { return NotYet("eval"); }
int RunEvalMerge(int, char**) { return NotYet("eval-merge"); }
int RunRender(int, char**) { return NotYet("render"); }
int RunLandscape(int, char**) { return NotYet("landscape"); }
int RunView(int, char**) { return NotYet("view"); }

}  // namespace regnet
