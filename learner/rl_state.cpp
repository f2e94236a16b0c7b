#include "learner/rl_state.hpp"

#include <array>
#include <cstdio>
#include <cstring>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"

namespace dancerl::learner {

namespace {
constexpr std::array<char, 8> kMagic = {'D', 'N', 'C', 'R', 'L', 'S', 'T', '\0'};
constexpr uint32_t kFormat = 6;  // 5: no style tracker and prior; 4: no FGD tracker either; 3:
                                 // no learner id either; 2: no magnitude tracker either; 1: no
                                 // contact tracker
constexpr uint64_t kMaxPriorBytes = uint64_t{1} << 30;
constexpr uint32_t kMaxString = 1 << 16;

bool get_string(ByteReader& r, std::string& s) {
  s = r.get_string(kMaxString);
  return r.ok();
}

void put_buffers(ByteWriter& w, const std::map<std::string, std::deque<double>>& buffers) {
  w.put<uint32_t>(static_cast<uint32_t>(buffers.size()));
  for (const auto& [track, values] : buffers) {
    w.put_string(track);
    w.put<uint32_t>(static_cast<uint32_t>(values.size()));
    for (const double v : values) w.put<double>(v);
  }
}

bool get_buffers(ByteReader& r, std::map<std::string, std::deque<double>>& buffers) {
  const auto tracks = r.get<uint32_t>();
  if (!r.ok() || tracks > kMaxString) return false;
  for (uint32_t i = 0; i < tracks; ++i) {
    std::string track;
    if (!get_string(r, track)) return false;
    const auto k = r.get<uint32_t>();
    if (!r.ok() || k > kMaxString) return false;
    std::deque<double>& values = buffers[track];
    for (uint32_t j = 0; j < k; ++j) values.push_back(r.get<double>());
  }
  return r.ok();
}
}  // namespace

Status save_rl_state(const std::string& path, const RlState& s) {
  ByteWriter w;
  w.put_span(std::span<const char>(kMagic));
  w.put<uint32_t>(kFormat);
  w.put_string(s.run_id);
  w.put<uint64_t>(s.seed);
  w.put<uint32_t>(s.version);
  const std::vector<std::byte> model = diffusion::checkpoint_to_bytes(s.model);
  w.put<uint64_t>(model.size());
  w.put_span(std::span<const std::byte>(model));
  put_buffers(w, s.imit_buffers);
  put_buffers(w, s.anti_buffers);
  put_buffers(w, s.contact_buffers);
  put_buffers(w, s.magnitude_buffers);
  w.put<uint64_t>(s.learner_id);
  put_buffers(w, s.fgd_buffers);
  put_buffers(w, s.style_buffers);
  w.put<uint64_t>(s.style_prior.size());
  w.put_span(std::span<const std::byte>(s.style_prior));
  w.put<uint32_t>(crc32(w.bytes()));
  return write_file_atomic(path, w.bytes());
}

Result<RlState> load_rl_state(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return std::unexpected(bytes.error());
  const std::span<const std::byte> all(*bytes);
  if (all.size() < 16 || std::memcmp(all.data(), kMagic.data(), 8) != 0)
    return fail_file(path, "not a dancerl learner state (bad magic)");
  uint32_t stored = 0;
  std::memcpy(&stored, all.data() + all.size() - 4, 4);
  if (stored != crc32(all.first(all.size() - 4)))
    return fail_file(path, "bad checksum: the learner state is corrupt or truncated");
  ByteReader r(all.first(all.size() - 4));
  std::array<char, 8> magic{};
  r.get_span(std::span<char>(magic));
  const uint32_t format = r.get<uint32_t>();
  if (format < 1 || format > kFormat)
    return fail_file(path, "unsupported learner state format " + std::to_string(format));
  RlState s;
  if (!get_string(r, s.run_id)) return fail_file(path, "truncated run id");
  s.seed = r.get<uint64_t>();
  s.version = r.get<uint32_t>();
  const auto model_size = r.get<uint64_t>();
  if (!r.ok() || r.remaining() < model_size) return fail_file(path, "truncated model");
  auto model = diffusion::checkpoint_from_bytes(all.subspan(r.position(), model_size), path + " (model)");
  if (!model) return std::unexpected(model.error());
  s.model = std::move(*model);
  std::vector<std::byte> skip(model_size);
  r.get_span(std::span<std::byte>(skip));
  if (!get_buffers(r, s.imit_buffers) || !get_buffers(r, s.anti_buffers) ||
      (format >= 2 && !get_buffers(r, s.contact_buffers)) || (format >= 3 && !get_buffers(r, s.magnitude_buffers)))
    return fail_file(path, "truncated reward statistics");
  if (format >= 4) s.learner_id = r.get<uint64_t>();
  if (!r.ok()) return fail_file(path, "truncated learner id");
  if (format >= 5 && !get_buffers(r, s.fgd_buffers))
    return fail_file(path, "truncated FGD statistics");
  if (format >= 6) {
    if (!get_buffers(r, s.style_buffers)) return fail_file(path, "truncated style statistics");
    const auto prior = r.get<uint64_t>();
    if (!r.ok() || prior > kMaxPriorBytes || r.remaining() < prior)
      return fail_file(path, "truncated dance prior");
    s.style_prior.resize(prior);
    r.get_span(std::span<std::byte>(s.style_prior));
  }
  if (r.remaining() != 0) return fail_file(path, "unexpected trailing bytes");
  return s;
}

Result<diffusion::Checkpoint> load_model(const std::string& path) {
  std::array<char, 8> magic{};
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return fail_file(path, "cannot be opened");
    const size_t got = std::fread(magic.data(), 1, magic.size(), f);
    std::fclose(f);
    if (got != magic.size()) return fail_file(path, "too short to be a model");
  }
  if (magic != kMagic) return diffusion::load_checkpoint(path);
  auto state = load_rl_state(path);
  if (!state) return std::unexpected(state.error());
  return std::move(state->model);
}

diffusion::Checkpoint weights_only(const diffusion::Checkpoint& checkpoint) {
  diffusion::Checkpoint out;
  out.config = checkpoint.config;
  out.normalizer = checkpoint.normalizer;
  out.music_normalizer = checkpoint.music_normalizer;
  out.seed = checkpoint.seed;
  out.state.step = checkpoint.state.step;
  const std::span<const float> weights = checkpoint.inference_params();
  out.state.params.assign(weights.begin(), weights.end());
  return out;
}

}  // namespace dancerl::learner
