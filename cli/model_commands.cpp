// `dancerl model info FILE` and `dancerl model export FILE --out OUT`: what a model file
// holds, and its weights-only form (the weights it samples with, no optimizer state) — how
// models/base-small.ckpt was made from the pre-training checkpoint, and how a fine-tuned
// model leaves its learner state to be shared. FILE is a `dancerl pretrain` checkpoint or a
// learner state (runs/RUN/learner.state).

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "learner/rl_state.hpp"

namespace dancerl::cli {
namespace {

struct ModelArgs {
  std::string in, out;
  bool force = false;
};

int run_info(const ModelArgs& a) {
  const auto ck = learner::load_model(a.in);
  if (!ck) return report(ck.error());
  std::printf("%s: %s\n", a.in.c_str(), diffusion::describe(ck->config).c_str());
  std::printf("parameters   %zu (%.1f MB as float32)\n", ck->state.params.size(),
              static_cast<double>(ck->state.params.size()) * 4 / 1e6);
  std::printf("step         %lld\n", static_cast<long long>(ck->state.step));
  std::printf("optimizer    %s\n", ck->state.adam.m.empty() ? "none (weights only)" : "Adam moments");
  std::printf("EMA weights  %s\n", ck->state.ema.empty() ? "none (samples with the parameters)" : "yes (samples with them)");
  std::printf("music norm   %s\n", ck->music_normalizer.channels() > 0 ? "yes" : "none (raw features)");
  return 0;
}

int run_export(const ModelArgs& a) {
  const auto ck = learner::load_model(a.in);
  if (!ck) return report(ck.error());
  if (std::filesystem::exists(a.out) && !a.force)
    return report(Error{a.out + ": exists already (pass --force to replace it)"});
  const diffusion::Checkpoint out = learner::weights_only(*ck);
  if (auto saved = diffusion::save_checkpoint(a.out, out); !saved) return report(saved.error());
  std::printf("%s -> %s: weights only, step %lld, %.1f MB\n", a.in.c_str(), a.out.c_str(),
              static_cast<long long>(out.state.step),
              static_cast<double>(std::filesystem::file_size(a.out)) / 1e6);
  return 0;
}

}  // namespace

void add_model_commands(CLI::App& app) {
  CLI::App* model = app.add_subcommand(
      "model", "Inspect a model file or export its weights-only form (for sharing a model)");
  model->require_subcommand(1);
  auto a = std::make_shared<ModelArgs>();
  CLI::App* info = model->add_subcommand("info", "Config, size, step and what state a model file holds");
  info->add_option("FILE", a->in, "a dancerl pretrain checkpoint or a learner state")
      ->required()
      ->check(readable_file());
  on_run(info, [a] { return run_info(*a); });
  CLI::App* exp = model->add_subcommand(
      "export", "Write the weights it samples with (the EMA when there is one) as a weights-only checkpoint");
  exp->add_option("FILE", a->in, "a dancerl pretrain checkpoint or a learner state")
      ->required()
      ->check(readable_file());
  exp->add_option("--out", a->out, "the weights-only checkpoint to write")->required();
  exp->add_flag("--force", a->force, "replace --out if it exists");
  on_run(exp, [a] { return run_export(*a); });
}

}  // namespace dancerl::cli
