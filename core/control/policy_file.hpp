#pragma once
// The weights-only policy model: what an imitator needs to act (the policy's sizes and
// parameters, the observation normalizer, and the observation layout it was trained on).
// Written to a temporary and renamed (write_file_atomic). Little-endian:
//   magic "DNCPOLI\0" | u32 version (1)
//   PolicyConfig (file_sections.hpp) | u32 ParamLayout fingerprint of that config
//   u32 n | observation layout string[n] | u64 observation layout hash (both the caller's)
//   blob: the observation normalizer (RunningNormalizer::to_bytes)
//   floats: the parameters (f32, the layout's size)
//   u32 CRC-32 of every byte before it
// Reading checks the checksum first, then every field; each error names the file.

#include <cstdint>
#include <string>
#include <vector>

#include "core/control/normalizer.hpp"
#include "core/control/policy.hpp"

namespace dancerl::control {

struct PolicyModel {
  PolicyConfig config;
  nn::Buffer<float> params;          // GaussianPolicy<float>(config).layout().size()
  RunningNormalizer obs_normalizer;  // config.observations channels
  std::string observation_layout;    // opaque: the environment's description of its observation
  uint64_t observation_layout_hash = 0;
};

std::vector<std::byte> policy_model_to_bytes(const PolicyModel& model);
Result<PolicyModel> policy_model_from_bytes(std::span<const std::byte> bytes,
                                            const std::string& source);
Status save_policy_model(const std::string& path, const PolicyModel& model);
Result<PolicyModel> load_policy_model(const std::string& path);

// The policy's mean action for raw observations (rows x O), normalized by the model's
// normalizer first: what an imitator does at each control step. `policy` is
// GaussianPolicy<float>(model.config); the result lives in ws.
const Matrix<float>& mean_action(const PolicyModel& model, const GaussianPolicy<float>& policy,
                                 const Matrix<float>& raw_obs, GaussianPolicy<float>::Workspace& ws,
                                 Matrix<float>& normalized);

// The model against the observation an environment produces: an error naming the file and
// both layouts when the hashes (or strings) differ.
Status check_observation_layout(const PolicyModel& model, const std::string& expected_layout,
                                uint64_t expected_hash, const std::string& source);

}  // namespace dancerl::control
