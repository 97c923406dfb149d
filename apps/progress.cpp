#include "progress.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <string>

namespace a1slam::app {

Progress::Progress(std::size_t total, bool enabled)
    : total_(total),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void Progress::update(std::size_t done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_draw_).count() < 0.1 && done != total_) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string line;
  if (total_ > 0) {
    const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    const int width = 30, filled = static_cast<int>(fraction * width);
    const double eta =
        rate > 0.0 ? static_cast<double>(total_ - std::min(done, total_)) / rate : 0.0;
    line = fmt::format("[{}{}] {:3.0f}% {}/{} scans, {:.0f} scans/s, ETA {:.0f} s",
                       std::string(filled, '='), std::string(width - filled, ' '), 100.0 * fraction,
                       done, total_, rate, eta);
  } else {
    line = fmt::format("{} scans, {:.0f} scans/s", done, rate);
  }
  fmt::print(stderr, "\r{}\x1b[K", line);
  drawn_ = true;
}

void Progress::clear() {
  if (drawn_) fmt::print(stderr, "\r\x1b[K");
}

void Progress::finish() {
  if (drawn_) fmt::print(stderr, "\n");
  drawn_ = false;
}

}  // namespace a1slam::app
