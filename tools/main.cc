// `regnet`: a launcher that answers `help` itself and runs every command in
// the library of its CommandLibrary (tools/command_list.h), opened on demand:
// libregnet_data_commands.so for `info`, `convert`, `synth` and `version`,
// libregnet_commands.so for the rest. So `help` waits for none of the
// libraries the commands link, and `info` for no registration method,
// renderer or network. A library is found like libregnet_learned.so: at the
// path in its environment variable, beside this executable (the build tree)
// or in REGNET_LIBRARY_DIR relative to it (an installed tree).
#include <cstdio>
#include <cstring>
#include <exception>

#include "core/util/dynamic_library.h"
#include "tools/command_list.h"

namespace {

// The library file and its environment variable for the command argv[1].
void LibraryOf(const char* command, const char** file, const char** env) {
  for (const regnet::CommandHelp* c = regnet::kCommandList; c->name; ++c) {
    if (std::strcmp(c->name, command) != 0) continue;
    if (c->library == regnet::CommandLibrary::kData) {
      *file = REGNET_DATA_COMMANDS_LIBRARY_NAME;
      *env = "REGNET_DATA_COMMANDS_LIBRARY";
      return;
    }
  }
  *file = REGNET_COMMANDS_LIBRARY_NAME;
  *env = "REGNET_COMMANDS_LIBRARY";
}

}  // namespace

int main(int argc, char** argv) {
  const int answered = regnet::AnswerWithoutCommands(argc, argv);
  if (answered >= 0) return answered;
  const char* file = nullptr;
  const char* env = nullptr;
  LibraryOf(regnet::CommandName(argv[1]), &file, &env);
  using Main = int (*)(int, char**);
  Main run = nullptr;
  try {
    const regnet::DynamicLibrary commands = regnet::DynamicLibrary::Open(
        regnet::FindOnDemandLibrary(file, REGNET_LIBRARY_DIR, env));
    run = reinterpret_cast<Main>(commands.Symbol("RegnetMain"));
  } catch (const std::exception& e) {
    std::fprintf(stderr,
                 "regnet: the commands' library is needed: %s (set %s to its "
                 "path)\n",
                 e.what(), env);
    return 1;
  }
  return run(argc, argv);
}
