#include "stop_signals.hpp"

#include <fmt/core.h>
#include <pthread.h>

#include <cstdlib>
#include <ctime>
#include <exception>

namespace a1slam::app {

StopSignals::StopSignals(std::function<void()> last_words) : last_words_(std::move(last_words)) {
  sigemptyset(&signals_);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&signals_, s);
  pthread_sigmask(SIG_BLOCK, &signals_, &previous_);
  thread_ = std::thread([this] { wait(); });
}

StopSignals::~StopSignals() {
  done_ = true;
  thread_.join();
  pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
}

void StopSignals::wait() {
  const timespec poll{0, 100'000'000};  // how soon the destructor is noticed
  while (!done_) {
    const int signal = sigtimedwait(&signals_, nullptr, &poll);
    if (signal <= 0) continue;
    int none = 0;
    if (first_.compare_exchange_strong(none, signal)) {
      fmt::print(stderr,
                 "\na1slam: SIG{}: stopping; saving the estimates as they are (a few seconds); "
                 "a second signal exits at once\n",
                 sigabbrev_np(signal));
      continue;
    }
    fmt::print(stderr, "\na1slam: SIG{} again: exiting now\n", sigabbrev_np(signal));
    try {
      if (last_words_) last_words_();
    } catch (const std::exception& e) {
      fmt::print(stderr, "a1slam: error: {}\n", e.what());
    }
    std::_Exit(exit_code(first_));
  }
}

}  // namespace a1slam::app
