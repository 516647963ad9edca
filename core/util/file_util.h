#pragma once

#include <filesystem>
#include <string>

namespace regnet {

// Output that appears under its final name only when complete: write to
// tmp_path(), then Commit() renames it to path(). Destroying an uncommitted
// AtomicOutput removes the temporary file or directory, so a failed run leaves
// nothing half-written. The temporary is registered with
// core/util/temporary_files.h, so SIGINT and SIGTERM remove it too, and the
// first AtomicOutput of a process in a directory removes the temporaries that
// killed runs left there.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& path() const { return path_; }
  const std::string& tmp_path() const { return tmp_path_; }
  // Renames tmp_path() to path(), replacing an existing file (a directory
  // target must not exist, or be empty). Throws regnet::Error on failure.
  void Commit();
  // Commit() that also replaces an existing directory path() (moved aside,
  // then removed once the new one is in place).
  void CommitReplacingDirectory();

 private:
  std::string path_;
  std::string tmp_path_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically (through AtomicOutput).
void WriteFileAtomic(const std::string& path, const std::string& content);
// Throws regnet::Error naming `path` unless it is a regular file (missing, a
// directory, a FIFO, a socket or a device). Call it before opening a path that
// is expected to be a file: a FIFO would block the open forever.
void CheckRegularFile(const std::string& path);
// Reads a whole regular file; throws regnet::Error naming the path when it
// is missing, not a regular file (a FIFO, a device, a directory) or
// unreadable.
std::string ReadFile(const std::string& path);

// Non-throwing file tests: a permission error reads as "absent", so that the
// caller's message names the path instead of the filesystem error.
bool IsFile(const std::filesystem::path& path);
bool IsDir(const std::filesystem::path& path);

}  // namespace regnet
