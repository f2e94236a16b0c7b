# bench/: benchmarks that print ratios measured side by side in one run

# core/nn: GFLOP/s of the layers against plain Eigen products of the same shapes.
dancerl_bench(nn_bench SOURCES nn_bench.cpp DEPS dancerl_nn)
# core/diffusion: the whole denoiser and a guided DDIM dance (bench/diffusion_vs_torch.sh).
dancerl_bench(diffusion_bench SOURCES diffusion_bench.cpp DEPS dancerl_diffusion)
# Does the base model dance? Foot height, joint speed, contact ratio, BAS of its samples.
dancerl_bench(base_model_stats SOURCES base_model_stats.cpp DEPS dancerl_diffusion dancerl_corpus dancerl_metrics)
# core/physics: scoring one 5 s clip vs sampling it with the small denoiser; the corpus AUC and
# what separates its artifact windows (study).
dancerl_bench(physics_bench SOURCES physics_bench.cpp physics_bench_corpus.cpp physics_bench_study.cpp DEPS dancerl_physics dancerl_policy dancerl_diffusion dancerl_synthesis)
# The learner's --skip-final-steps: the policy gradient's noise and signal per band of DDIM steps.
dancerl_bench(gradient_noise SOURCES gradient_noise.cpp DEPS dancerl_physics dancerl_diffusion dancerl_corpus)
# The paper's table (bench/paper_tables.sh runs the fine-tuning, then this).
dancerl_bench(paper_tables SOURCES paper_tables.cpp
  DEPS dancerl_physics dancerl_policy dancerl_diffusion dancerl_corpus dancerl_evaluation dancerl_learner CLI11::CLI11)
# core/physics: the tracking environment's control steps per second and zero-action tracking
# at 60, 120 and 240 Hz physics (the physics tests' hand-made motions; corpus clips made in memory).
dancerl_bench(env_bench SOURCES env_bench.cpp ../tests/physics/test_motions.cpp
  DEPS dancerl_physics dancerl_synthesis)
# learner/rl_update: seconds per sample of the policy gradient, small preset, 50 guided steps
# (bench/learner_gradient.sh runs it beside PyTorch computing the same gradient).
dancerl_bench(learner_gradient SOURCES learner_gradient.cpp DEPS dancerl_learner dancerl_diffusion)
# The policy job's actor on one core: steps per CPU second of collect_rollout, and the shares
# of the policy, the environment step, MuJoCo and the resets (bench/policy_throughput.sh).
dancerl_bench(policy_rollout_bench SOURCES policy_rollout_bench.cpp DEPS dancerl_policy dancerl_corpus)
dancerl_bench(policy_update_bench SOURCES policy_update_bench.cpp DEPS dancerl_policy dancerl_corpus)
