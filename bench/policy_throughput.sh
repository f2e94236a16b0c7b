#!/usr/bin/env bash
# The policy job's throughput, side by side in one run: `dancerl launch local --job policy`
# with 1 actor and with 2 actors (same settings, ITERATIONS iterations each, the shipped
# networks' sizes), then from the archive and the roles' logs:
#   - environment steps per second while the learner collects (physics + policy, all actors;
#     the iterations' wall time less their training time, iteration 0 left out: it holds the
#     start-up), and 2 actors against 1 (goal >= 1.8x on 2 free cores);
#   - each actor's steps per second of busy time (collecting + publishing);
#   - the DDS share of actor time: serializing and writing its rollouts, of its busy time and
#     of all its time (idle included) (goal <= 2 %);
# and, on one core, where an actor's time goes (bench/policy_rollout_bench: the policy, the
# environment step, MuJoCo's share).
#
#   bench/policy_throughput.sh [BUILD_DIR] [ITERATIONS] [ROLLOUTS] [STEPS] [PAIRS]
#
# PAIRS (default 2) pairs of the two launches in the order 1 2, 2 1, 1 2, ... so that the
# machine's drift (on shared 2-core machines, 10-30 % within minutes) falls on both alike;
# each pair's ratio is printed, and the pooled one over all pairs.
#
# Needs the corpus in ./corpus (made if missing). Figures are only as good as the machine is
# idle: other processes on the cores slow the actors unevenly.
set -euo pipefail
build=${1:-build}
iterations=${2:-4}
rollouts=${3:-8}
steps=${4:-1024}
pairs=${5:-2}
[[ "$iterations" =~ ^[0-9]+$ && "$iterations" -ge 2 ]] ||
  { echo "policy_throughput: ITERATIONS must be at least 2 (iteration 0 is left out), got '$iterations'" >&2; exit 2; }
[[ "$pairs" =~ ^[0-9]+$ && "$pairs" -ge 1 ]] ||
  { echo "policy_throughput: PAIRS must be at least 1, got '$pairs'" >&2; exit 2; }
dancerl="$build/dancerl"
bench="$build/bench/policy_rollout_bench"
[ -x "$dancerl" ] || { echo "policy_throughput: $dancerl not found (build first)" >&2; exit 1; }
command -v sqlite3 > /dev/null || { echo "policy_throughput: the sqlite3 shell is needed" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
stamp=$(date +%Y%m%d-%H%M%S)
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
order=()
for ((r = 1; r <= pairs; ++r)); do
  if ((r % 2)); then order+=("1 $r" "2 $r"); else order+=("2 $r" "1 $r"); fi
done
for entry in "${order[@]}"; do
  read -r actors r <<< "$entry"
  run="policy-throughput-$stamp-r$r-a$actors"
  "$dancerl" launch local --job policy --actors "$actors" --iterations "$iterations" \
    --rollouts "$rollouts" --steps "$steps" --run "$run" --eval-every 1000 --eval-windows 1 \
    > "runs-$run.out" 2>&1 || { cat "runs-$run.out"; exit 1; }
  rm -f "runs-$run.out"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '\n%-6s %-7s %16s %16s %12s %12s %12s %12s\n' pair actors "collect steps/s" "steps/s/actor" \
  "DDS % busy" "DDS % all" "dropped/it" "update s/it"
declare -A rate steps_sum seconds_sum
for ((r = 1; r <= pairs; ++r)); do
  for actors in 1 2; do
    run="policy-throughput-$stamp-r$r-a$actors"
    dir="runs/$run"
    # Steps collected and collection seconds of iterations 1.. (wall_s - train_s).
    read -r col_steps col_s dropped train_s < <(sqlite3 -separator ' ' "$dir/metrics.db" "
      SELECT SUM(i.samples) * $steps, SUM(w.value - t.value),
             (SELECT COALESCE(SUM(count), 0) FROM dropped WHERE run_id = '$run' AND version >= 1),
             AVG(t.value)
      FROM iterations i
      JOIN metrics w ON w.run_id = i.run_id AND w.version = i.version AND w.source = 'iter' AND w.key = 'wall_s'
      JOIN metrics t ON t.run_id = i.run_id AND t.version = i.version AND t.source = 'iter' AND t.key = 'train_s'
      WHERE i.run_id = '$run' AND i.version >= 1;")
    rate[$r.$actors]=$(awk -v s="$col_steps" -v t="$col_s" 'BEGIN { printf "%.1f", s / t }')
    steps_sum[$actors]=$(awk -v a="${steps_sum[$actors]:-0}" -v b="$col_steps" 'BEGIN { print a + b }')
    seconds_sum[$actors]=$(awk -v a="${seconds_sum[$actors]:-0}" -v b="$col_s" 'BEGIN { print a + b }')
    cat "$dir"/actor*.log | awk -v pair="$r" -v actors="$actors" -v steps="$steps" \
        -v rate="${rate[$r.$actors]}" -v dropped="$dropped" -v its="$((iterations - 1))" \
        -v train="$train_s" '
      /dancerl actor: .* published/ {
        for (i = 1; i <= NF; ++i) {
          if ($(i+1) == "published,") pub += $i
          if ($i == "sampling") samp += $(i+1)
          if ($i == "publishing") publ += $(i+1)
          if ($i == "idle") idle += $(i+1)
        }
      }
      END {
        busy = samp + publ
        printf "%-6d %-7d %16.0f %16.0f %11.3f%% %11.3f%% %12.1f %12.2f\n", pair, actors, rate,
               pub * steps / busy, 100 * publ / busy, 100 * publ / (busy + idle), dropped / its, train
      }'
  done
  awk -v r="$r" -v one="${rate[$r.1]}" -v two="${rate[$r.2]}" \
    'BEGIN { printf "pair %d: 2 actors against 1: %.2fx\n", r, two / one }'
done
awk -v s1="${steps_sum[1]}" -v t1="${seconds_sum[1]}" -v s2="${steps_sum[2]}" -v t2="${seconds_sum[2]}" \
  -v pairs="$pairs" 'BEGIN { printf "\n2 actors against 1 over %d pairs: %.2fx collection throughput (goal >= 1.8x)\n", pairs, (s2 / t2) / (s1 / t1) }'
if [ -x "$bench" ] && [ -f models/policy-small.model ]; then
  echo
  "$bench" --model models/policy-small.model --corpus corpus --rollouts 2 --steps "$steps"
fi
