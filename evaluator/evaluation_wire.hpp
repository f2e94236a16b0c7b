#pragma once
// The evaluation's inputs and output at the role's shell: the catalog topic's tracks and the
// weights topic's model as the domain types evaluation.hpp takes, and its result as the
// record the metrics database archives. The only place where evaluation meets the wire.

#include <cstdint>
#include <string>
#include <vector>

#include "evaluator/evaluation.hpp"
#include "idl/rl.h"
#include "idl/wire/wire.hpp"
#include "storage/metrics_store/records.hpp"

namespace dancerl::evaluator {

// Every track of the catalog, its features (frames x 35) and beats copied.
std::vector<EvaluationTrack> evaluation_tracks(const msg::Catalog& catalog);
// The model of a weights message (read_weights' result) as a weights-only checkpoint, its
// parameters moved; the sampler's settings are the message's (model.sampler).
diffusion::Checkpoint evaluation_checkpoint(wire::WireModel&& model);
// The record of version `version` of run `run_id`, finished at `finished_unix_s`.
metrics_store::EvaluationRecord evaluation_record(Evaluation&& evaluation,
                                                  const std::string& run_id, uint32_t version,
                                                  double finished_unix_s);

}  // namespace dancerl::evaluator
