#include "monitor/snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "idl/wire/wire.hpp"

namespace dancerl::monitor {

namespace {

using wire::status_counter;

int64_t counter_or_zero(const msg::Status& s, const std::string& name) {
  return static_cast<int64_t>(status_counter(s, name).value_or(0));
}

std::optional<double> metric(const msg::Iteration& it, const std::string& name) {
  for (const msg::NamedValue& v : it.metrics())
    if (v.name() == name && std::isfinite(v.value())) return v.value();
  return std::nullopt;
}

constexpr const char* kRejectedPrefix = "rejected.";
constexpr double kMinRateSpan_s = 2.0;
constexpr const char* kDroppedPrefix = "dropped.";

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

}  // namespace

bool is_malformed(const std::string& reason) {
  return reason != "stale" && reason != "duplicate";
}

Tracker::Tracker(MonitorConfig config, double started_s) : config_(config), started_s_(started_s) {}

void Tracker::add_topic(const std::string& topic) {
  if (std::find(topic_order_.begin(), topic_order_.end(), topic) == topic_order_.end())
    topic_order_.push_back(topic);
  topics_[topic];
}

void Tracker::expire(double now_s) {
  const double from = now_s - config_.window_s;
  for (auto& [name, t] : topics_)
    while (!t.recent.empty() && t.recent.front().first < from) t.recent.pop_front();
  for (auto& [id, times] : trajectories_)
    while (!times.empty() && times.front() < from) times.pop_front();
  for (auto& [id, p] : peers_)
    while (!p.beats.empty() && p.beats.front().received_s < from) p.beats.pop_front();
}

void Tracker::count(const std::string& topic, size_t bytes, double now_s, bool history) {
  add_topic(topic);
  Topic& t = topics_[topic];
  ++t.total;
  if (!history) t.recent.emplace_back(now_s, bytes);
  expire(now_s);
}

void Tracker::invalid(const std::string& topic, const std::string& kind) {
  add_topic(topic);
  ++topics_[topic].invalid;
  ++invalid_by_kind_[topic + "/" + kind];
}

void Tracker::on_status(const msg::Status& status, double now_s) {
  Peer& p = peers_[wire::status_sender(status)];
  p.last = status;
  p.received_s = now_s;
  ++p.heartbeats;
  if (auto published = status_counter(status, "published"))
    p.beats.push_back({now_s, static_cast<double>(status.time_ns()) * 1e-9, *published});
  expire(now_s);
}

void Tracker::on_trajectory(const msg::Trajectory& trajectory, double now_s) {
  trajectories_[trajectory.actor_id()].push_back(now_s);
  expire(now_s);
}

void Tracker::on_progress(const msg::Progress& progress) {
  auto it = progress_.find(progress.run_id());
  if (it == progress_.end() || progress.version() > it->second.version() ||
      (progress.version() == it->second.version() &&
       progress.done().size() >= it->second.done().size()))
    progress_[progress.run_id()] = progress;
}

void Tracker::on_learner(const std::string& run_id, uint64_t learner_id) {
  if (learner_id != 0) learners_[run_id].insert(learner_id);
}

void Tracker::on_iteration(const msg::Iteration& iteration) {
  auto it = iterations_.find(iteration.run_id());
  if (it == iterations_.end() || iteration.version() >= it->second.version())
    iterations_[iteration.run_id()] = iteration;
}

Snapshot Tracker::snapshot(double now_s) const {
  Snapshot snap;
  snap.time_unix_s = now_s;
  const double from = now_s - config_.window_s;
  snap.window_s = std::max(1e-3, std::min(config_.window_s, now_s - started_s_));

  // Rejected trajectories by actor, summed over the learners.
  std::map<std::string, int64_t> rejected;
  for (const auto& [id, p] : peers_)
    for (const msg::Counter& c : p.last.counters())
      if (starts_with(c.name(), kRejectedPrefix) && std::isfinite(c.value()))
        rejected[c.name().substr(std::string(kRejectedPrefix).size())] +=
            static_cast<int64_t>(c.value());

  for (const auto& [id, p] : peers_) {
    const msg::Status& s = p.last;
    ParticipantView v;
    v.id = id;
    v.role = s.role();
    v.host = s.host();
    v.pid = s.pid();
    v.run_id = s.run_id();
    v.state = s.state();
    v.weights_version = s.weights_version();
    v.heartbeat_age_s = std::max(0.0, now_s - p.received_s);
    v.stale = v.heartbeat_age_s > config_.stale_after_s;
    v.heartbeats = p.heartbeats;
    for (const msg::Counter& c : s.counters()) v.counters[c.name()] = c.value();
    if (v.stale) ++snap.stale;

    if (s.role() == "actor") {
      ActorView a;
      a.id = id;
      a.host = s.host();
      a.weights_version = s.weights_version();
      a.heartbeat_age_s = v.heartbeat_age_s;
      a.stale = v.stale;
      a.published = counter_or_zero(s, "published");
      a.stale_samples = counter_or_zero(s, "stale");
      a.failed_writes = counter_or_zero(s, "failed_writes");
      a.refused_weights = counter_or_zero(s, "refused_weights");
      if (auto r = rejected.find(id); r != rejected.end()) a.rejected = r->second;
      // The first and the last heartbeat of the window, on the actor's own clock.
      const Beat* first = nullptr;
      const Beat* last = nullptr;
      for (const Beat& b : p.beats) {
        if (b.received_s < from) continue;
        if (first == nullptr) first = &b;
        last = &b;
      }
      // Samples come one at a time: over less than 2 s the count is too coarse for a rate.
      if (first != nullptr && last->sender_s - first->sender_s >= kMinRateSpan_s)
        a.samples_per_s =
            std::max(0.0, last->published - first->published) / (last->sender_s - first->sender_s);
      if (auto uptime = status_counter(s, "uptime_s"); uptime && *uptime >= 1.0)
        a.average_samples_per_s = static_cast<double>(a.published) / *uptime;
      if (auto t = trajectories_.find(id); t != trajectories_.end())
        a.trajectories =
            std::count_if(t->second.begin(), t->second.end(), [&](double r) { return r >= from; });
      snap.actors.push_back(std::move(a));
    } else if (s.role() == "learner") {
      LearnerView l;
      l.id = id;
      l.run_id = s.run_id();
      l.state = s.state();
      l.version = s.weights_version();
      l.iterations = counter_or_zero(s, "iterations");
      if (auto c = status_counter(s, "collected")) l.collected = static_cast<int64_t>(*c);
      if (auto n = status_counter(s, "needed")) l.needed = static_cast<int64_t>(*n);
      if (!l.collected || !l.needed)
        if (auto pr = progress_.find(s.run_id());
            pr != progress_.end() && static_cast<int64_t>(pr->second.version()) == l.version) {
          l.collected = static_cast<int64_t>(pr->second.done().size());
          l.needed = static_cast<int64_t>(pr->second.tasks());
        }
      for (const msg::Counter& c : s.counters())
        if (starts_with(c.name(), kDroppedPrefix) && std::isfinite(c.value())) {
          const std::string reason = c.name().substr(std::string(kDroppedPrefix).size());
          l.dropped[reason] = static_cast<int64_t>(c.value());
          if (is_malformed(reason)) snap.invalid_reported += static_cast<int64_t>(c.value());
        }
      if (auto it = iterations_.find(s.run_id()); it != iterations_.end()) {
        l.last_iteration_version = it->second.version();
        l.last_iteration_samples = it->second.samples();
        l.mean_r_imit = metric(it->second, "mean_r_imit");
        l.mean_r_anti = metric(it->second, "mean_r_anti");
      }
      snap.learners.push_back(std::move(l));
    } else if (s.role() == "evaluator") {
      snap.invalid_reported += counter_or_zero(s, "refused");
    }
    if (const int64_t refused = counter_or_zero(s, "conflicts"); refused > 0) {
      snap.conflicts_refused += refused;
      snap.conflicts[s.run_id()];  // a second learner of this run, whether or not its weights were
                                   // seen here
    }
    snap.participants.push_back(std::move(v));
  }
  for (const auto& [run_id, ids] : learners_)
    if (ids.size() > 1 || snap.conflicts.count(run_id))
      snap.conflicts[run_id].assign(ids.begin(), ids.end());
  std::sort(snap.participants.begin(), snap.participants.end(), [](const auto& a, const auto& b) {
    return std::tie(a.role, a.host, a.pid) < std::tie(b.role, b.host, b.pid);
  });

  for (const std::string& name : topic_order_) {
    const Topic& t = topics_.at(name);
    TopicView v;
    v.topic = name;
    for (const auto& [received, bytes] : t.recent)
      if (received >= from) {
        ++v.messages;
        v.bytes += static_cast<int64_t>(bytes);
      }
    v.messages_per_s = static_cast<double>(v.messages) / snap.window_s;
    v.bytes_per_s = static_cast<double>(v.bytes) / snap.window_s;
    v.total_messages = t.total;
    v.invalid = t.invalid;
    snap.invalid_seen += t.invalid;
    snap.topics.push_back(std::move(v));
  }
  snap.invalid_by_kind = invalid_by_kind_;
  return snap;
}

}  // namespace dancerl::monitor
