#pragma once

// Runs `regnet` subcommands inside a test and captures what they print.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "core/util/check.h"

namespace regnet {
namespace test {

// What a command returned and printed.
struct CommandOutput {
  int exit_code = 0;
  std::string out;  // stdout
  std::string err;  // stderr
};

// An argv-level entry point such as RunInfo, or a test's binding of
// RunEvalWithFactory.
using CommandMain = std::function<int(int argc, char** argv)>;

// Runs `regnet ARGS...` through the dispatcher main() uses; args[0] is the
// subcommand ("info", "convert", ...).
CommandOutput RunCommand(const std::vector<std::string>& args);
// Runs `command` with argv = args (args[0] is the subcommand's name).
CommandOutput RunCommand(const CommandMain& command,
                         const std::vector<std::string>& args);
// Runs `body`, e.g. a direct XxxCommand call that returns 0, capturing stdout
// and stderr. An exception ends the capture and propagates.
CommandOutput CaptureOutput(const std::function<int()>& body);

// How a `regnet` process that was signalled while writing ended.
struct SignalledRun {
  // True when a temporary of the process appeared before it ended, so the
  // signal came mid-write.
  bool signalled_mid_write = false;
  // waitpid's status.
  int status = 0;
  // The entries of the watched directory once the process has ended.
  std::vector<std::string> entries;
};

// Starts the built `regnet ARGS...` (args[0] is the subcommand), waits until a
// temporary of that process (".NAME.tmpPID_N") appears in `watch_dir`, sends
// it `signal_number` and waits for it to end (a minute at most, then SIGKILL).
SignalledRun RunAndSignalMidWrite(const std::vector<std::string>& args,
                                  const std::string& watch_dir,
                                  int signal_number);

// Expects options.Check() to throw regnet::Error with a message that names
// `flag` (e.g. "--jobs").
template <typename Options>
void ExpectRefused(const Options& options, const std::string& flag) {
  try {
    options.Check();
    ADD_FAILURE() << "Check() accepted the options; expected it to name "
                  << flag;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(flag), std::string::npos)
        << "expected the message to name " << flag << ": " << e.what();
  }
}

}  // namespace test
}  // namespace regnet
