#pragma once
// The learner's TrainingState (docs/architecture.md): all that survives a restart, in one file
// written to a temporary and renamed. Layout, little-endian:
//   magic "DNCRLST\0" | u32 format (4) | run id (u32 n, bytes) | u64 seed | u32 version
//   | u32 n | diffusion checkpoint bytes (config, normalizers, params, Adam; step = version)
//   | 4 trackers (imit, anti, contact, magnitude): u32 tracks, per track: id (u32 n, bytes),
//     u32 k, f64 r[k] | u64 learner id | the FGD tracker, as the others | the style tracker
//     | u64 n | the dance prior's bytes[n] (core/control/dance_prior.hpp; n 0: none)
//     (read still: format 5 without the style tracker and the prior, format 4 without the
//     FGD tracker either, format 3 without the learner id either, format 2 without the
//     magnitude tracker either, format 1 without the contact tracker either)
//   | u32 CRC-32 of every byte before it.

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/checkpoint.hpp"

namespace dancerl::learner {

struct RlState {
  std::string run_id;
  uint64_t seed = 0;
  uint32_t version = 0;              // the weights version published last
  diffusion::Checkpoint model;       // params + Adam state (state.adam), normalizers, config
  std::map<std::string, std::deque<double>> imit_buffers, anti_buffers;
  std::map<std::string, std::deque<double>> contact_buffers;    // LearnerOptions::contact_weight
  std::map<std::string, std::deque<double>> magnitude_buffers;  // LearnerOptions::magnitude_weight
  std::map<std::string, std::deque<double>> fgd_buffers;        // LearnerOptions::fgd_weight
  std::map<std::string, std::deque<double>> style_buffers;      // LearnerOptions::style_weight
  // The dance prior (discriminator, Adam, normalizer, stream) as dance_prior_to_bytes makes
  // it; empty for a run without one.
  std::vector<std::byte> style_prior;
  // Weights::learner_id: drawn when the run starts (0 in a state of format 3: a resumed
  // learner draws one then), kept across --resume.
  uint64_t learner_id = 0;
};

Status save_rl_state(const std::string& path, const RlState& state);
Result<RlState> load_rl_state(const std::string& path);

// A model to sample with from either kind of file: a `dancerl pretrain` checkpoint, or a
// learner state (its fine-tuned weights at state.version, as `step`). Told apart by magic.
Result<diffusion::Checkpoint> load_model(const std::string& path);

// The weights the checkpoint samples with (its EMA when it has one) as the parameters, no
// optimizer state and no EMA: what a published model needs (flags 0), ~1/4 of the size.
diffusion::Checkpoint weights_only(const diffusion::Checkpoint& checkpoint);

}  // namespace dancerl::learner
