#pragma once

#include <string>

namespace regnet {

// The temporaries of AtomicOutput (".NAME.tmpPID_N" beside the target NAME)
// and what removes them when a run does not end normally:
// - an interrupted run (SIGINT, SIGTERM) removes its registered temporaries in
//   the signal handler and exits with 128 + the signal (130, 143);
// - a killed run (SIGKILL, a crash) cannot, so the next run that writes into
//   the same directory removes the temporaries of processes that no longer
//   exist, and names on stderr those of processes that are still running.

// Adds `path` (a file or a directory tree) to the table the signal handler
// removes. The table is preallocated (kMaxTemporaries paths of at most
// kMaxTemporaryPathLength bytes): a path that does not fit is not registered
// and is then only removed by a later run.
void RegisterTemporary(const std::string& path);
// Removes `path` from that table (after a commit or a normal cleanup).
void UnregisterTemporary(const std::string& path);
constexpr int kMaxTemporaries = 256;
constexpr int kMaxTemporaryPathLength = 4096;

// The number of paths now registered.
int NumRegisteredTemporaries();

// Installs the SIGINT and SIGTERM handlers that remove the registered
// temporaries (with async-signal-safe calls only: unlinkat, openat, getdents64,
// rmdir) and _exit(128 + signal). Idempotent.
void InstallTemporaryCleanupHandlers();

// Removes the registered temporaries now, as the signal handler does; returns
// how many of them were removed. Async-signal-safe.
int RemoveRegisteredTemporaries();

// The PID in a temporary's name ".NAME.tmpPID_N", or -1 when `filename` is not
// such a name.
long TemporaryOwnerPid(const std::string& filename);

// Removes every entry of `dir` named like a temporary whose process no longer
// exists (the PID is in the name) and names on stderr those of other
// processes that are still running (the PID may have been reused, so they are
// left alone). Returns the number removed. AtomicOutput calls it once per
// process for the directory of each target, so the debris of a killed run
// goes away with the next write there.
int RemoveStaleTemporaries(const std::string& dir);

}  // namespace regnet
