// An actor's work in the policy job on one core (never run by ctest): environment steps per
// CPU second of this thread, physics + policy, and where the time goes.
//
//   policy_rollout_bench --model FILE --corpus DIR [--rollouts N] [--steps T]
//
// 1. collect_rollout (core/policy/rollout.hpp) exactly as an actor calls it: steps per CPU
//    second (thread CPU time, so other processes on the machine do not count, only the
//    cache and frequency they cost).
// 2. The same loop of steps taken apart, with the same policy and episodes from the same
//    reference clips: the policy's forward pass and sample (normalize, mean, sample, log-prob),
//    the environment's step, of which MuJoCo's own stage timers (mjcb_time: position,
//    velocity, actuation, acceleration, constraint; the integrator's update is left out, so
//    that share is a lower bound), and the resets onto a new start frame. Shares of the loop's
//    CPU time, with the policy's mean taken both ways (matrix-vector products, as
//    collect_rollout does, and the network's forward on one row), runs alternating.
// 3. MuJoCo's stages one by one (kinematics, inertia, collision, constraint making and
//    projection, velocity, actuation, acceleration, the constraint solver), with the contacts
//    and constraint rows of a physics step.
//
// Run: `nice build/bench/policy_rollout_bench --model models/policy-small.model --corpus corpus`.

#include <mujoco/mujoco.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <optional>
#include <string>

#include "bench/cpu_timers.hpp"
#include "core/control/policy_file.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "storage/corpus/references.hpp"

namespace {

using namespace dancerl;

using bench::cpu_us;
using bench::mujoco_us;
using bench::thread_cpu_s;

// MuJoCo's stages as its timers name them, in pipeline order.
constexpr int kStages[] = {mjTIMER_POS_KINEMATICS, mjTIMER_POS_INERTIA, mjTIMER_POS_COLLISION,
                           mjTIMER_POS_MAKE,       mjTIMER_POS_PROJECT, mjTIMER_VELOCITY,
                           mjTIMER_ACTUATION,      mjTIMER_ACCELERATION, mjTIMER_CONSTRAINT};
constexpr const char* kStageNames[] = {"kinematics", "inertia",  "collision",
                                       "constraint making", "constraint projection", "velocity",
                                       "actuation", "acceleration", "constraint solver"};
constexpr int kNumStages = sizeof(kStages) / sizeof(kStages[0]);

struct Split {
  double stage_s[kNumStages] = {};
  double contacts = 0, constraints = 0, physics_steps = 0;  // sums over physics steps
  double policy_s = 0, step_s = 0, mujoco_s = 0, reset_s = 0, total_s = 0;
  long steps = 0;
};

// The rollout loop's parts timed (the loop of collect_rollout without the bookkeeping of
// its output, which step 1 measures whole). single_row: the mean as collect_rollout takes it
// (matrix-vector products); otherwise through the network's forward over rows (sgemm on one
// row), as it did before.
Result<Split> timed_steps(physics::TrackingEnv& env, const policy::ActingPolicy& p,
                          const policy::PreparedReferences& refs, long steps, int episode_steps,
                          uint64_t seed, bool single_row) {
  Split s;
  control::Rng rng{seed, 0};
  typename control::GaussianPolicy<float>::Workspace ws;
  const std::span<const float> params(p.model.params);
  const nn::Index o = env.observation_size(), a = env.action_size();
  nn::Matrix<float> raw(1, o), action(1, a);
  std::vector<double> action_d(static_cast<size_t>(a));
  bool need_reset = true;
  int in_episode = 0;
  const double t_begin = thread_cpu_s();
  for (long t = 0; t < steps; ++t) {
    if (need_reset) {
      const double t0 = thread_cpu_s();
      const size_t clip = rng.next_below(refs.size());
      const int frames = refs.clips[clip]->frames();
      const int start =
          static_cast<int>(rng.next_below(static_cast<uint64_t>(std::max(1, frames - 1))));
      if (auto r = env.reset(refs.clips[clip], start); !r) return std::unexpected(r.error());
      s.reset_s += thread_cpu_s() - t0;
      need_reset = false;
      in_episode = 0;
    }
    const double t0 = thread_cpu_s();
    const auto& obs = env.observation();
    for (nn::Index j = 0; j < o; ++j) raw(0, j) = static_cast<float>(obs[j]);
    const nn::Matrix<float> normalized = p.model.obs_normalizer.normalize(raw);
    const nn::Matrix<float> mean =
        single_row ? p.mean_of_one(normalized, ws) : p.network.mean(params, normalized, ws);
    action = p.network.sample_around(params, mean, rng);
    volatile float lp = p.network.log_prob_around(params, mean, action)(0);
    (void)lp;
    for (nn::Index j = 0; j < a; ++j) action_d[j] = action(0, j);
    const double t1 = thread_cpu_s();
    const mjData* d = env.data();
    const double mj0 = mujoco_us(d);
    double stage0[kNumStages];
    for (int k = 0; k < kNumStages; ++k) stage0[k] = d->timer[kStages[k]].duration;
    const int n0 = d->timer[mjTIMER_VELOCITY].number;
    auto step = env.step(action_d);
    if (!step) return std::unexpected(step.error());
    s.mujoco_s += 1e-6 * (mujoco_us(d) - mj0);
    for (int k = 0; k < kNumStages; ++k)
      s.stage_s[k] += 1e-6 * (d->timer[kStages[k]].duration - stage0[k]);
    // The contacts and constraint rows of the step's last physics step, once per sub-step.
    const int substeps = d->timer[mjTIMER_VELOCITY].number - n0;
    s.physics_steps += substeps;
    s.contacts += static_cast<double>(substeps) * d->ncon;
    s.constraints += static_cast<double>(substeps) * d->nefc;
    const double t2 = thread_cpu_s();
    s.policy_s += t1 - t0;
    s.step_s += t2 - t1;
    need_reset = step->terminal || step->truncated || ++in_episode >= episode_steps;
  }
  s.total_s = thread_cpu_s() - t_begin;
  s.steps = steps;
  return s;
}

int run(const std::string& model_path, const std::string& corpus_dir, int rollouts, int steps) {
  auto model = control::load_policy_model(model_path);
  if (!model) return std::fprintf(stderr, "%s\n", model.error().message.c_str()), 1;
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::fprintf(stderr, "%s\n", corpus.error().message.c_str()), 1;
  auto clips = corpus::load_references(*corpus, corpus::Split::kTrain);
  if (!clips) return std::fprintf(stderr, "%s\n", clips.error().message.c_str()), 1;
  auto config = physics::env_config_from_layout(model->observation_layout);
  if (!config) return std::fprintf(stderr, "%s\n", config.error().message.c_str()), 1;
  auto humanoid = physics::make_env_humanoid(motion::make_skeleton(clips->height_m), *config);
  if (!humanoid) return std::fprintf(stderr, "%s\n", humanoid.error().message.c_str()), 1;
  auto env = physics::TrackingEnv::create(*humanoid, *config);
  if (!env) return std::fprintf(stderr, "%s\n", env.error().message.c_str()), 1;
  auto refs = policy::prepare_references(**humanoid, *clips);
  if (!refs) return std::fprintf(stderr, "%s\n", refs.error().message.c_str()), 1;
  const policy::ActingPolicy acting(*model);
  const policy::RolloutConfig rc{.steps = steps, .max_episode_steps = 300};

  std::printf(
      "policy %s (%lld observations, %lld actions), physics %.0f Hz, "
      "%zu training clips\n",
      model_path.c_str(), static_cast<long long>(model->config.observations),
      static_cast<long long>(model->config.actions), config->physics_hz, clips->size());
  const double t0 = thread_cpu_s();
  long total = 0;
  for (int k = 0; k < rollouts; ++k) {
    auto r = policy::collect_rollout(*env, acting, *refs, rc, 1000 + k);
    if (!r) return std::fprintf(stderr, "%s\n", r.error().message.c_str()), 1;
    total += r->steps();
  }
  const double cpu = thread_cpu_s() - t0;
  std::printf("collect_rollout: %d x %d steps, %.2f CPU s: %.0f steps per CPU second\n", rollouts,
              steps, cpu, total / cpu);

  // The loop taken apart, both ways of computing the mean, alternating in the order fast
  // slow, slow fast (best of 2 each), so that the machine's drift falls on both.
  std::optional<Split> fast, slow;
  for (int rep = 0; rep < 2; ++rep)
    for (bool single_row : {rep == 0, rep != 0}) {
      auto split = timed_steps(*env, acting, *refs, static_cast<long>(rollouts) * steps, 300, 77,
                               single_row);
      if (!split) return std::fprintf(stderr, "%s\n", split.error().message.c_str()), 1;
      std::optional<Split>& best = single_row ? fast : slow;
      if (!best || split->total_s < best->total_s) best = *split;
    }
  for (bool single_row : {true, false}) {
    const Split& s = single_row ? *fast : *slow;
    auto pct = [&](double x) { return 100.0 * x / s.total_s; };
    std::printf("the loop taken apart, the mean %s: %.0f steps per CPU second\n",
                single_row ? "as matrix-vector products (collect_rollout's)"
                           : "through the network's forward on one row",
                s.steps / s.total_s);
    std::printf("  policy (normalize, forward, sample, log-prob) %5.1f %%\n", pct(s.policy_s));
    std::printf("  environment step                              %5.1f %%\n", pct(s.step_s));
    std::printf("    of which MuJoCo's stage timers (lower bound) %5.1f %%\n", pct(s.mujoco_s));
    std::printf("  resets                                        %5.1f %%\n", pct(s.reset_s));
    std::printf("  rest (timers, loop)                           %5.1f %%\n",
                pct(s.total_s - s.policy_s - s.step_s - s.reset_s));
  }
  const Split& s = *fast;
  std::printf("MuJoCo's stages (%.0f physics steps, %.1f contacts and %.1f constraint rows a step):\n",
              s.physics_steps, s.contacts / s.physics_steps, s.constraints / s.physics_steps);
  for (int k = 0; k < kNumStages; ++k)
    std::printf("  %-22s %6.2f us a physics step  %5.1f %% of the loop\n", kStageNames[k],
                1e6 * s.stage_s[k] / s.physics_steps, 100.0 * s.stage_s[k] / s.total_s);
  std::printf("matrix-vector mean against the forward on one row: %.2fx the steps per CPU second\n",
              slow->total_s / fast->total_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model = "models/policy-small.model", corpus_dir = "corpus";
  int rollouts = 4, steps = 1024;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--model") {
      model = argv[i + 1];
    } else if (flag == "--corpus") {
      corpus_dir = argv[i + 1];
    } else if (flag == "--rollouts") {
      rollouts = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--steps") {
      steps = std::max(1, std::atoi(argv[i + 1]));
    } else {
      std::fprintf(stderr,
                   "usage: policy_rollout_bench [--model FILE] [--corpus DIR] [--rollouts N] "
                   "[--steps T]\n");
      return 2;
    }
  }
  mjcb_time = cpu_us;
  return run(model, corpus_dir, rollouts, steps);
}
