#include "monitor/listener.hpp"

#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"
#include "idl/wire/wire.hpp"
#include "monitor/topics.hpp"

namespace dancerl::monitor {

namespace {

namespace dds = eprosima::fastdds::dds;

// A sample whose source timestamp is this much older than the monitor's start was in a
// durable (transient-local) history, not published while the monitor listened.
constexpr double kHistorySlack_s = 1.0;
// How long the monitor reads dancerl/iterations reliably after it starts: long enough to be
// sent the durable history (the last 16 iterations), after which a best-effort reader takes
// over. A reliable reader must acknowledge every record, and the learner waits (up to 1 s)
// for every matched reader's acknowledgment of each iteration's record, so a stopped monitor
// (Ctrl-Z) with a reliable reader would cost each iteration that second until its lease ran
// out.
constexpr double kReliableIterations_s = 5.0;

const TopicSpec& spec(const std::string& topic) {
  for (const TopicSpec& s : topic_specs())
    if (s.topic == topic) return s;
  return topic_specs().front();  // not reached: every topic used here is in the table
}

// `best_effort` for the topics the monitor only counts, whose writers keep every sample
// for a reliable reader (trajectories: keep all) or resend to it: a monitor that is stopped
// (Ctrl-Z) must not hold the run's writers.
template <class PubSubType>
Result<std::unique_ptr<bus::Reader<PubSubType>>> reader(const std::shared_ptr<bus::Participant>& p,
                                                        const std::string& topic,
                                                        bool best_effort = false) {
  return bus::Reader<PubSubType>::create(p, topic, spec(topic).reader_profile, best_effort);
}

}  // namespace

struct Listener::Impl {
  std::shared_ptr<bus::Participant> participant;
  std::unique_ptr<bus::Reader<msg::StatusPubSubType>> status;
  std::unique_ptr<bus::Reader<msg::CatalogPubSubType>> catalog;
  std::unique_ptr<bus::Reader<msg::WeightsPubSubType>> weights;
  std::unique_ptr<bus::Reader<msg::ProgressPubSubType>> progress;
  std::unique_ptr<bus::Reader<msg::TrajectoryPubSubType>> trajectories;
  std::unique_ptr<bus::Reader<msg::IterationPubSubType>> iterations;
  bool iterations_best_effort = false;
  // The policy job's topics (counted; weights and rollouts checked).
  std::unique_ptr<bus::Reader<msg::MotionCatalogPubSubType>> motions;
  std::unique_ptr<bus::Reader<msg::PolicyWeightsPubSubType>> policy_weights;
  std::unique_ptr<bus::Reader<msg::ProgressPubSubType>> policy_progress;
  std::unique_ptr<bus::Reader<msg::RolloutPubSubType>> rollouts;
  std::unique_ptr<bus::Writer<msg::StatusPubSubType>> status_writer;
  double started_s = 0;
  double last_beat_s = -1e300;
  uint64_t seq = 0;
  uint64_t messages = 0;
  int64_t newest_weights = -1;

  // Takes every waiting sample of one reader: counts it (serialized size), then `on` checks
  // and records it.
  template <class PubSubType, class On>
  void drain(bus::Reader<PubSubType>& r, const std::string& topic, Tracker& tracker, double now_s,
             On on) {
    using Message = typename PubSubType::type;
    Message m;
    dds::SampleInfo info;
    while (r.dds()->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const double source_s =
          info.source_timestamp.seconds() + info.source_timestamp.nanosec() * 1e-9;
      const size_t bytes = Message::getCdrSerializedSize(m) + 4;  // + the CDR encapsulation
      tracker.count(topic, bytes, now_s, source_s < started_s - kHistorySlack_s);
      ++messages;
      on(m);
      m = Message();
    }
  }

  // The policy job's readers, best effort as the fine-tuning topics they mirror (the
  // motions reliable, as the catalog).
  Status open_policy_readers() {
    auto motions = reader<msg::MotionCatalogPubSubType>(participant, wire::kMotionsTopic);
    if (!motions) return std::unexpected(motions.error());
    this->motions = std::move(*motions);
    auto weights =
        reader<msg::PolicyWeightsPubSubType>(participant, wire::kPolicyWeightsTopic, true);
    if (!weights) return std::unexpected(weights.error());
    policy_weights = std::move(*weights);
    auto progress = reader<msg::ProgressPubSubType>(participant, wire::kPolicyProgressTopic, true);
    if (!progress) return std::unexpected(progress.error());
    policy_progress = std::move(*progress);
    auto rollouts = reader<msg::RolloutPubSubType>(participant, wire::kRolloutsTopic, true);
    if (!rollouts) return std::unexpected(rollouts.error());
    this->rollouts = std::move(*rollouts);
    return {};
  }
};

Listener::Listener(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Listener::~Listener() = default;

Result<std::unique_ptr<Listener>> Listener::create(const ListenOptions& o, double started_s) {
  auto impl = std::make_unique<Impl>();
  impl->started_s = started_s;
  auto participant = bus::Participant::create({.domain = o.domain,
                                               .profiles_file = o.profiles_file,
                                               .name = "dancerl monitor",
                                               .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  impl->participant = *participant;
  auto& p = impl->participant;
  auto status = reader<msg::StatusPubSubType>(p, wire::kStatusTopic);
  if (!status) return std::unexpected(status.error());
  impl->status = std::move(*status);
  auto catalog = reader<msg::CatalogPubSubType>(p, wire::kCatalogTopic);
  if (!catalog) return std::unexpected(catalog.error());
  impl->catalog = std::move(*catalog);
  auto weights = reader<msg::WeightsPubSubType>(p, wire::kWeightsTopic, /*best_effort=*/true);
  if (!weights) return std::unexpected(weights.error());
  impl->weights = std::move(*weights);
  auto progress = reader<msg::ProgressPubSubType>(p, wire::kProgressTopic, /*best_effort=*/true);
  if (!progress) return std::unexpected(progress.error());
  impl->progress = std::move(*progress);
  auto trajectories =
      reader<msg::TrajectoryPubSubType>(p, wire::kTrajectoriesTopic, /*best_effort=*/true);
  if (!trajectories) return std::unexpected(trajectories.error());
  impl->trajectories = std::move(*trajectories);
  auto iterations = reader<msg::IterationPubSubType>(p, wire::kIterationsTopic);
  if (!iterations) return std::unexpected(iterations.error());
  impl->iterations = std::move(*iterations);
  if (auto s = impl->open_policy_readers(); !s) return std::unexpected(s.error());
  if (o.heartbeat) {
    auto writer = bus::Writer<msg::StatusPubSubType>::create(
        p, wire::kStatusTopic, spec(wire::kStatusTopic).writer_profile);
    if (!writer) return std::unexpected(writer.error());
    impl->status_writer = std::move(*writer);
  }
  return std::unique_ptr<Listener>(new Listener(std::move(impl)));
}

void Listener::poll(Tracker& tracker, double now_s) {
  Impl& s = *impl_;
  for (const TopicSpec& t : topic_specs()) tracker.add_topic(t.topic);
  s.drain(*s.status, wire::kStatusTopic, tracker, now_s, [&](const msg::Status& m) {
    if (m.role().empty() || m.host().empty() || m.pid() == 0)
      tracker.invalid(wire::kStatusTopic, "identity");
    else
      tracker.on_status(m, now_s);
  });
  s.drain(*s.catalog, wire::kCatalogTopic, tracker, now_s, [&](const msg::Catalog& m) {
    if (!wire::check_catalog(m)) tracker.invalid(wire::kCatalogTopic, "checksum");
  });
  s.drain(*s.weights, wire::kWeightsTopic, tracker, now_s, [&](const msg::Weights& m) {
    if (wire::params_checksum(m.params()) != m.params_checksum())
      tracker.invalid(wire::kWeightsTopic, "checksum");
    else
      s.newest_weights = std::max<int64_t>(s.newest_weights, m.version());
    tracker.on_learner(m.run_id(), m.learner_id());
  });
  s.drain(*s.progress, wire::kProgressTopic, tracker, now_s, [&](const msg::Progress& m) {
    for (const uint32_t id : m.done())
      if (id >= m.tasks()) {
        tracker.invalid(wire::kProgressTopic, "shape");
        return;
      }
    tracker.on_progress(m);
  });
  s.drain(*s.trajectories, wire::kTrajectoriesTopic, tracker, now_s, [&](const msg::Trajectory& m) {
    if (wire::trajectory_checksum(m) != m.checksum())
      tracker.invalid(wire::kTrajectoriesTopic, "checksum");
    tracker.on_trajectory(m, now_s);
  });
  auto on_iteration = [&](const msg::Iteration& m) {
    tracker.on_iteration(m);
    tracker.on_learner(m.run_id(), m.learner_id());
  };
  s.drain(*s.iterations, wire::kIterationsTopic, tracker, now_s, on_iteration);
  s.drain(*s.motions, wire::kMotionsTopic, tracker, now_s, [&](const msg::MotionCatalog& m) {
    if (!wire::read_motion_catalog(m)) tracker.invalid(wire::kMotionsTopic, "checksum");
  });
  s.drain(*s.policy_weights, wire::kPolicyWeightsTopic, tracker, now_s,
          [&](const msg::PolicyWeights& m) {
            if (!wire::read_policy_weights(m))
              tracker.invalid(wire::kPolicyWeightsTopic, "model");
            else
              s.newest_weights = std::max<int64_t>(s.newest_weights, m.version());
            tracker.on_learner(m.run_id(), wire::policy_learner_key(m.learner_id()));
          });
  s.drain(*s.policy_progress, wire::kPolicyProgressTopic, tracker, now_s,
          [&](const msg::Progress& m) {
            for (const uint32_t id : m.done())
              if (id >= m.tasks()) {
                tracker.invalid(wire::kPolicyProgressTopic, "shape");
                return;
              }
          });
  s.drain(*s.rollouts, wire::kRolloutsTopic, tracker, now_s, [&](const msg::Rollout& m) {
    if (wire::rollout_checksum(m) != m.checksum())
      tracker.invalid(wire::kRolloutsTopic, "checksum");
  });
  if (!s.iterations_best_effort && now_s - s.started_s >= kReliableIterations_s) {
    // The best-effort reader first, then the reliable one goes: a record in between may come
    // twice (on_iteration keeps the newest per run), none is missed.
    auto live = reader<msg::IterationPubSubType>(s.participant, wire::kIterationsTopic,
                                                 /*best_effort=*/true);
    if (live) {
      s.drain(*s.iterations, wire::kIterationsTopic, tracker, now_s, on_iteration);
      s.iterations = std::move(*live);
    }
    s.iterations_best_effort = true;  // a reader that cannot be made keeps the reliable one
  }
  if (s.status_writer && now_s - s.last_beat_s >= 1.0) {
    (void)s.status_writer->write(
        wire::make_status("", "monitor", s.seq++, s.newest_weights, "watching",
                          {{"messages", static_cast<double>(s.messages)}}));
    s.last_beat_s = now_s;
  }
}

}  // namespace dancerl::monitor
