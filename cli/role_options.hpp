#pragma once
// The flags of the roles, one table per role's options struct (option_table.hpp): `dancerl
// actor`, `dancerl learner` and `dancerl evaluator` declare all of a table, `launch local`
// declares the learner's training flags from the same table and passes the structs it fills
// to its children with argv().

#include <set>
#include <string>

#include "actor/actor.hpp"
#include "cli/option_table.hpp"
#include "evaluator/evaluator.hpp"
#include "learner/learner.hpp"

namespace dancerl::cli {

const OptionTable<actor::ActorOptions>& actor_options();
const OptionTable<learner::LearnerOptions>& learner_options();
const OptionTable<evaluator::EvaluatorOptions>& evaluator_options();

// The learner's flags that `launch local` offers under the same names: what the update does
// (samples, rewards, advantages, learning rate, sampler steps, seed). The run, corpus,
// domain, state, threads and iteration count it sets itself.
const std::set<std::string>& learner_training_flags();

}  // namespace dancerl::cli
