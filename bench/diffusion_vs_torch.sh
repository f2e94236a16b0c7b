#!/usr/bin/env bash
# The denoiser against PyTorch 1.13 on the CPU, side by side in one run, 1 thread each:
# forward and forward+backward (small, edge; batch 1, 8), one guided DDIM dance (50 steps,
# w = 2) per preset, GFLOP/s against a 1024^3 GEMM, and the time and peak memory of one 5 s
# small dance (its own process).
#
#   bench/diffusion_vs_torch.sh [BUILD_DIR] [--quick]      (BUILD_DIR default: build)
#
# PyTorch runs at its best: Debian's OpenBLAS (libopenblas0-pthread, deploy/install-deps.sh)
# as libblas.so.3, selected for the torch process alone through LD_LIBRARY_PATH (the system's
# alternatives are left as they are). The C++ side's large products run on the same
# OpenBLAS, one thread per call (core/nn/gemm.hpp). OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are unset for both
# processes so OpenBLAS picks its own kernel for this CPU in each; both kernels are printed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="build"
quick=""
for arg in "$@"; do
  case "$arg" in
    --quick) quick="--quick" ;;
    *) build="$arg" ;;
  esac
done
bench="$build/bench/diffusion_bench"
openblas_dir=/usr/lib/x86_64-linux-gnu/openblas-pthread
[ -x "$bench" ] || { echo "no $bench: cmake --build $build --target diffusion_bench" >&2; exit 1; }
[ -e "$openblas_dir/libblas.so.3" ] ||
  { echo "no $openblas_dir/libblas.so.3: apt-get install libopenblas0-pthread" >&2; exit 1; }

export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 DANCERL_BENCH_THREADS=1
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "# $(date -u +%Y-%m-%dT%H:%MZ)  $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "$(getconf _NPROCESSORS_ONLN) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
own_kernel=(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE)
echo "# C++:   ${own_kernel[*]} $bench --threads 1 $quick"
"${own_kernel[@]}" "$bench" --threads 1 $quick | tee "$out/cpp.txt" >&2
echo "# C++:   ${own_kernel[*]} $bench --memory"
"${own_kernel[@]}" "$bench" --memory | tee "$out/memory.txt" >&2
echo "# torch: env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE LD_LIBRARY_PATH=$openblas_dir" \
     "/usr/bin/python3 $here/diffusion_torch.py $quick"
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE LD_LIBRARY_PATH="$openblas_dir" \
  /usr/bin/python3 "$here/diffusion_torch.py" $quick | tee "$out/torch.txt" >&2
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

# Reference: PyTorch figures measured uncontended on this kind of machine (AMD EPYC, 1 thread).
awk '
  FNR == 1 { file++ }
  file <= 2 { cpp[$2] = $3; next }
  { torch[$2] = $3; if ($2 == "corename" || $2 == "blas" || $2 == "version") info[$2] = $3 }
  END {
    ref["small_b1_fwd_ms"] = 17; ref["small_b1_fwdbwd_ms"] = 49
    ref["edge_b1_fwd_ms"] = 96; ref["edge_b1_fwdbwd_ms"] = 278
    ref["small_dance_s"] = 1.5; ref["edge_dance_s"] = 8.2
    printf "\ntorch %s, BLAS %s, OpenBLAS kernel %s (C++: %s); 1 thread each; best of N runs;\n" \
           "ratio = torch time / C++ time (> 1: C++ faster); %%GEMM: C++ GFLOP/s (CPU time) " \
           "over its 1024^3 OpenBLAS GEMM\n",
           info["version"], info["blas"], info["corename"], cpp["blas_kernel"]
    printf "%-20s %9s %9s %7s | %9s %9s %7s | %6s %6s\n", "", "C++ wall", "torch", "ratio",
           "C++ CPU", "torch", "ratio", "ref.", "C++"
    printf "%-20s %9s %9s %7s | %9s %9s %7s | %6s %6s\n", "(ms, dance: s)", "", "", "t/C++",
           "", "", "t/C++", "torch", "%GEMM"
    n = split("small_b1_fwd small_b1_fwdbwd small_b8_fwd small_b8_fwdbwd " \
              "edge_b1_fwd edge_b1_fwdbwd edge_b8_fwd edge_b8_fwdbwd small_dance edge_dance",
              keys, " ")
    for (i = 1; i <= n; i++) {
      k = keys[i]
      dance = (k ~ /dance/)
      wk = dance ? k "_s" : k "_ms"
      ck = dance ? k "_cpu_s" : k "_cpu_ms"
      g = ((k "_gemm_pct") in cpp) ? cpp[k "_gemm_pct"] "%" : "-"
      r = (wk in ref) ? ref[wk] : "-"
      rw = (cpp[wk] > 0 && torch[wk] > 0) ? sprintf("%.2f", torch[wk] / cpp[wk]) : "-"
      rc = (cpp[ck] > 0 && torch[ck] > 0) ? sprintf("%.2f", torch[ck] / cpp[ck]) : "-"
      printf "%-20s %9s %9s %7s | %9s %9s %7s | %6s %6s\n", k, cpp[wk], torch[wk], rw, cpp[ck],
             torch[ck], rc, r, g
    }
    printf "1024^3 GEMM GFLOP/s (CPU time): C++/OpenBLAS %s (Eigen %s), torch/OpenBLAS %s\n",
           cpp["gemm_gflops"], cpp["eigen_gemm_gflops"], torch["gemm_gflops"]
    printf "C++ GFLOP/s (CPU time): small b8 fwd %s, fwd+bwd %s; edge b8 fwd %s, fwd+bwd %s (GEMM %s)\n",
           cpp["small_b8_fwd_gflops"], cpp["small_b8_fwdbwd_gflops"], cpp["edge_b8_fwd_gflops"],
           cpp["edge_b8_fwdbwd_gflops"], cpp["gemm_gflops"]
    printf "one 5 s small dance (50 guided steps), own process: %s s, peak RSS %s MB " \
           "(%s MB before the sampler)\n", cpp["memory_dance_s"], cpp["memory_peak_rss_mb"],
           cpp["memory_with_model_mb"]
  }' "$out/cpp.txt" "$out/memory.txt" "$out/torch.txt"
