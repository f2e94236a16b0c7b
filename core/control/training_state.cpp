#include "core/control/training_state.hpp"

#include <array>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "core/control/file_sections.hpp"

namespace dancerl::control {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'P', 'P', 'O', 'S', '\0'};
constexpr uint32_t kVersion = 1;
constexpr size_t kMaxLayoutString = size_t{1} << 20;
constexpr uint32_t kMaxExtra = uint32_t{1} << 30;

void put_network(ByteWriter& w, const NetworkState& n, Index size, const char* what) {
  DANCERL_NN_CHECK(static_cast<Index>(n.params.size()) == size &&
                       static_cast<Index>(n.adam.m.size()) == size &&
                       static_cast<Index>(n.adam.v.size()) == size,
                   what);
  file::put_floats(w, std::span<const float>(n.params.data(), n.params.size()));
  file::put_adam(w, n.adam);
}

Result<NetworkState> get_network(ByteReader& r, Index size, const std::string& what) {
  NetworkState n;
  auto params = file::get_floats(r, static_cast<uint64_t>(size), what + " parameters");
  if (!params) return std::unexpected(params.error());
  auto adam = file::get_adam(r, static_cast<uint64_t>(size), what);
  if (!adam) return std::unexpected(adam.error());
  n.params = std::move(*params);
  n.adam = std::move(*adam);
  return n;
}

}  // namespace

PolicyModel TrainingState::policy_model() const {
  PolicyModel model{policy_config, policy.params, obs_normalizer, observation_layout,
                    observation_layout_hash};
  model.obs_normalizer.set_frozen(true);  // a published model normalizes, it does not learn
  return model;
}

std::vector<std::byte> training_state_to_bytes(const TrainingState& s) {
  const GaussianPolicy<float> policy(s.policy_config);
  const ValueFunction<float> value(s.value_config);
  std::optional<Discriminator<float>> disc;
  if (s.discriminator_config) disc.emplace(*s.discriminator_config);
  DANCERL_NN_CHECK(s.obs_normalizer.channels() == s.policy_config.observations,
                   "training state: observation normalizer width");
  ByteWriter w;
  w.bytes().reserve(4096);  // (also keeps GCC 12's -Wstringop-overflow false positive away)
  w.put_span(std::span<const char>(kMagic));
  w.put<uint32_t>(kVersion);
  file::put_policy_config(w, s.policy_config);
  file::put_mlp_config(w, value.config());
  w.put<uint8_t>(disc ? 1 : 0);
  if (disc) file::put_mlp_config(w, disc->config());
  w.put<uint32_t>(policy.layout().fingerprint());
  w.put<uint32_t>(value.layout().fingerprint());
  w.put<uint32_t>(disc ? disc->layout().fingerprint() : 0);
  w.put_string(s.observation_layout);
  w.put<uint64_t>(s.observation_layout_hash);
  w.put<int64_t>(s.iteration);
  w.put<uint64_t>(s.rng.seed);
  w.put<uint64_t>(s.rng.counter);
  put_network(w, s.policy, policy.layout().size(), "training state: policy sizes");
  put_network(w, s.value, value.layout().size(), "training state: value sizes");
  if (disc) put_network(w, s.discriminator, disc->layout().size(), "training state: disc sizes");
  file::put_normalizer(w, s.obs_normalizer);
  if (disc) file::put_normalizer(w, s.disc_normalizer);
  w.put<uint32_t>(static_cast<uint32_t>(s.extra.size()));
  w.put_span(std::span<const std::byte>(s.extra));
  w.put<uint32_t>(crc32(w.bytes()));
  return std::move(w.bytes());
}

Result<TrainingState> training_state_from_bytes(std::span<const std::byte> bytes,
                                                const std::string& source) {
  if (auto frame = file::check_frame(bytes, kMagic, "training state"); !frame)
    return fail_file(source, frame.error().message);
  ByteReader r(bytes.first(bytes.size() - 4).subspan(kMagic.size()));
  const auto version = r.get<uint32_t>();
  if (!r.ok() || version != kVersion)
    return fail_file(source, "unsupported training state version " + std::to_string(version));
  TrainingState s;
  auto policy_config = file::get_policy_config(r);
  if (!policy_config) return fail_file(source, policy_config.error().message);
  s.policy_config = *policy_config;
  auto value_config = file::get_mlp_config(r, "value config");
  if (!value_config) return fail_file(source, value_config.error().message);
  s.value_config = *value_config;
  const auto has_disc = r.get<uint8_t>();
  if (!r.ok() || has_disc > 1) return fail_file(source, "bad discriminator flag");
  if (has_disc == 1) {
    auto disc_config = file::get_mlp_config(r, "discriminator config");
    if (!disc_config) return fail_file(source, disc_config.error().message);
    s.discriminator_config = *disc_config;
  }
  const GaussianPolicy<float> policy(s.policy_config);
  const ValueFunction<float> value(s.value_config);
  std::optional<Discriminator<float>> disc;
  if (s.discriminator_config) disc.emplace(*s.discriminator_config);
  const auto fp_policy = r.get<uint32_t>(), fp_value = r.get<uint32_t>(),
             fp_disc = r.get<uint32_t>();
  if (!r.ok() || fp_policy != policy.layout().fingerprint() ||
      fp_value != value.layout().fingerprint() ||
      fp_disc != (disc ? disc->layout().fingerprint() : 0))
    return fail_file(source,
                     "the parameter layouts do not match this build's networks (made by "
                     "an incompatible version?)");
  s.observation_layout = r.get_string(kMaxLayoutString);
  s.observation_layout_hash = r.get<uint64_t>();
  s.iteration = r.get<int64_t>();
  s.rng.seed = r.get<uint64_t>();
  s.rng.counter = r.get<uint64_t>();
  if (!r.ok() || s.iteration < 0) return fail_file(source, "truncated or bad header");
  for (auto [network, size, what] :
       {std::tuple{&s.policy, policy.layout().size(), "policy"},
        std::tuple{&s.value, value.layout().size(), "value"},
        std::tuple{&s.discriminator, disc ? disc->layout().size() : Index{-1}, "discriminator"}}) {
    if (size < 0) continue;
    auto n = get_network(r, size, what);
    if (!n) return fail_file(source, n.error().message);
    *network = std::move(*n);
  }
  auto obs = file::get_normalizer(r, source, "observation normalizer");
  if (!obs) return std::unexpected(obs.error());
  if (obs->channels() != s.policy_config.observations)
    return fail_file(source, "the observation normalizer's width differs from the policy's");
  s.obs_normalizer = std::move(*obs);
  if (disc) {
    auto features = file::get_normalizer(r, source, "discriminator normalizer");
    if (!features) return std::unexpected(features.error());
    if (features->channels() != disc->config().in)
      return fail_file(source, "the discriminator normalizer's width differs from its input");
    s.disc_normalizer = std::move(*features);
  }
  const auto extra = r.get<uint32_t>();
  if (!r.ok() || extra > kMaxExtra || r.remaining() != extra)
    return fail_file(source, "truncated or oversized trailing section");
  s.extra.resize(extra);
  r.get_span(std::span<std::byte>(s.extra));
  return s;
}

Status save_training_state(const std::string& path, const TrainingState& state) {
  return write_file_atomic(path, training_state_to_bytes(state));
}

Result<TrainingState> load_training_state(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  return training_state_from_bytes(*bytes, path);
}

}  // namespace dancerl::control
