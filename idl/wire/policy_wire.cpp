#include "idl/wire/policy_wire.hpp"

#include <cmath>

#include "core/common/checksum.hpp"

namespace dancerl::wire {

namespace {

template <class T>
uint32_t crc_of(const std::vector<T>& v, uint32_t seed) {
  return crc32(std::as_bytes(std::span<const T>(v)), seed);
}

uint32_t crc_of(const std::string& s, uint32_t seed) { return crc32(std::as_bytes(std::span(s)), seed); }

uint32_t motion_catalog_checksum(const msg::MotionCatalog& c) {
  uint32_t crc = crc_of(c.run_id(), 0);
  for (const msg::ReferenceClip& clip : c.clips()) {
    crc = crc_of(clip.id(), crc);
    const int64_t frames = clip.frames();
    crc = crc32(std::as_bytes(std::span(&frames, 1)), crc);
    crc = crc_of(clip.motion(), crc);
  }
  return crc;
}

template <class M>
void put_matrix(const M& m, std::vector<float>& out) {
  out.resize(static_cast<size_t>(m.size()));
  for (Index r = 0; r < m.rows(); ++r)
    for (Index c = 0; c < m.cols(); ++c) out[static_cast<size_t>(r * m.cols() + c)] = m(r, c);
}

Matrix<float> get_matrix(const std::vector<float>& v, Index rows, Index cols) {
  Matrix<float> m(rows, cols);
  for (Index r = 0; r < rows; ++r)
    for (Index c = 0; c < cols; ++c) m(r, c) = v[static_cast<size_t>(r * cols + c)];
  return m;
}

template <class T>
bool finite(const std::vector<T>& v) {
  for (T x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

msg::MotionCatalog make_motion_catalog(const std::string& run_id, const policy::ReferenceSet& references) {
  msg::MotionCatalog c;
  c.run_id(run_id);
  c.height_m(references.height_m);
  for (size_t i = 0; i < references.size(); ++i) {
    const motion::Motion& m = references.clips[i];
    msg::ReferenceClip clip;
    clip.id(references.ids[i]);
    clip.fps(m.fps);
    clip.frames(m.frames());
    std::vector<double> values(static_cast<size_t>(m.frames()) * 75);
    for (int f = 0; f < m.frames(); ++f) {
      for (int k = 0; k < 3; ++k) values[static_cast<size_t>(f) * 75 + k] = m.root_position(f, k);
      for (int k = 0; k < 72; ++k)
        values[static_cast<size_t>(f) * 75 + 3 + k] = m.local_rotation(f, k);
    }
    clip.motion(std::move(values));
    c.clips().push_back(std::move(clip));
  }
  c.checksum(motion_catalog_checksum(c));
  return c;
}

Result<policy::ReferenceSet> read_motion_catalog(const msg::MotionCatalog& c) {
  if (c.checksum() != motion_catalog_checksum(c)) return fail("motion catalog: checksum mismatch");
  if (!(c.height_m() > 0.5 && c.height_m() < 2.5)) return fail("motion catalog: implausible height");
  if (c.clips().empty()) return fail("motion catalog: no clip");
  policy::ReferenceSet out;
  out.height_m = c.height_m();
  for (const msg::ReferenceClip& clip : c.clips()) {
    const long frames = clip.frames();
    if (frames < 2 || clip.motion().size() != static_cast<size_t>(frames) * 75 ||
        !(clip.fps() > 0 && clip.fps() <= 1000) || !finite(clip.motion()))
      return fail("motion catalog: clip '" + clip.id() + "' has a bad shape or value");
    motion::Motion m;
    m.fps = clip.fps();
    m.root_position.resize(frames, 3);
    m.local_rotation.resize(frames, 72);
    for (long f = 0; f < frames; ++f) {
      for (int k = 0; k < 3; ++k) m.root_position(f, k) = clip.motion()[static_cast<size_t>(f) * 75 + k];
      for (int k = 0; k < 72; ++k) m.local_rotation(f, k) = clip.motion()[static_cast<size_t>(f) * 75 + 3 + k];
    }
    out.ids.push_back(clip.id());
    out.clips.push_back(std::move(m));
  }
  return out;
}

uint64_t policy_learner_key(const std::string& learner_id) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bits
  for (const char c : learner_id) {
    h ^= static_cast<uint8_t>(c);
    h *= 1099511628211ull;
  }
  return h == 0 ? 1 : h;
}

msg::PolicyWeights make_policy_weights(const std::string& run_id, const PolicyWork& work) {
  msg::PolicyWeights w;
  w.run_id(run_id);
  w.learner_id(work.learner_id);
  w.version(work.version);
  const std::vector<std::byte> bytes = control::policy_model_to_bytes(work.model);
  std::vector<uint8_t> model(bytes.size());
  for (size_t i = 0; i < bytes.size(); ++i) model[i] = static_cast<uint8_t>(bytes[i]);
  w.model(std::move(model));
  w.steps(work.rollout.steps);
  w.max_episode_steps(work.rollout.max_episode_steps);
  w.tasks(work.tasks);
  return w;
}

Result<PolicyWork> read_policy_weights(const msg::PolicyWeights& w) {
  PolicyWork work;
  work.version = w.version();
  work.learner_id = w.learner_id();
  std::vector<std::byte> bytes(w.model().size());
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::byte>(w.model()[i]);
  auto model = control::policy_model_from_bytes(bytes, "policy weights v" + std::to_string(w.version()));
  if (!model) return std::unexpected(model.error());
  work.model = std::move(*model);
  if (w.steps() <= 0 || w.steps() > 1000000 || w.max_episode_steps() <= 0)
    return fail("policy weights v" + std::to_string(w.version()) + ": bad step counts");
  work.rollout.steps = static_cast<int>(w.steps());
  work.rollout.max_episode_steps = static_cast<int>(w.max_episode_steps());
  work.tasks = w.tasks();
  return work;
}

uint32_t rollout_checksum(const msg::Rollout& r) {
  uint32_t crc = crc_of(r.run_id(), 0);
  crc = crc_of(r.learner_id(), crc);
  crc = crc_of(r.actor_id(), crc);
  const int64_t ids[] = {r.version(), r.task_id(), static_cast<int64_t>(r.seed()), r.steps(),
                         r.observation_size(), r.action_size(), r.feature_size()};
  crc = crc32(std::as_bytes(std::span(ids)), crc);
  for (const auto* v : {&r.observations(), &r.actions(), &r.log_probs(), &r.rewards(), &r.features(),
                        &r.final_observations()})
    crc = crc_of(*v, crc);
  crc = crc_of(r.flags(), crc);
  return crc;
}

msg::Rollout make_rollout(const std::string& run_id, const std::string& learner_id,
                          const std::string& actor_id, const policy::Rollout& r) {
  msg::Rollout m;
  m.run_id(run_id);
  m.version(r.version);
  m.learner_id(learner_id);
  m.actor_id(actor_id);
  m.task_id(r.task_id);
  m.seed(r.seed);
  m.steps(r.steps());
  m.observation_size(r.observations.cols());
  m.action_size(r.actions.cols());
  m.feature_size(r.features.cols() / 2);
  put_matrix(r.observations, m.observations());
  put_matrix(r.actions, m.actions());
  m.log_probs(r.log_probs);
  m.rewards(r.rewards);
  put_matrix(r.features, m.features());
  m.flags(r.flags);
  put_matrix(r.final_observations, m.final_observations());
  m.metric_names({"episodes", "falls", "goal_return_sum"});
  m.metric_values({static_cast<double>(r.episodes), static_cast<double>(r.falls), r.goal_return_sum});
  m.seconds(r.seconds);
  m.checksum(rollout_checksum(m));
  return m;
}

Result<policy::Rollout> read_rollout(const msg::Rollout& m, const std::string& run_id,
                                     const RolloutShape& shape, Refusal& refusal) {
  auto refuse = [&](const std::string& kind, const std::string& detail) -> Result<policy::Rollout> {
    refusal = {kind, detail};
    return fail(kind + ": " + detail);
  };
  if (m.run_id() != run_id) return refuse("run", "run '" + m.run_id() + "'");
  const size_t total = m.observations().size() + m.actions().size() + m.features().size() +
                       m.final_observations().size();
  if (total > kMaxRolloutFloats) return refuse("oversized", std::to_string(total) + " floats");
  if (m.checksum() != rollout_checksum(m)) return refuse("checksum", "rollout checksum mismatch");
  const long t = m.steps();
  if (m.observation_size() != shape.observations || m.action_size() != shape.actions ||
      m.feature_size() != shape.features || t != shape.steps)
    return refuse("shape", "sizes (" + std::to_string(t) + " steps, " + std::to_string(m.observation_size()) +
                               ", " + std::to_string(m.action_size()) + ", " + std::to_string(m.feature_size()) +
                               ") are not the version's");
  const size_t st = static_cast<size_t>(t);
  if (m.observations().size() != st * shape.observations || m.actions().size() != st * shape.actions ||
      m.features().size() != st * 2 * shape.features || m.log_probs().size() != st ||
      m.rewards().size() != st || m.flags().size() != st ||
      m.final_observations().size() % static_cast<size_t>(shape.observations) != 0)
    return refuse("shape", "a sequence has the wrong length");
  policy::Rollout r;
  r.version = m.version();
  r.task_id = m.task_id();
  r.seed = m.seed();
  r.observations = get_matrix(m.observations(), t, shape.observations);
  r.actions = get_matrix(m.actions(), t, shape.actions);
  r.features = get_matrix(m.features(), t, 2 * shape.features);
  r.log_probs = m.log_probs();
  r.rewards = m.rewards();
  r.flags = m.flags();
  const Index finals = static_cast<Index>(m.final_observations().size() / shape.observations);
  r.final_observations = get_matrix(m.final_observations(), finals, shape.observations);
  for (size_t i = 0; i < m.metric_names().size() && i < m.metric_values().size(); ++i) {
    const double v = m.metric_values()[i];
    if (m.metric_names()[i] == "episodes") r.episodes = static_cast<int>(v);
    if (m.metric_names()[i] == "falls") r.falls = static_cast<int>(v);
    if (m.metric_names()[i] == "goal_return_sum") r.goal_return_sum = v;
  }
  r.seconds = m.seconds();
  if (auto v = r.validate(shape.observations, shape.actions, shape.features); !v)
    return refuse(v.error().message.find("finite") != std::string::npos ? "nan" : "shape", v.error().message);
  return r;
}

}  // namespace dancerl::wire
