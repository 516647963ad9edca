#include "core/util/temporary_files.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <utility>
#include <vector>

namespace regnet {
namespace {

namespace fs = std::filesystem;

// A slot of the table is free, being written or read by a thread, or holds a
// path the signal handler may remove.
enum SlotState : int { kFree = 0, kBusy = 1, kReady = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[kMaxTemporaryPathLength];
};

// Preallocated: the signal handler must not allocate.
Slot g_slots[kMaxTemporaries];
static_assert(std::atomic<int>::is_always_lock_free,
              "the signal handler reads the slot states");

// The layout of the records getdents64 returns (linux_dirent64 is not in the
// C library's headers).
struct DirEntry64 {
  uint64_t d_ino;
  int64_t d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[1];
};

// Deep enough for every temporary the writers make (a directory output holds
// pair directories holding files).
constexpr int kMaxTreeDepth = 8;

bool IsDotOrDotDot(const char* name) {
  return name[0] == '.' &&
         (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'));
}

// Removes `name` under the directory `dirfd` and, for a directory, everything
// below it, with async-signal-safe calls only. Other threads may still be
// writing into the tree, so a directory is emptied until rmdir succeeds.
bool RemoveAt(int dirfd, const char* name, int depth) {
  if (unlinkat(dirfd, name, 0) == 0 || errno == ENOENT) return true;
  if ((errno != EISDIR && errno != EPERM) || depth >= kMaxTreeDepth)
    return false;
  for (int pass = 0; pass < 100; ++pass) {
    const int fd =
        openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return errno == ENOENT;
    alignas(8) char buffer[4096];
    for (;;) {
      const long n = syscall(SYS_getdents64, fd, buffer, sizeof(buffer));
      if (n <= 0) break;
      for (long offset = 0; offset < n;) {
        const auto* entry =
            reinterpret_cast<const DirEntry64*>(buffer + offset);
        if (!IsDotOrDotDot(entry->d_name))
          RemoveAt(fd, entry->d_name, depth + 1);
        offset += entry->d_reclen;
      }
    }
    close(fd);
    if (unlinkat(dirfd, name, AT_REMOVEDIR) == 0 || errno == ENOENT)
      return true;
    if (errno != ENOTEMPTY && errno != EEXIST) return false;
  }
  return false;
}

// Writes `text` to stderr (async-signal-safe).
void WriteStderr(const char* text) {
  size_t left = std::strlen(text);
  while (left > 0) {
    const ssize_t n = write(STDERR_FILENO, text, left);
    if (n <= 0) return;
    text += n;
    left -= static_cast<size_t>(n);
  }
}

// Decimal digits of `value` >= 0 into `out` (async-signal-safe).
void FormatInt(long value, char out[24]) {
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value > 0 && n < 23);
  for (int i = 0; i < n; ++i) out[i] = digits[n - 1 - i];
  out[n] = '\0';
}

std::atomic<bool> g_handling{false};

void OnTerminatingSignal(int signal_number) {
  // A second signal, on another thread, waits for the first one's _exit.
  if (g_handling.exchange(true)) {
    for (;;) pause();
  }
  const int removed = RemoveRegisteredTemporaries();
  char count[24];
  FormatInt(removed, count);
  WriteStderr(signal_number == SIGINT ? "\nregnet: interrupted (SIGINT)"
                                      : "\nregnet: terminated (SIGTERM)");
  WriteStderr("; removed ");
  WriteStderr(count);
  WriteStderr(removed == 1 ? " temporary output\n" : " temporary outputs\n");
  _exit(128 + signal_number);
}

}  // namespace

void RegisterTemporary(const std::string& path) {
  std::error_code ec;
  const std::string absolute = fs::absolute(path, ec).string();
  if (ec || absolute.size() >= static_cast<size_t>(kMaxTemporaryPathLength))
    return;
  for (Slot& slot : g_slots) {
    int expected = kFree;
    if (!slot.state.compare_exchange_strong(expected, kBusy)) continue;
    std::memcpy(slot.path, absolute.c_str(), absolute.size() + 1);
    slot.state.store(kReady, std::memory_order_release);
    return;
  }
}

void UnregisterTemporary(const std::string& path) {
  std::error_code ec;
  const std::string absolute = fs::absolute(path, ec).string();
  if (ec) return;
  for (Slot& slot : g_slots) {
    int expected = kReady;
    if (slot.state.load(std::memory_order_acquire) != kReady) continue;
    if (!slot.state.compare_exchange_strong(expected, kBusy)) continue;
    if (absolute == slot.path) {
      slot.state.store(kFree, std::memory_order_release);
      return;
    }
    slot.state.store(kReady, std::memory_order_release);
  }
}

int NumRegisteredTemporaries() {
  int n = 0;
  for (const Slot& slot : g_slots)
    n += slot.state.load(std::memory_order_acquire) == kReady;
  return n;
}

int RemoveRegisteredTemporaries() {
  int removed = 0;
  for (Slot& slot : g_slots) {
    if (slot.state.load(std::memory_order_acquire) != kReady) continue;
    if (access(slot.path, F_OK) != 0) continue;
    removed += RemoveAt(AT_FDCWD, slot.path, 0);
  }
  return removed;
}

void InstallTemporaryCleanupHandlers() {
  static std::once_flag once;
  std::call_once(once, []() {
    struct sigaction action;
    std::memset(&action, 0, sizeof(action));
    action.sa_handler = OnTerminatingSignal;
    sigfillset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
  });
}

long TemporaryOwnerPid(const std::string& filename) {
  const size_t tmp = filename.rfind(".tmp");
  const size_t underscore = filename.rfind('_');
  if (filename.size() < 2 || filename[0] != '.' || tmp == std::string::npos ||
      tmp == 0 || underscore == std::string::npos || underscore < tmp + 5 ||
      underscore + 1 == filename.size()) {
    return -1;
  }
  const auto digits = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      if (filename[i] < '0' || filename[i] > '9') return false;
    }
    return end > begin && end - begin <= 18;
  };
  if (!digits(tmp + 4, underscore) ||
      !digits(underscore + 1, filename.size())) {
    return -1;
  }
  return std::stol(filename.substr(tmp + 4, underscore - tmp - 4));
}

int RemoveStaleTemporaries(const std::string& dir) {
  const long own_pid = getpid();
  // Listed first, removed after: the directory does not change under the
  // iterator.
  std::vector<std::pair<fs::path, long>> candidates;
  std::error_code ec;
  for (const auto& entry :
       fs::directory_iterator(dir.empty() ? "." : dir, ec)) {
    const long pid = TemporaryOwnerPid(entry.path().filename().string());
    if (pid > 0 && pid != own_pid) candidates.emplace_back(entry.path(), pid);
  }
  int removed = 0;
  for (const auto& [path, pid] : candidates) {
    if (kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code remove_ec;
      fs::remove_all(path, remove_ec);
      if (remove_ec) continue;
      ++removed;
      std::fprintf(stderr,
                   "removed %s, a temporary left by process %ld, which no "
                   "longer runs\n",
                   path.c_str(), pid);
    } else {
      std::fprintf(stderr,
                   "note: %s is a temporary of process %ld, which is still "
                   "running; it is left alone\n",
                   path.c_str(), pid);
    }
  }
  return removed;
}

}  // namespace regnet
