#include "tests/test_util.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <random>
#include <vector>

namespace regnet {
namespace test {
namespace {

std::mutex g_mutex;
std::vector<std::filesystem::path>* g_temp_dirs = nullptr;

void RemoveTempDirs() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_temp_dirs) return;
  for (const auto& p : *g_temp_dirs) {
    std::error_code ec;
    std::filesystem::remove_all(p, ec);
  }
}

}  // namespace

std::string SharedDir() {
  if (const char* env = std::getenv("REGNET_SHARED_DIR")) return env;
  return REGNET_SHARED_DIR;
}

std::string SharedPath(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(SharedDir()) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

std::string MakeTempDir(const std::string& prefix) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_temp_dirs) {
    g_temp_dirs = new std::vector<std::filesystem::path>();
    std::atexit(RemoveTempDirs);
  }
  std::random_device rd;
  for (;;) {
    const auto p = std::filesystem::temp_directory_path() /
                   (prefix + "_" + std::to_string(rd()));
    if (std::filesystem::create_directory(p)) {
      g_temp_dirs->push_back(p);
      return p.string();
    }
  }
}

}  // namespace test
}  // namespace regnet
