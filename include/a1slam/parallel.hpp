// parallel.hpp — an explicit thread budget for the parallel parts of the core (TBB inside).
// Work is split into fixed index ranges whatever the thread count, so results that are
// reduced in index order are the same with 1 thread or many.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>

namespace a1slam {

class Parallel {
 public:
  /// threads >= 1; throws std::invalid_argument otherwise.
  explicit Parallel(int threads = 1);
  ~Parallel();
  Parallel(const Parallel&) = delete;
  Parallel& operator=(const Parallel&) = delete;

  int threads() const { return threads_; }
  /// Calls f(i) for i in [0, n), on up to threads() threads; serially when threads() == 1.
  void for_each(std::size_t n, const std::function<void(std::size_t)>& f) const;

 private:
  int threads_;
  struct Arena;  // TBB stays out of the public headers
  std::unique_ptr<Arena> arena_;
};

}  // namespace a1slam
