#include "core/diffusion/checkpoint.hpp"

#include <array>
#include <cmath>
#include <cstring>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"

namespace dancerl::diffusion {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'C', 'K', 'P', 'T', '\0'};
constexpr uint32_t kVersion = 2;
constexpr uint32_t kFirstVersion = 1;  // no music normalizer
constexpr uint32_t kHasAdam = 1u << 0;
constexpr uint32_t kHasEma = 1u << 1;
// Far above the edge preset (47M parameters), far below what would exhaust memory.
constexpr uint64_t kMaxParameters = uint64_t{1} << 31;
constexpr Index kMaxSize = Index{1} << 20;

void put_floats(ByteWriter& w, const nn::Buffer<float>& values) {
  w.put_span(std::span<const float>(values.data(), values.size()));
}

bool get_floats(ByteReader& r, nn::Buffer<float>& values, uint64_t count) {
  if (r.remaining() / sizeof(float) < count) return false;
  values.resize(static_cast<size_t>(count));
  return r.get_span(std::span<float>(values.data(), values.size()));
}

// The first non-finite value of a buffer, named by its tensor; empty when all are finite.
std::string first_non_finite(const nn::ParamLayout& layout, const nn::Buffer<float>& values,
                             const char* what) {
  for (const nn::ParamEntry& entry : layout.entries())
    for (Index i = 0; i < entry.span.size(); ++i)
      if (!std::isfinite(values[static_cast<size_t>(entry.span.offset + i)]))
        return std::string(what) + " of tensor " + entry.name + " (element " + std::to_string(i) +
               ") is not finite";
  return {};
}

}  // namespace

Matrix<float> music_input(const Checkpoint& checkpoint, const Matrix<float>& features) {
  if (checkpoint.music_normalizer.channels() == 0) return features;
  return checkpoint.music_normalizer.normalize(features);
}

std::string describe(const DenoiserConfig& c) {
  return "width " + std::to_string(c.width) + ", " + std::to_string(c.layers) + " layers, " +
         std::to_string(c.heads) + " heads, FF " + std::to_string(c.feedforward) + ", " +
         std::to_string(c.music_encoder_layers) + " encoder layers, time MLP x" +
         std::to_string(c.time_hidden_multiplier) + ", " + std::to_string(c.frames) + " frames, " +
         std::to_string(c.motion_channels) + "/" + std::to_string(c.music_channels) +
         " channels, dropout " + std::to_string(c.dropout);
}

std::vector<std::byte> checkpoint_to_bytes(const Checkpoint& ck) {
  const Denoiser<float> model(ck.config);
  const auto parameters = static_cast<uint64_t>(model.parameter_count());
  DANCERL_NN_CHECK(ck.state.params.size() == parameters, "checkpoint: parameters of another model");
  ByteWriter w;
  w.put_span(std::span<const char>(kMagic));
  w.put<uint32_t>(kVersion);
  const DenoiserConfig& c = ck.config;
  for (const Index v : {c.frames, c.motion_channels, c.music_channels, c.width, c.layers, c.heads,
                        c.feedforward, c.music_encoder_layers, c.time_hidden_multiplier})
    w.put<int64_t>(v);
  w.put<double>(c.dropout);
  w.put<uint32_t>(model.layout().fingerprint());
  w.put<uint64_t>(ck.seed);
  w.put<int64_t>(ck.state.step);
  const std::vector<std::byte> normalizer = ck.normalizer.to_bytes();
  w.put<uint32_t>(static_cast<uint32_t>(normalizer.size()));
  w.put_span(std::span<const std::byte>(normalizer));
  const std::vector<std::byte> music =
      ck.music_normalizer.channels() == 0 ? std::vector<std::byte>{} : ck.music_normalizer.to_bytes();
  w.put<uint32_t>(static_cast<uint32_t>(music.size()));
  w.put_span(std::span<const std::byte>(music));
  w.put<uint64_t>(parameters);
  put_floats(w, ck.state.params);
  const bool adam = !ck.state.adam.m.empty();
  const bool ema = !ck.state.ema.empty();
  w.put<uint32_t>((adam ? kHasAdam : 0) | (ema ? kHasEma : 0));
  if (adam) {
    DANCERL_NN_CHECK(ck.state.adam.m.size() == parameters && ck.state.adam.v.size() == parameters,
                     "checkpoint: Adam state of another model");
    w.put<int64_t>(ck.state.adam.step);
    put_floats(w, ck.state.adam.m);
    put_floats(w, ck.state.adam.v);
  }
  if (ema) {
    DANCERL_NN_CHECK(ck.state.ema.size() == parameters, "checkpoint: EMA of another model");
    put_floats(w, ck.state.ema);
  }
  w.put<uint32_t>(crc32(w.bytes()));
  return std::move(w.bytes());
}

Result<Checkpoint> checkpoint_from_bytes(std::span<const std::byte> bytes,
                                         const std::string& source) {
  if (bytes.size() < kMagic.size() + 8 || std::memcmp(bytes.data(), kMagic.data(), 8) != 0)
    return fail_file(source, "not a dancerl checkpoint (bad magic)");
  ByteReader r(bytes);
  std::array<char, 8> magic{};
  r.get_span(std::span<char>(magic));
  const auto version = r.get<uint32_t>();
  if (version < kFirstVersion || version > kVersion)
    return fail_file(source, "unsupported checkpoint version " + std::to_string(version) +
                                 " (this build reads versions " + std::to_string(kFirstVersion) +
                                 " to " + std::to_string(kVersion) + ")");
  uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  if (stored != crc32(bytes.first(bytes.size() - 4)))
    return fail_file(source, "bad checksum: the checkpoint is corrupt or truncated");

  Checkpoint ck;
  DenoiserConfig& c = ck.config;
  for (Index* v : {&c.frames, &c.motion_channels, &c.music_channels, &c.width, &c.layers, &c.heads,
                   &c.feedforward, &c.music_encoder_layers, &c.time_hidden_multiplier})
    *v = r.get<int64_t>();
  c.dropout = r.get<double>();
  const auto fingerprint = r.get<uint32_t>();
  ck.seed = r.get<uint64_t>();
  ck.state.step = r.get<int64_t>();
  if (!r.ok()) return fail_file(source, "truncated checkpoint header");
  for (const Index v : {c.frames, c.width, c.layers, c.heads, c.feedforward, c.motion_channels,
                        c.music_channels, c.music_encoder_layers, c.time_hidden_multiplier})
    if (v > kMaxSize) return fail_file(source, "implausible model size " + std::to_string(v));
  if (auto valid = c.validate(); !valid) return fail_file(source, valid.error().message);
  if (c.motion_channels != kMotionChannels)
    return fail_file(source, "model has " + std::to_string(c.motion_channels) +
                                 " motion channels, expected " + std::to_string(kMotionChannels));
  if (ck.state.step < 0) return fail_file(source, "negative step count");
  const Denoiser<float> model(c);
  if (fingerprint != model.layout().fingerprint())
    return fail_file(source, "the parameter layout does not match this build's model for " +
                                 describe(c) + " (made by an incompatible version?)");

  const auto normalizer_size = r.get<uint32_t>();
  if (!r.ok() || r.remaining() < normalizer_size) return fail_file(source, "truncated normalizer");
  auto normalizer = motion::MinMaxNormalizer::from_bytes(
      bytes.subspan(r.position(), normalizer_size), source + " (normalizer)");
  if (!normalizer) return std::unexpected(normalizer.error());
  if (normalizer->channels() != kMotionChannels)
    return fail_file(source, "normalizer has " + std::to_string(normalizer->channels()) +
                                 " channels, expected " + std::to_string(kMotionChannels));
  ck.normalizer = std::move(*normalizer);
  std::vector<std::byte> skip(normalizer_size);
  r.get_span(std::span<std::byte>(skip));
  if (version >= 2) {
    const auto music_size = r.get<uint32_t>();
    if (!r.ok() || r.remaining() < music_size) return fail_file(source, "truncated music normalizer");
    if (music_size > 0) {
      auto music = motion::MinMaxNormalizer::from_bytes(bytes.subspan(r.position(), music_size),
                                                        source + " (music normalizer)");
      if (!music) return std::unexpected(music.error());
      if (music->channels() != c.music_channels)
        return fail_file(source, "music normalizer has " + std::to_string(music->channels()) +
                                     " channels, the model takes " +
                                     std::to_string(c.music_channels));
      ck.music_normalizer = std::move(*music);
      skip.resize(music_size);
      r.get_span(std::span<std::byte>(skip));
    }
  }

  const auto parameters = r.get<uint64_t>();
  if (!r.ok() || parameters > kMaxParameters ||
      parameters != static_cast<uint64_t>(model.parameter_count()))
    return fail_file(source, "checkpoint has " + std::to_string(parameters) +
                                 " parameters, the model needs " +
                                 std::to_string(model.parameter_count()));
  if (!get_floats(r, ck.state.params, parameters)) return fail_file(source, "truncated parameters");
  const auto flags = r.get<uint32_t>();
  if (!r.ok() || (flags & ~(kHasAdam | kHasEma)) != 0)
    return fail_file(source, "unknown checkpoint flags");
  if ((flags & kHasAdam) != 0) {
    ck.state.adam.step = r.get<int64_t>();
    if (!r.ok() || ck.state.adam.step < 0) return fail_file(source, "bad Adam step");
    if (!get_floats(r, ck.state.adam.m, parameters) || !get_floats(r, ck.state.adam.v, parameters))
      return fail_file(source, "truncated Adam state");
  }
  if ((flags & kHasEma) != 0 && !get_floats(r, ck.state.ema, parameters))
    return fail_file(source, "truncated EMA weights");
  if (!r.ok() || r.remaining() < 4) return fail_file(source, "truncated checkpoint");
  if (r.remaining() > 4)
    return fail_file(source, std::to_string(r.remaining() - 4) + " unexpected trailing bytes");

  for (const auto& [buffer, what] :
       {std::pair{&ck.state.params, "parameter"}, std::pair{&ck.state.adam.m, "Adam m"},
        std::pair{&ck.state.adam.v, "Adam v"}, std::pair{&ck.state.ema, "EMA weight"}}) {
    if (buffer->empty()) continue;
    if (const std::string bad = first_non_finite(model.layout(), *buffer, what); !bad.empty())
      return fail_file(source, bad);
  }
  return ck;
}

Status save_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
  return write_file_atomic(path, checkpoint_to_bytes(checkpoint));
}

Result<Checkpoint> load_checkpoint(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  return checkpoint_from_bytes(*bytes, path);
}

Status check_config(const Checkpoint& checkpoint, const DenoiserConfig& expected,
                    const std::string& source) {
  if (checkpoint.config == expected) return {};
  return fail_file(source, "checkpoint model (" + describe(checkpoint.config) +
                               ") differs from the requested one (" + describe(expected) + ")");
}

}  // namespace dancerl::diffusion
