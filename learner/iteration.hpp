#pragma once
// The steps of one learner iteration that need no bus: the music and the tasks of a version,
// the collection of one valid trajectory per task (every other dropped under a named kind),
// the advantages (per-track normalized reward terms, eq. 4 with the terms beyond the paper)
// and the iteration's record. run_learner (learner.cpp) is the process around them: it
// publishes, reads the topics, beats, checkpoints.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "idl/rl.h"
#include "learner/advantage.hpp"
#include "learner/learner.hpp"
#include "learner/rl_state.hpp"
#include "learner/rl_update.hpp"

namespace dancerl::learner {

using NamedValues = std::vector<std::pair<std::string, double>>;

// The value of the per-sample metric `name`; nullopt when absent.
std::optional<double> find_metric(const NamedValues& metrics, const std::string& name);

// Every corpus track with its features and beats (the catalog), the train ones listed.
struct Music {
  msg::Catalog catalog;
  std::vector<std::string> train;                 // ids, sorted
  std::map<std::string, Matrix<float>> features;  // (frames x 35) by id
};
Result<Music> load_music(const std::string& corpus_dir, const std::string& run_id);

// The tasks of `version`: tracks_per_iter tracks, round-robin over a seeded shuffle of the
// training tracks (so all tracks come up equally often), samples_per_track each.
std::vector<msg::Task> make_tasks(const Music& music, const LearnerOptions& o, uint64_t seed,
                                  uint32_t version);

// The options a learner can run with, checked; the indices of its reward sources among
// anti_freezing_sources() and imitation_sources().
struct RewardSources {
  size_t anti_freezing = 0, imitation = 0;
};
Result<RewardSources> check_learner_options(const LearnerOptions& o);

// The chain steps whose score gradient the actors send for a model of `parameters`
// (Weights::score_steps): the steps the gradient sums, or 0 with --replay-gradients or above
// kMaxScoreGradientParameters (a trajectory must fit the large-data profile's 64 MiB
// shared-memory segment), where the learner replays every chain.
int actor_score_steps(const LearnerOptions& o, int64_t parameters);

// The advantages beyond the paper's two, each normalized per track from one sample metric.
struct ExtraTerm {
  const char* metric;  // the per-sample metric it is made of
  double sign;         // -1: less of it is better
  double weight;
  const char* drop_kind;  // a trajectory without the metric is dropped as this
  const char* fallback;   // the iteration metric counting its batch-normalized samples
  std::map<std::string, std::deque<double>>* buffers;  // its statistics in the learner state
  StatTracker tracker;
  int fallbacks = 0;
  // The learner adds the metric itself (the dance prior's r_style) after the collection: the
  // trajectories are not asked for it.
  bool learner_made = false;
};

// The reward terms and their per-track statistics (advantage.hpp), kept in the learner state.
struct RewardTerms {
  RewardTerms(const LearnerOptions& o, RlState& rl);
  void save_to(RlState& rl) const;  // the statistics into the state
  StatTracker imit, anti;
  std::array<ExtraTerm, 4> extra;  // A_contact, A_magnitude, A_FGD, A_style
};

// Every drop of the run, by kind and by the trajectory's actor (the heartbeat's figures);
// each kind logged once.
struct DropLog {
  std::map<std::string, int64_t> total, by_actor;
  std::set<std::string> logged;
};

// The collection of one version: the first valid trajectory of each task is accepted.
class Collection {
 public:
  Collection(const LearnerOptions& o, const RlState& rl, const Music& music,
             const RewardTerms& terms, const std::vector<msg::Task>& tasks, DropLog& log);

  // Takes `t`: true when it is accepted for its task, false when dropped (counted under
  // its kind in dropped() and in the log).
  bool offer(const msg::Trajectory& t);

  bool complete() const { return accepted_ == tasks_.size(); }
  size_t accepted() const { return accepted_; }
  const std::vector<Sample>& samples() const { return samples_; }              // by task
  const std::vector<NamedValues>& sample_metrics() const { return metrics_; }  // by task
  // The dances as scored (frames x wire::kMotionRowWidth), by task: empty unless a style
  // weight asks for them.
  const std::vector<Matrix<float>>& motions() const { return motions_; }
  // A metric the learner computed of task `task`'s sample (the dance prior's r_style).
  void add_metric(size_t task, const std::string& name, double value) {
    metrics_[task].emplace_back(name, value);
  }
  std::vector<msg::AcceptedSample>& accepted_samples() { return accepted_samples_; }
  const std::map<std::string, int64_t>& dropped() const { return dropped_; }  // this version's

 private:
  void drop(const std::string& actor_id, const std::string& kind, const std::string& detail);

  const LearnerOptions& o_;
  const RlState& rl_;
  const Music& music_;
  const RewardTerms& terms_;
  const std::vector<msg::Task>& tasks_;
  DropLog& log_;
  std::vector<Sample> samples_;
  std::vector<bool> have_;
  std::vector<NamedValues> metrics_;
  std::vector<Matrix<float>> motions_;
  std::vector<msg::AcceptedSample> accepted_samples_;  // the iteration record's
  std::map<std::string, int64_t> dropped_;
  size_t accepted_ = 0;
};

// The advantage of every sample (same order): alpha A_imit + beta A_anti plus the weighted
// terms beyond the paper, each normalized per track (eq. 4); permuted within tracks when
// --shuffle-advantages. Updates the terms' statistics.
struct Advantages {
  std::vector<double> values;
  std::vector<double> r_imit, r_anti;  // the rewards they were made of
  int fallback_imit = 0, fallback_anti = 0;
};
Advantages advantages(const LearnerOptions& o, const RlState& rl,
                      const std::vector<Sample>& samples,
                      const std::vector<NamedValues>& sample_metrics, RewardTerms& terms);

// The iteration's figures for the caller's log line: the version's, with the step's and the
// times of `timing` (its wait_s, gradient_s, publish_s).
IterationSummary summarize(uint32_t version, const UpdateReport& step, const Advantages& a,
                           const Collection& collection, const IterationSummary& timing);

// The iteration's record (what the evaluator archives): its figures, the drops, the run's
// settings `params`, the accepted samples.
msg::Iteration iteration_record(const LearnerOptions& o, const RlState& rl,
                                const IterationSummary& summary, const UpdateReport& step,
                                const Advantages& a, const RewardTerms& terms,
                                Collection& collection, const NamedValues& params);

// The run's settings as the iteration record carries them (params).
NamedValues run_params(const LearnerOptions& o, const RlState& rl, const RewardSources& sources);

}  // namespace dancerl::learner
