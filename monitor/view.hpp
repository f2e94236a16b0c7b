#pragma once
// A snapshot as text (the live view and `--once`) and as JSON (`--json`).

#include <nlohmann/json.hpp>
#include <string>

#include "monitor/snapshot.hpp"

namespace dancerl::monitor {

struct ViewHeader {
  int domain = 0;
  double listened_s = 0;  // since the monitor started
};

// Plain text, one table per section; no terminal control codes (the caller adds them).
std::string view_text(const Snapshot& snapshot, const ViewHeader& header);

// One object: {time_unix_s, domain, listened_s, window_s, participants: [...], actors: [...],
// learners: [...], topics: [...], stale, invalid: {seen, by_kind, reported}}. Unknown
// figures (a rate before two heartbeats) are null.
nlohmann::json to_json(const Snapshot& snapshot, const ViewHeader& header);

// "1.2 kB", "4.6 MB": bytes with a decimal prefix.
std::string human_bytes(double bytes);

}  // namespace dancerl::monitor
