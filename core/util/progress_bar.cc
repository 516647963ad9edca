#include "core/util/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace regnet {

ProgressBar::ProgressBar(std::string label, int64_t total, bool quiet)
    : label_(std::move(label)),
      total_(std::max<int64_t>(total, 0)),
      quiet_(quiet),
      tty_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Increment(int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  DrawLocked(false);
}

void ProgressBar::SetMessage(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  message_ = message;
}

void ProgressBar::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  DrawLocked(true);
  finished_ = true;
  if (!quiet_ && tty_) std::fputc('\n', stderr);
}

void ProgressBar::DrawLocked(bool force) {
  if (quiet_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const int decile = total_ > 0 ? static_cast<int>(10 * done_ / total_) : 0;
  if (!force) {
    if (tty_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
    if (!tty_ && decile == last_decile_) return;
  }
  // In logs the final state is printed once, not again by Finish().
  if (!tty_ && done_ == last_drawn_done_) return;
  last_draw_ = now;
  last_drawn_done_ = done_;
  last_decile_ = decile;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0.0;
  const double eta = rate > 0 && total_ > done_ ? (total_ - done_) / rate : 0.0;
  constexpr int kWidth = 30;
  const int filled =
      total_ > 0 ? static_cast<int>(kWidth * std::min(done_, total_) / total_)
                 : 0;
  std::string bar(kWidth, ' ');
  for (int i = 0; i < filled; ++i) bar[i] = '=';
  if (filled < kWidth && done_ > 0) bar[filled] = '>';
  std::fprintf(stderr, "%s%s [%s] %lld/%lld %.2f it/s ETA %.0fs %s%s",
               tty_ ? "\r" : "", label_.c_str(), bar.c_str(),
               static_cast<long long>(done_), static_cast<long long>(total_),
               rate, eta, message_.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

}  // namespace regnet
