#pragma once
// What the actor makes of its input topics, without the bus: the catalog, the weights of its
// run's learner (one learner per run: a second one under the same run id is refused), the
// tasks the learner accepted (dancerl/progress) and the tasks the other actors announce
// (dancerl/status). run_actor (actor.cpp) takes the messages and hands them here.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "actor/actor.hpp"
#include "actor/peers.hpp"
#include "core/diffusion/denoiser.hpp"
#include "idl/rl.h"
#include "idl/status.h"
#include "idl/wire/wire.hpp"

namespace dancerl::actor {

// The model of the weights the actor holds, with its sampler.
struct Current {
  std::string run_id;
  uint32_t version = 0;
  wire::WireModel model;
  std::vector<msg::Task> tasks;
  std::unique_ptr<diffusion::Denoiser<float>> denoiser;
  std::set<uint32_t> done;  // accepted by the learner (dancerl/progress)
  std::set<uint32_t> mine;  // published by this actor for this version
};

class Intake {
 public:
  Intake(const ActorOptions& o, std::string actor_id, ActorReport& report)
      : peers(actor_id), o_(o), actor_id_(std::move(actor_id)), report_(report) {}

  void on_catalog(msg::Catalog& c);
  // True when the actor holds new weights (a new version, or an older one after a resume).
  bool on_weights(const msg::Weights& w);
  void on_progress(const msg::Progress& p);
  void on_status(const msg::Status& st);

  // A message once per `kind` on stderr ("dancerl actor: ...").
  void log_once(const std::string& kind, const std::string& message);

  std::optional<msg::Catalog> catalog;
  std::optional<Current> current;
  std::map<std::string, uint64_t> learners;  // run id -> the learner whose weights are taken
  Peers peers;                               // what the other actors announce
  Clock::time_point last_weights = Clock::now();

 private:
  const ActorOptions& o_;
  std::string actor_id_;
  ActorReport& report_;
  std::set<std::string> logged_;  // refusal kinds logged once
};

}  // namespace dancerl::actor
