#!/usr/bin/env bash
# What a stopped observer costs a run: `dancerl launch local` with the same settings, alone
# and with a `dancerl monitor` on its domain that is suspended (SIGSTOP, as Ctrl-Z does) as
# soon as it has joined and stays stopped to the end. The two modes alternate over ROUNDS
# rounds (alone, stopped; stopped, alone; ...) so that drift in the machine's load falls on
# both alike. Per run it takes
#   - the wall seconds per iteration after the first (the first includes the roles'
#     start-up), from launch's "N s elapsed" of its iteration lines;
#   - the CPU seconds (user + system) of launch and every role it ran, per iteration, from
#     /usr/bin/time: on a loaded machine this is the steadier figure, since a stopped
#     monitor can only cost the run work (sending to it, resending, holding buffers), and
#     work shows as CPU time whatever else the machine runs.
# and prints the mean +- standard error over rounds for each mode and the change.
# The monitor reads the topics it only counts (weights, progress, trajectories) best
# effort, and dancerl/iterations too after its first 5 s, so no reliable writer waits for
# it (the learner waits up to 1 s per iteration for every reliable reader's acknowledgment
# of the iteration's record); once its participant's lease (20 s, Fast DDS's default) has
# run out, the others stop sending to it at all.
#
#   bench/monitor_stopped.sh [BUILD_DIR] [ITERATIONS] [ROUNDS] [EXTRA LAUNCH OPTIONS...]
#   e.g. bench/monitor_stopped.sh build 8 2 --samples-per-iter 8 --ddim-steps 20
set -euo pipefail
build=${1:-build}
iterations=${2:-6}
rounds=${3:-2}
shift $(($# > 3 ? 3 : $#))
dancerl="$build/dancerl"
[ -x "$dancerl" ] || { echo "monitor_stopped: $dancerl not found (build first)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "monitor_stopped: /usr/bin/time not found (apt-get install time)" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
stamp=$(date +%Y%m%d-%H%M%S)
results=$(mktemp)
trap 'rm -f "$results"' EXIT

# Wall seconds per iteration after the first.
per_iteration() {
  awk '/^iteration / { for (i = 1; i <= NF; ++i) if ($(i+1) == "s" && $(i+2) == "elapsed") t[++n] = $i }
       END { if (n < 2) { print "nan"; exit } printf "%.3f\n", (t[n] - t[1]) / (n - 1) }' "$1"
}

one_run() {  # MODE ROUND
  local mode=$1 round=$2 run="monitor-$stamp-$2-$1"
  local domain=$((100 + ($$ + round * 7 + ${#mode}) % 100)) cpu monitor=
  shift 2
  /usr/bin/time -f "%U %S" -o "runs-$run.cpu" "$dancerl" launch local --iterations "$iterations" \
    --run "$run" --domain "$domain" --eval-every 1000 --eval-windows 1 "$@" > "runs-$run.out" 2>&1 &
  local launch=$!
  if [ "$mode" = stopped ]; then
    "$dancerl" monitor --domain "$domain" > /dev/null 2>&1 &
    monitor=$!
    sleep 15 # joined and matched every writer
    kill -STOP "$monitor"
  fi
  wait "$launch" || { cat "runs-$run.out"; exit 1; }
  if [ -n "$monitor" ]; then kill -CONT "$monitor"; kill "$monitor"; wait "$monitor" || true; fi
  cpu=$(awk -v n="$iterations" '{ printf "%.3f", ($1 + $2) / n }' "runs-$run.cpu")
  echo "$mode $(per_iteration "runs-$run.out") $cpu" >> "$results"
  echo "round $round $mode: $(per_iteration "runs-$run.out") s per iteration, $cpu CPU s per iteration"
  mv "runs-$run.out" "runs/$run/launch.out"
  mv "runs-$run.cpu" "runs/$run/launch.cpu"
}

for ((r = 1; r <= rounds; ++r)); do
  if ((r % 2)); then order="alone stopped"; else order="stopped alone"; fi
  for mode in $order; do one_run "$mode" "$r" "$@"; done
done

awk '
  { n[$1]++; w[$1] += $2; ww[$1] += $2 * $2; c[$1] += $3; cc[$1] += $3 * $3 }
  function mean(s, k) { return s / n[k] }
  function se(s, ss, k) { if (n[k] < 2) return 0; v = (ss - s * s / n[k]) / (n[k] - 1); return sqrt(v > 0 ? v : 0) / sqrt(n[k]) }
  END {
    for (k in n) printf "%-8s wall %.2f +- %.2f s per iteration, CPU %.2f +- %.2f s per iteration (%d runs)\n",
      k, mean(w[k], k), se(w[k], ww[k], k), mean(c[k], k), se(c[k], cc[k], k), n[k]
    printf "stopped monitor: wall %+.1f %%, CPU %+.1f %%\n",
      100 * (w["stopped"] / n["stopped"] - w["alone"] / n["alone"]) / (w["alone"] / n["alone"]),
      100 * (c["stopped"] / n["stopped"] - c["alone"] / n["alone"]) / (c["alone"] / n["alone"])
  }' "$results"
