#pragma once
// What `dancerl monitor` shows, computed from the messages it received and when, with no
// DDS in it (the listener in listener.hpp feeds it; tests feed it by hand).
//
// Figures and where they come from:
// - participants: dancerl/status heartbeats, by host:pid; heartbeat age is measured on the
//   monitor's clock (receive time), so clocks of other hosts do not matter.
// - per actor: weights version (its heartbeat), samples/s = change of its "published"
//   counter over the window divided by the change of its own clock (time_ns) (and since it
//   started: "published" / "uptime_s", steadier for a short --once), rejected =
//   the learners' "rejected.<host:pid>" counters, stale / failed writes / refused weights
//   its own counters, trajectories = the ones the monitor received from it in the window.
// - per learner: the version it collects (its heartbeat), collected of needed (its
//   counters; dancerl/progress when a learner sends none), its drops by reason, the mean
//   rewards of the newest dancerl/iterations message of its run.
// - per topic: messages and serialized bytes (CDR payload) received in the window / window.
// - stale: heartbeat older than `stale_after_s`; invalid: messages that failed the
//   monitor's own checks (checksums, empty identity), by topic, plus the drops the learners
//   and the evaluator report for malformed data (every reason but stale and duplicate).

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "idl/rl.h"
#include "idl/status.h"

namespace dancerl::monitor {

struct MonitorConfig {
  double window_s = 10;      // rates are taken over the last window_s seconds
  double stale_after_s = 5;  // a heartbeat older than this is stale (the liveliness lease)
};

struct ParticipantView {
  std::string id;  // host:pid
  std::string role, host, run_id, state;
  uint32_t pid = 0;
  int64_t weights_version = -1;
  double heartbeat_age_s = 0;  // now - when its newest heartbeat arrived
  bool stale = false;
  uint64_t heartbeats = 0;                 // received since the monitor started
  std::map<std::string, double> counters;  // from its newest heartbeat
};

struct ActorView {
  std::string id;
  std::string host;
  int64_t weights_version = -1;
  double heartbeat_age_s = 0;
  bool stale = false;
  std::optional<double> samples_per_s;          // none until heartbeats 2 s apart arrived
  std::optional<double> average_samples_per_s;  // since it started: published / its uptime_s
  int64_t published = 0;                        // its "published" counter
  int64_t rejected = 0;       // its trajectories the learners dropped (any reason)
  int64_t stale_samples = 0;  // made from replaced weights, not published
  int64_t failed_writes = 0;
  int64_t refused_weights = 0;
  int64_t trajectories = 0;  // received by the monitor in the window
};

struct LearnerView {
  std::string id, run_id, state;
  int64_t version = -1;  // the version whose samples it collects
  std::optional<int64_t> collected, needed;
  int64_t iterations = 0;                  // done since it started
  std::map<std::string, int64_t> dropped;  // by reason, since it started
  // The newest iteration record of its run (dancerl/iterations).
  std::optional<int64_t> last_iteration_version;
  int64_t last_iteration_samples = 0;
  std::optional<double> mean_r_imit, mean_r_anti;
};

struct TopicView {
  std::string topic;
  int64_t messages = 0;  // in the window
  int64_t bytes = 0;
  double messages_per_s = 0;
  double bytes_per_s = 0;
  int64_t total_messages = 0;  // since the monitor started (including durable history)
  int64_t invalid = 0;         // since the monitor started
};

struct Snapshot {
  double time_unix_s = 0;
  double window_s = 0;  // the span the rates are over (shorter right after start)
  std::vector<ParticipantView> participants;  // by role, host, pid
  std::vector<ActorView> actors;
  std::vector<LearnerView> learners;
  std::vector<TopicView> topics;                   // in the order the topics were registered
  int stale = 0;                                   // participants with a stale heartbeat
  int64_t invalid_seen = 0;                        // messages failing the monitor's checks
  std::map<std::string, int64_t> invalid_by_kind;  // "trajectories/checksum" -> n
  int64_t invalid_reported = 0;                    // malformed data the roles report dropping
  // Runs whose weights or records came from more than one learner (Weights::learner_id), or
  // whose actors or evaluator refused a second learner's: run -> the learner ids seen here.
  // `conflicts_refused`: what they say they refused (their "conflicts" counters).
  std::map<std::string, std::vector<uint64_t>> conflicts;
  int64_t conflicts_refused = 0;
};

class Tracker {
 public:
  // started_s: when the monitor began listening (rates never span more than since then).
  Tracker(MonitorConfig config, double started_s);

  // The topics in display order (a topic never registered still gets a row once counted).
  void add_topic(const std::string& topic);
  // Every message received on `topic`, with its serialized size. `history` marks a durable
  // sample published before the monitor joined: counted in the totals, not in the rates.
  void count(const std::string& topic, size_t bytes, double now_s, bool history = false);
  // A message that failed a check (kind: "checksum", "identity", ...).
  void invalid(const std::string& topic, const std::string& kind);

  void on_status(const msg::Status& status, double now_s);
  void on_trajectory(const msg::Trajectory& trajectory, double now_s);
  void on_progress(const msg::Progress& progress);
  void on_iteration(const msg::Iteration& iteration);
  // A learner id seen publishing weights or records of `run_id` (0: a learner without one).
  void on_learner(const std::string& run_id, uint64_t learner_id);

  Snapshot snapshot(double now_s) const;
  const MonitorConfig& config() const { return config_; }

 private:
  struct Beat {
    double received_s;
    double sender_s;
    double published;
  };
  struct Peer {
    msg::Status last;
    double received_s = 0;
    uint64_t heartbeats = 0;
    std::deque<Beat> beats;  // within the window, for the samples/s of actors
  };
  struct Topic {
    std::deque<std::pair<double, size_t>> recent;  // (received_s, bytes) in the window
    int64_t total = 0;
    int64_t invalid = 0;
  };
  void expire(double now_s);

  MonitorConfig config_;
  double started_s_ = 0;
  std::map<std::string, Peer> peers_;  // by host:pid
  std::vector<std::string> topic_order_;
  std::map<std::string, Topic> topics_;
  std::map<std::string, std::deque<double>> trajectories_;  // actor id -> receive times
  std::map<std::string, int64_t> invalid_by_kind_;
  std::map<std::string, msg::Progress> progress_;     // newest by run id
  std::map<std::string, msg::Iteration> iterations_;  // newest by run id
  std::map<std::string, std::set<uint64_t>> learners_;  // run id -> learner ids seen
};

// Drop reasons that mean malformed data (not the normal stale / duplicate of a busy run).
bool is_malformed(const std::string& reason);

}  // namespace dancerl::monitor
