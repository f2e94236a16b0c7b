#pragma once
// Which model `dancerl dance --model M` samples with: "base" is the shipped
// models/base-small.ckpt (looked up beside the working directory, then beside the binary
// and its parent, so build/dancerl finds the source tree's copy), a run name is that run's
// fine-tuned weights (RUNS/NAME/learner.state, as `launch local` leaves them), anything else
// a model file (`dancerl pretrain` checkpoint, learner state or weights-only export).

#include <string>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::dance {

inline constexpr const char* kBaseModel = "models/base-small.ckpt";

struct ModelChoice {
  std::string path;         // the file to load
  std::string description;  // "base model models/base-small.ckpt", "run R (runs/R/...)", ...
};

// The folders searched for kBaseModel, in order: "." , the binary's folder, its parent.
std::vector<std::string> base_model_candidates();

// An existing file wins over a run of the same name. Errors are one line: a missing base
// model names every place looked at; a name that is neither a file nor a run lists the
// runs of `runs_dir` that have a learner state.
Result<ModelChoice> choose_model(const std::string& spec, const std::string& runs_dir = "runs");

}  // namespace dancerl::dance
