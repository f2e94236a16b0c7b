#include "core/control/policy_file.hpp"

#include <array>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "core/control/file_sections.hpp"

namespace dancerl::control {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'P', 'O', 'L', 'I', '\0'};
constexpr uint32_t kVersion = 1;
constexpr size_t kMaxLayoutString = size_t{1} << 20;

}  // namespace

std::vector<std::byte> policy_model_to_bytes(const PolicyModel& model) {
  const GaussianPolicy<float> policy(model.config);
  DANCERL_NN_CHECK(static_cast<Index>(model.params.size()) == policy.layout().size(),
                   "policy model: parameters of another policy");
  DANCERL_NN_CHECK(model.obs_normalizer.channels() == model.config.observations,
                   "policy model: normalizer width");
  ByteWriter w;
  w.bytes().reserve(4096);  // (also keeps GCC 12's -Wstringop-overflow false positive away)
  w.put_span(std::span<const char>(kMagic));
  w.put<uint32_t>(kVersion);
  file::put_policy_config(w, model.config);
  w.put<uint32_t>(policy.layout().fingerprint());
  w.put_string(model.observation_layout);
  w.put<uint64_t>(model.observation_layout_hash);
  file::put_normalizer(w, model.obs_normalizer);
  file::put_floats(w, std::span<const float>(model.params.data(), model.params.size()));
  w.put<uint32_t>(crc32(w.bytes()));
  return std::move(w.bytes());
}

Result<PolicyModel> policy_model_from_bytes(std::span<const std::byte> bytes,
                                            const std::string& source) {
  if (auto frame = file::check_frame(bytes, kMagic, "policy model"); !frame)
    return fail_file(source, frame.error().message);
  ByteReader r(bytes.first(bytes.size() - 4).subspan(kMagic.size()));
  const auto version = r.get<uint32_t>();
  if (!r.ok() || version != kVersion)
    return fail_file(source, "unsupported policy model version " + std::to_string(version) +
                                 " (this build reads version " + std::to_string(kVersion) + ")");
  PolicyModel model;
  auto config = file::get_policy_config(r);
  if (!config) return fail_file(source, config.error().message);
  model.config = *config;
  const GaussianPolicy<float> policy(model.config);
  const auto fingerprint = r.get<uint32_t>();
  if (!r.ok() || fingerprint != policy.layout().fingerprint())
    return fail_file(source,
                     "the parameter layout does not match this build's policy (made by "
                     "an incompatible version?)");
  model.observation_layout = r.get_string(kMaxLayoutString);
  model.observation_layout_hash = r.get<uint64_t>();
  if (!r.ok()) return fail_file(source, "truncated observation layout");
  auto normalizer = file::get_normalizer(r, source, "observation normalizer");
  if (!normalizer) return std::unexpected(normalizer.error());
  if (normalizer->channels() != model.config.observations)
    return fail_file(
        source, "the observation normalizer has " + std::to_string(normalizer->channels()) +
                    " channels, the policy takes " + std::to_string(model.config.observations));
  model.obs_normalizer = std::move(*normalizer);
  auto params = file::get_floats(r, static_cast<uint64_t>(policy.layout().size()), "parameters");
  if (!params) return fail_file(source, params.error().message);
  model.params = std::move(*params);
  if (r.remaining() != 0)
    return fail_file(source, std::to_string(r.remaining()) + " unexpected trailing bytes");
  return model;
}

Status save_policy_model(const std::string& path, const PolicyModel& model) {
  return write_file_atomic(path, policy_model_to_bytes(model));
}

Result<PolicyModel> load_policy_model(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  return policy_model_from_bytes(*bytes, path);
}

const Matrix<float>& mean_action(const PolicyModel& model, const GaussianPolicy<float>& policy,
                                 const Matrix<float>& raw_obs, GaussianPolicy<float>::Workspace& ws,
                                 Matrix<float>& normalized) {
  DANCERL_NN_CHECK(policy.config() == model.config, "mean_action: a policy of another config");
  normalized = model.obs_normalizer.normalize(raw_obs);
  return policy.mean(model.params, normalized, ws);
}

Status check_observation_layout(const PolicyModel& model, const std::string& expected_layout,
                                uint64_t expected_hash, const std::string& source) {
  if (model.observation_layout_hash == expected_hash && model.observation_layout == expected_layout)
    return {};
  return fail_file(source, "the policy was trained on observation layout '" +
                               model.observation_layout + "' (hash " +
                               std::to_string(model.observation_layout_hash) +
                               "), this environment produces '" + expected_layout + "' (hash " +
                               std::to_string(expected_hash) + ")");
}

}  // namespace dancerl::control
