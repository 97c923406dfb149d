// progress.hpp — a one-line progress bar with rate and ETA on a terminal; silent otherwise.
#pragma once

#include <chrono>
#include <cstddef>

namespace a1slam::app {

class Progress {
 public:
  /// `total` items (0 if unknown); draws only when `enabled` (a terminal).
  Progress(std::size_t total, bool enabled);
  void update(std::size_t done);
  /// Erases the bar so a message can be printed on a clean line.
  void clear();
  void finish();

 private:
  std::size_t total_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace a1slam::app
