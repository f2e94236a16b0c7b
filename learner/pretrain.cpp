#include "learner/pretrain.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "core/motion/skeleton.hpp"
#include "core/nn/random.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/diffusion/training.hpp"
#include "learner/rl_state.hpp"
#include "storage/corpus/dataset.hpp"

namespace dancerl::learner {

namespace {

using diffusion::LossTerms;
using nn::Matrix;
constexpr uint64_t kBatchStream = 0xba7c4ULL;

// Every clip and track normalized once, in float, so a batch is row copies.
struct Prepared {
  std::vector<motion::RowMatrixXf> clips;   // normalized EDGE frames
  std::vector<motion::RowMatrixXf> tracks;  // normalized music features
  std::vector<corpus::DatasetWindow> windows;
  std::vector<int> clip_track;
};

Prepared prepare(const corpus::Dataset& data, const motion::MinMaxNormalizer& motion_norm,
                 const motion::MinMaxNormalizer& music_norm) {
  Prepared p;
  for (const corpus::TrackData& t : data.tracks)
    p.tracks.push_back(music_norm.normalize(motion::RowMatrixXf(t.features)));
  for (const corpus::ClipData& c : data.clips) {
    p.clips.push_back(motion_norm.normalize(c.frames).cast<float>());
    p.clip_track.push_back(c.track);
  }
  p.windows = data.windows;
  return p;
}

// Rows of the windows `picks` into x0 (B*F x 151) and music (B*F x 35).
void assemble(const Prepared& p, const std::vector<size_t>& picks, Eigen::Index frames,
              Matrix<float>& x0, Matrix<float>& music) {
  const auto b = static_cast<Eigen::Index>(picks.size());
  x0.resize(b * frames, motion::kEdgeFrameSize);
  music.resize(b * frames, music::kFeatureDim);
  for (Eigen::Index s = 0; s < b; ++s) {
    const corpus::DatasetWindow& w = p.windows[picks[static_cast<size_t>(s)]];
    x0.middleRows(s * frames, frames) =
        p.clips[static_cast<size_t>(w.clip)].middleRows(w.start_frame, frames);
    music.middleRows(s * frames, frames) =
        p.tracks[static_cast<size_t>(p.clip_track[static_cast<size_t>(w.clip)])].middleRows(
            w.start_frame, frames);
  }
}

void add(LossTerms& sum, const LossTerms& x) {
  sum.recon += x.recon;
  sum.velocity += x.velocity;
  sum.fk += x.fk;
  sum.foot += x.foot;
  sum.total += x.total;
}

LossTerms scaled(LossTerms x, double f) {
  x.recon *= f;
  x.velocity *= f;
  x.fk *= f;
  x.foot *= f;
  x.total *= f;
  return x;
}

// The options, checked before anything is read (and before minutes or hours of training):
// the numbers, the preset's config, --resume and --init against what --out holds.
Result<diffusion::DenoiserConfig> check_pretrain_options(const PretrainOptions& o) {
  if (o.steps <= 0 || o.batch <= 0 || o.threads <= 0 || o.checkpoint_every <= 0 ||
      o.learning_rate <= 0 || o.warmup_steps < 0 || o.validation_windows < 0 ||
      o.final_lr_fraction < 0 || o.final_lr_fraction > 1)
    return fail("pretrain: --steps, --batch, --threads, --checkpoint-every and --lr must be "
                "positive, --warmup and --validation-windows non-negative, "
                "--final-lr-fraction in [0, 1]");
  auto config = diffusion::DenoiserConfig::preset(o.preset);
  if (!config) return std::unexpected(config.error());
  const bool exists = std::filesystem::exists(o.out);
  if (o.resume && !exists)
    return fail_file(o.out, "no checkpoint to resume (drop --resume to start a new run)");
  if (o.resume && !o.init.empty())
    return fail("pretrain: --init starts a new run and --resume continues one: pass one of them");
  if (!o.resume && exists)
    return fail_file(o.out, "exists already: pass --resume to continue it, or choose another --out");
  // Fail now rather than at the first checkpoint, minutes or hours of training later.
  if (const auto folder = std::filesystem::path(o.out).parent_path();
      !folder.empty() && !std::filesystem::is_directory(folder))
    return fail_file(o.out, "its folder " + folder.string() + " does not exist");

  return *config;
}

// The checkpoint the run starts from: --out's (--resume), the --init model's weights, or a
// new one with the normalizers fitted to the training split.
Result<diffusion::Checkpoint> starting_checkpoint(const PretrainOptions& o,
                                                  const diffusion::DenoiserConfig& config,
                                                  const corpus::Dataset& train) {
  diffusion::Checkpoint ck;
  if (o.resume) {
    auto loaded = diffusion::load_checkpoint(o.out);
    if (!loaded) return std::unexpected(loaded.error());
    if (auto same = diffusion::check_config(*loaded, config, o.out); !same)
      return std::unexpected(same.error());
    if (loaded->state.adam.m.empty())
      return fail_file(o.out, "has no optimizer state (a weights-only model) and cannot be resumed");
    if (loaded->music_normalizer.channels() != music::kFeatureDim)
      return fail_file(o.out, "has no music normalizer (not written by dancerl pretrain)");
    if (loaded->state.step > o.steps)
      return fail_file(o.out, "is at step " + std::to_string(loaded->state.step) +
                                  ", past --steps " + std::to_string(o.steps) +
                                  " (--steps counts the whole run: raise it to continue)");
    ck = std::move(*loaded);
  } else if (!o.init.empty()) {
    auto from = load_model(o.init);
    if (!from) return std::unexpected(from.error());
    if (auto same = diffusion::check_config(*from, config, o.init); !same)
      return std::unexpected(same.error());
    if (from->music_normalizer.channels() != music::kFeatureDim)
      return fail_file(o.init, "has no music normalizer (not written by dancerl pretrain)");
    ck = weights_only(*from);  // its step is reset with the fresh state below
    ck.seed = o.seed;
  } else {
    ck.config = config;
    ck.seed = o.seed;
    auto motion_norm = corpus::fit_motion_normalizer(train);
    if (!motion_norm) return std::unexpected(motion_norm.error());
    auto music_norm = corpus::fit_music_normalizer(train);
    if (!music_norm) return std::unexpected(music_norm.error());
    ck.normalizer = std::move(*motion_norm);
    ck.music_normalizer = std::move(*music_norm);
  }
  return ck;
}

}  // namespace

double pretrain_learning_rate(const PretrainOptions& o, int64_t step) {
  if (o.warmup_steps > 0 && step < o.warmup_steps)
    return o.learning_rate * static_cast<double>(step + 1) / static_cast<double>(o.warmup_steps);
  const double span = static_cast<double>(std::max<int64_t>(1, o.steps - o.warmup_steps));
  const double progress = std::clamp(static_cast<double>(step - o.warmup_steps) / span, 0.0, 1.0);
  const double cosine = 0.5 * (1.0 + std::cos(std::numbers::pi * progress));
  return o.learning_rate * (o.final_lr_fraction + (1.0 - o.final_lr_fraction) * cosine);
}

Result<PretrainReport> pretrain(const PretrainOptions& o, const std::atomic<bool>* stop,
                                const PretrainProgress& progress) {
  const auto start_time = std::chrono::steady_clock::now();
  auto config = check_pretrain_options(o);
  if (!config) return std::unexpected(config.error());
  auto corpus = corpus::load_corpus(o.corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  auto train = corpus::load_dataset(*corpus, corpus::Split::kTrain);
  if (!train) return std::unexpected(train.error());

  auto started = starting_checkpoint(o, *config, *train);
  if (!started) return std::unexpected(started.error());
  diffusion::Checkpoint& ck = *started;
  const Prepared data = prepare(*train, ck.normalizer, ck.music_normalizer);

  // Held-out windows, evenly spread over the test split (none when it has no window).
  Matrix<float> val_x0, val_music;
  if (o.validation_windows > 0) {
    if (auto test = corpus::load_dataset(*corpus, corpus::Split::kTest); test.has_value()) {
      const Prepared held = prepare(*test, ck.normalizer, ck.music_normalizer);
      std::vector<size_t> picks;
      const size_t n = std::min<size_t>(static_cast<size_t>(o.validation_windows), held.windows.size());
      for (size_t i = 0; i < n; ++i) picks.push_back(i * held.windows.size() / n);
      assemble(held, picks, ck.config.frames, val_x0, val_music);
    }
  }

  const diffusion::Denoiser<float> model(ck.config);
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  nn::ThreadPool pool(o.threads);
  diffusion::TrainingConfig tc;
  tc.seed = ck.seed;
  diffusion::Trainer trainer(model, ck.normalizer, skeleton, tc, pool);
  if (!o.resume && o.init.empty()) {
    ck.state = trainer.initial_state(ck.seed);
  } else if (!o.resume) {  // --init: its weights, a fresh optimizer and EMA
    diffusion::TrainingState fresh = trainer.initial_state(ck.seed);
    fresh.params = std::move(ck.state.params);
    if (!fresh.ema.empty()) fresh.ema = fresh.params;
    ck.state = std::move(fresh);
  }

  PretrainReport report;
  LossTerms interval_sum;
  int64_t interval_steps = 0;
  auto save = [&]() -> Status {
    if (interval_steps > 0) report.train = scaled(interval_sum, 1.0 / static_cast<double>(interval_steps));
    if (val_x0.rows() > 0)
      report.validation = trainer.evaluate(ck.inference_params(), val_x0, val_music, 0);
    report.step = ck.state.step;
    if (auto saved = diffusion::save_checkpoint(o.out, ck); !saved) return saved;
    if (!o.log_csv.empty()) {
      const bool fresh = !std::filesystem::exists(o.log_csv);
      std::FILE* f = std::fopen(o.log_csv.c_str(), "a");
      if (f == nullptr) return fail_file(o.log_csv, "cannot append to the log");
      if (fresh)
        std::fprintf(f, "step,loss,recon,velocity,fk,foot,val_loss,val_recon,val_velocity,val_fk,val_foot,lr,seconds\n");
      const LossTerms& t = report.train;
      const LossTerms& v = report.validation;
      std::fprintf(f, "%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.1f\n",
                   static_cast<long long>(ck.state.step), t.total, t.recon, t.velocity, t.fk,
                   t.foot, v.total, v.recon, v.velocity, v.fk, v.foot,
                   pretrain_learning_rate(o, ck.state.step),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count());
      std::fclose(f);
    }
    interval_sum = {};
    interval_steps = 0;
    return {};
  };

  std::vector<size_t> picks(static_cast<size_t>(o.batch));
  Matrix<float> x0, music;
  int64_t skipped = 0, ran = 0;
  // Steps ran since the last save (none when none ran: a resumed run already at --steps, or
  // stopped before its first step, leaves the checkpoint as it was).
  auto unsaved = [&] { return ran > 0 && report.step != ck.state.step; };
  while (ck.state.step < o.steps) {
    if (stop != nullptr && stop->load()) {
      report.interrupted = true;
      // The held-out loss of the save below can take a while on a busy machine: say so.
      if (unsaved())
        std::fprintf(stderr, "\npretrain: stopping at step %lld: %s, then saving %s\n",
                     static_cast<long long>(ck.state.step),
                     o.validation_windows > 0 ? "measuring the held-out loss" : "no held-out loss", o.out.c_str());
      break;
    }
    const int64_t step = ck.state.step;
    for (size_t i = 0; i < picks.size(); ++i)
      picks[i] = static_cast<size_t>(
          nn::random_bits(ck.seed, kBatchStream, static_cast<uint64_t>(step) * picks.size() + i) %
          data.windows.size());
    assemble(data, picks, ck.config.frames, x0, music);
    const double lr = pretrain_learning_rate(o, step);
    trainer.config().adam.learning_rate = lr;
    const diffusion::StepReport r = trainer.step(ck.state, x0, music);
    ++ran;
    if (r.skipped) {
      // The trainer leaves the parameters alone on a non-finite loss or gradient (and counts
      // the step, so the next batch is another); give up when it keeps happening.
      if (++skipped > 20) return fail("pretrain: the loss is not finite at step " + std::to_string(step) +
                                      " (20 steps skipped); lower --lr");
    } else {
      add(interval_sum, r.loss);
      ++interval_steps;
    }
    if (progress) progress(ck.state.step, o.steps, r.loss, lr);
    if (ck.state.step % o.checkpoint_every == 0 || ck.state.step == o.steps)
      if (auto saved = save(); !saved) return std::unexpected(saved.error());
  }
  if (unsaved())
    if (auto saved = save(); !saved) return std::unexpected(saved.error());
  report.step = ck.state.step;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return report;
}

}  // namespace dancerl::learner
