// `dancerl pretrain --corpus DIR --out FILE [--preset small] [--steps N] [--resume]`.

#include <csignal>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "core/common/progress.hpp"
#include "learner/pretrain.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }

int run_pretrain(const learner::PretrainOptions& options) {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::unique_ptr<Progress> progress;
  int64_t first = -1;
  double loss_ema = 0;
  const auto result = learner::pretrain(
      options, &g_stop,
      [&](int64_t step, int64_t steps, const diffusion::LossTerms& loss, double lr) {
        if (first < 0) {
          first = step - 1;
          progress = std::make_unique<Progress>("pretrain", static_cast<size_t>(steps - first), 2.0);
          loss_ema = loss.total;
        }
        if (std::isfinite(loss.total)) loss_ema = 0.98 * loss_ema + 0.02 * loss.total;
        char detail[160];
        std::snprintf(detail, sizeof detail, "step %lld/%lld  loss %.4f  lr %.2e",
                      static_cast<long long>(step), static_cast<long long>(steps), loss_ema, lr);
        progress->update(static_cast<size_t>(step - first), detail);
      });
  if (!result) return report(result.error());
  if (progress && !result->interrupted) progress->finish();
  if (first < 0) {  // no step ran
    std::printf("%s: at step %lld of %lld already, nothing to train%s\n", options.out.c_str(),
                static_cast<long long>(result->step), static_cast<long long>(options.steps),
                result->interrupted ? " (stopped)" : "");
    return result->interrupted ? 130 : 0;
  }
  char held_out[64] = "no held-out windows";
  if (result->validation.total != 0)
    std::snprintf(held_out, sizeof held_out, "held-out loss %.4f", result->validation.total);
  std::printf("%s: step %lld, train loss %.4f (recon %.4f, vel %.4f, FK %.4f, foot %.4f), "
              "%s, %.0f s%s\n",
              options.out.c_str(), static_cast<long long>(result->step), result->train.total,
              result->train.recon, result->train.velocity, result->train.fk, result->train.foot,
              held_out, result->seconds,
              result->interrupted ? "; interrupted: --resume continues" : "");
  return result->interrupted ? 130 : 0;
}

}  // namespace

void add_pretrain_commands(CLI::App& app) {
  auto options = std::make_shared<learner::PretrainOptions>();
  CLI::App* cmd = app.add_subcommand(
      "pretrain",
      "Pre-train the diffusion model on a corpus's training split (checkpointed; Ctrl-C "
      "saves, --resume continues bit for bit)");
  cmd->add_option("--corpus", options->corpus_dir, "Corpus folder (dancerl corpus make)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", options->out, "Checkpoint file to write (and --resume)")->required();
  cmd->add_option("--preset", options->preset, "Model size: tiny, small or edge")
      ->capture_default_str();
  cmd->add_option("--steps", options->steps, "Total optimizer steps of the run")
      ->capture_default_str();
  cmd->add_option("--batch", options->batch, "5 s windows per step")->capture_default_str();
  cmd->add_flag("--resume", options->resume, "Continue the run saved in --out");
  cmd->add_option("--init", options->init,
                  "Start a new run from this model's weights (e.g. models/base-small.ckpt): fresh "
                  "optimizer, EMA and schedule")
      ->check(CLI::ExistingFile);
  cmd->add_option("--threads", options->threads, "Worker threads (results depend on it)")
      ->check(cli::range(1, cli::kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed of a new run")->capture_default_str();
  cmd->add_option("--checkpoint-every", options->checkpoint_every, "Steps between checkpoints")
      ->capture_default_str();
  cmd->add_option("--lr", options->learning_rate, "Peak learning rate (AdamW)")
      ->capture_default_str();
  cmd->add_option("--warmup", options->warmup_steps, "Linear warm-up steps")->capture_default_str();
  cmd->add_option("--final-lr-fraction", options->final_lr_fraction,
                  "Cosine decay ends at this fraction of --lr")
      ->capture_default_str();
  cmd->add_option("--validation-windows", options->validation_windows,
                  "Held-out test windows for the validation loss")
      ->capture_default_str();
  cmd->add_option("--log", options->log_csv, "Append a CSV line per checkpoint to this file");
  on_run(cmd, [options] { return run_pretrain(*options); });
}

}  // namespace dancerl::cli
