#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace regnet {

// A thread-safe progress bar on stderr: "label [=====>    ] 12/89 3.4 it/s ETA
// 21s message". On a terminal it redraws in place; otherwise (logs, CI) it
// prints a line at every 10 % so logs stay short. Quiet mode prints nothing.
class ProgressBar {
 public:
  ProgressBar(std::string label, int64_t total, bool quiet = false);
  ~ProgressBar();

  // Advances by n and redraws when due.
  void Increment(int64_t n = 1);
  // A short trailing message (e.g. "loss 0.31").
  void SetMessage(const std::string& message);
  // Draws the final state and ends the line; called by the destructor if
  // needed.
  void Finish();

 private:
  void DrawLocked(bool force);

  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  bool quiet_;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  int64_t last_drawn_done_ = -1;
  std::string message_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace regnet
