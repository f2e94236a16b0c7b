#!/usr/bin/env bash
# RL fine-tuning of the shipped base model with the default settings
# (`dancerl launch local`: a learner, an evaluator and 2 actors on this machine) for at
# least 20 iterations; prints the held-out evaluation at version 0 and at the last version
# (mean r_imit must rise, penetration fall) and the wall time.
#
#   bench/rlft_small.sh [BUILD_DIR] [ITERATIONS] [extra launch options...]
#
# Needs the corpus at ./corpus (`dancerl corpus make --out corpus`) and
# models/base-small.ckpt. Writes runs/rlft-small-<time>/ (logs, learner state, metrics.db).
set -euo pipefail
build=${1:-build}
iterations=${2:-20}
shift $(( $# > 2 ? 2 : $# )) || true
dancerl="$build/dancerl"
[ -x "$dancerl" ] || { echo "rlft_small: $dancerl not found (build first)" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
run="rlft-small-$(date +%Y%m%d-%H%M%S)"
start=$(date +%s)
"$dancerl" launch local --actors 2 --iterations "$iterations" --run "$run" "$@"
end=$(date +%s)
db="runs/$run/metrics.db"
echo
echo "wall time: $((end - start)) s for $iterations iterations"
echo "held-out evaluation per version (mean r_imit, penetration rate, PFC, BAS):"
for metric in eval.mean_r_imit eval.penetration_rate eval.pfc eval.bas; do
  "$dancerl" query --db "$db" curve "$metric" --run "$run" --csv
done
echo "training samples per version (mean r_imit over the accepted samples):"
"$dancerl" query --db "$db" curve r_imit --run "$run" --csv
