#pragma once
// `dancerl pretrain`: trains the denoiser on the training split of a corpus (EDGE's
// pre-training) and keeps a resumable checkpoint. Every step draws its batch of windows
// from (seed, step) alone, and the trainer's own draws are counter-based too, so a run
// stopped and resumed is bit-identical to one that never stopped (same thread count).

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/common/error.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/loss.hpp"

namespace dancerl::learner {

struct PretrainOptions {
  std::string corpus_dir;
  std::string out;               // the checkpoint, rewritten every checkpoint_every steps
  std::string preset = "small";  // tiny, small, edge
  int64_t steps = 20000;         // total optimizer steps of the run (a resumed run included)
  int batch = 16;                // 5 s windows per step
  bool resume = false;           // continue `out` (an error when it does not exist)
  // A new run that starts from these weights (a weights-only model such as
  // models/base-small.ckpt, or any checkpoint's sampling weights) and their normalizers,
  // with a fresh optimizer, EMA and schedule: how training continues from a shipped model.
  std::string init;
  int threads = 2;
  uint64_t seed = 1;
  int64_t checkpoint_every = 250;  // steps; also when stopped by a signal and at the end
  // Learning rate: linear warm-up over `warmup_steps`, then a cosine decay from
  // `learning_rate` to `final_lr_fraction` of it at `steps`.
  double learning_rate = 4e-4;
  int64_t warmup_steps = 500;
  double final_lr_fraction = 0.1;
  int validation_windows = 64;  // test-split windows for the held-out loss (0: none)
  std::string log_csv;          // optional: one line per checkpoint appended
};

struct PretrainReport {
  int64_t step = 0;                  // optimizer steps in the checkpoint
  diffusion::LossTerms train;        // mean over the last checkpoint interval
  diffusion::LossTerms validation;   // held-out loss (EMA weights) at the last checkpoint
  double seconds = 0;                // wall time of this invocation
  bool interrupted = false;          // stopped by `stop` (the checkpoint is saved)
};

// What the loop reports every step (for a progress line).
using PretrainProgress =
    std::function<void(int64_t step, int64_t steps, const diffusion::LossTerms& loss, double lr)>;

// Learning rate at optimizer step `step` (0-based) of the schedule above.
double pretrain_learning_rate(const PretrainOptions& options, int64_t step);

// Runs until options.steps or until `stop` becomes true (checked between steps).
Result<PretrainReport> pretrain(const PretrainOptions& options, const std::atomic<bool>* stop = nullptr,
                                const PretrainProgress& progress = {});

}  // namespace dancerl::learner
