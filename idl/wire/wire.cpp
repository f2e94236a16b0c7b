#include "idl/wire/wire.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "core/common/checksum.hpp"
#include "core/music/beats.hpp"

namespace dancerl::wire {

namespace {

// CRC-32 chained over several byte ranges.
class Crc {
 public:
  template <class T>
  void add(std::span<const T> values) {
    const auto bytes = std::as_bytes(values);
    crc_ = crc32(bytes, crc_);
  }
  template <class T>
  void add_value(const T& v) {
    add(std::span<const T>(&v, 1));
  }
  void add(const std::string& s) {
    add_value(static_cast<uint64_t>(s.size()));
    add(std::span<const char>(s.data(), s.size()));
  }
  uint32_t value() const { return crc_; }

 private:
  uint32_t crc_ = 0;
};

template <class T>
bool all_finite(const std::vector<T>& v) {
  for (const T x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

uint32_t params_checksum(std::span<const float> params) {
  return crc32(std::as_bytes(params));
}

uint32_t catalog_checksum(const msg::Catalog& catalog) {
  Crc crc;
  crc.add(catalog.run_id());
  for (const msg::Track& t : catalog.tracks()) {
    crc.add(t.id());
    crc.add(t.split());
    crc.add_value(t.frames());
    crc.add(std::span<const float>(t.features()));
    crc.add(std::span<const double>(t.beat_times_s()));
  }
  return crc.value();
}

uint32_t trajectory_checksum(const msg::Trajectory& t) {
  Crc crc;
  crc.add(t.run_id());
  crc.add_value(t.version());
  crc.add(t.actor_id());
  crc.add_value(t.task_id());
  crc.add(t.track_id());
  crc.add_value(t.start_frame());
  crc.add_value(t.seed());
  crc.add_value(t.steps());
  crc.add_value(t.frames());
  crc.add_value(t.channels());
  crc.add(std::span<const float>(t.latents()));
  crc.add(std::span<const double>(t.log_probs()));
  for (const double r : {t.r_imit(), t.r_anti(), t.r_policy()}) crc.add_value(r);
  if (!t.mean_shifts().empty())
    crc.add(std::span<const float>(t.mean_shifts()));  // guided chains only
  if (!t.motion().empty()) crc.add(std::span<const float>(t.motion()));
  if (!t.score_gradient().empty()) {
    crc.add(std::span<const float>(t.score_gradient()));
    crc.add_value(t.score_steps());
  }
  return crc.value();
}

msg::Weights make_weights(const std::string& run_id, uint32_t version, const WireModel& model,
                          std::vector<msg::Task> tasks) {
  msg::Weights w;
  w.run_id(run_id);
  w.version(version);
  const diffusion::DenoiserConfig& c = model.config;
  w.frames(c.frames);
  w.motion_channels(c.motion_channels);
  w.music_channels(c.music_channels);
  w.width(c.width);
  w.layers(c.layers);
  w.heads(c.heads);
  w.feedforward(c.feedforward);
  w.music_encoder_layers(c.music_encoder_layers);
  w.time_hidden_multiplier(c.time_hidden_multiplier);
  w.dropout(c.dropout);
  w.layout_fingerprint(diffusion::Denoiser<float>(c).layout().fingerprint());
  auto to_octets = [](const std::vector<std::byte>& bytes) {
    std::vector<uint8_t> out(bytes.size());
    std::memcpy(out.data(), bytes.data(), bytes.size());
    return out;
  };
  w.motion_normalizer(to_octets(model.motion_normalizer.to_bytes()));
  if (model.music_normalizer.channels() > 0)
    w.music_normalizer(to_octets(model.music_normalizer.to_bytes()));
  w.params(std::vector<float>(model.params.begin(), model.params.end()));
  w.params_checksum(params_checksum(model.params));
  w.ddim_steps(model.sampler.steps);
  w.eta(model.sampler.eta);
  w.guidance(model.sampler.guidance);
  w.tasks(std::move(tasks));
  w.score_steps(model.score_steps);
  return w;
}

Result<WireModel> read_weights(const msg::Weights& w) {
  const std::string what = "weights v" + std::to_string(w.version()) + " of run " + w.run_id();
  WireModel m;
  diffusion::DenoiserConfig& c = m.config;
  c.frames = w.frames();
  c.motion_channels = w.motion_channels();
  c.music_channels = w.music_channels();
  c.width = w.width();
  c.layers = w.layers();
  c.heads = w.heads();
  c.feedforward = w.feedforward();
  c.music_encoder_layers = w.music_encoder_layers();
  c.time_hidden_multiplier = w.time_hidden_multiplier();
  c.dropout = w.dropout();
  for (const long long v :
       {w.frames(), w.width(), w.layers(), w.heads(), w.feedforward(), w.time_hidden_multiplier()})
    if (v <= 0 || v > (1 << 20))
      return fail(what + ": implausible model size " + std::to_string(v));
  if (c.motion_channels != diffusion::kMotionChannels ||
      c.music_channels != diffusion::kMusicChannels)
    return fail(what + ": a model of " + std::to_string(c.motion_channels) + "/" +
                std::to_string(c.music_channels) + " channels, this build knows 151/35");
  if (auto valid = c.validate(); !valid) return fail(what + ": " + valid.error().message);
  const diffusion::Denoiser<float> model(c);
  if (model.layout().fingerprint() != w.layout_fingerprint())
    return fail(what + ": its parameter layout is not this build's model for " +
                diffusion::describe(c) + " (another dancerl version?)");
  if (static_cast<Index>(w.params().size()) != model.parameter_count())
    return fail(what + ": " + std::to_string(w.params().size()) + " parameters, the model has " +
                std::to_string(model.parameter_count()));
  if (params_checksum(w.params()) != w.params_checksum()) return fail(what + ": bad checksum");
  if (!all_finite(w.params())) return fail(what + ": a parameter is not finite");
  auto normalizer = motion::MinMaxNormalizer::from_bytes(
      std::as_bytes(std::span<const uint8_t>(w.motion_normalizer())),
      what + " (motion normalizer)");
  if (!normalizer) return std::unexpected(normalizer.error());
  if (normalizer->channels() != diffusion::kMotionChannels)
    return fail(what + ": the motion normalizer has " + std::to_string(normalizer->channels()) +
                " channels");
  m.motion_normalizer = std::move(*normalizer);
  if (!w.music_normalizer().empty()) {
    auto music = motion::MinMaxNormalizer::from_bytes(
        std::as_bytes(std::span<const uint8_t>(w.music_normalizer())),
        what + " (music normalizer)");
    if (!music) return std::unexpected(music.error());
    if (music->channels() != diffusion::kMusicChannels)
      return fail(what + ": the music normalizer has " + std::to_string(music->channels()) +
                  " channels");
    m.music_normalizer = std::move(*music);
  }
  // What the actor's sampler accepts (steps 1000 used to pass here and abort the sampler),
  // with eta > 0: the trajectory needs log-probabilities.
  if (auto ok = diffusion::check_sampler_config(
          {.steps = w.ddim_steps(), .eta = w.eta(), .guidance = w.guidance()});
      !ok || !(w.eta() > 0))
    return fail(what + ": bad sampler settings: " +
                (ok ? std::string("eta must be > 0") : ok.error().message));
  m.sampler.steps = w.ddim_steps();
  m.sampler.eta = w.eta();
  m.sampler.guidance = w.guidance();
  if (w.score_steps() < 0 || w.score_steps() > w.ddim_steps())
    return fail(what + ": " + std::to_string(w.score_steps()) + " score steps of a " +
                std::to_string(w.ddim_steps()) + "-step chain");
  m.score_steps = w.score_steps();
  m.params.assign(w.params().begin(), w.params().end());
  return m;
}

Matrix<float> music_input(const WireModel& model, const Matrix<float>& features) {
  if (model.music_normalizer.channels() == 0) return features;
  return model.music_normalizer.normalize(features);
}

Status check_catalog(const msg::Catalog& catalog) {
  const std::string what = "catalog of run " + catalog.run_id();
  if (catalog_checksum(catalog) != catalog.checksum()) return fail(what + ": bad checksum");
  for (const msg::Track& t : catalog.tracks()) {
    if (t.frames() <= 0 ||
        t.features().size() != static_cast<size_t>(t.frames()) * diffusion::kMusicChannels)
      return fail(what + ": track " + t.id() + " has " + std::to_string(t.features().size()) +
                  " feature values for " + std::to_string(t.frames()) + " frames");
    if (!all_finite(t.features()) || !all_finite(t.beat_times_s()))
      return fail(what + ": track " + t.id() + " has a non-finite value");
  }
  return {};
}

Matrix<float> track_features(const msg::Track& t) {
  Matrix<float> m(t.frames(), diffusion::kMusicChannels);
  std::memcpy(m.data(), t.features().data(), t.features().size() * sizeof(float));
  return m;
}

const msg::Track* find_track(const msg::Catalog& catalog, const std::string& id) {
  for (const msg::Track& t : catalog.tracks())
    if (t.id() == id) return &t;
  return nullptr;
}

std::optional<Refusal> check_trajectory(const msg::Trajectory& t, const std::string& run_id,
                                        const diffusion::DenoiserConfig& config, int ddim_steps,
                                        size_t max_floats) {
  const std::string what =
      "trajectory of task " + std::to_string(t.task_id()) + " from " + t.actor_id();
  if (t.run_id() != run_id)
    return Refusal{"wrong_run", what + ": run '" + t.run_id() + "', expected '" + run_id + "'"};
  if (t.latents().size() > max_floats)
    return Refusal{"oversized",
                   what + ": " + std::to_string(t.latents().size()) + " latent values"};
  if (t.mean_shifts().size() > max_floats)
    return Refusal{"oversized",
                   what + ": " + std::to_string(t.mean_shifts().size()) + " mean shifts"};
  if (t.score_gradient().size() > max_floats)
    return Refusal{"oversized",
                   what + ": " + std::to_string(t.score_gradient().size()) + " gradient values"};
  if (t.steps() != ddim_steps || t.frames() != config.frames ||
      t.channels() != config.motion_channels ||
      t.latents().size() != static_cast<size_t>(ddim_steps + 1) *
                                static_cast<size_t>(config.frames) *
                                static_cast<size_t>(config.motion_channels) ||
      t.log_probs().size() != static_cast<size_t>(ddim_steps) ||
      (!t.mean_shifts().empty() &&
       t.mean_shifts().size() != static_cast<size_t>(ddim_steps) *
                                     static_cast<size_t>(config.frames) *
                                     static_cast<size_t>(config.motion_channels)) ||
      (!t.motion().empty() && t.motion().size() != static_cast<size_t>(config.frames) *
                                                       static_cast<size_t>(kMotionRowWidth)))
    return Refusal{"shape", what + ": " + std::to_string(t.steps()) + " steps x " +
                                std::to_string(t.frames()) + " x " + std::to_string(t.channels()) +
                                " with " + std::to_string(t.latents().size()) +
                                " latent values and " + std::to_string(t.log_probs().size()) +
                                " log-probs"};
  if (!t.score_gradient().empty()) {
    const Index parameters = diffusion::Denoiser<float>(config).parameter_count();
    if (static_cast<Index>(t.score_gradient().size()) != parameters || t.score_steps() < 1 ||
        t.score_steps() > ddim_steps)
      return Refusal{"shape", what + ": a score gradient of " +
                                  std::to_string(t.score_gradient().size()) + " values over " +
                                  std::to_string(t.score_steps()) + " steps, the model has " +
                                  std::to_string(parameters) + " parameters and " +
                                  std::to_string(ddim_steps) + " steps"};
  }
  if (trajectory_checksum(t) != t.checksum()) return Refusal{"checksum", what + ": bad checksum"};
  if (!all_finite(t.latents()) || !all_finite(t.log_probs()) || !all_finite(t.mean_shifts()) ||
      !all_finite(t.motion()) || !all_finite(t.score_gradient()) || !std::isfinite(t.r_imit()) ||
      !std::isfinite(t.r_anti()) || !std::isfinite(t.r_policy()))
    return Refusal{"nan", what + ": a non-finite latent, log-prob, gradient or reward"};
  return std::nullopt;
}

namespace {

std::vector<msg::NamedValue> named_values(
    const std::vector<std::pair<std::string, double>>& values) {
  std::vector<msg::NamedValue> out;
  for (const auto& [name, value] : values) {
    msg::NamedValue v;
    v.name(name);
    v.value(value);
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<std::pair<std::string, double>> value_pairs(
    const std::vector<msg::NamedValue>& values) {
  std::vector<std::pair<std::string, double>> out;
  for (const msg::NamedValue& v : values) out.emplace_back(v.name(), v.value());
  return out;
}

// `count` (F x C) matrices back to back in `values` (the message's latents or mean shifts).
std::vector<Matrix<float>> unpack_matrices(const std::vector<float>& values, long count,
                                           long frames, long channels) {
  std::vector<Matrix<float>> out;
  const size_t per = static_cast<size_t>(frames) * static_cast<size_t>(channels);
  for (long k = 0; k < count; ++k) {
    Matrix<float> m(frames, channels);
    std::memcpy(m.data(), values.data() + static_cast<size_t>(k) * per, per * sizeof(float));
    out.push_back(std::move(m));
  }
  return out;
}

// The matrices back to back, for the message.
std::vector<float> pack_matrices(const std::vector<Matrix<float>>& matrices) {
  std::vector<float> out;
  out.reserve(matrices.size() * (matrices.empty() ? 0 : static_cast<size_t>(matrices[0].size())));
  for (const Matrix<float>& x : matrices) out.insert(out.end(), x.data(), x.data() + x.size());
  return out;
}

}  // namespace

Matrix<float> motion_rows(const motion::Motion& m) {
  Matrix<float> rows(m.frames(), kMotionRowWidth);
  rows.leftCols(3) = m.root_position.cast<float>();
  rows.rightCols(kMotionRowWidth - 3) = m.local_rotation.cast<float>();
  return rows;
}

motion::Motion motion_from_rows(const Matrix<float>& rows, double fps) {
  motion::Motion m;
  m.fps = fps;
  if (rows.cols() != kMotionRowWidth) return m;
  m.root_position = rows.leftCols(3).cast<double>();
  m.local_rotation = rows.rightCols(kMotionRowWidth - 3).cast<double>();
  return m;
}

msg::Trajectory make_trajectory(const TrajectoryData& d) {
  msg::Trajectory t;
  t.run_id(d.run_id);
  t.version(d.version);
  t.actor_id(d.actor_id);
  t.task_id(d.task_id);
  t.track_id(d.track_id);
  t.start_frame(d.start_frame);
  t.seed(d.seed);
  t.steps(d.latents.empty() ? 0 : static_cast<int32_t>(d.latents.size() - 1));
  t.frames(d.latents.empty() ? 0 : static_cast<int32_t>(d.latents[0].rows()));
  t.channels(d.latents.empty() ? 0 : static_cast<int32_t>(d.latents[0].cols()));
  t.latents(pack_matrices(d.latents));
  t.log_probs(d.log_probs);
  t.mean_shifts(pack_matrices(d.mean_shifts));  // empty without guidance
  t.motion(std::vector<float>(d.motion.data(), d.motion.data() + d.motion.size()));
  t.score_gradient(d.score_gradient);
  t.score_steps(d.score_steps);
  t.r_imit(d.r_imit);
  t.r_anti(d.r_anti);
  t.r_policy(d.r_policy);
  t.failed(d.failed);
  t.metrics(named_values(d.metrics));
  t.sample_seconds(d.sample_seconds);
  t.score_seconds(d.score_seconds);
  t.publish_seconds(d.publish_seconds);
  t.checksum(trajectory_checksum(t));
  t.learner_id(d.learner_id);
  return t;
}

std::expected<TrajectoryData, Refusal> read_trajectory(const msg::Trajectory& t,
                                                       const std::string& run_id,
                                                       const diffusion::DenoiserConfig& config,
                                                       int ddim_steps, size_t max_floats) {
  if (auto refusal = check_trajectory(t, run_id, config, ddim_steps, max_floats))
    return std::unexpected(std::move(*refusal));
  TrajectoryData d;
  d.run_id = t.run_id();
  d.version = t.version();
  d.learner_id = t.learner_id();
  d.actor_id = t.actor_id();
  d.task_id = t.task_id();
  d.track_id = t.track_id();
  d.start_frame = t.start_frame();
  d.seed = t.seed();
  // (K+1) latents and K mean shifts (none for an unguided chain) of (F x C).
  d.latents = unpack_matrices(t.latents(), t.steps() + 1, t.frames(), t.channels());
  d.log_probs = t.log_probs();
  if (!t.mean_shifts().empty())
    d.mean_shifts = unpack_matrices(t.mean_shifts(), t.steps(), t.frames(), t.channels());
  if (!t.motion().empty())
    d.motion = std::move(unpack_matrices(t.motion(), 1, t.frames(), kMotionRowWidth)[0]);
  d.score_gradient = t.score_gradient();
  d.score_steps = t.score_steps();
  d.r_imit = t.r_imit();
  d.r_anti = t.r_anti();
  d.r_policy = t.r_policy();
  d.failed = t.failed();
  d.metrics = value_pairs(t.metrics());
  d.sample_seconds = t.sample_seconds();
  d.score_seconds = t.score_seconds();
  d.publish_seconds = t.publish_seconds();
  return d;
}

msg::AcceptedSample make_accepted_sample(const TrajectoryData& d, double received_unix_s) {
  msg::AcceptedSample a;
  a.task_id(d.task_id);
  a.actor_id(d.actor_id);
  a.track_id(d.track_id);
  a.start_frame(d.start_frame);
  a.seed(d.seed);
  a.r_imit(d.r_imit);
  a.r_anti(d.r_anti);
  a.r_policy(d.r_policy);
  a.failed(d.failed);
  a.metrics(named_values(d.metrics));
  a.sample_seconds(d.sample_seconds);
  a.score_seconds(d.score_seconds);
  a.received_unix_s(received_unix_s);
  return a;
}

TrajectoryData read_accepted_sample(const msg::AcceptedSample& a) {
  TrajectoryData d;
  d.task_id = a.task_id();
  d.actor_id = a.actor_id();
  d.track_id = a.track_id();
  d.start_frame = a.start_frame();
  d.seed = a.seed();
  d.r_imit = a.r_imit();
  d.r_anti = a.r_anti();
  d.r_policy = a.r_policy();
  d.failed = a.failed();
  d.metrics = value_pairs(a.metrics());
  d.sample_seconds = a.sample_seconds();
  d.score_seconds = a.score_seconds();
  return d;
}

std::vector<double> window_beats(const msg::Track& track, long start, long frames) {
  return music::beats_in_window(track.beat_times_s(), start, frames);
}

msg::Status make_status(const std::string& run_id, const std::string& role, uint64_t seq,
                        int64_t weights_version, const std::string& state,
                        const Counters& counters) {
  msg::Status s;
  s.run_id(run_id);
  s.role(role);
  s.host(host_name());
  s.pid(static_cast<uint32_t>(getpid()));
  s.seq(seq);
  s.time_ns(static_cast<uint64_t>(unix_now() * 1e9));
  s.weights_version(weights_version);
  s.state(state);
  for (const auto& [name, value] : counters) {
    msg::Counter c;
    c.name(name);
    c.value(value);
    s.counters().push_back(std::move(c));
  }
  return s;
}

std::string status_sender(const msg::Status& status) {
  return status.host() + ":" + std::to_string(status.pid());
}

std::optional<double> status_counter(const msg::Status& status, const std::string& name) {
  for (const msg::Counter& c : status.counters())
    if (c.name() == name && std::isfinite(c.value())) return c.value();
  return std::nullopt;
}

std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::string process_id() {
  return host_name() + ":" + std::to_string(getpid());
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace dancerl::wire
