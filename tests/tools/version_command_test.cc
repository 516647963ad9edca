#include "tools/version_command.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "tests/tools/command_test_util.h"

namespace regnet {
namespace {

const char* const kLibraries[] = {"LibTorch",    "OpenCV", "VTK",  "HDF5",
                                  "OpenImageIO", "Open3D", "Eigen"};

TEST(VersionCommand, BuildInfoNamesEveryLibraryWithAVersion) {
  const BuildInfo& info = GetBuildInfo();
  EXPECT_TRUE(std::regex_match(info.version, std::regex(R"(\d+\.\d+\.\d+)")))
      << info.version;
  EXPECT_TRUE(info.git_commit == "unknown" ||
              std::regex_match(info.git_commit, std::regex("[0-9a-f]{12}")))
      << info.git_commit;
  ASSERT_EQ(info.libraries.size(), std::size(kLibraries));
  for (size_t i = 0; i < info.libraries.size(); ++i) {
    EXPECT_EQ(info.libraries[i].first, kLibraries[i]);
    // Every dependency of this build was found with a version.
    EXPECT_TRUE(std::regex_match(info.libraries[i].second,
                                 std::regex(R"(\d+(\.\d+)+)")))
        << kLibraries[i] << ": " << info.libraries[i].second;
  }
}

TEST(VersionCommand, PrintsTextThroughTheDispatcher) {
  const test::CommandOutput out = test::RunCommand({"version"});
  ASSERT_EQ(out.exit_code, 0) << out.err;
  const BuildInfo& info = GetBuildInfo();
  EXPECT_EQ(out.out.rfind("regnet " + info.version + "\n", 0), 0u) << out.out;
  EXPECT_NE(out.out.find("commit " + info.git_commit + "\n"),
            std::string::npos);
  for (const auto& [name, version] : info.libraries) {
    EXPECT_TRUE(std::regex_search(
        out.out,
        std::regex("\n  " + name + " +" +
                   std::regex_replace(version, std::regex(R"(\.)"), R"(\.)") +
                   "\n")))
        << name << " in\n"
        << out.out;
  }
  EXPECT_EQ(test::RunCommand({"--version"}).out, out.out);
}

TEST(VersionCommand, PrintsJson) {
  const test::CommandOutput out = test::RunCommand({"version", "--json"});
  ASSERT_EQ(out.exit_code, 0) << out.err;
  const nlohmann::json j = nlohmann::json::parse(out.out);
  const BuildInfo& info = GetBuildInfo();
  EXPECT_EQ(j.at("version"), info.version);
  EXPECT_EQ(j.at("git_commit"), info.git_commit);
  ASSERT_EQ(j.at("libraries").size(), info.libraries.size());
  for (const auto& [name, version] : info.libraries) {
    EXPECT_EQ(j["libraries"].at(name), version) << name;
  }
}

TEST(VersionCommand, RefusesUnknownFlags) {
  EXPECT_NE(test::RunCommand({"version", "--bogus"}).exit_code, 0);
}

}  // namespace
}  // namespace regnet
