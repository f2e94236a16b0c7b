#!/usr/bin/env bash
# The learner's policy gradient (eq. 4 of the paper) against PyTorch 1.13 computing the same
# gradient batched with torch.autograd, side by side in one run: seconds per sample for the
# small preset, 50 guided DDIM steps (w = 2), 150 frames, 2 threads each; and, given a second
# build folder (e.g. of an older commit that has bench/learner_gradient.cpp), the same
# gradient there ("before").
#
#   bench/learner_gradient.sh [BUILD_DIR] [BEFORE_BUILD_DIR] [--samples N] [--steps N]
#   (defaults: build, 8 samples, 50 steps)
#
# The C++ side also times the gradient as the actors compute it (the score gradient
# back-propagated while each chain is sampled: what it adds to sampling, row "actors").
# The C++ side dumps its chains, parameters and gradient; the torch side loads them, so both
# compute the gradient of the same J, and the gradients are compared (max_rel_diff). Peak
# resident memory from /usr/bin/time -v. OpenBLAS picks its own kernel for this CPU in every
# process (OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset); PyTorch uses Debian's pthread
# OpenBLAS (1 BLAS thread; torch's own threads: 2, then 1), as in bench/diffusion_vs_torch.sh.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
builds=()
samples=8
steps=50
while [ $# -gt 0 ]; do
  case "$1" in
    --samples) samples="$2"; shift ;;
    --steps) steps="$2"; shift ;;
    *) builds+=("$1") ;;
  esac
  shift
done
[ ${#builds[@]} -ge 1 ] || builds=(build)
openblas_dir=/usr/lib/x86_64-linux-gnu/openblas-pthread
for b in "${builds[@]}"; do
  [ -x "$b/bench/learner_gradient" ] ||
    { echo "no $b/bench/learner_gradient: cmake --build $b --target learner_gradient" >&2; exit 1; }
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
own_kernel=(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE)

echo "# $(date -u +%Y-%m-%dT%H:%MZ)  $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "$(getconf _NPROCESSORS_ONLN) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
run() {  # run NAME COMMAND...: stdout to $out/NAME.txt, peak RSS appended
  local name="$1"; shift
  echo "# $name: $*"
  /usr/bin/time -v -o "$out/$name.time" "$@" | tee "$out/$name.txt" >&2
  awk -v n="$name" '/Maximum resident/ { printf "%s time_v_peak_rss_mb %.1f\n", n, $NF / 1024 }' \
    "$out/$name.time" >> "$out/$name.txt"
}
run after "${own_kernel[@]}" "${builds[0]}/bench/learner_gradient" --samples "$samples" \
  --steps "$steps" --threads 2 --dump "$out/case"
if [ ${#builds[@]} -ge 2 ]; then
  run before "${own_kernel[@]}" "${builds[1]}/bench/learner_gradient" --samples "$samples" \
    --steps "$steps" --threads 2
fi
# PyTorch with 2 threads and with 1 (its OpenMP threads spin-wait, which costs it dearly on a
# loaded machine); the table compares against the faster.
for t in 2 1; do
  run "torch$t" "${own_kernel[@]}" OMP_NUM_THREADS=$t OPENBLAS_NUM_THREADS=1 DANCERL_BENCH_THREADS=$t \
    LD_LIBRARY_PATH="$openblas_dir" /usr/bin/python3 "$here/learner_gradient_torch.py" "$out/case"
done
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

awk '
  { v[FILENAME ":" $2] = $3 }
  FNR == 1 { n = FILENAME; sub(/.*\//, "", n); sub(/\.txt$/, "", n); names[++count] = n; file[n] = FILENAME }
  END {
    printf "\nlearner gradient, small preset, %s guided steps, %s samples, C++ 2 threads, torch 2 and 1\n",
           v[file["after"] ":steps"], v[file["after"] ":samples"]
    printf "%-8s %12s %12s %10s %10s %14s\n", "", "s/sample", "CPU s/sample", "peak MB",
           "objective", "gradient norm"
    for (i = 1; i <= count; i++) {
      n = names[i]; f = file[n]
      printf "%-8s %12s %12s %10s %10s %14s\n", n, v[f ":s_per_sample"], v[f ":cpu_s_per_sample"],
             v[f ":time_v_peak_rss_mb"], v[f ":objective"], v[f ":gradient_norm"]
    }
    f = file["after"]
    printf "%-8s %12s %12s %10s %10s %14s\n", "actors", v[f ":score_s_per_sample"],
           v[f ":score_cpu_s_per_sample"], v[f ":peak_rss_after_score_mb"], "",
           "(max rel. diff " v[f ":score_max_rel_diff"] ")"
    printf "(actors: what the score gradient adds to sampling each chain, %s s a sample alone; with a\n", v[f ":sample_s_per_sample"]
    printf " chain per thread at once, as two actors side by side: %s s a sample)\n", v[f ":score_parallel_s_per_sample"]
    a = v[file["after"] ":s_per_sample"]
    sa = v[f ":score_parallel_s_per_sample"]
    if ("before" in file) printf "before / after: %.2fx   before / actors: %.2fx\n",
                                 v[file["before"] ":s_per_sample"] / a, v[file["before"] ":s_per_sample"] / sa
    t = v[file["torch2"] ":s_per_sample"]; t1 = v[file["torch1"] ":s_per_sample"]
    if (t1 < t) t = t1
    printf "torch (faster of 2 and 1 threads) / after:  %.2fx   / actors: %.2fx   (torch vs C++ gradient: max relative difference %s)\n",
           t / a, t / sa, v[file["torch2"] ":max_rel_diff"]
  }' "$out/after.txt" $( [ ${#builds[@]} -ge 2 ] && echo "$out/before.txt" ) "$out/torch2.txt" \
    "$out/torch1.txt"
