// The entry point of libregnet_data_commands.so, which the launcher (main.cc)
// opens to run a command of CommandLibrary::kData: only the dataset and
// synthetic-data code (HDF5, WebP, LZ4, OpenCV) and `version`, none of the
// registration, rendering or network libraries.
#include <iterator>

#include "tools/command_list.h"
#include "tools/commands.h"

namespace {

const regnet::CommandEntry kCommands[] = {
    {"info", regnet::RunInfo},
    {"convert", regnet::RunConvert},
    {"synth", regnet::RunSynth},
    {"version", regnet::RunVersion},
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int RegnetMain(int argc,
                                                                 char** argv) {
  return regnet::RunListedCommand(
      kCommands, static_cast<int>(std::size(kCommands)), argc, argv);
}
