// Physics scoring benchmarks, printed side by side in one run (never run by ctest):
//
//   physics_bench timing [--corpus DIR (default ./corpus)] [--repeats N]
//     scoring one 5 s clip (imitation + rewards + metrics, physics::Scorer) on one core
//     against sampling the same clip with the `small` denoiser (50 guided DDIM steps,
//     random-init weights, one worker): CPU seconds of this thread / process. Goals: scoring
//     <= 50 ms and <= 0.2 x sampling. Also times the scoring with MuJoCo's PGS
//     solver (10 iterations) instead of the default Newton, with the PD's damping as
//     armature (HumanoidConfig::damping_as_armature), and with both, repeats interleaved.
//
//   physics_bench corpus [--corpus DIR] [--stride FRAMES]
//     the corpus AUC: every clip of the corpus cut into 5 s windows; windows overlapping an
//     artifact label form the artifact group, windows of clean clips the clean group
//     (windows of artifact clips away from their labels are left out). Prints each group's
//     mean r_imit (and r_policy), the AUC of r_imit (P(clean window > artifact window)),
//     per artifact type, and per clip (a clip's worst window). Goal: AUC >= 0.8.
//
//   physics_bench timing|corpus|twins ... --imitator POLICY
//     corpus and twins with a learned policy file (dancerl policy train) as the imitator;
//     timing adds a row scoring the clip with it.
//
//   physics_bench twins [--corpus DIR]
//     the corpus AUC paired: every artifact event against its clip's clean twin (the same clip
//     regenerated without its artifacts, corpus::synthesize_clip), the 5 s window centred on
//     the event in both: mean r_imit of each, the share of pairs where the twin scores
//     higher, and the AUC of the twins' windows against the artifact windows.
//
//   physics_bench study [--corpus DIR] [--stride FRAMES] [--imitator POLICY] [--dump FILE]
//     the windows of `corpus`, imitated once each: AUCs of eq. 5's terms, r_policy, failure,
//     body distance, self-contact and residual force and worst-second statistics
//     (physics_bench_study.cpp); --dump writes every window's frames as CSV.
//
//   physics_bench diag [--repeats N]
//     the first N windows of the corpus (150-frame stride, clean clips and artifact windows),
//     one line each: the reference's fastest joint (m/s), r_imit, failure, residual, distance.
//
//   physics_bench speeds
//     every clean clip's reference speeds: percentiles of the fastest joint per frame
//     (m/s), frames above 4..10 m/s, the fastest frame of the 12 fastest clips and its move.
//
//   DANCERL_CLIP=ID physics_bench frames --stride START
//     one window (clip ID, from frame START) frame by frame: mean and worst joint distance,
//     reference and imitated root and lowest joint (DANCERL_EVERY=1: every frame).
//
//   Experiment knobs (environment; corpus, diag, frames): DANCERL_ID, DANCERL_NET,
//   DANCERL_RESET, DANCERL_STOP, DANCERL_HINGEPD (0/1: ImitatorConfig inverse_dynamics,
//   limit_net_torque, reset_on_failure, stop_at_failure, hinge_space_pd), DANCERL_TORQUE (scales
//   the torque limits), DANCERL_KP (scales kp and kd), DANCERL_HZ (physics rate), DANCERL_FMAX
//   (residual force bound x weight), DANCERL_TMAX (residual torque bound x weight x height),
//   DANCERL_NOSELF (no collisions between body parts), DANCERL_MARGIN (self-contact margin, m),
//   DANCERL_ARMDAMP (0/1: HumanoidConfig::damping_as_armature),
//   DANCERL_SOLVER (newton, the default, or pgs), DANCERL_ITER (solver iterations).
//   With --imitator: DANCERL_PHZ, DANCERL_PFMAX, DANCERL_PTMAX, DANCERL_PFALL, DANCERL_PSAMPLE
//   (bench_acting below) and the humanoid's knobs act on the policy's environment.
//
// Run: `unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE; build/bench/physics_bench timing`.

#include "bench/physics_bench.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/diffusion/sampler.hpp"
#include "core/motion/fk.hpp"
#include "core/motion/motion_file.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/score.hpp"
#include "core/policy/policy_imitator.hpp"
#include "storage/corpus/manifest.hpp"
#include "synthesis/corpus.hpp"
#include "synthesis/pose.hpp"

namespace dancerl::bench {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// P(a random clean score > a random artifact score), ties count half.
double auc(const std::vector<double>& clean, const std::vector<double>& artifact) {
  if (clean.empty() || artifact.empty()) return 0.5;
  double wins = 0;
  for (double c : clean)
    for (double a : artifact) wins += c > a ? 1.0 : c == a ? 0.5 : 0.0;
  return wins / (static_cast<double>(clean.size()) * static_cast<double>(artifact.size()));
}

// The first clean 5 s window of the corpus (from 5 s in, past the clip's first steps).
Result<motion::Motion> timing_clip(const corpus::Corpus& c, std::string& name) {
  for (const auto& clip : c.clips) {
    if (!clip.artifacts.empty() || clip.frames < 300) continue;
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) return std::unexpected(m.error());
    name = clip.id + " frames 150..299";
    return motion::slice(*m, 150, 150);
  }
  return fail("corpus has no clean clip of 10 s");
}

bool for_each_window(const corpus::Corpus& c, int stride,
                     const std::function<bool(const corpus::ClipInfo&, int, const motion::Motion&,
                                              const corpus::ArtifactLabel*)>& visit) {
  for (const auto& clip : c.clips) {
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      return false;
    }
    for (int start = 0; start + 150 <= m->frames(); start += stride) {
      const corpus::ArtifactLabel* label = nullptr;
      for (const auto& l : clip.artifacts)
        if (l.start_frame < start + 150 && l.end_frame > start) label = &l;
      if (!clip.artifacts.empty() && !label) continue;  // an artifact clip's clean part
      if (!visit(clip, start, motion::slice(*m, start, 150), label)) return false;
    }
  }
  return true;
}

std::string g_imitator;

// The policy's knobs (environment): DANCERL_PHZ (its physics rate), DANCERL_PFMAX /
// DANCERL_PTMAX (its residual bounds x weight, x weight x height), DANCERL_PSAMPLE=SEED (a
// sampled action instead of the mean), DANCERL_PFALL (its fall distance, m); DANCERL_NOSELF,
// DANCERL_MARGIN, DANCERL_ARMDAMP, DANCERL_SOLVER and DANCERL_ITER act on its humanoid too.
policy::PolicyActing bench_acting() {
  policy::PolicyActing acting;
  const physics::HumanoidConfig h = bench_config().humanoid;
  acting.adjust = [h](physics::TrackingEnvConfig& c) {
    c.humanoid.self_collision = h.self_collision;
    c.humanoid.self_contact_margin_m = h.self_contact_margin_m;
    c.humanoid.damping_as_armature = h.damping_as_armature;
    c.humanoid.solver = h.solver;
    c.humanoid.solver_iterations = h.solver_iterations;
    if (const char* v = std::getenv("DANCERL_PHZ")) c.physics_hz = std::atof(v);
    if (const char* v = std::getenv("DANCERL_PFMAX")) c.residual_force_max_bw = std::atof(v);
    if (const char* v = std::getenv("DANCERL_PTMAX")) c.residual_torque_max_bw_h = std::atof(v);
    if (const char* v = std::getenv("DANCERL_PFALL")) c.fall_distance_m = std::atof(v);
  };
  if (const char* v = std::getenv("DANCERL_PSAMPLE")) {
    acting.sample = true;
    acting.seed = std::strtoull(v, nullptr, 10);
  }
  return acting;
}

Result<std::shared_ptr<const physics::Imitator>> load_imitator(const motion::Skeleton& skeleton) {
  auto imitator = policy::PolicyImitator::load(g_imitator, skeleton, {}, bench_acting());
  if (!imitator) return std::unexpected(imitator.error());
  return std::shared_ptr<const physics::Imitator>(std::move(*imitator));
}

bool use_imitator(physics::Scorer& scorer) {
  if (g_imitator.empty()) return true;
  auto imitator = load_imitator(scorer.humanoid().skeleton());
  if (!imitator) {
    std::fprintf(stderr, "%s\n", imitator.error().message.c_str());
    return false;
  }
  scorer.set_imitator(std::move(*imitator));
  return true;
}

int run_timing(const corpus::Corpus& c, int repeats) {
  std::string name;
  auto clip = timing_clip(c, name);
  if (!clip) {
    std::fprintf(stderr, "%s\n", clip.error().message.c_str());
    return 1;
  }
  // The default (Newton, 50 iterations), PGS with 10 iterations and the PD's
  // damping as armature (experiments/imitation-physics/), alone and with PGS;
  // repeats interleaved so that all see the same machine.
  struct Timed {
    Timed(std::string n, const physics::ScoreConfig& config) : name(std::move(n)), scorer(config) {}
    std::string name;
    physics::Scorer scorer;
    double cpu = 0, imitate_wall = 0, metrics_wall = 0;  // sums over the repeats
    physics::Score last;
  };
  physics::ScoreConfig pgs, armature, armature_pgs;
  for (physics::ScoreConfig* c : {&pgs, &armature_pgs}) {
    c->humanoid.solver = physics::HumanoidConfig::Solver::kPgs;
    c->humanoid.solver_iterations = 10;
  }
  for (physics::ScoreConfig* c : {&armature, &armature_pgs}) c->humanoid.damping_as_armature = true;
  std::vector<std::unique_ptr<Timed>> timed;
  timed.push_back(std::make_unique<Timed>("default", physics::ScoreConfig{}));
  timed.push_back(std::make_unique<Timed>("MuJoCo's PGS solver, 10 iterations", pgs));
  timed.push_back(std::make_unique<Timed>("the PD's damping as armature", armature));
  timed.push_back(std::make_unique<Timed>("the PD's damping as armature, PGS 10", armature_pgs));
  if (!g_imitator.empty()) {  // the learned policy (its own 120 Hz humanoid) as the imitator
    timed.push_back(std::make_unique<Timed>("the policy of --imitator", physics::ScoreConfig{}));
    if (!use_imitator(timed.back()->scorer)) return 1;
  }
  for (auto& t : timed) {
    if (!t->scorer.ok()) return 1;
    (void)t->scorer.score(*clip);  // warm-up: the mjData is made once
  }
  for (int i = 0; i < repeats; ++i) {
    for (auto& t : timed) {
      const double cpu0 = thread_cpu_s();
      auto s = t->scorer.score(*clip);
      t->cpu += thread_cpu_s() - cpu0;
      if (!s) {
        std::fprintf(stderr, "%s\n", s.error().message.c_str());
        return 1;
      }
      t->imitate_wall += s->imitate_seconds;
      t->metrics_wall += s->metrics_seconds;
      t->last = std::move(*s);
    }
  }
  const Timed& newton = *timed.front();
  const double score_cpu = newton.cpu / repeats;
  const physics::Score& last = newton.last;

  const diffusion::DenoiserConfig config = diffusion::DenoiserConfig::small();
  const diffusion::Denoiser<float> model(config);
  nn::Buffer<float> params = model.layout().zeros<float>();
  model.layout().initialize(std::span<float>(params.data(), params.size()), 1);
  nn::ThreadPool pool(1);  // one core, as the scoring
  diffusion::Sampler<float> sampler(model, pool);
  diffusion::Matrix<float> music(config.frames, diffusion::kMusicChannels);
  for (diffusion::Index r = 0; r < music.rows(); ++r)
    for (diffusion::Index k = 0; k < music.cols(); ++k)
      music(r, k) = static_cast<float>(((r * 37 + k * 11) % 97) / 48.5 - 1.0);
  (void)sampler.sample(params, music, 0);  // warm-up
  const int sample_repeats = std::max(1, repeats / 5);
  const double sample_cpu0 = process_cpu_s();
  for (int i = 0; i < sample_repeats; ++i) (void)sampler.sample(params, music, 1 + i);
  const double sample_cpu = (process_cpu_s() - sample_cpu0) / sample_repeats;

  std::printf("clip: %s (%d frames, 5 s), physics %d Hz, %ld steps per clip\n", name.c_str(),
              clip->frames(),
              static_cast<int>(1.0 / newton.scorer.humanoid().model()->opt.timestep + 0.5),
              last.physics_steps);
  std::printf(
      "  score one clip (imitation + rewards + metrics), 1 core: %7.1f ms CPU"
      "  (wall: imitation+rewards %.1f ms, metrics %.1f ms)   goal <= 50 ms\n",
      1e3 * score_cpu, 1e3 * newton.imitate_wall / repeats, 1e3 * newton.metrics_wall / repeats);
  for (size_t k = 1; k < timed.size(); ++k)
    std::printf("  the same with %-38s %7.1f ms CPU  (%.2f of the default; r_imit %.4f)\n",
                (timed[k]->name + ":").c_str(), 1e3 * timed[k]->cpu / repeats,
                timed[k]->cpu / newton.cpu, timed[k]->last.r_imit);
  std::printf("  sample one clip, small denoiser, 50 guided DDIM steps, 1 worker: %7.1f ms CPU\n",
              1e3 * sample_cpu);
  std::printf("  ratio score / sample: %.3f   goal <= 0.2\n", score_cpu / sample_cpu);
  std::printf("  (r_imit %.4f, r_policy %.4f, failed %s)\n", last.r_imit, last.r_policy,
              last.failed ? last.failure.c_str() : "no");
  return 0;
}

// Experiment knobs (environment, for the corpus and diag modes): DANCERL_ID=0 turns the
// inverse-dynamics feed-forward off, DANCERL_TORQUE=x scales the torque limits,
// DANCERL_HZ=n sets the physics rate, DANCERL_FMAX=x the residual force bound.
physics::ScoreConfig bench_config() {
  physics::ScoreConfig config;
  config.features = false;
  if (std::getenv("DANCERL_NOSELF")) config.humanoid.self_collision = false;
  if (const char* v = std::getenv("DANCERL_ARMDAMP"))
    config.humanoid.damping_as_armature = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_NET")) config.imitator.limit_net_torque = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_RESET")) config.imitator.reset_on_failure = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_STOP")) config.imitator.stop_at_failure = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_ID")) config.imitator.inverse_dynamics = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_HINGEPD")) config.imitator.hinge_space_pd = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_TORQUE"))
    for (double& t : config.humanoid.torque_limit_nm) t *= std::atof(v);
  if (const char* v = std::getenv("DANCERL_SOLVER")) {
    const std::string solver = v;
    if (solver != "newton" && solver != "pgs") {
      std::fprintf(stderr, "physics_bench: DANCERL_SOLVER must be newton or pgs, got %s\n", v);
      std::exit(2);
    }
    config.humanoid.solver = solver == "pgs" ? physics::HumanoidConfig::Solver::kPgs
                                             : physics::HumanoidConfig::Solver::kNewton;
  }
  if (const char* v = std::getenv("DANCERL_ITER")) config.humanoid.solver_iterations = std::atoi(v);
  if (const char* v = std::getenv("DANCERL_HZ")) config.humanoid.timestep_s = 1.0 / std::atof(v);
  if (const char* v = std::getenv("DANCERL_FMAX"))
    config.imitator.residual_force_max_bw = std::atof(v);
  if (const char* v = std::getenv("DANCERL_TMAX"))
    config.imitator.residual_torque_max_bw_h = std::atof(v);
  if (const char* v = std::getenv("DANCERL_MARGIN"))
    config.humanoid.self_contact_margin_m = std::atof(v);
  if (const char* v = std::getenv("DANCERL_KP"))
    for (auto& g : config.humanoid.gains) {
      g.kp *= std::atof(v);
      g.kd *= std::atof(v);
    }
  return config;
}

// The first `count` windows of clean clips (stride 150), one line each.
int run_diag(const corpus::Corpus& c, int count) {
  physics::Scorer scorer(bench_config());
  if (!scorer.ok()) return 1;
  int done = 0;
  for (const auto& clip : c.clips) {
    if (done >= count) break;
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) return 1;
    for (int start = 0; start + 150 <= m->frames() && done < count; start += 150) {
      std::string type = "clean";
      for (const auto& label : clip.artifacts)
        if (label.start_frame < start + 150 && label.end_frame > start) type = label.type;
      if (!clip.artifacts.empty() && type == "clean") continue;
      auto s = scorer.score(motion::slice(*m, start, 150));
      if (!s) return 1;
      ++done;
      const auto fk =
          motion::forward_kinematics(motion::slice(*m, start, 150), scorer.humanoid().skeleton())
              .positions;
      double vmax = 0;
      for (int f = 0; f + 1 < 150; ++f)
        for (int j = 0; j < 24; ++j)
          vmax =
              std::max(vmax, 30 * (fk.block<1, 3>(f + 1, 3 * j) - fk.block<1, 3>(f, 3 * j)).norm());
      std::printf("vmax %5.1f ", vmax);
      std::printf("%-14s %4d %-16s r_imit %.3f  %-11s @%4d  res max %.2f mean %.2f dist %.3f\n",
                  clip.id.c_str(), start, type.c_str(), s->r_imit, s->failure.c_str(),
                  s->first_failed_frame, *s->metric("max_residual_force"),
                  *s->metric("mean_residual_force"), *s->metric("mean_body_distance"));
    }
  }
  return 0;
}

// One window frame by frame: reference and imitated root, lowest joint, body distance.
int run_frames(const corpus::Corpus& c, const std::string& id, int start) {
  physics::Scorer scorer(bench_config());
  for (const auto& clip : c.clips) {
    if (clip.id != id) continue;
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) return 1;
    const motion::Motion ref = motion::slice(*m, start, 150);
    auto s = scorer.score(ref);
    if (!s) return 1;
    const auto fr = motion::forward_kinematics(ref, scorer.humanoid().skeleton()).positions;
    const auto fs = motion::forward_kinematics(s->imitated, scorer.humanoid().skeleton()).positions;
    for (int f = 0; f < 150; f += std::getenv("DANCERL_EVERY") ? 1 : 3) {
      double lr = 9, ls = 9;
      for (int j = 0; j < 24; ++j) {
        lr = std::min(lr, fr(f, 3 * j + 2));
        ls = std::min(ls, fs(f, 3 * j + 2));
      }
      double dist = 0, worst = 0;
      int worst_j = 0;
      for (int j = 0; j < 24; ++j) {
        const double e = (fr.block<1, 3>(f, 3 * j) - fs.block<1, 3>(f, 3 * j)).norm();
        dist += e / 24;
        if (e > worst) {
          worst = e;
          worst_j = j;
        }
      }
      std::printf("dist %.3f worst %s %.2f ref %.2f %.2f %.2f sim %.2f %.2f %.2f ", dist,
                  motion::kJointNames[worst_j].data(), worst, fr(f, 3 * worst_j),
                  fr(f, 3 * worst_j + 1), fr(f, 3 * worst_j + 2), fs(f, 3 * worst_j),
                  fs(f, 3 * worst_j + 1), fs(f, 3 * worst_j + 2));
      std::printf(
          "%3d ref root %6.3f %6.3f %6.3f low %6.3f | sim root %6.3f %6.3f %6.3f low %6.3f\n", f,
          ref.root_position(f, 0), ref.root_position(f, 1), ref.root_position(f, 2), lr,
          s->imitated.root_position(f, 0), s->imitated.root_position(f, 1),
          s->imitated.root_position(f, 2), ls);
    }
    std::printf("r_imit %.3f %s @%d\n", s->r_imit, s->failure.c_str(), s->first_failed_frame);
    return 0;
  }
  return 1;
}

// Every clean clip's reference speeds: the fastest joint per frame (finite differences of
// FK positions), its percentiles and the fastest frames with the move being danced.
int run_speeds(const corpus::Corpus& c) {
  physics::Scorer scorer(bench_config());
  if (!scorer.ok()) return 1;
  std::vector<double> fastest;  // per frame, all clean clips
  struct Peak {
    double v;
    std::string where;
  };
  std::vector<Peak> peaks;  // per clip
  for (const auto& clip : c.clips) {
    if (!clip.artifacts.empty()) continue;
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) return 1;
    const auto fk = motion::forward_kinematics(*m, scorer.humanoid().skeleton()).positions;
    Peak peak{0, ""};
    for (int f = 0; f + 1 < m->frames(); ++f) {
      double v = 0;
      int jv = 0;
      for (int j = 0; j < 24; ++j) {
        const double s = 30 * (fk.block<1, 3>(f + 1, 3 * j) - fk.block<1, 3>(f, 3 * j)).norm();
        if (s > v) {
          v = s;
          jv = j;
        }
      }
      fastest.push_back(v);
      if (v > peak.v) {
        std::string move;
        for (const auto& seg : clip.moves)
          if (f >= seg.start_frame && f < seg.end_frame) move = seg.name;
        peak = {v, clip.id + " @" + std::to_string(f) + " " + std::string(motion::kJointNames[jv]) +
                       " (" + move + ")"};
      }
    }
    peaks.push_back(peak);
  }
  std::vector<double> sorted = fastest;
  std::sort(sorted.begin(), sorted.end());
  const auto pct = [&](double p) {
    return sorted.empty() ? 0.0 : sorted[static_cast<size_t>(p * (sorted.size() - 1))];
  };
  std::printf(
      "clean clips: %zu frames; fastest joint per frame: p50 %.2f p90 %.2f p99 %.2f "
      "p99.9 %.2f max %.2f m/s\n",
      sorted.size(), pct(0.5), pct(0.9), pct(0.99), pct(0.999), pct(1.0));
  for (double limit : {4.0, 6.0, 8.0, 10.0})
    std::printf("  frames above %4.1f m/s: %ld\n", limit,
                std::count_if(sorted.begin(), sorted.end(), [&](double v) { return v > limit; }));
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.v > b.v; });
  for (size_t i = 0; i < std::min<size_t>(12, peaks.size()); ++i)
    std::printf("  %5.2f m/s  %s\n", peaks[i].v, peaks[i].where.c_str());
  return 0;
}

}  // namespace dancerl::bench

int main(int argc, char** argv) {
  using namespace dancerl::bench;
  std::string mode = argc > 1 ? argv[1] : "timing";
  std::string dir = "corpus";  // as everywhere: `dancerl corpus make --out corpus` in the checkout
  std::string dump;            // study: the per-frame CSV
  int repeats = 10, stride = 75;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--corpus") {
      dir = argv[i + 1];
    } else if (flag == "--repeats") {
      repeats = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--stride") {
      stride = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--imitator") {
      g_imitator = argv[i + 1];
    } else if (flag == "--dump") {
      dump = argv[i + 1];
    } else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  auto c = corpus::load_corpus(dir);
  if (!c) {
    std::fprintf(stderr, "%s (make it with `dancerl corpus make --out %s`, or pass --corpus DIR)\n",
                 c.error().message.c_str(), dir.c_str());
    return 1;
  }
  if (mode == "timing") return run_timing(*c, repeats);
  if (mode == "corpus") return run_corpus(*c, stride);
  if (mode == "diag") return run_diag(*c, repeats);
  if (mode == "speeds") return run_speeds(*c);
  if (mode == "twins") return run_twins(*c);
  if (mode == "study") return run_study(*c, stride, dump);
  if (mode == "frames") return run_frames(*c, std::getenv("DANCERL_CLIP"), stride);
  std::fprintf(stderr,
               "usage: physics_bench timing|corpus|twins|study|diag|speeds|frames [--corpus DIR] "
               "[--repeats N] "
               "[--stride FRAMES] [--imitator POLICY] [--dump FILE]\n");
  return 2;
}
