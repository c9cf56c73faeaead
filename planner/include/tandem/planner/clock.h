#pragma once
// Wall time of the steady (monotonic) clock, for the seconds that reports, logs and benchmarks print.
#include <chrono>

namespace tandem::planner {

/// Seconds of steady-clock time since `t0`.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace tandem::planner
