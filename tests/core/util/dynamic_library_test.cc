#include "core/util/dynamic_library.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

#include "core/util/check.h"

namespace regnet {
namespace {

// The message of the regnet::Error `body` throws ("" when it throws none).
template <typename Body>
std::string ErrorOf(Body body) {
  try {
    body();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DynamicLibrary, MissingFileNamesThePathAndTheLoader) {
  const std::string path = "/nonexistent/libregnet_missing.so";
  const std::string error = ErrorOf([&]() { DynamicLibrary::Open(path); });
  EXPECT_NE(error.find("cannot load " + path), std::string::npos) << error;
  // dlerror()'s own words.
  EXPECT_NE(error.find("No such file"), std::string::npos) << error;
}

TEST(DynamicLibrary, FindsSymbolsAndNamesAMissingOne) {
  const DynamicLibrary libm = DynamicLibrary::Open("libm.so.6");
  using Cos = double (*)(double);
  const auto cos = reinterpret_cast<Cos>(libm.Symbol("cos"));
  EXPECT_DOUBLE_EQ(cos(0.0), 1.0);
  const std::string error =
      ErrorOf([&]() { libm.Symbol("regnet_no_such_symbol"); });
  EXPECT_NE(error.find("libm.so.6 has no symbol regnet_no_such_symbol"),
            std::string::npos)
      << error;
}

TEST(DynamicLibrary, TellsWhichLibrariesAreMapped) {
  EXPECT_TRUE(IsLibraryLoaded("libc.so"));
  EXPECT_FALSE(IsLibraryLoaded("libregnet_no_such_library"));
  DynamicLibrary::Open("libm.so.6");
  EXPECT_TRUE(IsLibraryLoaded("libm.so"));
}

TEST(FindOnDemandLibrary, EnvironmentThenBesideTheExecutableThenInstalled) {
  const char* env = "REGNET_TEST_ON_DEMAND_LIBRARY";
  setenv(env, "/somewhere/libx.so", 1);
  EXPECT_EQ(FindOnDemandLibrary("libx.so", "../lib/regnet", env),
            "/somewhere/libx.so");
  unsetenv(env);
  const std::filesystem::path dir = ExecutableDir();
  ASSERT_FALSE(dir.empty());
  // No such file beside the test binary: the install location, normalised.
  EXPECT_EQ(FindOnDemandLibrary("libregnet_absent.so", "../lib/regnet", env),
            (dir.parent_path() / "lib/regnet/libregnet_absent.so").string());
  // A file beside the executable wins over the install location.
  const std::string self =
      std::filesystem::read_symlink("/proc/self/exe").filename().string();
  EXPECT_EQ(FindOnDemandLibrary(self, "../lib/regnet", env),
            (dir / self).string());
}

}  // namespace
}  // namespace regnet
