#include "core/control/file_sections.hpp"

#include <cmath>
#include <cstring>

#include "core/common/checksum.hpp"

namespace dancerl::control::file {

namespace {

constexpr uint32_t kMaxHidden = 16;

void put_hidden(ByteWriter& w, const std::vector<Index>& hidden, MlpActivation a, double scale) {
  w.put<uint32_t>(static_cast<uint32_t>(hidden.size()));
  for (const Index h : hidden) w.put<int64_t>(h);
  w.put<uint8_t>(static_cast<uint8_t>(a));
  w.put<double>(scale);
}

Status get_hidden(ByteReader& r, std::vector<Index>& hidden, MlpActivation& a, double& scale,
                  const std::string& what) {
  const auto count = r.get<uint32_t>();
  if (!r.ok() || count > kMaxHidden) return fail(what + ": bad hidden layer count");
  hidden.resize(count);
  for (Index& h : hidden) h = r.get<int64_t>();
  const auto activation = r.get<uint8_t>();
  scale = r.get<double>();
  if (!r.ok()) return fail(what + ": truncated");
  if (activation > static_cast<uint8_t>(MlpActivation::tanh))
    return fail(what + ": unknown activation " + std::to_string(activation));
  a = static_cast<MlpActivation>(activation);
  return {};
}

}  // namespace

void put_mlp_config(ByteWriter& w, const MlpConfig& c) {
  w.put<int64_t>(c.in);
  w.put<int64_t>(c.out);
  put_hidden(w, c.hidden, c.activation, c.output_init_scale);
}

Result<MlpConfig> get_mlp_config(ByteReader& r, const std::string& what) {
  MlpConfig c;
  c.in = r.get<int64_t>();
  c.out = r.get<int64_t>();
  if (auto s = get_hidden(r, c.hidden, c.activation, c.output_init_scale, what); !s)
    return std::unexpected(s.error());
  if (auto valid = c.validate(); !valid) return fail(what + ": " + valid.error().message);
  return c;
}

void put_policy_config(ByteWriter& w, const PolicyConfig& c) {
  w.put<int64_t>(c.observations);
  w.put<int64_t>(c.actions);
  put_hidden(w, c.hidden, c.activation, c.output_init_scale);
  w.put<double>(c.log_std_init);
  w.put<uint8_t>(c.learn_log_std ? 1 : 0);
}

Result<PolicyConfig> get_policy_config(ByteReader& r) {
  PolicyConfig c;
  c.observations = r.get<int64_t>();
  c.actions = r.get<int64_t>();
  if (auto s = get_hidden(r, c.hidden, c.activation, c.output_init_scale, "policy config"); !s)
    return std::unexpected(s.error());
  c.log_std_init = r.get<double>();
  const auto learn = r.get<uint8_t>();
  if (!r.ok() || learn > 1) return fail("policy config: truncated or bad log_std flag");
  c.learn_log_std = learn == 1;
  if (auto valid = c.validate(); !valid) return fail("policy config: " + valid.error().message);
  return c;
}

void put_floats(ByteWriter& w, std::span<const float> values) {
  w.put<uint64_t>(values.size());
  w.put_span(values);
}

Result<nn::Buffer<float>> get_floats(ByteReader& r, uint64_t expected, const std::string& what) {
  const auto n = r.get<uint64_t>();
  if (!r.ok()) return fail(what + ": truncated");
  if (n != expected)
    return fail(what + ": " + std::to_string(n) + " values, the model needs " +
                std::to_string(expected));
  if (r.remaining() / sizeof(float) < n) return fail(what + ": truncated");
  nn::Buffer<float> values(static_cast<size_t>(n));
  r.get_span(std::span<float>(values.data(), values.size()));
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      return fail(what + ": value " + std::to_string(i) + " is not finite");
  return values;
}

void put_adam(ByteWriter& w, const nn::AdamState<float>& adam) {
  w.put<int64_t>(adam.step);
  put_floats(w, std::span<const float>(adam.m.data(), adam.m.size()));
  put_floats(w, std::span<const float>(adam.v.data(), adam.v.size()));
}

Result<nn::AdamState<float>> get_adam(ByteReader& r, uint64_t parameters, const std::string& what) {
  nn::AdamState<float> adam;
  adam.step = r.get<int64_t>();
  if (!r.ok() || adam.step < 0) return fail(what + ": bad Adam step");
  auto m = get_floats(r, parameters, what + " Adam m");
  if (!m) return std::unexpected(m.error());
  auto v = get_floats(r, parameters, what + " Adam v");
  if (!v) return std::unexpected(v.error());
  adam.m = std::move(*m);
  adam.v = std::move(*v);
  return adam;
}

void put_normalizer(ByteWriter& w, const RunningNormalizer& n) {
  const std::vector<std::byte> bytes = n.to_bytes();
  w.put<uint32_t>(static_cast<uint32_t>(bytes.size()));
  w.put_span(std::span<const std::byte>(bytes));
}

Result<RunningNormalizer> get_normalizer(ByteReader& r, const std::string& source,
                                         const std::string& what) {
  const auto size = r.get<uint32_t>();
  if (!r.ok() || r.remaining() < size) return fail_file(source, what + ": truncated");
  std::vector<std::byte> bytes(size);
  r.get_span(std::span<std::byte>(bytes));
  return RunningNormalizer::from_bytes(bytes, source + " (" + what + ")");
}

Status check_frame(std::span<const std::byte> bytes, std::span<const char> magic,
                   const std::string& kind) {
  if (bytes.size() < magic.size() + 8 || std::memcmp(bytes.data(), magic.data(), magic.size()) != 0)
    return fail("not a dancerl " + kind + " (bad magic)");
  uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  if (stored != crc32(bytes.first(bytes.size() - 4)))
    return fail("bad checksum: the " + kind + " is corrupt or truncated");
  return {};
}

}  // namespace dancerl::control::file
