#pragma once
// The project's random numbers: a tiny seeded generator with a fixed algorithm (SplitMix64), a portable uniform double
// for std::mt19937_64 streams, and a stable string hash, so sampled outputs are identical on every platform and
// standard library (std:: distributions are implementation-defined).
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

namespace tandem::planner {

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
  /// Two independent standard normal numbers (Box–Muller on two uniforms).
  std::pair<double, double> normals() {
    const double r = std::sqrt(-2.0 * std::log(1.0 - uniform()));
    const double angle = 2 * M_PI * uniform();
    return {r * std::cos(angle), r * std::sin(angle)};
  }

 private:
  std::uint64_t state_;
};

/// A uniform double in [0, 1) from one 64-bit draw: x · 2⁻⁶⁴, kept below 1. This is what libstdc++'s
/// std::uniform_real_distribution<double>(0, 1) makes of one std::mt19937_64 output, but written here, so a stream
/// of std::mt19937_64 (whose algorithm the standard fixes) gives the same doubles on every standard library.
inline double unit_double(std::uint64_t x) {
  const double u = static_cast<double>(x) * 0x1.0p-64;
  return u < 1.0 ? u : std::nextafter(1.0, 0.0);
}

/// FNV-1a hash of a string (stable across platforms, unlike std::hash).
inline std::uint64_t stable_hash(const std::string& s, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

}  // namespace tandem::planner
