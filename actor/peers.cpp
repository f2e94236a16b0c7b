#include "actor/peers.hpp"

#include <algorithm>
#include <cstdio>

namespace dancerl::actor {

namespace {

double seconds_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// The claim of counter `name` of `st` (a task id, or < 0 / absent: none); `before` is what
// the peer announced under that name last, whose first-heard time is kept while it holds the
// same task.
std::optional<PeerTask> announced(const msg::Status& st, const std::string& name,
                                  const std::optional<PeerTask>& before, bool same_version,
                                  Clock::time_point now) {
  const std::optional<double> task = wire::status_counter(st, name);
  if (!task || *task < 0) return std::nullopt;
  const auto id = static_cast<uint32_t>(*task);
  if (same_version && before && before->task == id) return before;
  return PeerTask{id, now};
}

}  // namespace

double mean_task_s(double sample_s, double score_s, double published) {
  return published > 0 ? (sample_s + score_s) / published : 0.0;
}

void Peers::on_status(const msg::Status& st, Clock::time_point now) {
  if (st.role() != "actor") return;
  const std::string id = wire::status_sender(st);
  if (id == self_) return;
  // Actors not heard for ten times the live span are gone (their claims long presumed dead).
  std::erase_if(peers_, [&](const auto& p) {
    return seconds_between(p.second.heard, now) > 10 * kPeerAliveS;
  });
  Peer& peer = peers_[id];
  const bool same = peer.run == st.run_id() && peer.version == st.weights_version();
  peer.working = announced(st, "task", peer.working, same, now);
  peer.sent = announced(st, "sent", peer.sent, same, now);
  peer.run = st.run_id();
  peer.version = st.weights_version();
  peer.task_s = mean_task_s(wire::status_counter(st, "sample_s").value_or(0),
                            wire::status_counter(st, "score_s").value_or(0),
                            wire::status_counter(st, "published").value_or(0));
  peer.heard = now;
}

std::vector<Claim> Peers::claims(const std::string& run, int64_t version,
                                 Clock::time_point now) const {
  std::vector<Claim> out;
  for (const auto& [id, p] : peers_) {
    if (p.run != run || p.version != version) continue;
    for (const std::optional<PeerTask>& t : {p.working, p.sent})
      if (t) out.push_back({t->task, seconds_between(t->since, now), p.task_s});
  }
  return out;
}

Stripe Peers::stripe(const std::string& run, Clock::time_point now) const {
  std::vector<std::string> alive = {self_};
  for (const auto& [id, p] : peers_)
    if (p.run == run && seconds_between(p.heard, now) <= kPeerAliveS) alive.push_back(id);
  std::sort(alive.begin(), alive.end());
  const auto at = std::find(alive.begin(), alive.end(), self_);
  return {static_cast<size_t>(at - alive.begin()), alive.size()};
}

wire::Counters actor_counters(const ActorReport& report, double uptime_s, int64_t working_on,
                              int64_t sent) {
  return {{"published", static_cast<double>(report.published)},
          {"stale", static_cast<double>(report.stale)},
          {"failed_writes", static_cast<double>(report.failed_writes)},
          {"refused_weights", static_cast<double>(report.refused_weights)},
          {"conflicts", static_cast<double>(report.conflicts)},
          {"sample_s", report.sample_s},
          {"score_s", report.score_s},
          {"idle_s", report.idle_s},
          {"uptime_s", uptime_s},
          {"task", static_cast<double>(working_on)},
          {"sent", static_cast<double>(sent)}};
}

std::unique_ptr<bus::Reader<msg::StatusPubSubType>> open_peer_reader(
    const std::shared_ptr<bus::Participant>& participant) {
  auto reader =
      bus::Reader<msg::StatusPubSubType>::create(participant, wire::kStatusTopic, "status_reader");
  if (reader) return std::move(*reader);
  std::fprintf(stderr,
               "dancerl actor: cannot read dancerl/status (%s): going on without knowing which "
               "tasks the other actors work on (with --secure: make the certificates again with "
               "deploy/security/make-certs.sh)\n",
               reader.error().message.c_str());
  return nullptr;
}

}  // namespace dancerl::actor
