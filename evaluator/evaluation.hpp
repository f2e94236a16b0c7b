#pragma once
// The evaluator's fixed-seed evaluation of one weights version: every held-out (test)
// track of the catalog, `windows_per_track` 5 s windows at fixed places with fixed seeds
// (the same at every version), sampled with the version's weights, scored in MuJoCo, and
// the full metric suite over the set. Domain types only: no DDS (the evaluator role converts
// the catalog and the weights, evaluation_wire.hpp) and no SQLite, so that a benchmark links
// it without Fast DDS (library dancerl_evaluation).

#include <memory>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/motion.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/physics/imitator.hpp"

namespace dancerl::evaluator {

// A music track of the run's catalog (the catalog topic's Track, in domain types).
struct EvaluationTrack {
  std::string id;                    // "t17"
  std::string split;                 // "train" or "test": only test tracks are evaluated
  nn::Matrix<float> features;        // (frames x 35) raw music features (core/music)
  std::vector<double> beat_times_s;  // the music's beats
};

struct EvaluationOptions {
  int windows_per_track = 4;
  uint64_t seed = 7;
  std::string corpus_dir;  // ground truth for Div/FID (test clips); empty: those are skipped
  // Imitates the samples instead of the PD tracker (a learned policy, core/policy), as the
  // actors of the run do; null: the PD tracker.
  std::shared_ptr<const physics::Imitator> imitator;
  // Sampled as the run's actors sample (core/diffusion/foot_guidance.hpp; off by default).
  diffusion::FootGuidanceConfig foot_guidance;
  bool hold_contacts = false;
};

// Kinetic and geometric features of the corpus's test clips, cut in 5 s windows.
struct GroundTruth {
  motion::RowMatrixXd kinetic, geometric;  // (windows x 72), (windows x 32)
};
Result<GroundTruth> load_ground_truth(const std::string& corpus_dir);

// Div_k, Div_g, FID_k, FID_g of a set of motions against the ground truth: every motion is
// cut into 5 s windows (back to back, the tail shorter than 5 s dropped) like the truth,
// and only the feature columns where the truth varies are used. Fails with fewer than 2
// windows.
Result<std::vector<std::pair<std::string, double>>> distribution_against(
    const std::vector<const motion::Motion*>& motions, const GroundTruth& truth);

// One version's evaluation: the windows sampled and the metrics' means over them.
struct Evaluation {
  int64_t samples = 0;
  std::vector<std::pair<std::string, double>> metrics;
};

// The evaluation of the model `model` (a weights-only checkpoint: its config, normalizers and
// inference parameters) sampled with `sampler`. Metrics: mean_r_imit, mean_r_anti,
// mean_r_policy, fall_rate, mean of every per-sample metric of the scorer under its own name
// (penetration_rate, pfc, bas, magnitude, ...), div_k, div_g (and fid_k, fid_g) when ground
// truth is given. Fails when no test track is one window long.
Result<Evaluation> evaluate(const std::vector<EvaluationTrack>& tracks,
                            const diffusion::Checkpoint& model,
                            const diffusion::SamplerConfig& sampler,
                            const EvaluationOptions& options, const GroundTruth* ground_truth,
                            nn::ThreadPool& pool);

}  // namespace dancerl::evaluator
