#include "a1slam/parallel.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <stdexcept>
#include <string>

namespace a1slam {

struct Parallel::Arena {
  explicit Arena(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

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
  arena_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                      });
  });
}

}  // namespace a1slam
