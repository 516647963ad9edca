#pragma once

#include <string>

namespace regnet {
namespace test {

// The research data folder (../shared beside the checkout, or
// $REGNET_SHARED_DIR).
std::string SharedDir();
// SharedDir() + "/" + relative when that exists, else "" (callers GTEST_SKIP).
std::string SharedPath(const std::string& relative);
// A fresh, empty directory under the system temp dir, removed at process exit.
std::string MakeTempDir(const std::string& prefix = "regnet_test");

}  // namespace test
}  // namespace regnet

// Skips the current test when a ../shared file is absent.
#define REGNET_REQUIRE_SHARED(var, relative)                    \
  const std::string var = ::regnet::test::SharedPath(relative); \
  if (var.empty()) GTEST_SKIP() << "shared data missing: " << relative
