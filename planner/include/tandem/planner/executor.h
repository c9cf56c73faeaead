#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace tandem::planner {

/// Cooperative cancellation: a flag plus an optional deadline, checked inside every long loop.
class CancelToken {
 public:
  void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  void set_deadline(std::chrono::steady_clock::time_point t) { deadline_ = t; }
  bool cancelled() const {
    return cancelled_.load(std::memory_order_relaxed) || (deadline_ && std::chrono::steady_clock::now() > *deadline_);
  }
  /// Throws Cancelled when cancelled; call it where unwinding is the right response.
  void throw_if_cancelled() const;

 private:
  std::atomic<bool> cancelled_{false};
  std::optional<std::chrono::steady_clock::time_point> deadline_;
};

/// Thrown by CancelToken::throw_if_cancelled.
struct Cancelled : std::exception {
  const char* what() const noexcept override { return "cancelled"; }
};

/// Runs independent tasks; stages merge results by index so output never depends on the worker count.
class Executor {
 public:
  virtual ~Executor() = default;
  /// Calls body(i) for i in [0, n), possibly concurrently; rethrows the first exception by lowest index.
  virtual void parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) = 0;
  virtual std::size_t concurrency() const = 0;
};

/// Runs every task on the calling thread, in index order.
class SerialExecutor final : public Executor {
 public:
  void parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) override;
  std::size_t concurrency() const override { return 1; }
};

/// A TBB task arena limited to `workers` threads (0 = number of cores).
class ThreadPoolExecutor final : public Executor {
 public:
  explicit ThreadPoolExecutor(std::size_t workers = 0);
  ~ThreadPoolExecutor() override;
  void parallel_for(std::size_t n, const std::function<void(std::size_t)>& body) override;
  std::size_t concurrency() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Receives progress of a running stage: stage name, fraction in [0, 1], a short message.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void progress(const std::string& stage, double fraction, const std::string& message) = 0;
};

/// Discards progress.
class NullProgress final : public ProgressSink {
 public:
  void progress(const std::string&, double, const std::string&) override {}
};

}  // namespace tandem::planner
