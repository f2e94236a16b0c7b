#pragma once
// The evaluator's part in the policy job (learner/policy_learner.hpp). The rollouts the
// learner used come with its iteration records on dancerl/iterations (one AcceptedSample
// per task, learner/policy_record.hpp) and are archived by the evaluator's shared intake as
// the fine-tuning samples are; the rollouts topic itself is never archived, so the archive
// holds exactly the learner's rollouts, once. Here: the fixed held-out tracking evaluation
// (core/policy/evaluation.hpp) of the versions on dancerl/policy_weights, queued by version
// as the weights arrive (every `eval_every`, version 0 always, and the one the evaluator
// exits after) and run one at a time on a thread of its own: mean r_imit (eq. 5 on the whole
// window), falls (0.25 m test) and mean body error (cm) on `windows_per_track` evenly spread
// 5 s windows of every clean clip of the corpus's test split, with the version's policy
// (its mean action).
//
// Weights of one learner per run are taken (PolicyWeights::learner_id, the first seen);
// another's are refused and counted as conflicts.

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/common/error.hpp"
#include "core/control/policy_file.hpp"
#include "core/motion/motion.hpp"
#include "evaluator/archive_writer.hpp"
#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "storage/metrics_store/records.hpp"

namespace dancerl::evaluator {

struct PolicyEvaluationOptions {
  std::string run;  // only this run (empty: every run)
  int eval_every = 5;
  int exit_after_version = -1;
  int windows_per_track = 4;  // per clip of the test split
  int threads = 1;
  std::string corpus_dir = "corpus";
};

// The held-out windows of a corpus's test split: `per_clip` evenly spread 5 s windows
// (150 frames) of every clean test clip, and the skeleton they are on.
struct HeldOutWindows {
  std::vector<motion::Motion> windows;
  double height_m = 1.70;
};
Result<HeldOutWindows> held_out_windows(const std::string& corpus_dir, int per_clip);

// One evaluation of a policy on the held-out windows, as the archive's record (samples: the
// windows; metrics mean_r_imit, falls, mean_body_error_cm, eval_seconds).
Result<metrics_store::EvaluationRecord> evaluate_policy(const control::PolicyModel& model,
                                                        const HeldOutWindows& held_out,
                                                        const std::string& run_id, uint32_t version,
                                                        int threads);

class PolicyTracking {
 public:
  // Opens the reader of dancerl/policy_weights; the windows are loaded when weights first
  // arrive (a corpus without a test split: evaluations fail, counted, said once).
  static Result<std::unique_ptr<PolicyTracking>> create(
      const PolicyEvaluationOptions& options, std::shared_ptr<bus::Participant> participant);
  ~PolicyTracking();

  // Takes the weights on the topic and queues the versions due; starts the next evaluation
  // when none is running.
  void poll();
  // A finished evaluation (its record, or why it failed), once.
  std::optional<Result<metrics_store::EvaluationRecord>> take();
  bool busy() const { return busy_.load(); }
  // Some run's weights reached `version`, its evaluation is taken and nothing else waits.
  bool finished(uint32_t version) const;
  int64_t conflicts() const { return conflicts_; }
  // Evaluations taken but not made yet: waiting, and the one running.
  int64_t waiting() const;
  // The newest version of `run` taken (-1: none), for the evaluator's heartbeat.
  int64_t holds(const std::string& run) const;

 private:
  struct Run {
    std::string learner_id;  // the first seen
    uint32_t version = 0;
    bool any = false;
    std::set<uint32_t> queued, evaluated;
    std::map<uint32_t, control::PolicyModel> pending;
  };
  explicit PolicyTracking(const PolicyEvaluationOptions& options);
  void start_next();
  void log_once(const std::string& kind, const std::string& message);

  PolicyEvaluationOptions o_;
  std::unique_ptr<bus::Reader<msg::PolicyWeightsPubSubType>> reader_;
  std::map<std::string, Run> runs_;
  std::optional<Result<HeldOutWindows>> held_out_;
  std::set<std::string> logged_;
  int64_t conflicts_ = 0;
  std::thread thread_;
  std::atomic<bool> busy_{false};
  std::mutex mutex_;
  struct Finished {
    std::string run;
    uint32_t version = 0;
    Result<metrics_store::EvaluationRecord> record;
  };
  std::optional<Finished> result_;
};

// One turn of the evaluator's loop for the policy job: takes the weights, queues and starts
// evaluations, and hands a finished one to the writer (a failed one is counted in `failed`
// and said: the archive is then incomplete).
void archive_policy_evaluations(PolicyTracking& tracking, ArchiveWriter& writer, int64_t& failed,
                                bool verbose);

}  // namespace dancerl::evaluator
