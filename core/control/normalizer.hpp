#pragma once
// Running mean and variance of observations (or discriminator features), and the
// normalization (x - mean) / sqrt(var + epsilon) clipped to [-clip, clip], as rl_games'
// RunningMeanStd and OpenAI baselines' RunningMeanStd: a batch's mean and (biased) variance
// are merged into the running ones by the parallel algorithm of Chan, Golub and LeVeque
// (1979):
//   delta = mean_b - mean,  n' = n + n_b,  mean' = mean + delta n_b / n'
//   var' = (var n + var_b n_b + delta^2 n n_b / n') / n'
// The statistics start at mean 0, variance 1, count 1e-4 (baselines' epsilon) and are kept
// in double. A frozen normalizer ignores update() (a trained model's).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::control {

using nn::Index;
using nn::Matrix;

class RunningNormalizer {
 public:
  struct Config {
    double clip = 5.0;
    double epsilon = 1e-5;  // inside the square root
    double initial_count = 1e-4;
    bool operator==(const Config&) const = default;
  };

  RunningNormalizer() = default;
  explicit RunningNormalizer(Index channels) : RunningNormalizer(channels, Config{}) {}
  RunningNormalizer(Index channels, const Config& config);

  // batch (rows x channels); no-op when frozen or empty.
  template <class T>
  void update(const Matrix<T>& batch);

  // (rows x channels) normalized and clipped, in T.
  template <class T>
  Matrix<T> normalize(const Matrix<T>& x) const;

  Index channels() const { return static_cast<Index>(mean_.size()); }
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& variance() const { return var_; }
  double count() const { return count_; }
  const Config& config() const { return config_; }
  bool frozen() const { return frozen_; }
  void set_frozen(bool frozen) { frozen_ = frozen; }

  // Little-endian: magic "DNCRMS\0\0" | i64 channels | f64 clip, epsilon, initial_count,
  // count | u8 frozen | f64 mean[C] | f64 var[C] | u32 CRC-32 of what precedes.
  std::vector<std::byte> to_bytes() const;
  // `source` names the file (or the section of one) in errors.
  static Result<RunningNormalizer> from_bytes(std::span<const std::byte> bytes,
                                              const std::string& source);

  bool operator==(const RunningNormalizer&) const = default;

 private:
  Config config_;
  std::vector<double> mean_, var_;
  double count_ = 0.0;
  bool frozen_ = false;
};

}  // namespace dancerl::control
