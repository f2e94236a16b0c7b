#!/usr/bin/python3
"""The PyTorch 1.13 peer of bench/diffusion_bench.cpp: the same denoiser
(tests/diffusion/torch_reference.py, the module the C++ model is tested against), float32,
on the CPU, timed the same way (best of N runs after a warm-up, wall-clock and CPU time of the thread).

Run by bench/diffusion_vs_torch.sh, which selects Debian's OpenBLAS (libopenblas0-pthread)
as libblas.so.3 for this process and unsets OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE so that
OpenBLAS picks its own kernel for the CPU; the kernel that ran is printed.

Prints "torch KEY VALUE" lines: KEY is {small,edge}_b{1,8}_{fwd,fwdbwd}_{ms,cpu_ms},
{small,edge}_dance_{s,cpu_s} (one 5 s dance, 50 guided DDIM steps, w = 2, eta = 1), gemm_gflops
(1024^3 float product), threads, blas, corename.
"""

import ctypes
import math
import os
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "diffusion"))
import torch_reference as ref  # noqa: E402

PRESETS = {
    "small": dict(width=128, layers=4, heads=4, feedforward=256),
    "edge": dict(width=512, layers=8, heads=8, feedforward=1024),
}
FRAMES = 150


def config(preset):
    c = dict(frames=FRAMES, motion_channels=151, music_channels=35, music_encoder_layers=2,
             time_hidden_multiplier=4)
    c.update(PRESETS[preset])
    return c


def best_ms(fn, reps, warmup=2):
    """Best wall-clock and best CPU time of this thread (1 thread: torch runs its kernels on
    the calling thread), in ms."""
    for _ in range(warmup):
        fn()
    wall = cpu = math.inf
    for _ in range(reps):
        start, start_cpu = time.perf_counter(), time.thread_time()
        fn()
        cpu = min(cpu, time.thread_time() - start_cpu)
        wall = min(wall, time.perf_counter() - start)
    return wall * 1e3, cpu * 1e3


def blas_info():
    """The BLAS library this process mapped and, for OpenBLAS, its kernel (corename)."""
    path = ""
    with open("/proc/self/maps") as maps:
        for line in maps:
            if "blas" in line and ".so" in line:
                path = line.split()[-1]
                break
    corename = "n/a"
    if path:
        lib = ctypes.CDLL(path)
        if hasattr(lib, "openblas_get_corename"):
            lib.openblas_get_corename.restype = ctypes.c_char_p
            corename = lib.openblas_get_corename().decode()
    return os.path.realpath(path) if path else "none", corename


def init(model, seed):
    torch.manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0.0, 0.02)


def cosine_alpha_bar(steps=1000, s=0.008, max_beta=0.999):
    f = lambda t: math.cos((t / steps + s) / (1 + s) * math.pi / 2) ** 2  # noqa: E731
    bar, out = 1.0, []
    for i in range(steps):
        beta = min(1 - f(i + 1) / f(i), max_beta)
        bar *= 1 - beta
        out.append(bar)
    return out


def dance(model, music, steps=50, guidance=2.0, eta=1.0, seed=0):
    """One guided DDIM dance as core/diffusion's Sampler: the music encoded once, both passes
    as one batch of 2 (conditional, unconditional), x0 = clamp(u + w (c - u))."""
    alpha_bar = cosine_alpha_bar()
    grid = [round(999 - k * 999 / steps) for k in range(steps + 1)]
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        tokens, hidden = model.encode_music(music, torch.tensor([True]))
        w = model.width
        null_tokens = model.null_cond_embed[None]
        null_hidden = model.null_cond_hidden
        tokens2 = torch.cat((tokens, null_tokens), dim=0)
        hidden2 = torch.cat((hidden, null_hidden.expand(1, w)), dim=0)
        x = torch.randn(1, FRAMES, 151, generator=gen)
        for k in range(steps):
            t, t_prev = grid[k], grid[k + 1]
            a_t, a_prev = alpha_bar[t], alpha_bar[t_prev]
            out = model.denoise(x.expand(2, -1, -1), torch.tensor([t, t]), tokens2, hidden2)
            cond, uncond = out[:1], out[1:]
            x0 = torch.clamp(uncond + guidance * (cond - uncond), -1, 1)
            eps = (x - math.sqrt(a_t) * x0) / math.sqrt(1 - a_t)
            sigma = eta * math.sqrt((1 - a_prev) / (1 - a_t) * (1 - a_t / a_prev))
            mean = math.sqrt(a_prev) * x0 + math.sqrt(1 - a_prev - sigma ** 2) * eps
            x = mean + sigma * torch.randn(x.shape, generator=gen)
    return x


def main():
    threads = int(os.environ.get("DANCERL_BENCH_THREADS", "1"))
    torch.set_num_threads(threads)
    quick = "--quick" in sys.argv
    blas, corename = blas_info()
    print(f"torch version {torch.__version__}")
    print(f"torch threads {torch.get_num_threads()}")
    print(f"torch blas {blas}")
    print(f"torch corename {corename}")

    a = torch.randn(1024, 1024)
    b = torch.randn(1024, 1024)
    ms = best_ms(lambda: torch.mm(a, b), 3 if quick else 10)[1]
    print(f"torch gemm_gflops {2 * 1024 ** 3 / (ms * 1e-3) / 1e9:.1f}")

    for preset in ("small", "edge"):
        c = config(preset)
        model = ref.DanceDecoder(c)
        init(model, 1)
        for batch in (1, 8):
            gen = torch.Generator().manual_seed(batch)
            x_t = torch.randn(batch, FRAMES, 151, generator=gen)
            music = torch.randn(batch, FRAMES, 35, generator=gen)
            t = torch.tensor([(97 * i + 13) % 1000 for i in range(batch)])
            keep = torch.tensor([True] * batch)
            weights = torch.randn(batch, FRAMES, 151, generator=gen)
            reps = 2 if quick else (10 if preset == "small" else 3 if batch == 1 else 2)

            def forward():
                with torch.no_grad():
                    model(x_t, t, music, keep)

            def forward_backward():
                model.zero_grad(set_to_none=False)
                (model(x_t, t, music, keep) * weights).sum().backward()

            # One backward first: glibc's malloc raises its mmap threshold once large blocks
            # are freed, and until then every no-grad forward pays page faults for its
            # attention tensors (measured: 2-6x slower at small batch 8).
            forward_backward()
            for name, fn in (("fwd", forward), ("fwdbwd", forward_backward)):
                wall, cpu = best_ms(fn, reps)
                print(f"torch {preset}_b{batch}_{name}_ms {wall:.2f}")
                print(f"torch {preset}_b{batch}_{name}_cpu_ms {cpu:.2f}")
        music = torch.randn(1, FRAMES, 35, generator=torch.Generator().manual_seed(7))
        steps = 5 if quick else 50
        start, start_cpu = time.perf_counter(), time.thread_time()
        dance(model, music, steps=steps)
        print(f"torch {preset}_dance_s {(time.perf_counter() - start) * 50 / steps:.3f}")
        print(f"torch {preset}_dance_cpu_s {(time.thread_time() - start_cpu) * 50 / steps:.3f}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
