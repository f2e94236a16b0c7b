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
//   limit_net_torque, reset_on_failure, stop_at_failure, hinge_space_pd), DANCERL_TORQUE (scales the torque limits), DANCERL_KP (scales kp and
//   kd), DANCERL_HZ (physics rate), DANCERL_FMAX (residual force bound x weight),
//   DANCERL_TMAX (residual torque bound x weight x height),
//   DANCERL_NOSELF (no collisions between body parts), DANCERL_MARGIN (self-contact margin, m),
//   DANCERL_ARMDAMP (0/1: HumanoidConfig::damping_as_armature),
//   DANCERL_SOLVER (newton, the default, or pgs), DANCERL_ITER (solver iterations).
//
// Run: `unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE; build/bench/physics_bench timing`.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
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
#include "synthesis/corpus.hpp"
#include "storage/corpus/manifest.hpp"
#include "synthesis/pose.hpp"

namespace {

using namespace dancerl;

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

// --imitator FILE: a learned policy (dancerl policy train) imitates in every mode instead of
// the PD tracker.
std::string g_imitator;

// Puts the --imitator policy into `scorer`; false (with the reason printed) if it fails.
bool use_imitator(physics::Scorer& scorer) {
  if (g_imitator.empty()) return true;
  auto imitator = policy::PolicyImitator::load(g_imitator, scorer.humanoid().skeleton());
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
              clip->frames(), static_cast<int>(1.0 / newton.scorer.humanoid().model()->opt.timestep + 0.5),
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

struct Group {
  std::vector<double> imit, policy;
  std::vector<double> contact;  // minus the self_contact_force metric (higher: cleaner)
  int failed = 0;
};

// Experiment knobs (environment, for the corpus and diag modes): DANCERL_ID=0 turns the
// inverse-dynamics feed-forward off, DANCERL_TORQUE=x scales the torque limits,
// DANCERL_HZ=n sets the physics rate, DANCERL_FMAX=x the residual force bound.
physics::ScoreConfig bench_config() {
  physics::ScoreConfig config;
  config.features = false;
  if (std::getenv("DANCERL_NOSELF")) config.humanoid.self_collision = false;
  if (const char* v = std::getenv("DANCERL_ARMDAMP")) config.humanoid.damping_as_armature = std::atoi(v);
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
  if (const char* v = std::getenv("DANCERL_MARGIN")) config.humanoid.self_contact_margin_m = std::atof(v);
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
      const auto fk = motion::forward_kinematics(motion::slice(*m, start, 150),
                                                 scorer.humanoid().skeleton()).positions;
      double vmax = 0;
      for (int f = 0; f + 1 < 150; ++f)
        for (int j = 0; j < 24; ++j)
          vmax = std::max(vmax, 30 * (fk.block<1, 3>(f + 1, 3 * j) - fk.block<1, 3>(f, 3 * j)).norm());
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
      std::printf("dist %.3f worst %s %.2f ref %.2f %.2f %.2f sim %.2f %.2f %.2f ", dist, motion::kJointNames[worst_j].data(), worst, fr(f, 3 * worst_j), fr(f, 3 * worst_j + 1), fr(f, 3 * worst_j + 2), fs(f, 3 * worst_j), fs(f, 3 * worst_j + 1), fs(f, 3 * worst_j + 2));
      std::printf("%3d ref root %6.3f %6.3f %6.3f low %6.3f | sim root %6.3f %6.3f %6.3f low %6.3f\n",
                  f, ref.root_position(f, 0), ref.root_position(f, 1), ref.root_position(f, 2), lr,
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
        peak = {v, clip.id + " @" + std::to_string(f) + " " +
                       std::string(motion::kJointNames[jv]) + " (" + move + ")"};
      }
    }
    peaks.push_back(peak);
  }
  std::vector<double> sorted = fastest;
  std::sort(sorted.begin(), sorted.end());
  const auto pct = [&](double p) {
    return sorted.empty() ? 0.0 : sorted[static_cast<size_t>(p * (sorted.size() - 1))];
  };
  std::printf("clean clips: %zu frames; fastest joint per frame: p50 %.2f p90 %.2f p99 %.2f "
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

int run_corpus(const corpus::Corpus& c, int stride) {
  physics::ScoreConfig config = bench_config();
  physics::Scorer scorer(config);
  if (!scorer.ok() || !use_imitator(scorer)) return 1;
  Group clean, artifact;
  std::map<std::string, Group> by_type;
  std::vector<double> clip_clean, clip_artifact;
  const double cpu0 = thread_cpu_s();
  int windows = 0;
  for (const auto& clip : c.clips) {
    auto m = motion::read_motion(c.clip_path(clip));
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      return 1;
    }
    double worst = 2.0;
    for (int start = 0; start + 150 <= m->frames(); start += stride) {
      std::string type;
      for (const auto& label : clip.artifacts)
        if (label.start_frame < start + 150 && label.end_frame > start) type = label.type;
      if (!clip.artifacts.empty() && type.empty()) continue;  // an artifact clip's clean part
      auto s = scorer.score(motion::slice(*m, start, 150));
      if (!s) {
        std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start, s.error().message.c_str());
        return 1;
      }
      ++windows;
      worst = std::min(worst, s->r_imit);
      for (Group* g :
           {type.empty() ? &clean : &artifact, type.empty() ? nullptr : &by_type[type]}) {
        if (!g) continue;
        g->imit.push_back(s->r_imit);
        g->policy.push_back(s->r_policy);
        g->contact.push_back(-*s->metric("self_contact_force"));
        g->failed += s->failed ? 1 : 0;
      }
    }
    (clip.artifacts.empty() ? clip_clean : clip_artifact).push_back(worst);
  }
  const double cpu = thread_cpu_s() - cpu0;
  std::printf("corpus %s: %zu clips, %d windows of 150 frames at a %d-frame stride, %.1f s CPU\n",
              c.dir.c_str(), c.clips.size(), windows, stride, cpu);
  std::printf("  %-22s %8s %10s %10s %8s %8s\n", "group", "windows", "r_imit", "r_policy", "failed",
              "AUC");
  auto row = [&](const std::string& name, const Group& g, double a) {
    std::printf("  %-22s %8zu %10.4f %10.4f %8d", name.c_str(), g.imit.size(), mean(g.imit),
                mean(g.policy), g.failed);
    if (a >= 0) std::printf(" %8.3f", a);
    std::printf("\n");
  };
  row("clean", clean, -1);
  row("artifact (all)", artifact, auc(clean.imit, artifact.imit));
  for (const auto& [type, g] : by_type) row("  " + type, g, auc(clean.imit, g.imit));
  std::printf("  AUC of r_policy (eq. 1), all artifacts: %.3f\n",
              auc(clean.policy, artifact.policy));
  std::printf("  AUC of minus the self-contact force: all artifacts %.3f;", auc(clean.contact, artifact.contact));
  for (const auto& [type, g] : by_type) std::printf(" %s %.3f", type.c_str(), auc(clean.contact, g.contact));
  std::printf("\n");
  std::printf("  per clip (worst window): clean %zu mean %.4f, artifact %zu mean %.4f, AUC %.3f\n",
              clip_clean.size(), mean(clip_clean), clip_artifact.size(), mean(clip_artifact),
              auc(clip_clean, clip_artifact));
  std::printf("  goal: AUC of r_imit >= 0.8\n");
  return 0;
}

// The corpus AUC paired: every artifact event of the corpus against its clip's clean twin
// (corpus::synthesize_clip without the artifacts: the same music, dancer and no-jump ranges,
// none of the clip's events), the 5 s window centred on the event scored in both. Flags a
// window whose twin dances other moves (possible after a skate) or that holds another event.
int run_twins(const corpus::Corpus& c) {
  if (c.generator_version != corpus::kGeneratorVersion || c.tracks.empty() || c.clips.empty() ||
      c.clips.size() % c.tracks.size() != 0) {
    std::fprintf(stderr, "twins: %s is not a corpus of this generator (%.*s)\n", c.dir.c_str(),
                 static_cast<int>(corpus::kGeneratorVersion.size()),
                 corpus::kGeneratorVersion.data());
    return 1;
  }
  corpus::CorpusConfig config;
  config.seed = c.seed;
  config.artifact_share = c.artifact_share;
  config.tracks = static_cast<int>(c.tracks.size());
  config.dancers_per_track = static_cast<int>(c.clips.size() / c.tracks.size());
  config.fps = c.clips.front().fps;
  physics::Scorer scorer(bench_config());
  if (!scorer.ok() || !use_imitator(scorer)) return 1;
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);  // make_corpus's
  struct Pairs {
    std::vector<double> twin, artifact;
    int twin_failed = 0, artifact_failed = 0, twin_higher = 0;
  };
  std::map<std::string, Pairs> by_type;
  Pairs all, single;  // single: one event in the window, the same moves in both
  const double cpu0 = thread_cpu_s();
  for (size_t i = 0; i < c.clips.size(); ++i) {
    const corpus::ClipInfo& clip = c.clips[i];
    if (clip.artifacts.empty()) continue;
    auto plan = corpus::plan_clip(config, static_cast<int>(i));
    if (!plan) {
      std::fprintf(stderr, "twins: %s\n", plan.error().message.c_str());
      return 1;
    }
    auto file = motion::read_motion(c.clip_path(clip));
    if (!file) {
      std::fprintf(stderr, "%s\n", file.error().message.c_str());
      return 1;
    }
    const corpus::Dance with = corpus::synthesize_clip(*plan, skeleton, true);
    const corpus::Dance without = corpus::synthesize_clip(*plan, skeleton, false);
    const motion::Motion artifact = corpus::to_motion(with.poses, with.roots, config.fps);
    const motion::Motion twin = corpus::to_motion(without.poses, without.roots, config.fps);
    // The regenerated clip must be the file: otherwise the settings read back are not the
    // ones the corpus was made with.
    if (plan->id != clip.id || artifact.frames() != file->frames() ||
        (artifact.root_position - file->root_position).cwiseAbs().maxCoeff() > 1e-6 ||
        (artifact.local_rotation - file->local_rotation).cwiseAbs().maxCoeff() > 1e-6) {
      std::fprintf(stderr, "twins: clip %s does not regenerate from the manifest's settings\n",
                   clip.id.c_str());
      return 1;
    }
    // Where the two dances stop being the same choreography: the choreographer picks moves
    // from where the body stands, and a skate leaves the body elsewhere, so after a skate the
    // twin may dance other moves.
    auto same = [](const corpus::MoveLabel& x, const corpus::MoveLabel& y) {
      return x.name == y.name && x.start_frame == y.start_frame && x.end_frame == y.end_frame &&
             x.mirrored == y.mirrored;
    };
    const auto [w, o] = std::mismatch(with.moves.begin(), with.moves.end(), without.moves.begin(),
                                      without.moves.end(), same);
    constexpr int kNever = std::numeric_limits<int>::max();
    const int same_moves_until = std::min(w == with.moves.end() ? kNever : w->start_frame,
                                          o == without.moves.end() ? kNever : o->start_frame);
    const int n = std::min(artifact.frames(), twin.frames());
    for (const auto& label : clip.artifacts) {
      const int mid = (label.start_frame + label.end_frame) / 2;
      const int start = std::clamp(mid - 75, 0, std::max(n - 150, 0));
      const int frames = std::min(150, n - start);
      std::string other;  // another event of the clip inside this window
      for (const auto& l : clip.artifacts)
        if (&l != &label && l.start_frame < start + frames && l.end_frame > start) other = l.type;
      const bool diverged = same_moves_until < start + frames;
      auto a = scorer.score(motion::slice(artifact, start, frames));
      auto t = scorer.score(motion::slice(twin, start, frames));
      if (!a || !t) {
        std::fprintf(stderr, "%s@%d: %s\n", clip.id.c_str(), start,
                     (!a ? a.error() : t.error()).message.c_str());
        return 1;
      }
      // How far the artifact moves the reference: the largest joint displacement (m); after a
      // skate mostly the distance it slid the body.
      const auto pa = motion::forward_kinematics(motion::slice(artifact, start, frames), skeleton).positions;
      const auto pt = motion::forward_kinematics(motion::slice(twin, start, frames), skeleton).positions;
      double moved = 0;
      for (int f = 0; f < frames; ++f)
        for (int j = 0; j < motion::kNumJoints; ++j)
          moved = std::max(moved, (pa.block<1, 3>(f, 3 * j) - pt.block<1, 3>(f, 3 * j)).norm());
      std::printf("  %-8s %-17s frames %4d..%4d  moved %.2f m  twin %.3f %-11s  artifact %.3f %-11s",
                  clip.id.c_str(), label.type.c_str(), start, start + frames, moved, t->r_imit,
                  t->failure.c_str(), a->r_imit, a->failure.c_str());
      if (diverged) std::printf("  moves differ from frame %d", same_moves_until);
      if (!other.empty()) std::printf("  window also holds %s", other.c_str());
      std::printf("\n");
      Pairs* clean_pair = !diverged && other.empty() ? &single : nullptr;
      for (Pairs* p : {&all, &by_type[label.type], clean_pair}) {
        if (!p) continue;
        p->twin.push_back(t->r_imit);
        p->artifact.push_back(a->r_imit);
        p->twin_failed += t->failed ? 1 : 0;
        p->artifact_failed += a->failed ? 1 : 0;
        p->twin_higher += t->r_imit > a->r_imit ? 1 : 0;
      }
    }
  }
  std::printf("corpus %s: %zu artifact events, each against its clip's clean twin, %.1f s CPU\n",
              c.dir.c_str(), all.twin.size(), thread_cpu_s() - cpu0);
  std::printf("  %-22s %6s %12s %12s %14s %10s %8s\n", "type", "pairs", "twin r_imit",
              "artif. r_imit", "failed t / a", "twin > a", "AUC");
  auto row = [](const std::string& name, const Pairs& p) {
    std::printf("  %-22s %6zu %12.4f %12.4f %8d / %-3d %6d (%3.0f %%) %8.3f\n", name.c_str(),
                p.twin.size(), mean(p.twin), mean(p.artifact), p.twin_failed, p.artifact_failed,
                p.twin_higher, 100.0 * p.twin_higher / std::max<size_t>(p.twin.size(), 1),
                auc(p.twin, p.artifact));
  };
  row("all", all);
  for (const auto& [type, p] : by_type) row("  " + type, p);
  row("one event, same moves", single);
  std::printf("  (AUC: the twins' windows against the artifact windows, unpaired, as in `corpus`;\n"
              "   one event, same moves: pairs whose window holds no other event and whose twin\n"
              "   dances the same moves to the window's end)\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = argc > 1 ? argv[1] : "timing";
  std::string dir = "corpus";  // as everywhere: `dancerl corpus make --out corpus` in the checkout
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
  if (mode == "frames") return run_frames(*c, std::getenv("DANCERL_CLIP"), stride);
  std::fprintf(stderr,
               "usage: physics_bench timing|corpus|twins|diag|speeds|frames [--corpus DIR] [--repeats N] "
               "[--stride FRAMES] [--imitator POLICY]\n");
  return 2;
}
