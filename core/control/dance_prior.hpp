#pragma once
// AMP's discriminator as a motion prior for the dance model (beyond the paper): D tells the
// corpus's clean clips (real) from the dance model's samples (fake), both as kinematic
// transitions x = [phi(s), phi(s')] of AMP's per-frame features computed from the motion
// (physics/amp_features.hpp: no simulation), normalized by a RunningNormalizer fitted to the
// real transitions. D is trained by AMP's least-squares objective with the gradient penalty
// (discriminator.hpp, eq. 8 of AMP) and a sample's style reward is the mean over its
// transitions of
//   r_S = max(0, 1 - 0.25 (D - 1)^2)                                        (AMP eq. 7)
// which the learner normalizes per track like its other rewards (one more advantage).
//
// The state (network, Adam, normalizer, minibatch stream, steps taken) is saved with the
// learner's and in its own file, little-endian:
//   magic "DNCDPRI\0" | u32 format (1) | MlpConfig | u32 ParamLayout fingerprint
//   | i64 Adam steps taken | u64 rng seed | u64 rng counter | floats params | Adam state
//   | blob transition normalizer | u32 CRC-32 of every byte before it
// (sections as file_sections.hpp). Reading checks every field and that the network takes
// the transitions of the caller's motion layout.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/control/discriminator.hpp"
#include "core/control/normalizer.hpp"
#include "core/control/rng.hpp"
#include "core/control/training_state.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::control {

struct DancePriorConfig {
  std::vector<Index> hidden = {256, 128};  // AMP's discriminator is (1024, 512): ours is smaller
  // AMP's w_gp 10. Adam at 1e-4: AMP's 1e-5 meets millions of transitions per run, ours a
  // few thousand per iteration and `steps` steps on them.
  DiscriminatorConfig discriminator{.adam = {.learning_rate = 1e-4}};
  Index minibatch = 256;   // real and fake transitions per Adam step, each
  int steps = 16;          // Adam steps per iteration (on its samples)
  int warmup_steps = 200;  // a fresh prior's steps on the first samples before their reward
};

struct DancePrior {
  MlpConfig config;              // in = 2 x features per frame, out = 1
  NetworkState disc;             // parameters and Adam state
  RunningNormalizer normalizer;  // of the transitions (config.in channels)
  Rng rng;                       // the minibatches' draws
  int64_t steps = 0;             // Adam steps taken (0: fresh, untrained)

  bool operator==(const DancePrior&) const = default;
};

// A fresh prior for transitions of 2 x `features` channels: D initialized from `seed`, the
// normalizer fitted to `real` (rows x 2 features).
Result<DancePrior> new_dance_prior(const DancePriorConfig& config, Index features,
                                   const Matrix<float>& real, uint64_t seed);

// The mean r_S of each sample's transitions: `fake` holds the samples' rows back to back,
// `rows[s]` of sample s (the sum is fake.rows()).
std::vector<double> dance_style_rewards(const DancePrior& prior, const Matrix<float>& fake,
                                        std::span<const Index> rows);

// `steps` Adam steps of L_D on minibatches of `real` against `fake` (raw transitions; both
// normalized by the prior's normalizer), drawn from the prior's stream; then the normalizer
// takes the fakes (as the policy's trainer does). The steps' statistics averaged.
// Bit-identical for a given thread count.
DiscStats train_dance_prior(const DancePriorConfig& config, DancePrior& prior,
                            const Matrix<float>& real, const Matrix<float>& fake, int steps,
                            nn::ThreadPool* pool = nullptr);

std::vector<std::byte> dance_prior_to_bytes(const DancePrior& prior);
// `source` names the file in errors; `features` is the caller's per-frame feature count:
// a prior of another width is refused ("does not fit the motion layout").
Result<DancePrior> dance_prior_from_bytes(std::span<const std::byte> bytes,
                                          const std::string& source, Index features);
Status save_dance_prior(const std::string& path, const DancePrior& prior);
Result<DancePrior> load_dance_prior(const std::string& path, Index features);

}  // namespace dancerl::control
