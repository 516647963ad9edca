#include "core/util/file_util.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include "core/util/check.h"
#include "core/util/temporary_files.h"

namespace regnet {
namespace fs = std::filesystem;

namespace {

// A fresh temporary name beside `target`: ".NAME.tmpPID_N".
std::string TemporaryName(const fs::path& target) {
  static std::atomic<int> counter{0};
  return (target.parent_path() /
          ("." + target.filename().string() + ".tmp" +
           std::to_string(getpid()) + "_" + std::to_string(counter++)))
      .string();
}

// RemoveStaleTemporaries once per directory and process: the first write into
// a directory clears what killed runs left there.
void RemoveStaleTemporariesOnce(const fs::path& dir) {
  static std::mutex mutex;
  static std::set<std::string> scanned;
  std::error_code ec;
  const std::string key = fs::absolute(dir.empty() ? "." : dir, ec).string();
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!scanned.insert(key).second) return;
  }
  RemoveStaleTemporaries(dir.string());
}

}  // namespace

AtomicOutput::AtomicOutput(std::string path) : path_(std::move(path)) {
  const fs::path p(path_);
  RemoveStaleTemporariesOnce(p.parent_path());
  tmp_path_ = TemporaryName(p);
  RegisterTemporary(tmp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(tmp_path_, ec);
  UnregisterTemporary(tmp_path_);
}

void AtomicOutput::Commit() {
  std::error_code ec;
  fs::rename(tmp_path_, path_, ec);
  REGNET_CHECK(!ec) << "cannot move " << tmp_path_ << " to " << path_ << ": "
                    << ec.message();
  committed_ = true;
  UnregisterTemporary(tmp_path_);
}

void AtomicOutput::CommitReplacingDirectory() {
  if (!IsDir(path_)) {
    Commit();
    return;
  }
  // The old tree moves to a temporary name of its own, so a run killed in
  // between leaves debris that the next run removes, never a missing target.
  const std::string old_path = TemporaryName(fs::path(path_));
  RegisterTemporary(old_path);
  std::error_code ec;
  fs::rename(path_, old_path, ec);
  REGNET_CHECK(!ec) << "cannot move the existing " << path_
                    << " aside: " << ec.message();
  Commit();
  fs::remove_all(old_path, ec);
  UnregisterTemporary(old_path);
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

void CheckRegularFile(const std::string& path) {
  // A FIFO or device would block or never end: only regular files are read.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  REGNET_CHECK(!ec && std::filesystem::exists(status))
      << path << ": no such file";
  REGNET_CHECK(!std::filesystem::is_directory(status))
      << path << ": is a directory, expected a file";
  REGNET_CHECK(std::filesystem::is_regular_file(status))
      << path << ": not a regular file (a FIFO, socket or device)";
}

std::string ReadFile(const std::string& path) {
  CheckRegularFile(path);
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
