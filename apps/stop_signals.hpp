// stop_signals.hpp — SIGINT, SIGTERM and SIGHUP during a long run: the first asks the run to
// stop reading and save what it has; a second one exits at once, after `last_words`.
#pragma once

#include <signal.h>

#include <atomic>
#include <functional>
#include <thread>

namespace a1slam::app {

class StopSignals {
 public:
  /// Blocks the three signals in this thread and every thread started after it, and waits for
  /// them on a thread of its own: construct it before any other thread starts.
  explicit StopSignals(std::function<void()> last_words);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// The first signal received, 0 while none.
  int received() const { return first_.load(); }
  /// The shell's convention: 128 + the signal (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
  static int exit_code(int signal) { return 128 + signal; }

 private:
  void wait();

  std::function<void()> last_words_;
  sigset_t signals_{}, previous_{};
  std::atomic<int> first_{0};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace a1slam::app
