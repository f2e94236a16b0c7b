#pragma once
// The random stream of training: a seed and a counter over nn/random.hpp's counter-based
// generator, so the whole state is two integers that a checkpoint saves and restores bit
// for bit, and a draw depends only on (seed, stream, counter), never on threads.

#include <cstdint>

#include "core/nn/random.hpp"

namespace dancerl::control {

struct Rng {
  uint64_t seed = 0;
  uint64_t counter = 0;  // draws taken

  static constexpr uint64_t kStream = 0x636f6e74726f6cULL;  // "control"

  uint64_t next_bits() { return nn::random_bits(seed, kStream, counter++); }
  double next_uniform() { return nn::uniform01(next_bits()); }
  // Standard normal (Box–Muller on a second stream; the counter is shared, so every
  // counter value is used once whatever the mix of draws).
  double next_normal() { return nn::standard_normal(seed, kStream + 1, counter++); }
  // Uniform integer in [0, n) (n > 0; the modulo bias is below 2^-40 for n < 2^24).
  uint64_t next_below(uint64_t n) { return next_bits() % n; }

  bool operator==(const Rng&) const = default;
};

}  // namespace dancerl::control
