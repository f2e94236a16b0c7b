#include "learner/iteration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <utility>

#include "core/common/number.hpp"
#include "core/music/features.hpp"
#include "core/nn/random.hpp"
#include "idl/wire/wire.hpp"
#include "learner/style_prior.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::learner {

namespace {

constexpr uint64_t kTrackStream = 0x7ac5ULL, kWindowStream = 0x3d0ULL, kSeedStream = 0x5eedULL;

msg::NamedValue named(const std::string& name, double value) {
  msg::NamedValue v;
  v.name(name);
  v.value(value);
  return v;
}

// The index of `value` among an option's `names`, or an error listing them ("a, b or c").
Result<size_t> source_index(const std::string& option, const std::vector<std::string>& names,
                            const std::string& value) {
  const auto found = std::find(names.begin(), names.end(), value);
  if (found != names.end()) return static_cast<size_t>(found - names.begin());
  std::string listed;
  for (size_t i = 0; i < names.size(); ++i)
    listed += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return fail("learner: " + option + " must be " + listed + ", got '" + value + "'");
}

}  // namespace

std::optional<double> find_metric(const NamedValues& metrics, const std::string& name) {
  for (const auto& [key, value] : metrics)
    if (key == name) return value;
  return std::nullopt;
}

Result<Music> load_music(const std::string& corpus_dir, const std::string& run_id) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  Music m;
  m.catalog.run_id(run_id);
  std::vector<msg::Track> tracks;
  for (const corpus::TrackInfo& info : corpus->tracks) {
    auto f = music::load_music_features(corpus->track_path(info));
    if (!f) return std::unexpected(f.error());
    if (f->frames < 150) continue;
    msg::Track t;
    t.id(info.id);
    t.style(info.style);
    t.split(std::string(corpus::split_name(info.split)));
    t.bpm(info.bpm);
    t.frames(f->frames);
    t.features(std::vector<float>(f->values.data(), f->values.data() + f->values.size()));
    t.beat_times_s(info.beat_times_s);  // the music's own grid (the corpus made it on it)
    tracks.push_back(std::move(t));
    m.features[info.id] = f->values;
    if (info.split == corpus::Split::kTrain) m.train.push_back(info.id);
  }
  if (m.train.empty()) return fail_file(corpus_dir, "has no training track of 5 s or more");
  std::sort(m.train.begin(), m.train.end());
  m.catalog.tracks(std::move(tracks));
  m.catalog.checksum(wire::catalog_checksum(m.catalog));
  return m;
}

std::vector<msg::Task> make_tasks(const Music& music, const LearnerOptions& o, uint64_t seed,
                                  uint32_t version) {
  const size_t n = music.train.size();
  const int per_track = std::max(1, o.samples_per_track);
  const int tracks = std::max(1, (o.samples_per_iter + per_track - 1) / per_track);
  std::vector<msg::Task> tasks;
  for (int i = 0; i < tracks && static_cast<int>(tasks.size()) < o.samples_per_iter; ++i) {
    // Round r of the round-robin uses the shuffle of epoch r.
    const uint64_t slot =
        static_cast<uint64_t>(version) * static_cast<uint64_t>(tracks) + static_cast<uint64_t>(i);
    const uint64_t epoch = slot / n;
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    for (size_t j = n - 1; j > 0; --j)
      std::swap(order[j], order[nn::random_bits(seed, kTrackStream + epoch, j) % (j + 1)]);
    const std::string& id = music.train[order[slot % n]];
    const auto frames = music.features.at(id).rows();
    const auto windows = static_cast<uint64_t>((frames - 150) / 15 + 1);
    for (int k = 0; k < per_track && static_cast<int>(tasks.size()) < o.samples_per_iter; ++k) {
      msg::Task t;
      t.id(static_cast<uint32_t>(tasks.size()));
      t.track_id(id);
      const uint64_t counter = (static_cast<uint64_t>(version) << 20) + tasks.size();
      t.start_frame(
          static_cast<int32_t>(15 * (nn::random_bits(seed, kWindowStream, counter) % windows)));
      t.seed(nn::random_bits(seed, kSeedStream, counter));
      tasks.push_back(t);
    }
  }
  return tasks;
}

Result<RewardSources> check_learner_options(const LearnerOptions& o) {
  if (o.run.empty()) return fail("learner: --run names the run");
  const std::pair<const char*, double> positive[] = {
      {"--samples-per-iter", static_cast<double>(o.samples_per_iter)},
      {"--samples-per-track", static_cast<double>(o.samples_per_track)},
      {"--threads", static_cast<double>(o.threads)},
      {"--checkpoint-every", static_cast<double>(o.checkpoint_every)},
      {"--ddim-steps", static_cast<double>(o.ddim_steps)},
      {"--eta", o.eta},
      {"--lr", o.learning_rate}};
  for (const auto& [name, value] : positive)
    if (!(value > 0) || !std::isfinite(value))
      return fail("learner: " + std::string(name) + " must be a positive number, got " +
                  shortest_number(value));
  if (auto ok = diffusion::check_sampler_config(
          {.steps = o.ddim_steps, .eta = o.eta, .guidance = o.guidance});
      !ok)
    return fail("learner: " + ok.error().message);
  if (auto ok = check_skip_final_steps(o.skip_final_steps, o.ddim_steps); !ok)
    return fail("learner: " + ok.error().message);
  for (const auto& [name, value] : {std::pair{"--alpha", o.alpha}, std::pair{"--beta", o.beta},
                                    std::pair{"--contact-weight", o.contact_weight},
                                    std::pair{"--magnitude-weight", o.magnitude_weight},
                                    std::pair{"--fgd-weight", o.fgd_weight}})
    if (!std::isfinite(value))
      return fail("learner: " + std::string(name) + " must be finite, got " +
                  std::to_string(value));
  if (auto ok = check_style_weight(o.style_weight, o.style_prior); !ok)
    return fail("learner: " + ok.error().message);
  const auto anti_source =
      source_index("--anti-freezing", anti_freezing_sources(), o.anti_freezing);
  if (!anti_source) return std::unexpected(anti_source.error());
  if (o.anti_freezing == "magnitude" && o.magnitude_weight != 0)
    return fail(
        "learner: --magnitude-weight adds the magnitude beside A_anti; with --anti-freezing "
        "magnitude "
        "A_anti is the magnitude already (use one or the other)");
  const auto imitation_source = source_index("--imitation", imitation_sources(), o.imitation);
  if (!imitation_source) return std::unexpected(imitation_source.error());
  return RewardSources{.anti_freezing = *anti_source, .imitation = *imitation_source};
}

RewardTerms::RewardTerms(const LearnerOptions& o, RlState& rl)
    : imit(AdvantageConfig{.ranks = o.rank_advantages}),
      anti(AdvantageConfig{.ranks = o.rank_advantages}),
      extra{ExtraTerm{"self_contact_force", -1.0, o.contact_weight, "no_self_contact_metric",
                      "fallback_contact", &rl.contact_buffers,
                      StatTracker(AdvantageConfig{.ranks = o.rank_advantages})},
            ExtraTerm{"magnitude", 1.0, o.magnitude_weight, "no_magnitude_metric",
                      "fallback_magnitude", &rl.magnitude_buffers,
                      StatTracker(AdvantageConfig{.ranks = o.rank_advantages})},
            ExtraTerm{"fgd", -1.0, o.fgd_weight, "no_fgd_metric", "fallback_fgd", &rl.fgd_buffers,
                      StatTracker(AdvantageConfig{.ranks = o.rank_advantages})},
            ExtraTerm{"r_style", 1.0, o.style_weight, "no_motion", "fallback_style",
                      &rl.style_buffers, StatTracker(AdvantageConfig{.ranks = o.rank_advantages}),
                      0, true}} {
  imit.set_buffers(rl.imit_buffers);
  anti.set_buffers(rl.anti_buffers);
  for (ExtraTerm& e : extra) e.tracker.set_buffers(*e.buffers);
}

void RewardTerms::save_to(RlState& rl) const {
  rl.imit_buffers = imit.buffers();
  rl.anti_buffers = anti.buffers();
  for (const ExtraTerm& e : extra) *e.buffers = e.tracker.buffers();
}

Collection::Collection(const LearnerOptions& o, const RlState& rl, const Music& music,
                       const RewardTerms& terms, const std::vector<msg::Task>& tasks, DropLog& log)
    : o_(o),
      rl_(rl),
      music_(music),
      terms_(terms),
      tasks_(tasks),
      log_(log),
      samples_(tasks.size()),
      have_(tasks.size(), false),
      metrics_(tasks.size()),
      motions_(tasks.size()),
      accepted_samples_(tasks.size()) {}

void Collection::drop(const std::string& actor_id, const std::string& kind,
                      const std::string& detail) {
  ++dropped_[kind];
  ++log_.total[kind];
  ++log_.by_actor[actor_id];
  if (log_.logged.insert(kind).second)
    std::fprintf(stderr, "dancerl learner: dropped a trajectory (%s): %s (logged once per kind)\n",
                 kind.c_str(), detail.c_str());
}

bool Collection::offer(const msg::Trajectory& t) {
  if (t.run_id() != o_.run) {
    drop(t.actor_id(), "wrong_run", "run '" + t.run_id() + "' from " + t.actor_id());
    return false;
  }
  if (t.learner_id() != rl_.learner_id) {
    drop(t.actor_id(), "wrong_learner",
         "weights of another learner under run '" + o_.run + "', from " + t.actor_id());
    return false;
  }
  if (t.version() != rl_.version) {
    drop(t.actor_id(), "stale",
         "version " + std::to_string(t.version()) + " while collecting " +
             std::to_string(rl_.version) + ", from " + t.actor_id());
    return false;
  }
  if (t.task_id() >= tasks_.size()) {
    drop(t.actor_id(), "unknown_task",
         "task " + std::to_string(t.task_id()) + " from " + t.actor_id());
    return false;
  }
  const msg::Task& task = tasks_[t.task_id()];
  if (t.track_id() != task.track_id() || t.start_frame() != task.start_frame() ||
      t.seed() != task.seed()) {
    drop(t.actor_id(), "unknown_music",
         "task " + std::to_string(t.task_id()) + " is " + task.track_id() +
             ", the trajectory says " + t.track_id());
    return false;
  }
  auto data = wire::read_trajectory(t, o_.run, rl_.model.config, o_.ddim_steps);
  if (!data) {
    drop(t.actor_id(), data.error().kind, data.error().detail);
    return false;
  }
  if (have_[t.task_id()]) {
    drop(t.actor_id(), "duplicate",
         "task " + std::to_string(t.task_id()) + " again, from " + t.actor_id());
    return false;
  }
  const std::optional<double> r_anti =
      anti_freezing_reward(o_.anti_freezing, data->r_anti, data->metrics);
  if (!r_anti) {
    drop(t.actor_id(), "no_anti_freezing_metric", "no " + o_.anti_freezing + " among its metrics");
    return false;
  }
  const std::optional<double> r_imit = imitation_reward(o_.imitation, data->r_imit, data->metrics);
  if (!r_imit) {
    drop(t.actor_id(), "no_imitation_metric", "no " + o_.imitation + " metric among its metrics");
    return false;
  }
  const auto lacking =
      std::find_if(terms_.extra.begin(), terms_.extra.end(), [&](const ExtraTerm& e) {
        return e.weight != 0 && !e.learner_made && !find_metric(data->metrics, e.metric);
      });
  if (lacking != terms_.extra.end()) {
    drop(t.actor_id(), lacking->drop_kind,
         std::string("no ") + lacking->metric + " among its metrics");
    return false;
  }
  if (o_.style_weight != 0 && data->motion.rows() != rl_.model.config.frames) {
    drop(t.actor_id(), "no_motion", "no scored motion for the dance prior (an older actor?)");
    return false;
  }
  Sample& s = samples_[t.task_id()];
  s.track_id = data->track_id;
  s.latents = std::move(data->latents);
  s.log_probs = data->log_probs;
  s.mean_shifts = std::move(data->mean_shifts);
  // The actor's score gradient when this learner asks for it over these steps (its size, the
  // model's parameter count, is checked above; weights of an earlier publication of this
  // version may have said other steps); a sample without one is replayed.
  s.score_gradient.clear();
  if (data->score_steps > 0 &&
      data->score_steps == actor_score_steps(o_, static_cast<int64_t>(data->score_gradient.size())))
    s.score_gradient = std::move(data->score_gradient);
  s.music = diffusion::music_input(
      rl_.model, Matrix<float>(music_.features.at(data->track_id)
                                   .middleRows(data->start_frame, rl_.model.config.frames)));
  s.r_imit = *r_imit;
  s.r_anti = *r_anti;
  accepted_samples_[t.task_id()] = wire::make_accepted_sample(*data, wire::unix_now());
  metrics_[t.task_id()] = std::move(data->metrics);
  if (o_.style_weight != 0) motions_[t.task_id()] = std::move(data->motion);
  have_[t.task_id()] = true;
  ++accepted_;
  return true;
}

Advantages advantages(const LearnerOptions& o, const RlState& rl,
                      const std::vector<Sample>& samples,
                      const std::vector<NamedValues>& sample_metrics, RewardTerms& terms) {
  Advantages a;
  std::vector<std::string> track_ids;
  for (const Sample& s : samples) {
    track_ids.push_back(s.track_id);
    a.r_imit.push_back(s.r_imit);
    a.r_anti.push_back(s.r_anti);
  }
  const std::vector<double> a_imit = terms.imit.update(track_ids, a.r_imit, &a.fallback_imit);
  const std::vector<double> a_anti = terms.anti.update(track_ids, a.r_anti, &a.fallback_anti);
  a.values.resize(samples.size());
  for (size_t i = 0; i < samples.size(); ++i)
    a.values[i] = o.alpha * a_imit[i] + o.beta * a_anti[i];
  for (ExtraTerm& e : terms.extra) {
    if (e.weight == 0) continue;
    std::vector<double> rewards;  // every accepted sample has the metric
    for (const NamedValues& values : sample_metrics)
      rewards.push_back(e.sign * *find_metric(values, e.metric));
    e.fallbacks = 0;
    const std::vector<double> extra = e.tracker.update(track_ids, rewards, &e.fallbacks);
    for (size_t i = 0; i < samples.size(); ++i) a.values[i] += e.weight * extra[i];
  }
  if (o.shuffle_advantages)
    a.values =
        shuffled_within_tracks(track_ids, a.values, nn::mix64(rl.seed ^ (0x9e37ULL + rl.version)));
  return a;
}

IterationSummary summarize(uint32_t version, const UpdateReport& step, const Advantages& a,
                           const Collection& collection, const IterationSummary& timing) {
  IterationSummary summary;
  summary.version = version;
  summary.samples = static_cast<int>(collection.samples().size());
  summary.mean_r_imit = mean_std(a.r_imit).mean;
  summary.mean_r_anti = mean_std(a.r_anti).mean;
  summary.objective = step.objective;
  summary.grad_norm = step.grad_norm;
  summary.skipped = step.skipped;
  summary.wait_s = timing.wait_s;
  summary.gradient_s = timing.gradient_s;
  summary.publish_s = timing.publish_s;
  for (const auto& [kind, n] : collection.dropped()) summary.dropped += n;
  return summary;
}

msg::Iteration iteration_record(const LearnerOptions& o, const RlState& rl,
                                const IterationSummary& summary, const UpdateReport& step,
                                const Advantages& a, const RewardTerms& terms,
                                Collection& collection, const NamedValues& params) {
  msg::Iteration it;
  it.run_id(o.run);
  it.version(rl.version);
  it.samples(static_cast<uint32_t>(summary.samples));
  it.skipped(step.skipped);
  std::vector<msg::NamedValue> metrics = {named("mean_r_imit", summary.mean_r_imit),
                                          named("mean_r_anti", summary.mean_r_anti),
                                          named("objective", step.objective),
                                          named("grad_norm", step.grad_norm),
                                          named("lr", o.learning_rate),
                                          named("wait_s", summary.wait_s),
                                          named("gradient_s", summary.gradient_s),
                                          named("publish_s", summary.publish_s),
                                          named("max_log_prob_diff", step.max_log_prob_diff),
                                          named("replayed_chains", step.checks.replayed),
                                          named("verified_chains", step.checks.verified),
                                          named("score_gradient_diff", step.checks.score_gradient_diff),
                                          named("fallback_imit", a.fallback_imit),
                                          named("fallback_anti", a.fallback_anti)};
  for (const ExtraTerm& e : terms.extra)
    if (e.weight != 0) metrics.push_back(named(e.fallback, e.fallbacks));
  std::map<std::string, std::pair<double, int>> metric_sums;
  for (const NamedValues& values : collection.sample_metrics())
    for (const auto& [name, value] : values) {
      metric_sums[name].first += value;
      ++metric_sums[name].second;
    }
  for (const auto& [name, sum] : metric_sums)
    metrics.push_back(named("mean_" + name, sum.first / sum.second));
  it.metrics(std::move(metrics));
  std::vector<msg::Count> counts;
  for (const auto& [kind, n] : collection.dropped()) {
    msg::Count c;
    c.name(kind);
    c.value(static_cast<uint64_t>(n));
    counts.push_back(c);
  }
  it.dropped(std::move(counts));
  std::vector<msg::NamedValue> settings;
  for (const auto& [name, value] : params) settings.push_back(named(name, value));
  it.params(std::move(settings));
  it.time_unix_s(wire::unix_now());
  it.learner_id(rl.learner_id);
  it.accepted(std::move(collection.accepted_samples()));
  return it;
}

int actor_score_steps(const LearnerOptions& o, int64_t parameters) {
  if (o.replay_gradients || parameters > kMaxScoreGradientParameters) return 0;
  return o.ddim_steps - o.skip_final_steps;
}

NamedValues run_params(const LearnerOptions& o, const RlState& rl, const RewardSources& sources) {
  return {{"samples_per_iter", o.samples_per_iter},
          {"samples_per_track", o.samples_per_track},
          {"lr", o.learning_rate},
          {"alpha", o.alpha},
          {"beta", o.beta},
          {"contact_weight", o.contact_weight},
          {"magnitude_weight", o.magnitude_weight},
          {"fgd_weight", o.fgd_weight},
          {"style_weight", o.style_weight},
          {"anti_freezing_source",
           static_cast<double>(sources.anti_freezing)},  // 0 r_anti, 1 velocity, 2 magnitude
          {"imitation_source",
           static_cast<double>(sources.imitation)},  // 0 r_imit, 1 penetration, 2 self_contact
          {"shuffle_advantages", o.shuffle_advantages ? 1.0 : 0.0},
          {"rank_advantages", o.rank_advantages ? 1.0 : 0.0},
          {"skip_final_steps", o.skip_final_steps},
          {"replay_gradients", o.replay_gradients ? 1.0 : 0.0},
          {"verify_gradients_every", o.verify_gradients_every},
          {"max_grad_norm", o.max_grad_norm},
          {"ddim_steps", o.ddim_steps},
          {"eta", o.eta},
          {"guidance", o.guidance},
          {"seed", static_cast<double>(rl.seed)},
          {"width", static_cast<double>(rl.model.config.width)},
          {"layers", static_cast<double>(rl.model.config.layers)}};
}

}  // namespace dancerl::learner
