#pragma once
// The corpus's own pseudo-random numbers. std::uniform_*_distribution and
// std::normal_distribution are implementation-defined (their output differs between
// standard libraries), so the corpus draws everything from SplitMix64 (Steele, Lea &
// Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014) with the
// conversions written out here. Every track and dancer gets its own stream derived from
// the corpus seed, so one track's bytes do not depend on how many others are made.

#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>
#include <utility>

namespace dancerl::corpus {

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  // A generator for a named sub-stream: same parent seed and key give the same stream.
  static Rng derive(uint64_t seed, std::string_view key, uint64_t index = 0) {
    uint64_t h = 1469598103934665603ull;  // FNV-1a 64 over the key, then mixed with index
    for (const char c : key) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    Rng mix(seed ^ h);
    mix.next();
    return Rng(mix.next() ^ (index * 0x9E3779B97F4A7C15ull));
  }

  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive); the modulo bias is below 2^-40 for our ranges.
  int uniform_int(int lo, int hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(next() % span);
  }
  bool chance(double p) { return uniform() < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }
  // Standard normal by Box-Muller (one value per call, the second discarded for simplicity).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Index drawn with probability proportional to weights (all >= 0, not all 0).
  int weighted(std::span<const double> weights) {
    double total = 0;
    for (const double w : weights) total += w;
    double x = uniform() * total;
    for (size_t i = 0; i < weights.size(); ++i) {
      x -= weights[i];
      if (x < 0) return static_cast<int>(i);
    }
    return static_cast<int>(weights.size()) - 1;
  }
  // Fisher-Yates.
  template <class T>
  void shuffle(std::span<T> values) {
    for (size_t i = values.size(); i > 1; --i) {
      const size_t j = static_cast<size_t>(next() % i);
      std::swap(values[i - 1], values[j]);
    }
  }

 private:
  uint64_t state_;
};

}  // namespace dancerl::corpus
