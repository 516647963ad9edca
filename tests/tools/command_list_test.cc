// The command list the launcher answers from agrees with the dispatcher.
#include "tools/command_list.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/tools/command_test_util.h"

namespace regnet {
namespace {

int Answer(std::vector<std::string> args) {
  args.insert(args.begin(), "regnet");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return AnswerWithoutCommands(static_cast<int>(argv.size()), argv.data());
}

TEST(CommandList, EveryListedCommandRuns) {
  int listed = 0;
  for (const CommandHelp* c = kCommandList; c->name != nullptr; ++c) {
    ++listed;
    EXPECT_EQ(Answer({c->name}), -1) << c->name;
    const test::CommandOutput run = test::RunCommand({c->name, "--help"});
    EXPECT_EQ(run.exit_code, 0) << c->name << ": " << run.err;
    EXPECT_NE(run.out.find("Usage: regnet " + std::string(c->name)),
              std::string::npos)
        << run.out;
  }
  EXPECT_EQ(listed, 11);
}

TEST(CommandList, HelpAndUnknownNeedNoCommand) {
  EXPECT_EQ(Answer({}), 2);
  EXPECT_EQ(Answer({"help"}), 0);
  EXPECT_EQ(Answer({"--help"}), 0);
  // `version` runs in the data commands' library (its build information).
  EXPECT_EQ(Answer({"version"}), -1);
  EXPECT_EQ(Answer({"--version"}), -1);
  EXPECT_EQ(Answer({"no-such-command"}), 2);
  const test::CommandOutput help = test::RunCommand({"help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const CommandHelp* c = kCommandList; c->name != nullptr; ++c)
    EXPECT_NE(help.out.find(c->help), std::string::npos) << c->name;
}

}  // namespace
}  // namespace regnet
