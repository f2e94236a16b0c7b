#pragma once
// What an actor hears of the other actors on dancerl/status, without the bus, for either job
// (actor.cpp, policy_actor.cpp): the task each one works on (counter "task"), the task it
// published last (counter "sent"), and which actors are alive. The first two are claims the
// actor leaves alone (task_choice.hpp). The last published one counts because its trajectory
// or rollout may still be on its way to the learner: until the learner's progress lists it,
// it looks open, and an actor that took it in that gap made a copy the learner drops as a
// duplicate. The live actors' ids, sorted, rank the actors for the stripe of tasks each
// prefers, so that actors that get new weights at the same instant start on different tasks.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "actor/actor.hpp"
#include "actor/task_choice.hpp"
#include "idl/bus/bus.hpp"
#include "idl/status.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"

namespace dancerl::actor {

using Clock = std::chrono::steady_clock;

// An actor heard within this long counts for the stripes (an actor that collects a long
// rollout sends no heartbeat meanwhile).
inline constexpr double kPeerAliveS = 30.0;

// An actor takes its first task only after listening this long to the heartbeats (it sends
// its own meanwhile): actors started together get the weights at once, and without it would
// take their first tasks before they hear each other (a collision in every (tasks) runs).
inline constexpr double kHearPeersS = 2.0;

// A task another actor announced.
struct PeerTask {
  uint32_t task = 0;
  Clock::time_point since;  // when this actor first heard it
};

// The newest heartbeat of another actor.
struct Peer {
  std::string run;
  int64_t version = -1;             // of its weights
  std::optional<PeerTask> working;  // the task in its hands
  std::optional<PeerTask> sent;     // the task it published last, of `version`
  double task_s = 0;                // its mean seconds per task, 0 before its first
  Clock::time_point heard;
};

// Mean seconds per task of an actor from its counters (0 before its first).
double mean_task_s(double sample_s, double score_s, double published);

class Peers {
 public:
  explicit Peers(std::string self) : self_(std::move(self)) {}

  // A heartbeat: noted when it is another actor's. `now`: when it was taken.
  void on_status(const msg::Status& st, Clock::time_point now = Clock::now());
  // The tasks of version `version` of run `run` the other actors hold, as choose_task takes
  // them (ages at `now`).
  std::vector<Claim> claims(const std::string& run, int64_t version,
                            Clock::time_point now = Clock::now()) const;
  // This actor's place among the actors of `run` heard within kPeerAliveS (itself included),
  // by sorted id.
  Stripe stripe(const std::string& run, Clock::time_point now = Clock::now()) const;
  const std::map<std::string, Peer>& peers() const { return peers_; }

 private:
  std::string self_;
  std::map<std::string, Peer> peers_;  // by "host:pid"
};

// The heartbeat counters of an actor: the report's totals, the uptime, the task being worked
// on and the one published last (-1: none), which the other actors leave alone.
wire::Counters actor_counters(const ActorReport& report, double uptime_s, int64_t working_on,
                              int64_t sent);

// The reader of the other actors' heartbeats; null, said once on stderr, when the DDS-Security
// permissions do not let actors read dancerl/status (made before they did): the actor then
// works on, blind to the others' tasks.
std::unique_ptr<bus::Reader<msg::StatusPubSubType>> open_peer_reader(
    const std::shared_ptr<bus::Participant>& participant);

}  // namespace dancerl::actor
