#pragma once
// Between the wire (idl/rl.idl messages) and the core types: checksums, conversions, and the
// checks every receiver runs before trusting a message. A failed check names its kind
// (a short stable word: "checksum", "shape", "nan", ...) so receivers count drops by kind.

#include <cstdint>
#include <expected>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/motion.hpp"
#include "idl/rl.h"
#include "idl/status.h"

namespace dancerl::wire {

using nn::Index;
using nn::Matrix;

// The topics (docs/architecture.md). QoS profiles are named <kind>_writer/_reader.
inline constexpr const char* kCatalogTopic = "dancerl/catalog";
inline constexpr const char* kWeightsTopic = "dancerl/weights";
inline constexpr const char* kProgressTopic = "dancerl/progress";
inline constexpr const char* kTrajectoriesTopic = "dancerl/trajectories";
inline constexpr const char* kIterationsTopic = "dancerl/iterations";
inline constexpr const char* kStatusTopic = "dancerl/status";

// Upper bound on a trajectory's latents (floats): far above edge-sized chains of 5 s.
inline constexpr size_t kMaxTrajectoryFloats = size_t{64} << 20;

uint32_t params_checksum(std::span<const float> params);
uint32_t catalog_checksum(const msg::Catalog& catalog);
uint32_t trajectory_checksum(const msg::Trajectory& trajectory);

// A refused message: why (`kind`, for counters) and what exactly (`detail`, for the log).
struct Refusal {
  std::string kind;
  std::string detail;
};

// --- weights ---------------------------------------------------------------------------
// A model as the weights topic carries it.
struct WireModel {
  diffusion::DenoiserConfig config;
  motion::MinMaxNormalizer motion_normalizer;
  motion::MinMaxNormalizer music_normalizer;  // channels() == 0: raw features
  nn::Buffer<float> params;
  diffusion::SamplerConfig sampler;
  // The chain steps (from the first) whose score gradient the trajectories carry; 0: none.
  int score_steps = 0;
};

msg::Weights make_weights(const std::string& run_id, uint32_t version, const WireModel& model,
                          std::vector<msg::Task> tasks);
// Checks the config is one this build can run (layout fingerprint), the sizes, the
// normalizers, the checksum and that every parameter is finite.
Result<WireModel> read_weights(const msg::Weights& weights);

// The model's music input for (frames x 35) raw features.
Matrix<float> music_input(const WireModel& model, const Matrix<float>& features);

// --- catalog ---------------------------------------------------------------------------
struct TrackView {
  const msg::Track* track = nullptr;
  Matrix<float> features;  // (frames x 35)
};
// Checks the checksum and every track's shape and values.
Status check_catalog(const msg::Catalog& catalog);
Matrix<float> track_features(const msg::Track& track);  // (frames x 35)
const msg::Track* find_track(const msg::Catalog& catalog, const std::string& id);

// --- trajectories ----------------------------------------------------------------------
// Checks a trajectory against what its version's weights say: run id, shapes, sizes,
// finite values, checksum. Returns the refusal or nothing. More than `max_floats` latent
// values is "oversized" (no model makes that many), checked before anything is read.
std::optional<Refusal> check_trajectory(const msg::Trajectory& trajectory,
                                        const std::string& run_id,
                                        const diffusion::DenoiserConfig& config, int ddim_steps,
                                        size_t max_floats = kMaxTrajectoryFloats);

// A trajectory as the actor makes it and the learner and the evaluator take it: the task it
// answers, the chain, the scores. What the Trajectory message carries, in core types.
struct TrajectoryData {
  std::string run_id;
  uint32_t version = 0;     // of the weights it was sampled with
  uint64_t learner_id = 0;  // Weights::learner_id of those weights
  std::string actor_id;     // "host:pid"
  uint32_t task_id = 0;
  std::string track_id;
  int32_t start_frame = 0;
  uint64_t seed = 0;
  std::vector<Matrix<float>> latents;  // (K+1) of (F x C): x_T first, x_0 last
  std::vector<double> log_probs;       // (K)
  // The foot-ground guidance's shift of each step's mean: K of (F x C), empty for an
  // unguided chain; the learner replays each step as N(mu_theta + shift, sigma^2).
  std::vector<Matrix<float>> mean_shifts;
  // (F x kMotionRowWidth) the dance as scored (motion_rows), or empty (an actor that does
  // not send it); the learner's dance prior needs it.
  Matrix<float> motion;
  // sum_k d log p_k / d params over the weights' score_steps (Sampler's score_gradient), or
  // empty (weights of score_steps 0).
  std::vector<float> score_gradient;
  int32_t score_steps = 0;  // the steps it sums (0 without one)
  double r_imit = 0, r_anti = 0, r_policy = 0;          // eq. 5, eq. 6, eq. 1
  bool failed = false;                                  // the imitation fell
  std::vector<std::pair<std::string, double>> metrics;  // per-sample metrics
  double sample_seconds = 0, score_seconds = 0;
  double publish_seconds = 0;  // the actor's previous write()
};

// A motion as the trajectory carries it: per frame the root position (3) and the 24 joints'
// axis-angle rotations (72), (frames x 75); and back at `fps` (an empty motion for rows of
// another width).
inline constexpr Index kMotionRowWidth = 75;
Matrix<float> motion_rows(const motion::Motion& motion);
motion::Motion motion_from_rows(const Matrix<float>& rows, double fps = 30.0);

// The message of `data`, with its checksum. Every latent has the first one's shape.
msg::Trajectory make_trajectory(const TrajectoryData& data);
// The data of a trajectory that passes check_trajectory (the same arguments), or the refusal.
std::expected<TrajectoryData, Refusal> read_trajectory(const msg::Trajectory& trajectory,
                                                       const std::string& run_id,
                                                       const diffusion::DenoiserConfig& config,
                                                       int ddim_steps,
                                                       size_t max_floats = kMaxTrajectoryFloats);

// What an iteration record says of a sample the learner used: `data` without its chain,
// with the time the learner took it; and back (no latents, no log-probabilities; the run,
// version and learner are the record's).
msg::AcceptedSample make_accepted_sample(const TrajectoryData& data, double received_unix_s);
TrajectoryData read_accepted_sample(const msg::AcceptedSample& sample);

// The beats of a track inside frames [start, start + frames) at 30 fps, in seconds from the
// window's start (what the scorer's BAS takes).
std::vector<double> window_beats(const msg::Track& track, long start, long frames);

// A heartbeat of this process (host, pid, wall clock filled in), with its counters
// (name -> value: totals such as "published", "dropped.nan"; the monitor shows them).
using Counters = std::vector<std::pair<std::string, double>>;
msg::Status make_status(const std::string& run_id, const std::string& role, uint64_t seq,
                        int64_t weights_version, const std::string& state,
                        const Counters& counters = {});

// "host:pid" of the process that sent `status` (what process_id() gives there).
std::string status_sender(const msg::Status& status);
// The value of counter `name` of a heartbeat; nullopt when absent or not finite.
std::optional<double> status_counter(const msg::Status& status, const std::string& name);

// "host:pid" of this process.
std::string process_id();
std::string host_name();
double unix_now();

}  // namespace dancerl::wire
