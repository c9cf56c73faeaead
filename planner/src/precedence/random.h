#pragma once
// A tiny seeded generator with a fixed algorithm (SplitMix64), so sampled outputs are identical on every platform
// and standard library (std:: distributions are implementation-defined).
#include <cstdint>
#include <string>

namespace tandem::planner::precedence {

/// SplitMix64 generator: 64-bit state, uniform doubles in [0, 1).
class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) { return n ? next() % n : 0; }

 private:
  std::uint64_t state_;
};

/// FNV-1a hash of a string (stable across platforms, unlike std::hash).
inline std::uint64_t stable_hash(const std::string& s, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

}  // namespace tandem::planner::precedence
