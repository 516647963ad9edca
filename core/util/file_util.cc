#include "core/util/file_util.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/check.h"

namespace regnet {
namespace fs = std::filesystem;

AtomicOutput::AtomicOutput(std::string path) : path_(std::move(path)) {
  static std::atomic<int> counter{0};
  const fs::path p(path_);
  tmp_path_ = (p.parent_path() /
               ("." + p.filename().string() + ".tmp" +
                std::to_string(getpid()) + "_" + std::to_string(counter++)))
                  .string();
}

AtomicOutput::~AtomicOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(tmp_path_, ec);
}

void AtomicOutput::Commit() {
  std::error_code ec;
  fs::rename(tmp_path_, path_, ec);
  REGNET_CHECK(!ec) << "cannot move " << tmp_path_ << " to " << path_ << ": "
                    << ec.message();
  committed_ = true;
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  AtomicOutput out(path);
  {
    std::ofstream file(out.tmp_path(), std::ios::binary);
    REGNET_CHECK(file) << path << ": cannot open for writing";
    file << content;
    file.close();
    REGNET_CHECK(file) << path << ": write failed";
  }
  out.Commit();
}

std::string ReadFile(const std::string& path) {
  // A FIFO or device would block or never end: only regular files are read.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  REGNET_CHECK(!ec && std::filesystem::exists(status))
      << path << ": no such file";
  REGNET_CHECK(std::filesystem::is_regular_file(status))
      << path << ": not a regular file";
  std::ifstream file(path, std::ios::binary);
  REGNET_CHECK(file) << path << ": cannot open for reading";
  std::ostringstream ss;
  ss << file.rdbuf();
  return ss.str();
}

bool IsFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

bool IsDir(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

}  // namespace regnet
