#pragma once
// One task of the actor, without the bus: the dance sampled with the weights held (DDIM with
// eta > 0 and guidance, the chain recorded) and scored in MuJoCo; the trajectory's data
// before the actor's identity and its publishing time are added.

#include "actor/actor.hpp"
#include "actor/intake.hpp"
#include "core/common/error.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/physics/score.hpp"
#include "idl/wire/wire.hpp"

namespace dancerl::actor {

// `track` holds the task's window (the caller checks it). An error when the scorer fails.
// `o`: the foot-ground guidance of the chain and the contact hold of its dance (off by
// default); a guided chain's data carries its mean shifts.
Result<wire::TrajectoryData> sample_and_score(Current& current, const msg::Track& track,
                                              const msg::Task& task, nn::ThreadPool& pool,
                                              physics::Scorer& scorer,
                                              const ActorOptions& o = ActorOptions{});

}  // namespace dancerl::actor
