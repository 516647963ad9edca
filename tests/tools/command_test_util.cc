#include "tests/tools/command_test_util.h"

#include <gtest/gtest.h>

#include "tools/commands.h"

namespace regnet {
namespace test {

CommandOutput CaptureOutput(const std::function<int()>& body) {
  CommandOutput output;
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  try {
    output.exit_code = body();
  } catch (...) {
    testing::internal::GetCapturedStdout();
    testing::internal::GetCapturedStderr();
    throw;
  }
  output.out = testing::internal::GetCapturedStdout();
  output.err = testing::internal::GetCapturedStderr();
  return output;
}

CommandOutput RunCommand(const CommandMain& command,
                         const std::vector<std::string>& args) {
  // argv as main() gets it: mutable strings and a null entry after the last.
  std::vector<std::string> strings = args;
  std::vector<char*> argv;
  for (std::string& s : strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  return CaptureOutput(
      [&]() { return command(static_cast<int>(strings.size()), argv.data()); });
}

CommandOutput RunCommand(const std::vector<std::string>& args) {
  std::vector<std::string> with_program = {"regnet"};
  with_program.insert(with_program.end(), args.begin(), args.end());
  return RunCommand(RunRegnet, with_program);
}

}  // namespace test
}  // namespace regnet
