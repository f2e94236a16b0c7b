#pragma once
// The evaluator's fixed-seed evaluation of one weights version: every held-out (test)
// track of the catalog, `windows_per_track` 5 s windows at fixed places with fixed seeds
// (the same at every version), sampled with the version's weights, scored in MuJoCo, and
// the full metric suite over the set. No DDS here: the evaluator role calls it.

#include <memory>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/physics/imitator.hpp"
#include "idl/rl.h"
#include "idl/wire/wire.hpp"
#include "storage/metrics/records.hpp"

namespace dancerl::evaluator {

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

// Metrics: mean_r_imit, mean_r_anti, mean_r_policy, fall_rate, mean of every per-sample
// metric of the scorer under its own name (penetration_rate, pfc, bas, magnitude, ...),
// div_k, div_g (and fid_k, fid_g) when ground truth is given.
Result<metrics_store::EvaluationRecord> evaluate(const msg::Catalog& catalog,
                                                 const wire::WireModel& model,
                                                 const std::string& run_id, uint32_t version,
                                                 const EvaluationOptions& options,
                                                 const GroundTruth* ground_truth, nn::ThreadPool& pool);

}  // namespace dancerl::evaluator
