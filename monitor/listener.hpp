#pragma once
// The monitor's DDS side: one participant with a reader on every topic (the roles' own
// reader profiles, so it matches every writer the way the roles do), feeding a Tracker.
// It checks what it can on its own (checksums, identities) and heartbeats as role
// "monitor" on dancerl/status.
//
// The readers are reliable where the roles' are (trajectories, weights): a monitor that
// stops taking (suspended with Ctrl-Z) makes the actors' writes wait, as a stuck learner
// would; poll() takes everything that is waiting each time it runs.

#include <memory>
#include <string>

#include "core/common/error.hpp"
#include "idl/bus/security.hpp"
#include "monitor/snapshot.hpp"

namespace dancerl::monitor {

struct ListenOptions {
  int domain = 0;
  std::string profiles_file;      // empty: $DANCERL_PROFILES, else the built-in profiles
  bool heartbeat = true;          // announce this monitor on dancerl/status
  bus::SecurityOptions security;  // DDS-Security (the "monitor" identity of make-certs.sh)
};

class Listener {
 public:
  // started_s: the monitor's start (unix s); durable samples written before it are history.
  static Result<std::unique_ptr<Listener>> create(const ListenOptions& options, double started_s);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  // Takes every waiting message of every topic into `tracker` (receive time: now_s), and
  // sends the monitor's heartbeat when a second has passed since the last one.
  void poll(Tracker& tracker, double now_s);

 private:
  struct Impl;
  explicit Listener(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dancerl::monitor
