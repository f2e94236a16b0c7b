#include "evaluator/evaluation.hpp"

#include <map>
#include <optional>

#include "core/diffusion/sampler.hpp"
#include "core/metrics/distribution.hpp"
#include "core/metrics/geometric_features.hpp"
#include "core/metrics/kinetic_features.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/beats.hpp"
#include "core/nn/random.hpp"
#include "core/physics/score.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::evaluator {

namespace {

constexpr long kWindow = 150;
using nn::Index;
using nn::Matrix;

struct Features {
  std::vector<Eigen::VectorXd> kinetic, geometric;
};

Status add_features(const motion::Motion& m, const motion::Skeleton& skeleton, Features& f) {
  const motion::RowMatrixXd positions = motion::joint_positions(m, skeleton);
  auto k = metrics::kinetic_features(positions);
  if (!k) return std::unexpected(k.error());
  auto g = metrics::geometric_features(positions, metrics::geometric_options_for(skeleton));
  if (!g) return std::unexpected(g.error());
  f.kinetic.push_back(*k);
  f.geometric.push_back(*g);
  return {};
}

motion::RowMatrixXd stack(const std::vector<Eigen::VectorXd>& rows) {
  motion::RowMatrixXd m(static_cast<Index>(rows.size()), rows.empty() ? 0 : rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i) m.row(static_cast<Index>(i)) = rows[i].transpose();
  return m;
}

// The columns where the ground truth varies: a feature that is constant over the truth
// (a pose relation that never holds in the test clips) would be divided by ~0 when
// z-scored and swamp every distance.
std::pair<motion::RowMatrixXd, motion::RowMatrixXd> varying_columns(
    const motion::RowMatrixXd& generated, const motion::RowMatrixXd& truth) {
  std::vector<Index> keep;
  for (Index c = 0; c < truth.cols(); ++c) {
    const double mean = truth.col(c).mean();
    const double var = (truth.col(c).array() - mean).square().mean();
    if (var > 1e-12) keep.push_back(c);
  }
  motion::RowMatrixXd g(generated.rows(), static_cast<Index>(keep.size()));
  motion::RowMatrixXd t(truth.rows(), static_cast<Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) {
    g.col(static_cast<Index>(i)) = generated.col(keep[i]);
    t.col(static_cast<Index>(i)) = truth.col(keep[i]);
  }
  return {g, t};
}

}  // namespace

Result<GroundTruth> load_ground_truth(const std::string& corpus_dir) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  Features f;
  for (const corpus::Window& w :
       corpus::windows(*corpus, corpus::Split::kTest, {.stride_frames = 150})) {
    const corpus::ClipInfo& clip = corpus->clips[static_cast<size_t>(w.clip)];
    auto m = motion::read_motion(corpus->clip_path(clip));
    if (!m) return std::unexpected(m.error());
    if (auto ok = add_features(motion::slice(*m, w.start_frame, kWindow), skeleton, f); !ok)
      return std::unexpected(ok.error());
  }
  if (f.kinetic.size() < 2)
    return fail_file(corpus_dir, "fewer than 2 test windows for the ground truth");
  return GroundTruth{stack(f.kinetic), stack(f.geometric)};
}

Result<std::vector<std::pair<std::string, double>>> distribution_against(
    const std::vector<const motion::Motion*>& motions, const GroundTruth& truth) {
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  Features generated;
  for (const motion::Motion* m : motions)
    for (int start = 0; start + static_cast<int>(kWindow) <= m->frames();
         start += static_cast<int>(kWindow))
      if (auto ok = add_features(motion::slice(*m, start, static_cast<int>(kWindow)), skeleton,
                                 generated);
          !ok)
        return std::unexpected(ok.error());
  if (generated.kinetic.size() < 2) return fail("Div/FID: fewer than 2 windows of 5 s");
  const auto [gen_k, truth_k] = varying_columns(stack(generated.kinetic), truth.kinetic);
  const auto [gen_g, truth_g] = varying_columns(stack(generated.geometric), truth.geometric);
  auto k = metrics::distribution_metrics(gen_k, truth_k);
  if (!k) return std::unexpected(k.error());
  auto g = metrics::distribution_metrics(gen_g, truth_g);
  if (!g) return std::unexpected(g.error());
  return std::vector<std::pair<std::string, double>>{
      {"div_k", k->diversity}, {"div_g", g->diversity}, {"fid_k", k->fid}, {"fid_g", g->fid}};
}

Result<Evaluation> evaluate(const std::vector<EvaluationTrack>& tracks,
                            const diffusion::Checkpoint& model,
                            const diffusion::SamplerConfig& sampler_config,
                            const EvaluationOptions& o, const GroundTruth* ground_truth,
                            nn::ThreadPool& pool) {
  const Index frames = model.config.frames;
  // The windows: evenly spread over each test track, seeds from (seed, track, window).
  struct Item {
    const EvaluationTrack* track;
    long start;
    uint64_t seed;
  };
  std::vector<Item> items;
  for (const EvaluationTrack& t : tracks) {
    if (t.split != "test" || t.features.rows() < frames) continue;
    const long span = t.features.rows() - static_cast<long>(frames);
    for (int w = 0; w < o.windows_per_track; ++w) {
      const long start = o.windows_per_track == 1 ? 0 : span * w / (o.windows_per_track - 1);
      items.push_back(
          {&t, start - start % 15,
           nn::random_bits(o.seed, std::hash<std::string>{}(t.id), static_cast<uint64_t>(w))});
    }
  }
  if (items.empty()) return fail("evaluation: the catalog has no test track of one window");

  const diffusion::Denoiser<float> denoiser(model.config);
  diffusion::Sampler<float> sampler(denoiser, pool, sampler_config);
  physics::Scorer scorer;
  if (o.imitator) scorer.set_imitator(o.imitator);
  const motion::Skeleton skeleton = motion::make_skeleton(scorer.config().height_m);
  std::optional<diffusion::FootGuidance> guidance;
  diffusion::SampleOptions<float> sample_options{.record_latents = false};
  if (o.foot_guidance.weight > 0) {
    guidance.emplace(skeleton, model.normalizer, o.foot_guidance);
    sample_options.guide = [&guidance](int, const Matrix<float>& x0, Matrix<float>& dx0) {
      guidance->prediction_step(x0, dx0);
    };
  }
  std::map<std::string, std::pair<double, int>> sums;
  auto add = [&](const std::string& name, double v) {
    sums[name].first += v;
    ++sums[name].second;
  };
  std::vector<motion::Motion> generated;
  for (const Item& item : items) {
    const Matrix<float> features = item.track->features.middleRows(item.start, frames);
    const diffusion::Chain<float> chain =
        sampler.sample(model.inference_params(), diffusion::music_input(model, features), item.seed,
                       sample_options);
    motion::DecodedFrames decoded =
        motion::decode(model.normalizer.denormalize(chain.x0_hat.cast<double>().eval()),
                       30.0);  // as the actors score
    if (o.hold_contacts)
      diffusion::hold_contacts(decoded.motion, decoded.contacts, skeleton,
                               o.foot_guidance.contact_threshold);
    auto score = scorer.score(decoded.motion,
                              music::beats_in_window(item.track->beat_times_s, item.start, frames));
    if (!score) return std::unexpected(score.error());
    add("mean_r_imit", score->r_imit);
    add("mean_r_anti", score->r_anti);
    add("mean_r_policy", score->r_policy);
    add("fall_rate", score->failed ? 1.0 : 0.0);
    for (const auto& [name, value] : score->metrics) add(name, value);
    generated.push_back(decoded.motion);
  }
  Evaluation evaluation;
  evaluation.samples = static_cast<int64_t>(items.size());
  for (const auto& [name, sum] : sums)
    evaluation.metrics.emplace_back(name, sum.first / sum.second);
  if (ground_truth != nullptr) {
    std::vector<const motion::Motion*> set;
    for (const motion::Motion& m : generated) set.push_back(&m);
    if (auto d = distribution_against(set, *ground_truth); d)
      for (const auto& metric : *d) evaluation.metrics.push_back(metric);
  }
  return evaluation;
}

}  // namespace dancerl::evaluator
