#pragma once
// The learner's dance prior (LearnerOptions::style_weight > 0; core/control/dance_prior.hpp):
// AMP's discriminator trained by the learner as the samples arrive, on the corpus's clean
// training clips (real) against the samples of each version (fake), both as transitions of
// AMP's features computed from the motion (physics/amp_features.hpp: kinematic, at the
// motions' 30 fps). Per iteration, in AMP's order: every sample's r_S from the current D
// (a fresh prior first takes its warm-up steps on the first samples, so that the first
// rewards are not those of a random D), then D's Adam steps on these samples.

#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/control/dance_prior.hpp"
#include "core/nn/thread_pool.hpp"
#include "learner/learner.hpp"

namespace dancerl::learner {

using nn::Matrix;

// Per-frame AMP features of the motions the prior sees (physics::kAmpFeatureSize).
nn::Index style_feature_size();

// The style weight within [0, kMaxStyleWeight], and a --style-prior only with a weight.
Status check_style_weight(double weight, const std::string& prior_file);

// Checks a dance prior file (--style-prior) fits the motion layout: one line naming the file.
Status check_style_prior_file(const std::string& path);

struct StyleStep {
  std::vector<double> rewards;  // r_S of each sample, in order
  control::DiscStats train;     // D's steps on these samples
  int warmup_steps = 0;         // taken before the rewards (a fresh prior's first iteration)
};

class StylePrior {
 public:
  // The real transitions of `corpus_dir`'s clean training clips, and the prior: the saved one
  // (`saved`, a resumed state's bytes; `state_path` names it), else the file `prior_file`,
  // else a fresh one from `seed`.
  static Result<StylePrior> open(const std::string& corpus_dir, const std::vector<std::byte>& saved,
                                 const std::string& state_path, const std::string& prior_file,
                                 uint64_t seed, const control::DancePriorConfig& config = {});

  // `motions` (frames x wire::kMotionRowWidth each, as the trajectories carry them): their
  // r_S, then the prior's training on them.
  Result<StyleStep> step(const std::vector<Matrix<float>>& motions, nn::ThreadPool* pool);

  const control::DancePrior& prior() const { return prior_; }
  nn::Index real_transitions() const { return real_.rows(); }

 private:
  control::DancePriorConfig config_;
  Matrix<float> real_;  // (transitions x 2 features)
  control::DancePrior prior_;
};

}  // namespace dancerl::learner
