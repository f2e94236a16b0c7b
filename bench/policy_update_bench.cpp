// The policy learner's update (policy::train_iteration: GAE, PPO's minibatch epochs, the
// discriminator's steps, the normalizers) on one and on two OpenBLAS threads, side by side in
// one run (never run by ctest).
//
//   policy_update_bench [--corpus DIR] [--rollouts N] [--steps T] [--reps R]
//
// A new run's state with the shipped networks' sizes (policy 512-256, value 256-128,
// discriminator 256-128) on the corpus's training clips at the default physics, N rollouts of
// T steps collected once with it (2 threads), then R repeats of the same iteration from copies
// of that state with TrainerConfig::update_threads 1 and 2 (in the order 1 2, 2 1, ...): wall seconds of each
// (best of R), the ratio, and how far apart the two versions' policy parameters end (the
// threads associate the products' sums differently).
//
// Run: `nice build/bench/policy_update_bench --corpus corpus`.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/nn/gemm.hpp"
#include "core/policy/serial_trainer.hpp"
#include "core/policy/trainer.hpp"
#include "storage/corpus/references.hpp"

namespace {

using namespace dancerl;

int fail(const std::string& message) {
  std::fprintf(stderr, "policy_update_bench: %s\n", message.c_str());
  return 1;
}

int run(const std::string& corpus_dir, int rollouts, int steps, int reps) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return fail(corpus.error().message);
  auto clips = corpus::load_references(*corpus, corpus::Split::kTrain);
  if (!clips) return fail(clips.error().message);
  auto real = policy::reference_transitions(*clips);
  if (!real) return fail(real.error().message);
  const physics::TrackingEnvConfig env_config;
  auto state = policy::new_training_state(policy::NetworkConfig{}, env_config, *clips, *real, 1);
  if (!state) return fail(state.error().message);
  auto humanoid = physics::make_env_humanoid(motion::make_skeleton(clips->height_m), env_config);
  if (!humanoid) return fail(humanoid.error().message);
  auto prepared = policy::prepare_references(**humanoid, *clips);
  if (!prepared) return fail(prepared.error().message);
  const policy::RolloutConfig rc{.steps = steps, .max_episode_steps = 300};
  auto batch = policy::collect_rollouts(*state, *humanoid, env_config, *prepared, rc, rollouts, 2);
  if (!batch) return fail(batch.error().message);
  std::printf("policy update of %d x %d steps, OpenBLAS kernel %s, %d repeats\n", rollouts, steps,
              nn::blas_kernel(), reps);

  double best[3] = {1e30, 1e30, 1e30};
  control::TrainingState after[3];
  for (int rep = 0; rep < reps; ++rep)
    for (int threads : {1 + rep % 2, 2 - rep % 2}) {  // 1 2, 2 1, 1 2, ...
      policy::TrainerConfig config;
      config.update_threads = threads;
      control::TrainingState s = *state;
      const auto t0 = std::chrono::steady_clock::now();
      auto stats = policy::train_iteration(config, s, *batch, *real);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!stats) return fail(stats.error().message);
      std::printf("  %d thread%s: %.3f s\n", threads, threads == 1 ? " " : "s", wall);
      best[threads] = std::min(best[threads], wall);
      after[threads] = std::move(s);
    }
  double max_rel = 0;
  const auto& p1 = after[1].policy.params;
  const auto& p2 = after[2].policy.params;
  for (size_t i = 0; i < p1.size(); ++i)
    max_rel = std::max(max_rel, std::abs(static_cast<double>(p1[i]) - p2[i]) /
                                    std::max(1e-3, std::abs(static_cast<double>(p1[i]))));
  std::printf("best: 1 thread %.3f s, 2 threads %.3f s: %.2fx\n", best[1], best[2],
              best[1] / best[2]);
  std::printf("policy parameters after the iteration, 2 threads against 1: max relative difference "
              "%.2e (denominator at least 1e-3)\n",
              max_rel);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string corpus_dir = "corpus";
  int rollouts = 8, steps = 1024, reps = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--corpus") {
      corpus_dir = argv[i + 1];
    } else if (flag == "--rollouts") {
      rollouts = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--steps") {
      steps = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--reps") {
      reps = std::max(1, std::atoi(argv[i + 1]));
    } else {
      std::fprintf(stderr,
                   "usage: policy_update_bench [--corpus DIR] [--rollouts N] [--steps T] "
                   "[--reps R]\n");
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr, "policy_update_bench: %s needs a value\n", argv[argc - 1]);
    return 2;
  }
  return run(corpus_dir, rollouts, steps, reps);
}
