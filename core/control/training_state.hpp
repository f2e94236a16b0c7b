#pragma once
// The learner's whole training state, saved and restored bit for bit so that a resumed run
// continues exactly as an uninterrupted one: the policy, value function and (optional)
// discriminator with their Adam states, the observation and discriminator-feature
// normalizers, the iteration counter, the training random stream, and the caller's own
// opaque bytes (its counters, its environments' streams). Little-endian:
//   magic "DNCPPOS\0" | u32 version (1)
//   PolicyConfig | MlpConfig value | u8 has discriminator | [MlpConfig discriminator]
//   u32 fingerprints of the three ParamLayouts (0 without a discriminator)
//   u32 n | observation layout[n] | u64 its hash
//   i64 iteration | u64 rng seed | u64 rng counter
//   for policy, value, [discriminator]: floats params | Adam state
//   blob observation normalizer | [blob discriminator-feature normalizer]
//   u32 n | extra bytes[n]
//   u32 CRC-32 of every byte before it

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/control/discriminator.hpp"
#include "core/control/normalizer.hpp"
#include "core/control/policy.hpp"
#include "core/control/policy_file.hpp"
#include "core/nn/optimizer.hpp"

namespace dancerl::control {

struct NetworkState {
  nn::Buffer<float> params;
  nn::AdamState<float> adam;  // moments of params.size() (AdamState::zeros at the start)

  bool operator==(const NetworkState& o) const {
    return params == o.params && adam.m == o.adam.m && adam.v == o.adam.v &&
           adam.step == o.adam.step;
  }
};

struct TrainingState {
  PolicyConfig policy_config;
  MlpConfig value_config;                         // out = 1
  std::optional<MlpConfig> discriminator_config;  // out = 1; none: PPO alone
  NetworkState policy, value, discriminator;      // discriminator empty without one
  RunningNormalizer obs_normalizer;               // policy_config.observations channels
  RunningNormalizer disc_normalizer;              // discriminator_config->in channels
  std::string observation_layout;
  uint64_t observation_layout_hash = 0;
  int64_t iteration = 0;
  Rng rng;
  std::vector<std::byte> extra;  // the caller's, stored as is

  // The weights-only model of the current policy (its normalizer frozen).
  PolicyModel policy_model() const;
  bool operator==(const TrainingState&) const = default;
};

std::vector<std::byte> training_state_to_bytes(const TrainingState& state);
Result<TrainingState> training_state_from_bytes(std::span<const std::byte> bytes,
                                                const std::string& source);
Status save_training_state(const std::string& path, const TrainingState& state);
Result<TrainingState> load_training_state(const std::string& path);

}  // namespace dancerl::control
