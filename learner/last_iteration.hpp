#pragma once
// The last iteration record of a learner, CDR-serialized beside its state file (written like
// it: a temporary file, then renamed). Both learners write it after every iteration and a
// resumed learner republishes it: a learner can die after its checkpoint but before a late or
// restarting evaluator took the record, and the evaluator upserts iterations, so a second
// copy changes nothing. The state is saved every --checkpoint-every iterations and the record
// every iteration, so a learner killed between two saves leaves a record newer than its state;
// that record is not the state's (the resumed learner redoes the iteration and sends a new
// one), and load_last_iteration returns only the record of the iteration that made the state.

#include <cstdint>
#include <optional>
#include <string>

#include "idl/rl.h"

namespace dancerl::learner {

// STATE_PATH.last_iteration
std::string last_iteration_path(const std::string& state_path);

// Best effort: a record that cannot be written only loses the republish on --resume.
void save_last_iteration(const std::string& state_path, msg::Iteration& it);

// The saved record when it is of `run` and of the iteration before `next_version` (the
// version the state would publish next); otherwise nothing.
std::optional<msg::Iteration> load_last_iteration(const std::string& state_path,
                                                  const std::string& run, uint32_t next_version);

}  // namespace dancerl::learner
