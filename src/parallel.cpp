#include "a1slam/parallel.hpp"

#include <stdexcept>
#include <string>

#ifdef A1SLAM_PARALLEL_STD_THREADS
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>
#else
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

namespace a1slam {

#ifdef A1SLAM_PARALLEL_STD_THREADS
// Plain threads, for ThreadSanitizer builds (make tsan): TBB's own synchronisation is not
// instrumented there, so its scheduler would hide real races among false ones.
struct Parallel::Arena {
  explicit Arena(int threads) : threads(threads) {}
  int threads;
  void for_each(std::size_t n, const std::function<void(std::size_t)>& f) const {
    std::atomic<std::size_t> next = 0;
    std::exception_ptr failure;
    std::mutex failure_mutex;
    const auto work = [&] {
      for (std::size_t i = next++; i < n; i = next++) {
        try {
          f(i);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(failure_mutex);
          if (!failure) failure = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads && static_cast<std::size_t>(t) < n; ++t) pool.emplace_back(work);
    work();
    for (auto& thread : pool) thread.join();
    if (failure) std::rethrow_exception(failure);
  }
};
#else
struct Parallel::Arena {
  explicit Arena(int threads) : arena(threads) {}
  tbb::task_arena arena;
  void for_each(std::size_t n, const std::function<void(std::size_t)>& f) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                        });
    });
  }
};
#endif

Parallel::Parallel(int threads) : threads_(threads) {
  if (threads < 1)
    throw std::invalid_argument("Parallel: threads must be >= 1, got " + std::to_string(threads));
  if (threads > 1) arena_ = std::make_unique<Arena>(threads);
}

Parallel::~Parallel() = default;

void Parallel::for_each(std::size_t n, const std::function<void(std::size_t)>& f) const {
  if (!arena_ || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  arena_->for_each(n, f);
}

}  // namespace a1slam
