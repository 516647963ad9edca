#include "tests/tools/command_test_util.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "core/util/temporary_files.h"
#include "tools/commands.h"

namespace regnet {
namespace test {

namespace {

namespace fs = std::filesystem;

bool HasTemporaryOf(const std::string& dir, pid_t pid) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (TemporaryOwnerPid(e.path().filename().string()) == pid) return true;
  }
  return false;
}

}  // namespace

SignalledRun RunAndSignalMidWrite(const std::vector<std::string>& args,
                                  const std::string& watch_dir,
                                  int signal_number) {
  std::vector<std::string> strings = {REGNET_BINARY};
  strings.insert(strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t child = fork();
  if (child == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  SignalledRun run;
  bool ended = false;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!ended && !run.signalled_mid_write) {
    if (waitpid(child, &run.status, WNOHANG) == child) {
      ended = true;
    } else if (HasTemporaryOf(watch_dir, child)) {
      run.signalled_mid_write = true;
      kill(child, signal_number);
    } else if (std::chrono::steady_clock::now() > deadline) {
      kill(child, SIGKILL);
      break;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  if (!ended) waitpid(child, &run.status, 0);
  for (const auto& e : fs::directory_iterator(watch_dir))
    run.entries.push_back(e.path().filename().string());
  return run;
}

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
