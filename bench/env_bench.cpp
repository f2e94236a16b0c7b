// The tracking environment (core/physics/tracking_env.hpp) at each physics rate (never run by
// ctest):
//
//   env_bench [hand|corpus] [--repeats N] [--rates 60,120,240] [--clips N]
//
// hand (the default):
// For every rate, on the physics tests' hand-made motions (tests/physics/test_motions: a 5 s
// squat dance at speeds 1 and 1.5, standing, a leaning fall) with no corpus needed:
// - speed: control steps (one reference frame, 30 Hz) per CPU second of this thread with zero
//   actions and with Gaussian actions (std 0.1, a policy's exploration), and MuJoCo's share
//   (the sum of its own stage timers, mjcb_time: position, velocity, actuation, acceleration,
//   constraint; the Euler update itself is left out, so the share is a lower bound);
// - tracking with zero action (the env's hinge PD without residual support) against the
//   TrackingImitator (its residual wrench on; at the same rate and at its default 240 Hz):
//   whole-clip r_imit (eq. 5), mean and largest body distance, the first failed frame.
// corpus: the first N clean clips of the default corpus (storage/corpus, synthesized in memory:
//   no corpus directory needed), cut into 5 s windows at a 150-frame stride: zero-action
//   tracking at every rate against the TrackingImitator at every rate (240 Hz: the scorer's): mean
//   r_imit, falls (windows where the 0.25 m test fired), mean body distance.
//
// Run: `unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE; nice build/bench/env_bench`.

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cpu_timers.hpp"
#include "core/physics/rewards.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/physics/tracking_imitator.hpp"
#include "synthesis/corpus.hpp"
#include "synthesis/pose.hpp"
#include "tests/physics/test_motions.hpp"

namespace {

using namespace dancerl;
using namespace dancerl::physics;

using bench::cpu_us;
using bench::mujoco_us;
using bench::thread_cpu_s;

struct Clip {
  std::string name;
  motion::Motion motion;
};

struct Tracking {
  double r_imit = 0, mean_distance = 0, max_distance = 0;
  int failed_at = -1;
};

Tracking summarize(const motion::Motion& reference, const Imitation& im,
                   const motion::Skeleton& skeleton) {
  Tracking t;
  auto r = imitation_reward(reference, im.imitated, skeleton);
  t.r_imit = r ? r->total : -1;
  for (double d : im.body_distance_m) {
    t.mean_distance += d / static_cast<double>(im.body_distance_m.size());
    t.max_distance = std::max(t.max_distance, d);
  }
  t.failed_at = im.failed ? im.first_failed_frame : -1;
  return t;
}

void print(const char* who, const Clip& clip, const Tracking& t) {
  std::printf("    %-26s %-18s r_imit %.4f  distance mean %6.1f mm max %6.1f mm  failed at %d\n",
              who, clip.name.c_str(), t.r_imit, 1e3 * t.mean_distance, 1e3 * t.max_distance,
              t.failed_at);
}

int run_rate(double hz, const std::vector<Clip>& clips, int repeats) {
  TrackingEnvConfig config;
  config.physics_hz = hz;
  auto humanoid = make_env_humanoid(motion::make_skeleton(1.70), config);
  if (!humanoid) {
    std::fprintf(stderr, "%s\n", humanoid.error().message.c_str());
    return 1;
  }
  auto env = TrackingEnv::create(*humanoid, config);
  if (!env) {
    std::fprintf(stderr, "%s\n", env.error().message.c_str());
    return 1;
  }
  const auto& skeleton = (*humanoid)->skeleton();
  std::printf("physics %g Hz (%d substeps per 30 fps frame), %s\n", hz,
              static_cast<int>(hz / 30 + 0.5), env->observation_layout().c_str());
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (const bool noisy : {false, true}) {
    long steps = 0, physics = 0;
    double mujoco = 0;
    const double cpu0 = thread_cpu_s();
    std::vector<double> action(kEnvActionSize, 0.0);
    for (int rep = 0; rep < repeats; ++rep)
      for (const Clip& clip : clips) {
        if (!env->reset(clip.motion, 0)) return 1;
        for (;;) {
          if (noisy)
            for (double& a : action) a = noise(rng);
          auto s = env->step(action);
          if (!s) {
            std::fprintf(stderr, "%s\n", s.error().message.c_str());
            return 1;
          }
          ++steps;
          if (s->truncated) break;  // through falls: the cost of whole clips
        }
        physics += env->imitation().physics_steps;
        mujoco += mujoco_us(env->data());
      }
    const double cpu = thread_cpu_s() - cpu0;
    std::printf(
        "  %-14s %7.0f control steps/s per core, %6.1f us per physics step, MuJoCo >= %.0f %%\n",
        noisy ? "actions N(0,.1)" : "zero action", steps / cpu, 1e6 * cpu / physics,
        100 * 1e-6 * mujoco / cpu);
  }
  ImitatorConfig same;
  HumanoidConfig base = config.humanoid;
  base.timestep_s = 1.0 / hz;
  auto same_humanoid = make_humanoid(skeleton, base);
  auto default_humanoid = make_humanoid(skeleton, HumanoidConfig{});
  if (!same_humanoid || !default_humanoid) return 1;
  const TrackingImitator tracker_same(*same_humanoid), tracker_240(*default_humanoid);
  std::vector<double> zero(kEnvActionSize, 0.0);
  for (const Clip& clip : clips) {
    if (!env->reset(clip.motion, 0)) return 1;
    for (;;) {
      auto s = env->step(zero);
      if (!s) return 1;
      if (s->truncated) break;
    }
    print("env, zero action", clip, summarize(clip.motion, env->imitation(), skeleton));
    auto a = tracker_same.imitate(clip.motion);
    auto b = tracker_240.imitate(clip.motion);
    if (!a || !b) return 1;
    print("TrackingImitator same rate", clip, summarize(clip.motion, *a, skeleton));
    print("TrackingImitator 240 Hz", clip, summarize(clip.motion, *b, skeleton));
  }
  return 0;
}

// The first `count` clean clips of the default corpus, as make_corpus would write them.
Result<std::vector<motion::Motion>> clean_clips(int count) {
  const corpus::CorpusConfig config;
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  std::vector<motion::Motion> out;
  const int clips = config.tracks * config.dancers_per_track;
  for (int i = 0; i < clips && static_cast<int>(out.size()) < count; ++i) {
    auto plan = corpus::plan_clip(config, i);
    if (!plan) return std::unexpected(plan.error());
    if (!plan->artifacts.labels.empty()) continue;
    const corpus::Dance dance = corpus::synthesize_clip(*plan, skeleton, false);
    out.push_back(corpus::to_motion(dance.poses, dance.roots, config.fps));
  }
  return out;
}

struct Tally {
  std::vector<double> r_imit, distance;
  int failed = 0;
  double cpu_s = 0;
  void add(const Tracking& t) {
    r_imit.push_back(t.r_imit);
    distance.push_back(t.mean_distance);
    failed += t.failed_at >= 0 ? 1 : 0;
  }
  void print(const std::string& who) const {
    double r = 0, d = 0;
    for (size_t i = 0; i < r_imit.size(); ++i) {
      r += r_imit[i] / static_cast<double>(r_imit.size());
      d += distance[i] / static_cast<double>(r_imit.size());
    }
    std::printf(
        "  %-34s windows %3zu  r_imit %.4f  falls %3d  mean distance %6.1f mm  %.2f s CPU\n",
        who.c_str(), r_imit.size(), r, failed, 1e3 * d, cpu_s);
  }
};

int run_corpus(const std::vector<double>& rates, int count) {
  auto clips = clean_clips(count);
  if (!clips) {
    std::fprintf(stderr, "%s\n", clips.error().message.c_str());
    return 1;
  }
  std::vector<motion::Motion> windows;
  for (const motion::Motion& m : *clips)
    for (int start = 0; start + 150 <= m.frames(); start += 150)
      windows.push_back(motion::slice(m, start, 150));
  std::printf("%zu clean clips of the default corpus, %zu windows of 150 frames\n", clips->size(),
              windows.size());
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  for (double hz : rates) {
    HumanoidConfig h;
    h.timestep_s = 1.0 / hz;
    auto humanoid = make_humanoid(skeleton, h);
    if (!humanoid) return 1;
    const TrackingImitator tracker(*humanoid);
    Tally t;
    const double cpu0 = thread_cpu_s();
    for (const motion::Motion& w : windows) {
      auto im = tracker.imitate(w);
      if (!im) return 1;
      t.add(summarize(w, *im, skeleton));
    }
    t.cpu_s = thread_cpu_s() - cpu0;
    char name[64];
    std::snprintf(name, sizeof name, "TrackingImitator %g Hz (residual)", hz);
    t.print(name);
  }
  for (double hz : rates) {
    TrackingEnvConfig config;
    config.physics_hz = hz;
    auto humanoid = make_env_humanoid(skeleton, config);
    if (!humanoid) return 1;
    auto env = TrackingEnv::create(*humanoid, config);
    if (!env) return 1;
    const std::vector<double> zero(kEnvActionSize, 0.0);
    Tally t;
    const double cpu0 = thread_cpu_s();
    for (const motion::Motion& w : windows) {
      if (!env->reset(w, 0)) return 1;
      for (;;) {
        auto s = env->step(zero);
        if (!s) return 1;
        if (s->truncated) break;
      }
      t.add(summarize(w, env->imitation(), skeleton));
    }
    t.cpu_s = thread_cpu_s() - cpu0;
    char name[64];
    std::snprintf(name, sizeof name, "env %g Hz, zero action", hz);
    t.print(name);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3, corpus_clips = 6;
  std::vector<double> rates = {60, 120, 240};
  int first = 1;
  std::string mode = "hand";
  if (argc > 1 && argv[1][0] != '-') {
    mode = argv[1];
    first = 2;
  }
  for (int i = first; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--clips") {
      corpus_clips = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--repeats") {
      repeats = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--rates") {
      rates.clear();
      std::stringstream list(argv[i + 1]);
      for (std::string item; std::getline(list, item, ',');)
        rates.push_back(std::atof(item.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: env_bench [hand|corpus] [--repeats N] [--rates 60,120,240] "
                   "[--clips N]\n");
      return 2;
    }
  }
  mjcb_time = cpu_us;
  if (mode == "corpus") return run_corpus(rates, corpus_clips);
  if (mode != "hand") {
    std::fprintf(stderr, "unknown mode %s (hand or corpus)\n", mode.c_str());
    return 2;
  }
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::Motion dance = physics::testing::squat_dance(skeleton);
  const std::vector<Clip> clips = {
      {"squat dance", dance},
      {"squat dance x1.5", physics::testing::squat_dance(skeleton, 150, 1.5)},
      {"standing", physics::testing::standing(150, skeleton)},
      {"leaning 0.3 rad", physics::testing::leaning(skeleton, 150, 30, 0.3)},
  };
  for (double hz : rates)
    if (int rc = run_rate(hz, clips, repeats); rc != 0) return rc;
  return 0;
}
