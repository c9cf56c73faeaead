#include "tandem/planner/executor.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace tandem::planner {

void CancelToken::throw_if_cancelled() const {
  if (cancelled()) throw Cancelled();
}

void SerialExecutor::parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) {
  for (std::size_t i = 0; i < n; ++i) body(i);
}

struct ThreadPoolExecutor::Impl {
  explicit Impl(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

ThreadPoolExecutor::ThreadPoolExecutor(std::size_t workers) {
  const std::size_t n = workers ? workers : std::max(1u, std::thread::hardware_concurrency());
  impl_ = std::make_unique<Impl>(static_cast<int>(n));
}

ThreadPoolExecutor::~ThreadPoolExecutor() = default;

std::size_t ThreadPoolExecutor::concurrency() const { return static_cast<std::size_t>(impl_->arena.max_concurrency()); }

void ThreadPoolExecutor::parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) {
  // Every task runs even when an earlier one throws; the error of the lowest index wins, so the reported
  // failure does not depend on scheduling.
  std::vector<std::exception_ptr> errors(n);
  impl_->arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      try {
        body(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    });
  });
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace tandem::planner
