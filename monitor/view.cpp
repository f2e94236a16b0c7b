#include "monitor/view.hpp"

#include <cstdio>
#include <ctime>
#include <sstream>

namespace dancerl::monitor {

namespace {

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string version(int64_t v) {
  return v < 0 ? "-" : "v" + std::to_string(v);
}

std::string utc(double unix_s) {
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

template <class T>
nlohmann::json optional_json(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

std::string human_bytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  int u = 0;
  while (bytes >= 1000 && u < 4) {
    bytes /= 1000;
    ++u;
  }
  return u == 0 ? format("%.0f B", bytes) : format("%.1f %s", bytes, units[u]);
}

std::string view_text(const Snapshot& s, const ViewHeader& h) {
  std::ostringstream out;
  std::map<std::string, int> roles;
  for (const ParticipantView& p : s.participants) ++roles[p.role];
  std::string by_role;
  for (const auto& [role, n] : roles)
    by_role += (by_role.empty() ? "" : ", ") + std::to_string(n) + " " + role;
  out << "dancerl monitor, domain " << h.domain << ", " << utc(s.time_unix_s)
      << format(", listening %.1f s, rates over %.1f s\n", h.listened_s, s.window_s);
  out << "participants: " << s.participants.size() << (by_role.empty() ? "" : " (" + by_role + ")")
      << ", " << s.stale << " stale; invalid: " << s.invalid_seen << " seen by the monitor, "
      << s.invalid_reported << " malformed dropped by the roles\n";
  for (const auto& [run_id, ids] : s.conflicts) {
    std::string listed;
    for (const uint64_t id : ids)
      listed +=
          (listed.empty() ? "" : ", ") + format("%016llx", static_cast<unsigned long long>(id));
    out << "CONFLICT: run " << run_id
        << ": a second learner publishes under its id (learners seen: "
        << (listed.empty() ? "-" : listed)
        << "); the actors and the evaluator keep the first and refused " << s.conflicts_refused
        << " messages of another (use distinct --run ids; --secure keeps others out)\n";
  }
  out << "\n";

  out << format("%-10s %-16s %8s %-12s %8s %9s  %s\n", "ROLE", "HOST", "PID", "RUN", "WEIGHTS",
                "HEARTBEAT", "STATE");
  for (const ParticipantView& p : s.participants)
    out << format("%-10s %-16s %8u %-12s %8s %7.1f s  %s%s\n", p.role.c_str(), p.host.c_str(),
                  p.pid, p.run_id.empty() ? "-" : p.run_id.c_str(),
                  version(p.weights_version).c_str(), p.heartbeat_age_s, p.state.c_str(),
                  p.stale ? " [STALE]" : "");
  if (s.participants.empty()) out << "(no heartbeat on dancerl/status yet)\n";

  for (const LearnerView& l : s.learners) {
    out << "\nlearner " << l.id << ": run " << l.run_id << ", " << version(l.version) << " "
        << l.state;
    if (l.collected && l.needed) out << ", " << *l.collected << " of " << *l.needed << " samples";
    out << ", " << l.iterations << (l.iterations == 1 ? " iteration" : " iterations") << " done";
    if (l.last_iteration_version)
      out << format("; last iteration v%lld: %lld samples, mean r_imit %.4f, mean r_anti %.3g",
                    static_cast<long long>(*l.last_iteration_version),
                    static_cast<long long>(l.last_iteration_samples), l.mean_r_imit.value_or(NAN),
                    l.mean_r_anti.value_or(NAN));
    out << "\n";
    if (!l.dropped.empty()) {
      out << "  dropped:";
      for (const auto& [reason, n] : l.dropped) out << " " << reason << " " << n;
      out << "\n";
    }
  }

  if (!s.actors.empty()) {
    // SAMPLES/S over the window, AVERAGE since the actor started.
    out << "\n"
        << format("%-24s %8s %10s %8s %10s %9s %7s %7s %8s %9s\n", "ACTOR", "WEIGHTS", "SAMPLES/S",
                  "AVERAGE", "PUBLISHED", "REJECTED", "STALE", "FAILED", "REFUSED", "HEARTBEAT");
    auto rate = [](const std::optional<double>& r) {
      return r ? format("%.2f", *r) : std::string("-");
    };
    for (const ActorView& a : s.actors)
      out << format("%-24s %8s %10s %8s %10lld %9lld %7lld %7lld %8lld %7.1f s%s\n", a.id.c_str(),
                    version(a.weights_version).c_str(), rate(a.samples_per_s).c_str(),
                    rate(a.average_samples_per_s).c_str(), static_cast<long long>(a.published),
                    static_cast<long long>(a.rejected), static_cast<long long>(a.stale_samples),
                    static_cast<long long>(a.failed_writes),
                    static_cast<long long>(a.refused_weights), a.heartbeat_age_s,
                    a.stale ? " [STALE]" : "");
  }

  out << "\n"
      << format("%-22s %8s %12s %9s %8s\n", "TOPIC", "MSG/S", "BYTES/S", "MESSAGES", "INVALID");
  for (const TopicView& t : s.topics)
    out << format("%-22s %8.2f %10s/s %9lld %8lld\n", t.topic.c_str(), t.messages_per_s,
                  human_bytes(t.bytes_per_s).c_str(), static_cast<long long>(t.total_messages),
                  static_cast<long long>(t.invalid));
  for (const auto& [kind, n] : s.invalid_by_kind) out << "invalid " << kind << ": " << n << "\n";
  return out.str();
}

nlohmann::json to_json(const Snapshot& s, const ViewHeader& h) {
  using nlohmann::json;
  json j;
  j["time_unix_s"] = s.time_unix_s;
  j["domain"] = h.domain;
  j["listened_s"] = h.listened_s;
  j["window_s"] = s.window_s;
  j["participants"] = json::array();
  for (const ParticipantView& p : s.participants)
    j["participants"].push_back({{"id", p.id},
                                 {"role", p.role},
                                 {"host", p.host},
                                 {"pid", p.pid},
                                 {"run_id", p.run_id},
                                 {"state", p.state},
                                 {"weights_version", p.weights_version},
                                 {"heartbeat_age_s", p.heartbeat_age_s},
                                 {"stale", p.stale},
                                 {"heartbeats", p.heartbeats},
                                 {"counters", p.counters}});
  j["actors"] = json::array();
  for (const ActorView& a : s.actors)
    j["actors"].push_back({{"id", a.id},
                           {"host", a.host},
                           {"weights_version", a.weights_version},
                           {"samples_per_s", optional_json(a.samples_per_s)},
                           {"average_samples_per_s", optional_json(a.average_samples_per_s)},
                           {"published", a.published},
                           {"rejected", a.rejected},
                           {"stale_samples", a.stale_samples},
                           {"failed_writes", a.failed_writes},
                           {"refused_weights", a.refused_weights},
                           {"trajectories", a.trajectories},
                           {"heartbeat_age_s", a.heartbeat_age_s},
                           {"stale", a.stale}});
  j["learners"] = json::array();
  for (const LearnerView& l : s.learners)
    j["learners"].push_back({{"id", l.id},
                             {"run_id", l.run_id},
                             {"state", l.state},
                             {"version", l.version},
                             {"collected", optional_json(l.collected)},
                             {"needed", optional_json(l.needed)},
                             {"iterations", l.iterations},
                             {"dropped", l.dropped},
                             {"last_iteration_version", optional_json(l.last_iteration_version)},
                             {"last_iteration_samples", l.last_iteration_samples},
                             {"mean_r_imit", optional_json(l.mean_r_imit)},
                             {"mean_r_anti", optional_json(l.mean_r_anti)}});
  j["topics"] = json::array();
  for (const TopicView& t : s.topics)
    j["topics"].push_back({{"topic", t.topic},
                           {"messages", t.messages},
                           {"bytes", t.bytes},
                           {"messages_per_s", t.messages_per_s},
                           {"bytes_per_s", t.bytes_per_s},
                           {"total_messages", t.total_messages},
                           {"invalid", t.invalid}});
  j["stale"] = s.stale;
  j["conflicts"] = {{"runs", s.conflicts}, {"refused", s.conflicts_refused}};
  j["invalid"] = {
      {"seen", s.invalid_seen}, {"by_kind", s.invalid_by_kind}, {"reported", s.invalid_reported}};
  return j;
}

}  // namespace dancerl::monitor
