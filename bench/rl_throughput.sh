#!/usr/bin/env bash
# RL throughput, side by side in one run: `dancerl launch local` with 1 actor and with
# 2 actors (same settings, ITERATIONS iterations each), then from the roles' logs:
#   - actor samples per second of busy time (sampling + scoring + publishing),
#   - the share of actor time spent serializing and publishing over DDS (goal <= 2%),
#   - learner seconds per iteration: waiting for samples, gradient, publishing,
#   - collection throughput (accepted samples per second of waiting), 2 actors vs 1.
#
#   bench/rl_throughput.sh [BUILD_DIR] [ITERATIONS]
set -euo pipefail
build=${1:-build}
iterations=${2:-3}
dancerl="$build/dancerl"
[ -x "$dancerl" ] || { echo "rl_throughput: $dancerl not found (build first)" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
stamp=$(date +%Y%m%d-%H%M%S)
for actors in 1 2; do
  run="throughput-$stamp-a$actors"
  "$dancerl" launch local --actors "$actors" --iterations "$iterations" --run "$run" \
    --eval-every 1000 --eval-windows 1 > "runs-$run.out" 2>&1 || { cat "runs-$run.out"; exit 1; }
  rm -f "runs-$run.out"
done
printf '\n%-8s %14s %12s %14s %10s %10s %12s %12s\n' actors "samples/s/act" "publish %" "collect smp/s" "wait s/it" "grad s/it" "publish s/it" "dropped/it"
for actors in 1 2; do
  dir="runs/throughput-$stamp-a$actors"
  cat "$dir"/actor*.log | awk -v actors="$actors" -v learner="$dir/learner.log" '
    /dancerl actor: .* published/ {
      for (i = 1; i <= NF; ++i) {
        if ($(i+1) == "published,") pub += $i
        if ($i == "sampling") samp += $(i+1)
        if ($i == "scoring") score += $(i+1)
        if ($i == "publishing") publ += $(i+1)
      }
    }
    END {
      while ((getline line < learner) > 0) {
        if (line ~ / -> v/) {
          n = split(line, f, " ")
          for (i = 1; i <= n; ++i) {
            if (f[i] == "wait") wait += f[i+1]
            if (f[i] == "gradient") grad += f[i+1]
            if (f[i] == "publish") pubs += f[i+1]
            if (f[i] == "dropped") drop += f[i-1]
            if (f[i] == "samples,") samples += f[i-1]
          }
          ++its
        }
      }
      busy = samp + score + publ
      printf "%-8d %14.3f %11.2f%% %14.3f %10.1f %10.1f %12.2f %12.1f\n", actors,
             pub / busy,
             100 * publ / busy, samples / wait, wait / its, grad / its, pubs / its, drop / its
    }'
done
