// The paper's table on the embedded corpus. For every held-out (test) track and
// fixed seeds, a long dance (default 20 s, overlapping 5 s windows) from each model, scored
// in MuJoCo by the same Scorer the actors use, against the corpus's own clean test clips:
//   Ground truth      the clean test clips (their first --seconds)
//   Base              the base model's dances
//   Base w/ Proj      the base model's dances replaced by the humanoid's imitation of them
//                     (the paper's "EDGE w/ Proj"); its r_imit is that of imitating the
//                     projected motion again; one row per --proj-residual
//   NAME              each --model NAME=FILE (a learner state or any checkpoint)
// Columns: penetration rate (faces inside a non-adjacent part per frame), PFC, FGD (the
// foot-ground deviation: the lowest joint's mean distance to the floor, cm), BAS (the
// track's beats), Div_k / Div_g (5 s windows, against the test clips' 5 s windows),
// magnitude of motion, mean r_imit, falls; the means carry their standard error, the
// penetration rate also its median (a few dances penetrate a lot, most not at all), and the
// change against the base its paired t (the same track and seed in both rows). A second
// table splits PFC into its parts (the root's normalised acceleration, what normalises it,
// the feet's horizontal steps), to see which one a change of PFC comes from. Writes a
// markdown table (--out) and, with --motions DIR, every dance as DIR/<row>-<track>-<seed>.motion.
//
//   paper_tables --corpus DIR --base CKPT [--model NAME=FILE ...] [--seconds 20] [--seeds 4]
//                [--threads 2] [--steps 50] [--guidance 2] [--out FILE.md] [--motions DIR]
//                [--proj-friction F] [--proj-residual B ...]
//
// --proj-friction and --proj-residual change the humanoid that projects (the floor's
// friction; the bound of the pelvis's residual force and torque, in body weights and body
// weights x height), not the one that scores: to see how much "w/ Proj"'s PFC owes to feet
// held by friction and a body that cannot be pushed about while they slide. Given several
// times, --proj-residual gives a projection row for each bound (each with --proj-friction).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/diffusion/long_dance.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/metrics/foot_contact.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/features.hpp"
#include "core/nn/random.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/score.hpp"
#include "core/policy/policy_imitator.hpp"
#include "evaluator/evaluation.hpp"
#include "learner/rl_state.hpp"
#include "storage/corpus/manifest.hpp"

namespace {

using namespace dancerl;

struct Options {
  std::string corpus, base, out, motions;
  std::vector<std::string> models;        // NAME=FILE
  std::vector<std::string> plain_models;  // NAME=FILE, sampled without guidance and hold
  double seconds = 20;
  int seeds = 4;
  int threads = 2;
  int steps = 50;
  double guidance = 2;
  double proj_friction = physics::HumanoidConfig{}.floor_friction;
  std::vector<double> proj_residuals = {physics::ImitatorConfig{}.residual_force_max_bw};
  std::string imitator;  // a policy file scores (and projects) instead of the PD tracker
  // The --model rows sample as their actors did (core/diffusion/foot_guidance.hpp); the base
  // row stays the plain base model.
  double fgd_guidance = 0;
  bool hold_contacts = false;
};

// Per-dance values of one row, in the column order below.
const std::vector<std::string> kColumns = {"penetration_rate", "pfc",   "fgd", "bas",
                                           "magnitude",        "r_imit"};
// PFC's parts per dance (core/metrics/foot_contact.hpp): the mean normalised root
// acceleration a_n, what it is normalised by (max |a|, m/s^2), the mean product of the two
// feet's horizontal steps m_L m_R (x 10^4, PFC's scale) and the mean horizontal step of the
// slower foot min(m_L, m_R) (cm per frame).
const std::vector<std::string> kPfcParts = {"pfc.mean_a_n", "pfc.max_a", "pfc.mean_mL_mR",
                                            "pfc.slower_foot_cm"};

struct Row {
  std::string name;
  std::map<std::string, std::vector<double>> values;
  std::vector<motion::Motion> dances;
  int falls = 0;
  std::vector<std::pair<std::string, double>> distribution;
};

struct TestTrack {
  const corpus::TrackInfo* info;
  music::FeatureMatrix features;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

double standard_error(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
}

// Beats of the track inside [0, seconds).
std::vector<double> beats_within(const corpus::TrackInfo& track, double seconds) {
  std::vector<double> out;
  for (double b : track.beat_times_s)
    if (b < seconds) out.push_back(b);
  return out;
}

dancerl::Status add_scored(Row& row, physics::Scorer& scorer, const motion::Motion& m,
                           const std::vector<double>& beats, motion::Motion* imitated) {
  auto score = scorer.score(m, beats);
  if (!score) return std::unexpected(score.error());
  for (const std::string& c : kColumns) {
    if (c == "r_imit") {
      row.values[c].push_back(score->r_imit);
    } else if (const double* v = score->metric(c)) {
      row.values[c].push_back(*v);
    }
  }
  if (score->failed) ++row.falls;
  // The Scorer's PFC keeps only its value: its parts from the same positions (the body the
  // Scorer plays the motion on).
  const auto kinematics = motion::forward_kinematics(m, scorer.humanoid().skeleton());
  auto pfc = metrics::physical_foot_contact(kinematics.positions, m.fps);
  if (!pfc) return std::unexpected(pfc.error());
  double a_n = 0, feet = 0, slower = 0;
  const auto terms = static_cast<double>(pfc->root_acceleration.size());
  for (size_t t = 0; t < pfc->root_acceleration.size(); ++t) {
    a_n += pfc->root_acceleration[t] / terms;
    feet += 1e4 * pfc->left_displacement[t] * pfc->right_displacement[t] / terms;
    slower += 100 * std::min(pfc->left_displacement[t], pfc->right_displacement[t]) / terms;
  }
  const double parts[] = {a_n, pfc->max_root_acceleration, feet, slower};  // in kPfcParts' order
  for (size_t i = 0; i < kPfcParts.size(); ++i) row.values[kPfcParts[i]].push_back(parts[i]);
  row.dances.push_back(m);
  if (imitated != nullptr) *imitated = std::move(score->imitated);
  return {};
}

// The per-dance values of a column (empty when the row has none).
const std::vector<double>& column_values(const Row& row, const std::string& column) {
  static const std::vector<double> none;
  const auto it = row.values.find(column);
  return it == row.values.end() ? none : it->second;
}

std::string cell(const Row& row, const std::string& column) {
  const std::vector<double>& v = column_values(row, column);
  if (v.empty()) return "–";
  char text[64];
  std::snprintf(text, sizeof text, "%.4g ± %.2g", mean(v), standard_error(v));
  return text;
}

double row_mean(const Row& row, const std::string& column) {
  return mean(column_values(row, column));
}

std::string distribution_cell(const Row& row, const std::string& name) {
  for (const auto& [n, v] : row.distribution)
    if (n == name) {
      char text[32];
      std::snprintf(text, sizeof text, "%.3g", v);
      return text;
    }
  return "–";
}

std::string percent_change(double now, double before) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.1f%%", 100.0 * (now - before) / std::abs(before));
  return text;
}

std::string median_cell(const Row& row, const std::string& column) {
  std::vector<double> v = column_values(row, column);
  if (v.empty()) return "–";
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
  return text;
}

// The change of a column's mean as a multiple of the standard error of the paired
// per-dance differences (dance k of both rows: the same track and seed): |t| < 2 is noise.
std::string paired_t(const Row& now, const Row& before, const std::string& column) {
  const std::vector<double>& a = column_values(now, column);
  const std::vector<double>& b = column_values(before, column);
  if (a.size() != b.size() || a.size() < 2) return "–";
  std::vector<double> d(a.size());
  for (size_t k = 0; k < d.size(); ++k) d[k] = a[k] - b[k];
  const double se = standard_error(d);
  char text[32];
  std::snprintf(text, sizeof text, "%+.1f", se > 0 ? mean(d) / se : 0.0);
  return text;
}

// One projection per residual bound, each with its own humanoid only when that differs
// from the scoring one (otherwise the base row's imitation is the projection).
struct Projection {
  std::optional<physics::Scorer> scorer;
  Row row;
  int failures = 0;  // dances whose projection fell (the imitation that made it)
};

std::vector<Projection> projections_of(const Options& o, const physics::ScoreConfig& score_config) {
  std::vector<Projection> projections;
  for (const double residual : o.proj_residuals) {
    Projection& p = projections.emplace_back();
    p.row.name = "Base w/ Proj";
    if (o.proj_friction != score_config.humanoid.floor_friction ||
        residual != score_config.imitator.residual_force_max_bw ||
        residual != score_config.imitator.residual_torque_max_bw_h) {
      physics::ScoreConfig proj_config = score_config;
      proj_config.humanoid.floor_friction = o.proj_friction;
      proj_config.imitator.residual_force_max_bw = residual;
      proj_config.imitator.residual_torque_max_bw_h = residual;
      p.scorer.emplace(proj_config);
      char suffix[96];
      std::snprintf(suffix, sizeof suffix, " (%sfriction %g, residual %g)",
                    o.imitator.empty() ? "" : "PD tracker, ", o.proj_friction, residual);
      p.row.name += suffix;
    }
  }
  return projections;
}

// The test split's tracks of at least `frames` frames (shorter ones skipped, said), by id.
Result<std::vector<TestTrack>> test_tracks(const corpus::Corpus& corpus, Eigen::Index frames) {
  std::vector<TestTrack> tracks;
  for (const corpus::TrackInfo& info : corpus.tracks) {
    if (info.split != corpus::Split::kTest) continue;
    auto f = music::load_music_features(corpus.track_path(info));
    if (!f) return std::unexpected(f.error());
    if (f->frames < frames) {
      std::fprintf(stderr,
                   "paper_tables: test track %s is %.1f s, shorter than --seconds; skipped\n",
                   info.id.c_str(), f->frames / static_cast<double>(music::kFps));
      continue;
    }
    tracks.push_back({&info, f->values});
  }
  std::sort(tracks.begin(), tracks.end(),
            [](const TestTrack& a, const TestTrack& b) { return a.info->id < b.info->id; });
  return tracks;
}

// The ground truth's row: the clean test clips' first `frames` frames, scored.
Result<Row> ground_truth_row(const corpus::Corpus& corpus, physics::Scorer& scorer,
                             Eigen::Index frames) {
  Row gt{.name = "Ground truth (test clips)"};
  for (const corpus::ClipInfo& clip : corpus.clips) {
    const corpus::TrackInfo* track = corpus.find_track(clip.track);
    if (track == nullptr || track->split != corpus::Split::kTest || !clip.artifacts.empty())
      continue;
    auto m = motion::read_motion(corpus.clip_path(clip));
    if (!m) return std::unexpected(m.error());
    const int n = std::min(m->frames(), static_cast<int>(frames));
    if (auto ok = add_scored(gt, scorer, motion::slice(*m, 0, n), beats_within(*track, n / 30.0),
                             nullptr);
        !ok)
      return std::unexpected(ok.error());
  }
  std::fprintf(stderr, "paper_tables: ground truth, %zu clean test clips scored\n",
               gt.dances.size());
  return gt;
}

// The table of the rows (rows[1] the base model) in Markdown, with the change of every row
// against the base and PFC's parts, and a footer of the settings.
std::string table_markdown(const std::vector<Row>& rows, const Options& o, size_t n_tracks,
                           double wall_s) {
  std::string md;
  md +=
      "| Method | Penetration rate ↓ | (median) | PFC ↓ | FGD (cm) ↓ | BAS ↑ | Div_k → | Div_g → | "
      "Magnitude | mean r_imit ↑ | falls | dances |\n";
  md += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const Row& row : rows) {
    md += "| " + row.name + " | " + cell(row, "penetration_rate") + " | " +
          median_cell(row, "penetration_rate") + " | " + cell(row, "pfc") + " | " +
          cell(row, "fgd") + " | " + cell(row, "bas") + " | " + distribution_cell(row, "div_k") +
          " | " + distribution_cell(row, "div_g") + " | " + cell(row, "magnitude") + " | " +
          cell(row, "r_imit") + " | " + std::to_string(row.falls) + " | " +
          std::to_string(row.dances.size()) + " |\n";
  }
  // Against the base (rows[1]).
  md +=
      "\nChange against the base model (means; in brackets the change over the standard error of "
      "the "
      "paired per-dance differences, same track and seed: |t| < 2 is within noise):\n\n"
      "| Method | Penetration rate | PFC | FGD | BAS | Magnitude | mean r_imit |\n| --- | --- | "
      "--- | --- | --- | --- | --- |\n";
  const Row& base = rows[1];
  for (size_t i = 2; i < rows.size(); ++i) {
    md += "| " + rows[i].name + " |";
    for (const std::string& c : kColumns)
      md += " " + percent_change(row_mean(rows[i], c), row_mean(base, c)) + " (t " +
            paired_t(rows[i], base, c) + ") |";
    md += "\n";
  }
  md +=
      "\nPFC's parts (core/metrics/foot_contact.hpp; PFC = 10^4 mean_t m_L m_R a_n): the mean "
      "normalised "
      "root acceleration a_n, max |a| that normalises it (m/s^2), 10^4 x the mean product of the "
      "feet's "
      "horizontal steps m_L m_R, and the mean step of the slower foot (cm per frame):\n\n"
      "| Method | PFC | mean a_n | max \\|a\\| | 10^4 mean m_L m_R | slower foot |\n| --- | --- | "
      "--- | --- | --- | --- |\n";
  for (const Row& row : rows) {
    md += "| " + row.name + " | " + cell(row, "pfc");
    for (const std::string& c : kPfcParts) md += " | " + cell(row, c);
    md += " |\n";
  }
  char footer[512];
  std::snprintf(
      footer, sizeof footer,
      "\n%zu test tracks x %d seeds, %.0f s dances, DDIM %d steps, guidance %.2g, eta 1; "
      "scored by %s; --model rows with foot-ground guidance %g%s (--plain-model rows without); "
      "%.0f s of wall time.\n",
      n_tracks, o.seeds, o.seconds, o.steps, o.guidance,
      o.imitator.empty() ? "the PD tracker" : ("the policy " + o.imitator).c_str(), o.fgd_guidance,
      o.hold_contacts ? " and the contact hold" : "", wall_s);
  md += footer;
  return md;
}

// The rows to sample: the base, every --model (sampled as their actors did) and every
// --plain-model (without the guidance and the hold).
struct Model {
  std::string name, file;
  bool guided = true;
};
Result<std::vector<Model>> rows_to_sample(const Options& o) {
  std::vector<Model> models = {{"Base", o.base, false}};
  for (const auto& [specs, guided] :
       {std::pair{&o.models, true}, std::pair{&o.plain_models, false}})
    for (const std::string& spec : *specs) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
        return fail("--model and --plain-model take NAME=FILE, got '" + spec + "'");
      models.push_back({spec.substr(0, eq), spec.substr(eq + 1), guided});
    }
  return models;
}

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  auto corpus = corpus::load_corpus(o.corpus);
  if (!corpus) return std::fprintf(stderr, "paper_tables: %s\n", corpus.error().message.c_str()), 1;
  auto truth = evaluator::load_ground_truth(o.corpus);
  if (!truth) return std::fprintf(stderr, "paper_tables: %s\n", truth.error().message.c_str()), 1;
  const auto frames = static_cast<Eigen::Index>(std::lround(o.seconds * music::kFps));

  auto loaded = test_tracks(*corpus, frames);
  if (!loaded) return std::fprintf(stderr, "paper_tables: %s\n", loaded.error().message.c_str()), 1;
  const std::vector<TestTrack>& tracks = *loaded;
  if (tracks.empty()) return std::fprintf(stderr, "paper_tables: no test track of --seconds\n"), 1;
  if (!o.motions.empty()) std::filesystem::create_directories(o.motions);

  physics::ScoreConfig score_config;
  score_config.features = false;
  physics::Scorer scorer(score_config);
  // --imitator: the learned policy scores every row and projects "Base w/ Proj"; the rows of
  // another --proj-residual or --proj-friction stay the PD tracker's (the policy's bounds
  // are its environment's).
  if (!o.imitator.empty()) {
    auto imitator = policy::PolicyImitator::load(o.imitator, scorer.humanoid().skeleton());
    if (!imitator)
      return std::fprintf(stderr, "paper_tables: %s\n", imitator.error().message.c_str()), 1;
    scorer.set_imitator(std::move(*imitator));
  }
  std::vector<Projection> projections = projections_of(o, score_config);
  // The scoring humanoid's imitation is kept from the base row when a projection uses it.
  const bool keep_imitation = std::any_of(projections.begin(), projections.end(),
                                          [](const Projection& p) { return !p.scorer; });
  nn::ThreadPool pool(o.threads);
  std::vector<Row> rows;

  // Ground truth: the clean test clips.
  auto gt = ground_truth_row(*corpus, scorer, frames);
  if (!gt) return std::fprintf(stderr, "paper_tables: %s\n", gt.error().message.c_str()), 1;
  rows.push_back(std::move(*gt));

  auto parsed = rows_to_sample(o);
  if (!parsed) return std::fprintf(stderr, "paper_tables: %s\n", parsed.error().message.c_str()), 1;
  const std::vector<Model>& models = *parsed;
  auto file_name = [](std::string s) {
    for (char& c : s)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return s;
  };

  for (size_t mi = 0; mi < models.size(); ++mi) {
    auto ck = learner::load_model(models[mi].file);
    if (!ck) return std::fprintf(stderr, "paper_tables: %s\n", ck.error().message.c_str()), 1;
    const diffusion::Denoiser<float> denoiser(ck->config);
    diffusion::Sampler<float> sampler(denoiser, pool,
                                      {.steps = o.steps, .eta = 1.0, .guidance = o.guidance});
    Row row{.name = models[mi].name};
    std::optional<diffusion::FootGuidance> guidance;
    if (models[mi].guided && o.fgd_guidance > 0)
      guidance.emplace(scorer.humanoid().skeleton(), ck->normalizer,
                       diffusion::FootGuidanceConfig{.weight = o.fgd_guidance});
    for (const TestTrack& t : tracks) {
      const std::vector<double> beats = beats_within(*t.info, o.seconds);
      for (int s = 0; s < o.seeds; ++s) {
        // The same seeds for every model: differences are the weights', not the noise's.
        const uint64_t seed = nn::random_bits(20261214, std::hash<std::string>{}(t.info->id),
                                              static_cast<uint64_t>(s));
        const nn::Matrix<float> music = t.features.topRows(frames);
        auto dance = diffusion::generate_long_dance(
            sampler, ck->inference_params(), ck->normalizer, diffusion::music_input(*ck, music),
            seed, diffusion::kWindowFrames / 2, {}, guidance ? &*guidance : nullptr);
        if (!dance)
          return std::fprintf(stderr, "paper_tables: %s\n", dance.error().message.c_str()), 1;
        motion::DecodedFrames decoded = motion::decode(*dance, music::kFps);
        if (models[mi].guided && o.hold_contacts)
          diffusion::hold_contacts(decoded.motion, decoded.contacts, scorer.humanoid().skeleton());
        const motion::Motion m = std::move(decoded.motion);
        motion::Motion imitated;
        const int falls_before = row.falls;
        if (auto ok =
                add_scored(row, scorer, m, beats, mi == 0 && keep_imitation ? &imitated : nullptr);
            !ok)
          return std::fprintf(stderr, "paper_tables: %s\n", ok.error().message.c_str()), 1;
        // Projections of the base model's dances, each scored by the scoring humanoid.
        for (Projection& p : mi == 0 ? std::span(projections) : std::span<Projection>()) {
          const motion::Motion* projected = &imitated;
          std::optional<physics::Score> own;
          if (p.scorer) {
            auto projection = p.scorer->score(m, beats);
            if (!projection)
              return std::fprintf(stderr, "paper_tables: %s\n", projection.error().message.c_str()),
                     1;
            own = std::move(*projection);
            projected = &own->imitated;
          }
          if (own ? own->failed : row.falls > falls_before) ++p.failures;
          if (auto ok = add_scored(p.row, scorer, *projected, beats, nullptr); !ok)
            return std::fprintf(stderr, "paper_tables: %s\n", ok.error().message.c_str()), 1;
        }
        if (!o.motions.empty()) {
          const std::string stem = o.motions + "/" + file_name(models[mi].name) + "-" + t.info->id +
                                   "-" + std::to_string(s);
          if (auto ok = motion::write_motion(stem + ".motion", m); !ok)
            return std::fprintf(stderr, "paper_tables: %s\n", ok.error().message.c_str()), 1;
        }
        std::fprintf(
            stderr,
            "paper_tables: %s, %s seed %d: penetration %.3f, r_imit %.3f (%.0f s elapsed)\n",
            models[mi].name.c_str(), t.info->id.c_str(), s, row.values["penetration_rate"].back(),
            row.values["r_imit"].back(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
    }
    rows.push_back(std::move(row));
    if (mi == 0)
      for (Projection& p : projections) {
        // The projection's success rate: the share of dances whose imitation did not fall.
        const double n = static_cast<double>(p.row.dances.size());
        char success[48];
        std::snprintf(success, sizeof success, " (success %.0f %%)", 100.0 * (n - p.failures) / n);
        p.row.name += success;
        rows.push_back(std::move(p.row));
      }
  }

  for (Row& row : rows) {
    std::vector<const motion::Motion*> set;
    for (const motion::Motion& m : row.dances) set.push_back(&m);
    if (auto d = evaluator::distribution_against(set, *truth); d) row.distribution = *d;
  }

  const std::string md =
      table_markdown(rows, o, tracks.size(),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::fputs(md.c_str(), stdout);
  if (!o.out.empty()) {
    std::ofstream out(o.out);
    out << md;
    if (!out) return std::fprintf(stderr, "paper_tables: cannot write %s\n", o.out.c_str()), 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app(
      "The paper's table on the embedded corpus: ground truth, base, base with projection "
      "and fine-tuned models on the held-out music");
  app.add_option("--corpus", o.corpus, "Corpus folder")->required();
  app.add_option("--base", o.base, "Base model checkpoint")->required();
  app.add_option("--model", o.models,
                 "NAME=FILE: a fine-tuned model (learner state or checkpoint), repeatable");
  app.add_option("--plain-model", o.plain_models,
                 "NAME=FILE sampled without --fgd-guidance and --hold-contacts (an ablation's "
                 "model; repeatable)");
  app.add_option("--seconds", o.seconds, "Length of each dance")->capture_default_str();
  app.add_option("--seeds", o.seeds, "Dances per test track and model")->capture_default_str();
  app.add_option("--threads", o.threads, "Sampling threads")->capture_default_str();
  app.add_option("--steps", o.steps, "DDIM steps")->capture_default_str();
  app.add_option("--guidance", o.guidance, "Classifier-free guidance w")->capture_default_str();
  app.add_option("--out", o.out, "Markdown table to write");
  app.add_option("--motions", o.motions, "Folder for every generated dance (.motion)");
  app.add_option("--proj-friction", o.proj_friction,
                 "Floor friction of the humanoid that projects (not the scoring one)")
      ->capture_default_str();
  app.add_option("--proj-residual", o.proj_residuals,
                 "Residual force (body weights) and torque (body weights x height) bound of the "
                 "projecting imitator; "
                 "repeatable: a projection row for each")
      ->capture_default_str();
  app.add_option("--imitator", o.imitator,
                 "A policy file (dancerl policy train) scores every row and projects the base "
                 "instead of the PD tracker");
  app.add_option(
      "--fgd-guidance", o.fgd_guidance,
      "Foot-ground guidance weight of the --model rows' sampling (as their actors'; 0: off)");
  app.add_flag("--hold-contacts", o.hold_contacts,
               "The --model rows' dances hold feet still while their contact lasts");
  CLI11_PARSE(app, argc, argv);
  if (auto ok = diffusion::check_foot_guidance({.weight = o.fgd_guidance}); !ok)
    return std::fprintf(stderr, "paper_tables: %s\n", ok.error().message.c_str()), 1;
  if (o.seconds < 5 || o.seeds < 1 || o.threads < 1)
    return std::fprintf(stderr, "paper_tables: --seconds >= 5, --seeds, --threads >= 1\n"), 1;
  if (!(o.proj_friction > 0) || !std::all_of(o.proj_residuals.begin(), o.proj_residuals.end(),
                                             [](double b) { return b >= 0; }))
    return std::fprintf(stderr, "paper_tables: --proj-friction > 0 and --proj-residual >= 0\n"), 1;
  if (auto ok =
          diffusion::check_sampler_config({.steps = o.steps, .eta = 1.0, .guidance = o.guidance});
      !ok)
    return std::fprintf(stderr, "paper_tables: %s\n", ok.error().message.c_str()), 1;
  return run(o);
}
