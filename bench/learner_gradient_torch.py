#!/usr/bin/python3
"""The PyTorch 1.13 peer of bench/learner_gradient.cpp: the learner's policy gradient
(eq. 4 of the paper, learner/rl_update.hpp) over the chains the C++ side dumped
(learner_gradient --dump DIR), computed batched with torch.autograd on the same model
(tests/diffusion/torch_reference.py), float32 on the CPU:

  J = (1/B) sum_s A_s sum_k log p(x_{k+1,s} | x_{k,s}, c_s),
  x0 = clamp(u + w (c - u), -1, 1),  mean = c_x0 x0 + c_xt x_t,
  log p = -|x_{k+1} - mean|^2 / (2 sigma^2 n) - log sigma - log(2 pi) / 2    (n = F*151)

The music is encoded once per sample (a leaf whose gradient is accumulated over every step,
then pushed through the encoder once, as the C++ side does); the denoiser runs on batches of
--batch sequences: steps of several chains, the conditional and unconditional pass of each.

  learner_gradient_torch.py DIR [--batch N] [--reps N]

Prints "torch KEY VALUE": s_per_sample, cpu_s_per_sample (process CPU time), objective,
gradient_norm, max_rel_diff (|g_torch - g_cpp| / max |g_cpp|), peak_rss_mb, threads.
"""

import math
import os
import resource
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "diffusion"))
import torch_reference as ref  # noqa: E402

FRAMES = 150
CONFIG = dict(frames=FRAMES, motion_channels=151, music_channels=35, music_encoder_layers=2,
              time_hidden_multiplier=4, width=128, layers=4, heads=4, feedforward=256)


def load(folder):
    samples, steps, guidance, chunk = open(f"{folder}/config.txt").read().split()
    samples, steps, guidance = int(samples), int(steps), float(guidance)
    model = ref.DanceDecoder(CONFIG)
    flat = torch.from_numpy(np.fromfile(f"{folder}/params.f32", dtype="<f4"))
    ref.load_flat(model, ref.read_manifest(f"{folder}/manifest.txt"), flat)
    latents = torch.from_numpy(np.fromfile(f"{folder}/latents.f32", dtype="<f4")).reshape(
        samples, steps + 1, FRAMES, 151)
    music = torch.from_numpy(np.fromfile(f"{folder}/music.f32", dtype="<f4")).reshape(
        samples, FRAMES, 35)
    advantages = torch.from_numpy(np.fromfile(f"{folder}/advantages.f64", dtype="<f8"))
    coefficients = [tuple(float(v) for v in line.split()) for line in open(f"{folder}/steps.txt")]
    grads = np.fromfile(f"{folder}/grads.f32", dtype="<f4")
    return model, latents, music, advantages, coefficients, guidance, grads


def policy_gradient(model, latents, music, advantages, coefficients, guidance, batch):
    """J and its gradient (in the parameters' .grad)."""
    model.zero_grad(set_to_none=False)
    samples, steps = latents.shape[0], latents.shape[1] - 1
    n = FRAMES * 151
    tokens, hidden = model.encode_music(music, torch.ones(samples, dtype=torch.bool))
    tokens_leaf = tokens.detach().requires_grad_(True)
    hidden_leaf = hidden.detach().requires_grad_(True)
    null_tokens = model.null_cond_embed[None]
    null_hidden = model.null_cond_hidden
    # Every (sample, step) pair, taken `batch / 2` at a time (two passes each).
    pairs = [(s, k) for s in range(samples) for k in range(steps)]
    per = max(1, batch // 2)
    objective = 0.0
    for begin in range(0, len(pairs), per):
        group = pairs[begin:begin + per]
        s_idx = torch.tensor([s for s, _ in group])
        k_idx = torch.tensor([k for _, k in group])
        m = len(group)
        x_t = latents[s_idx, k_idx]
        x_prev = latents[s_idx, k_idx + 1]
        t = torch.tensor([int(coefficients[k][0]) for _, k in group])
        c_x0 = torch.tensor([coefficients[k][1] for _, k in group])[:, None, None]
        c_xt = torch.tensor([coefficients[k][2] for _, k in group])[:, None, None]
        sigma = torch.tensor([coefficients[k][3] for _, k in group], dtype=torch.float64)
        tok = torch.cat((tokens_leaf[s_idx], null_tokens.expand(m, -1, -1)), dim=0)
        hid = torch.cat((hidden_leaf[s_idx], null_hidden.expand(m, -1)), dim=0)
        out = model.denoise(torch.cat((x_t, x_t)), torch.cat((t, t)), tok, hid)
        cond, uncond = out[:m], out[m:]
        x0 = torch.clamp(uncond + guidance * (cond - uncond), -1, 1)
        mean = c_x0 * x0 + c_xt * x_t
        squared = ((x_prev - mean) ** 2).sum(dim=(1, 2)).double()
        log_p = -squared / (2 * sigma ** 2 * n) - torch.log(sigma) - 0.5 * math.log(2 * math.pi)
        j = (advantages[s_idx] * log_p).sum() / samples
        j.backward()
        objective += j.item()
    torch.autograd.backward((tokens, hidden), (tokens_leaf.grad, hidden_leaf.grad))
    return objective


def main():
    folder = sys.argv[1]
    batch = int(sys.argv[sys.argv.index("--batch") + 1]) if "--batch" in sys.argv else 32
    reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 2
    torch.set_num_threads(int(os.environ.get("DANCERL_BENCH_THREADS", "2")))
    model, latents, music, advantages, coefficients, guidance, cpp_grads = load(folder)
    samples = latents.shape[0]
    best_wall = best_cpu = math.inf
    for r in range(reps + 1):  # r = 0: the warm-up
        start, start_cpu = time.perf_counter(), time.process_time()
        objective = policy_gradient(model, latents, music, advantages, coefficients, guidance,
                                    batch)
        if r > 0:
            best_cpu = min(best_cpu, time.process_time() - start_cpu)
            best_wall = min(best_wall, time.perf_counter() - start)
    # The gradient in the C++ flat layout (tensors at their manifest offsets, padding zero).
    g = np.zeros_like(cpp_grads, dtype=np.float64)
    named = dict(model.named_parameters())
    for name, offset, rows, cols in ref.read_manifest(f"{folder}/manifest.txt"):
        g[offset:offset + rows * cols] = named[name].grad.reshape(-1).double().numpy()
    scale = np.abs(cpp_grads).max()
    print(f"torch threads {torch.get_num_threads()}")
    print(f"torch batch {batch}")
    print(f"torch s_per_sample {best_wall / samples:.4f}")
    print(f"torch cpu_s_per_sample {best_cpu / samples:.4f}")
    print(f"torch objective {objective:.6g}")
    print(f"torch gradient_norm {np.linalg.norm(g):.6g}")
    print(f"torch max_rel_diff {np.abs(g - cpp_grads).max() / scale:.3g}")
    print(f"torch peak_rss_mb {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.1f}")


if __name__ == "__main__":
    main()
