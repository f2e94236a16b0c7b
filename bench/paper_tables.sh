#!/usr/bin/env bash
# Issue 6: the paper's table on the embedded corpus, with one command:
#
#   bench/paper_tables.sh [BUILD_DIR] [ITERATIONS]        (default: build 20)
#
# 1. RL fine-tuning of the shipped base model twice with `dancerl launch local` (2 actors,
#    the default learner settings): with the imitation and anti-freezing rewards (alpha = beta
#    = 1) and without the anti-freezing reward (beta = 0); both runs in one metrics database.
# 2. bench/paper_tables: 20 s dances for every held-out test track and 4 fixed seeds from the
#    base model, the base model with projection and both fine-tuned models, scored in MuJoCo,
#    against the corpus's clean test clips: penetration rate, PFC, BAS, Div_k/Div_g,
#    magnitude, mean r_imit.
# 3. bench/results/paper_tables.md (the table, the date, the machine, the wall time, the
#    command), bench/results/paper_tables.png (held-out penetration rate and magnitude over
#    the fine-tuning iterations of both runs) and runs/paper-<time>/side_by_side.mp4 (one test
#    track, base on the left, fine-tuned on the right, penetrating parts red, with its music).
#
# Needs the corpus at ./corpus (made when missing) and models/base-small.ckpt. Extra
# settings for both fine-tuning runs go in PAPER_LAUNCH_OPTIONS (e.g. "--lr 3e-5"); the first
# run's anti-freezing weight in PAPER_BETA (default: the learner's), the number of seeds per
# test track in PAPER_SEEDS (default 4).
set -euo pipefail
build=${1:-build}
iterations=${2:-20}
dancerl="$build/dancerl"
tables="$build/bench/paper_tables"
for tool in "$dancerl" "$tables"; do
  [ -x "$tool" ] || { echo "paper_tables: $tool not found (build first: cmake --build $build -j2)" >&2; exit 1; }
done
[ -d corpus ] || "$dancerl" corpus make --out corpus
base=models/base-small.ckpt
stamp=$(date +%Y%m%d-%H%M%S)
dir="runs/paper-$stamp"
mkdir -p "$dir" bench/results
db="$dir/metrics.db"
start=$(date +%s)
read -r -a extra <<< "${PAPER_LAUNCH_OPTIONS:-}"
beta_option=()
[ -n "${PAPER_BETA:-}" ] && beta_option=(--beta "$PAPER_BETA")
seeds=${PAPER_SEEDS:-4}

echo "== fine-tuning with imitation + anti-freezing rewards ($iterations iterations)"
"$dancerl" launch local --actors 2 --iterations "$iterations" --run "paper-$stamp-imit-anti" --db "$db" \
  --base "$base" "${beta_option[@]}" "${extra[@]}"
echo "== fine-tuning with the imitation reward only (beta = 0)"
"$dancerl" launch local --actors 2 --iterations "$iterations" --run "paper-$stamp-imit-only" --db "$db" \
  --base "$base" --beta 0 "${extra[@]}"
finetune_end=$(date +%s)

echo "== the table"
"$tables" --corpus corpus --base "$base" \
  --model "RL fine-tuned (imitation + anti-freezing)=runs/paper-$stamp-imit-anti/learner.state" \
  --model "RL fine-tuned, no anti-freezing=runs/paper-$stamp-imit-only/learner.state" \
  --seconds 20 --seeds "$seeds" --motions "$dir/motions" --out "$dir/table.md"
end=$(date +%s)

"$dancerl" plot --db "$db" --metric eval.penetration_rate --metric eval.magnitude \
  --run "paper-$stamp-imit-anti" --run "paper-$stamp-imit-only" \
  --title "held-out evaluation over fine-tuning (dancerl, embedded corpus)" --out bench/results/paper_tables.png

# One test track, seed 0: base (left) against fine-tuned (right).
track=$(ls "$dir/motions" | sed -n 's/^Base-\(.*\)-0\.motion$/\1/p' | head -1)
"$dancerl" render "$dir/motions/Base-$track-0.motion" \
  --beside "$dir/motions/RL_fine_tuned__imitation___anti_freezing_-$track-0.motion" \
  --music "corpus/music/$track.wav" --out "$dir/side_by_side.mp4" || echo "paper_tables: the video failed (see above)"

{
  echo "# The paper's table on the embedded corpus"
  echo
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $(nproc) cores of $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1),"
  echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), base model $base ($(sha256sum "$base" | cut -c1-12))."
  echo "Command: \`${PAPER_LAUNCH_OPTIONS:+PAPER_LAUNCH_OPTIONS=\"$PAPER_LAUNCH_OPTIONS\" }${PAPER_BETA:+PAPER_BETA=$PAPER_BETA }${PAPER_SEEDS:+PAPER_SEEDS=$PAPER_SEEDS }bench/paper_tables.sh $build $iterations\`;"
  echo "wall time $((end - start)) s ($((finetune_end - start)) s for the two fine-tuning runs of $iterations iterations each)."
  echo
  cat "$dir/table.md"
  echo
  echo "Held-out evaluation during fine-tuning: the evaluator's fixed-seed 5 s windows of the"
  echo "test tracks (\`launch local --eval-windows\` per track, every \`--eval-every\` versions; 4 and 5"
  echo "unless PAPER_LAUNCH_OPTIONS says otherwise; \`dancerl query --db $db eval\`, a few columns):"
  echo
  "$dancerl" query --db "$db" eval --csv | python3 -c '
import csv, sys
rows = list(csv.DictReader(sys.stdin))
cols = ["penetration_rate", "pfc", "bas", "magnitude", "mean_r_imit", "mean_r_anti", "div_k", "div_g"]
print("| run | version | " + " | ".join(cols) + " |")
print("| --- | --- |" + " --- |" * len(cols))
for r in rows:
    print("| " + r["run_id"] + " | " + r["version"] + " | " + " | ".join("%.4g" % float(r[c]) for c in cols) + " |")
'
  echo
  echo "![penetration rate and magnitude over fine-tuning](paper_tables.png)"
} > bench/results/paper_tables.md
echo
echo "wrote bench/results/paper_tables.md, bench/results/paper_tables.png, $dir/side_by_side.mp4"
