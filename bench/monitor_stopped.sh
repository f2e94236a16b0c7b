#!/usr/bin/env bash
# What a stopped observer costs a run: `dancerl launch local` twice with the same settings,
# once alone and once with a `dancerl monitor` on its domain that is suspended (SIGSTOP, as
# Ctrl-Z does) as soon as it has joined and stays stopped to the end. Prints the mean
# seconds per iteration of both (from launch's "N s elapsed" of the first and last
# iteration lines) and their ratio; the monitor reads the topics it only counts (weights,
# progress, trajectories) best effort, so no reliable writer waits for it.
#
#   bench/monitor_stopped.sh [BUILD_DIR] [ITERATIONS] [EXTRA LAUNCH OPTIONS...]
#   e.g. bench/monitor_stopped.sh build 6 --samples-per-iter 8 --ddim-steps 20
set -euo pipefail
build=${1:-build}
iterations=${2:-6}
shift $(( $# > 2 ? 2 : $# ))
dancerl="$build/dancerl"
[ -x "$dancerl" ] || { echo "monitor_stopped: $dancerl not found (build first)" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
stamp=$(date +%Y%m%d-%H%M%S)
# Seconds per iteration after the first (the first includes the roles' start-up).
per_iteration() {
  awk '/^iteration / { for (i = 1; i <= NF; ++i) if ($(i+1) == "s" && $(i+2) == "elapsed") t[++n] = $i }
       END { if (n < 2) { print "nan"; exit } printf "%.2f\n", (t[n] - t[1]) / (n - 1) }' "$1"
}
for mode in alone stopped; do
  run="monitor-$stamp-$mode"
  domain=$(( 100 + ($$ + ${#mode}) % 100 ))
  "$dancerl" launch local --iterations "$iterations" --run "$run" --domain "$domain" --eval-every 1000 \
    --eval-windows 1 "$@" > "runs-$run.out" 2>&1 &
  launch=$!
  if [ "$mode" = stopped ]; then
    "$dancerl" monitor --domain "$domain" > /dev/null 2>&1 &
    monitor=$!
    sleep 15            # joined and matched every writer
    kill -STOP "$monitor"
  fi
  wait "$launch" || { cat "runs-$run.out"; exit 1; }
  if [ "$mode" = stopped ]; then kill -CONT "$monitor"; kill "$monitor"; wait "$monitor" || true; fi
  eval "${mode}_s=$(per_iteration "runs-$run.out")"
  mv "runs-$run.out" "runs/$run/launch.out"
done
awk -v a="$alone_s" -v s="$stopped_s" 'BEGIN {
  printf "seconds per iteration: alone %.2f, with a stopped monitor %.2f (%+.1f %%)\n", a, s, 100 * (s - a) / a }'
