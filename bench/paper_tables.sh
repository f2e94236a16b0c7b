#!/usr/bin/env bash
# The paper's table on the embedded corpus, with one command:
#
#   bench/paper_tables.sh [BUILD_DIR] [ITERATIONS]     (default: build, and 20 iterations)
#
# 1. RL fine-tuning of the shipped base model twice with `dancerl launch local` (2 actors):
#    with the imitation and anti-freezing rewards, and without the anti-freezing reward
#    (beta = 0); both runs in one metrics database. Which rewards and gradient, PAPER_METHOD:
#      self-contact  (default) the configuration that gives the paper's effect here
#                    (experiments/paper-table/): the imitation advantage from the per-track ranks of
#                    minus the simulation's self-contact force, ranked eq. 6 at beta 0.5, the
#                    gradient without each chain's last 10 denoising steps, 128 samples per
#                    step (8 per track): `--imitation self_contact --rank-advantages --beta 0.5
#                    --skip-final-steps 10 --samples-per-iter 128 --samples-per-track 8`;
#                    PAPER_SAMPLES sets the samples per step (64 with 15 iterations: ~37 min
#                    against ~90, the goal on two draws of three, experiments/paper-table/)
#      paper         the paper's method (docs/method.md), the learner's defaults: eq. 5
#                    and eq. 6, z-scored per track, alpha = beta = 1, every denoising step,
#                    16 samples per step
#      published     the method's published version scored and rewarded by the learned policy
#                    (PAPER_IMITATOR, default models/policy-small.model): eq. 5 + eq. 6 + the
#                    FGD reward (PAPER_FGD_WEIGHT, default 1), FGD guidance (PAPER_FGD_GUIDANCE,
#                    default 1) and the contact hold, per-track normalization, PAPER_SAMPLES
#                    samples per step (default 16); five runs instead of two: the method, without
#                    anti-freezing (beta 0), without the FGD reward and guidance, the dance prior
#                    instead of eq. 6 (beta 0, --style-weight PAPER_STYLE_WEIGHT, default 1) and
#                    the self-contact method above at the same samples per step; the table adds
#                    the protocol beside it
# 2. bench/paper_tables: 20 s dances for every held-out test track and fixed seeds from the
#    base model, the base model with projection and both fine-tuned models, scored in MuJoCo,
#    against the corpus's clean test clips: penetration rate, PFC (and its parts), BAS,
#    Div_k/Div_g, magnitude, mean r_imit. Two projection rows: with the scoring humanoid's
#    residual bound (0.2 body weights: flight and balance on nothing stay untrackable) and
#    with a bound of 1 body weight, which can carry the pelvis while the feet slide
#    (experiments/paper-table/).
# 3. experiments/paper-table/paper_tables.md (the table, the date, the machine, the wall time, the
#    command), experiments/paper-table/paper_tables.png (held-out penetration rate and magnitude over
#    the fine-tuning iterations of both runs) and runs/paper-<time>/side_by_side.mp4 (one test
#    track, base on the left, fine-tuned on the right, penetrating parts red, with its music).
#
# Needs the corpus at ./corpus (made when missing) and models/base-small.ckpt. Other settings:
# PAPER_SEEDS (seeds per test track, default 8), PAPER_BETA (the first run's anti-freezing
# weight; default 0.5, or 1 with PAPER_METHOD=paper) and PAPER_LAUNCH_OPTIONS (more `launch
# local` options for both runs, e.g. "--seed 2" or "--lr 3e-5"; an option the method or the
# evaluation (--eval-windows 8 --eval-every 5) already sets is refused as given twice) and
# PAPER_IMITATOR (a policy file, e.g. models/policy-small.model: the actors, the evaluator and
# the table score with the learned policy, and it projects "Base w/ Proj"; unset: the PD tracker),
# PAPER_FGD_WEIGHT, PAPER_FGD_GUIDANCE and PAPER_HOLD_CONTACTS=1 (the method's published version:
# the FGD advantage's weight, the foot-ground guidance's weight and the contact hold, given to
# both runs and, for the guidance and the hold, to the fine-tuned rows of the table; unset: off).
set -euo pipefail
build=${1:-build}
method=${PAPER_METHOD:-self-contact}
samples=${PAPER_SAMPLES:-$([ "$method" = published ] && echo 16 || echo 128)}
[[ "$samples" =~ ^[1-9][0-9]*$ ]] || { echo "paper_tables: PAPER_SAMPLES is a number of samples per step (e.g. 64), not '$samples'" >&2; exit 2; }
case "$method" in
  self-contact)
    method_options=(--imitation self_contact --rank-advantages --skip-final-steps 10
                    --samples-per-iter "$samples" --samples-per-track 8)
    default_beta=0.5
    with_anti="RL fine-tuned (ranked self-contact + anti-freezing)"
    without_anti="RL fine-tuned, ranked self-contact, no anti-freezing" ;;
  paper)
    [ -z "${PAPER_SAMPLES:-}" ] || { echo "paper_tables: PAPER_SAMPLES is for PAPER_METHOD=self-contact (the paper method keeps the learner's 16)" >&2; exit 2; }
    method_options=()
    default_beta=1
    with_anti="RL fine-tuned (imitation + anti-freezing)"
    without_anti="RL fine-tuned, no anti-freezing" ;;
  published)
    method_options=(--samples-per-iter "$samples" --samples-per-track 4)
    default_beta=1
    with_anti="Published method (eq. 5 + eq. 6 + FGD reward, FGD guidance, contact hold)"
    without_anti="Published method without anti-freezing (beta 0)"
    : "${PAPER_IMITATOR:=models/policy-small.model}" "${PAPER_FGD_WEIGHT:=1}" "${PAPER_FGD_GUIDANCE:=1}"
    : "${PAPER_HOLD_CONTACTS:=1}" "${PAPER_STYLE_WEIGHT:=1}" ;;
  *) echo "paper_tables: PAPER_METHOD is self-contact (the default), paper or published, not '$method'" >&2; exit 2 ;;
esac
iterations=${2:-20}
beta=${PAPER_BETA:-$default_beta}
seeds=${PAPER_SEEDS:-8}
seconds_table=20
dancerl="$build/dancerl"
tables="$build/bench/paper_tables"
for tool in "$dancerl" "$tables"; do
  [ -x "$tool" ] || { echo "paper_tables: $tool not found (build first: cmake --build $build -j2)" >&2; exit 1; }
done
[ -d corpus ] || "$dancerl" corpus make --out corpus
base=models/base-small.ckpt
stamp=$(date +%Y%m%d-%H%M%S)
dir="runs/paper-$stamp"
mkdir -p "$dir" experiments/paper-table
db="$dir/metrics.db"
start=$(date +%s)
read -r -a extra <<< "${PAPER_LAUNCH_OPTIONS:-}"
# The held-out evaluation behind the PNG: 8 fixed 5 s windows per test track every 5 versions
# (the launch's default of 4 rests on a few windows that penetrate a lot).
eval_options=(--eval-windows 8 --eval-every 5)
imitator_options=()
if [ -n "${PAPER_IMITATOR:-}" ]; then
  [ -f "$PAPER_IMITATOR" ] || { echo "paper_tables: PAPER_IMITATOR: $PAPER_IMITATOR: not found" >&2; exit 2; }
  imitator_options=(--imitator "$PAPER_IMITATOR")
fi
published_options=()
sampling_options=()
[ -z "${PAPER_FGD_WEIGHT:-}" ] || published_options+=(--fgd-weight "$PAPER_FGD_WEIGHT")
[ -z "${PAPER_FGD_GUIDANCE:-}" ] || sampling_options+=(--fgd-guidance "$PAPER_FGD_GUIDANCE")
[ -z "${PAPER_HOLD_CONTACTS:-}" ] || sampling_options+=(--hold-contacts)

# The runs: id|row name|table option (--model: sampled with the guidance and the hold as its
# actors were; --plain-model: without)|its own options beside the method's and the common ones.
runs=("imit-anti|$with_anti|--model|--beta $beta ${published_options[*]} ${sampling_options[*]}"
      "imit-only|$without_anti|--model|--beta 0 ${published_options[*]} ${sampling_options[*]}")
if [ "$method" = published ]; then
  runs+=("no-fgd|Published method without the FGD reward and guidance|--plain-model|--beta $beta"
         "style|Published method, the dance prior instead of eq. 6 (beta 0, style weight $PAPER_STYLE_WEIGHT)|--model|--beta 0 --style-weight $PAPER_STYLE_WEIGHT ${published_options[*]} ${sampling_options[*]}"
         "self-contact|Self-contact method (ranked self-contact + eq. 6 at beta 0.5, last 10 steps left out)|--plain-model|--imitation self_contact --rank-advantages --skip-final-steps 10 --beta 0.5")
fi
model_options=()
run_ids=()
for spec in "${runs[@]}"; do
  IFS='|' read -r id name kind own <<< "$spec"
  read -r -a own_options <<< "$own"
  echo "== fine-tuning: $name (PAPER_METHOD=$method, $iterations iterations)"
  "$dancerl" launch local --actors 2 --iterations "$iterations" --run "paper-$stamp-$id" --db "$db" \
    --base "$base" "${method_options[@]}" "${eval_options[@]}" "${imitator_options[@]}" \
    "${own_options[@]}" "${extra[@]}"
  model_options+=("$kind" "$name=runs/paper-$stamp-$id/learner.state")
  run_ids+=("$id")
done
finetune_end=$(date +%s)

echo "== the table"
"$tables" --corpus corpus --base "$base" \
  "${model_options[@]}" \
  --proj-residual 0.2 --proj-residual 1 \
  --seconds "$seconds_table" --seeds "$seeds" --motions "$dir/motions" --out "$dir/table.md" "${imitator_options[@]}" "${sampling_options[@]}"
end=$(date +%s)

"$dancerl" plot --db "$db" --metric eval.penetration_rate --metric eval.magnitude \
  $(printf -- "--run paper-$stamp-%s " "${run_ids[@]}") \
  --title "held-out evaluation over fine-tuning (dancerl, embedded corpus)" --out experiments/paper-table/paper_tables.png

# One test track, seed 0: base (left) against fine-tuned (right). bench/paper_tables names
# a row's files after its name with every other character than a letter or digit as '_'.
fine_tuned=$(printf '%s' "$with_anti" | tr -c '[:alnum:]' '_')
track=$(ls "$dir/motions" | sed -n 's/^Base-\(.*\)-0\.motion$/\1/p' | head -1)
"$dancerl" render "$dir/motions/Base-$track-0.motion" \
  --beside "$dir/motions/$fine_tuned-$track-0.motion" --labels "base model,RL fine-tuned" \
  --music "corpus/music/$track.wav" --out "$dir/side_by_side.mp4" || echo "paper_tables: the video failed (see above)"

# The protocol beside the table (the published method's).
protocol() {
  echo "Protocol: training on the corpus's training split (15 tracks), the table on its 5 held-out"
  echo "test tracks (t15-t19, \`corpus/manifest.json\`); fine-tuning samples are 5 s windows (150 frames"
  echo "at 30 fps) of the training tracks, $samples per step (4 per track), $iterations steps, the learner's"
  echo "seed 1 unless PAPER_LAUNCH_OPTIONS sets one; the table's dances are ${seconds_table} s (600 frames at"
  echo "30 fps, overlapping 5 s windows, DDIM 50 steps, guidance 2, eta 1), $seeds fixed seeds per test"
  echo "track, the same seeds for every row. Every row is scored by the same humanoid and imitator"
  echo "(${PAPER_IMITATOR:-the PD tracker}): penetration rate = faces of the body's part meshes inside a"
  echo "non-adjacent part per frame; PFC = EDGE's physical foot contact score on the played body; FGD ="
  echo "the lowest joint's mean distance to the floor (cm, penetration and floating both count); BAS ="
  echo "beat alignment with the track's beats; Div_k / Div_g and magnitude on 5 s windows against the"
  echo "clean test clips; r_imit = eq. 5 of imitating the dance (docs/method.md#metrics). Means ± standard"
  echo "error; each change against the base with its paired t over the same track and seed."
  echo
}

{
  echo "# The paper's table on the embedded corpus"
  echo
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $(nproc) cores of $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1),"
  echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), base model $base ($(sha256sum "$base" | cut -c1-12))."
  echo "Command: \`${PAPER_METHOD:+PAPER_METHOD=$PAPER_METHOD }${PAPER_LAUNCH_OPTIONS:+PAPER_LAUNCH_OPTIONS=\"$PAPER_LAUNCH_OPTIONS\" }${PAPER_BETA:+PAPER_BETA=$PAPER_BETA }${PAPER_SAMPLES:+PAPER_SAMPLES=$PAPER_SAMPLES }${PAPER_SEEDS:+PAPER_SEEDS=$PAPER_SEEDS }${PAPER_IMITATOR:+PAPER_IMITATOR=$PAPER_IMITATOR }${PAPER_FGD_WEIGHT:+PAPER_FGD_WEIGHT=$PAPER_FGD_WEIGHT }${PAPER_FGD_GUIDANCE:+PAPER_FGD_GUIDANCE=$PAPER_FGD_GUIDANCE }${PAPER_HOLD_CONTACTS:+PAPER_HOLD_CONTACTS=$PAPER_HOLD_CONTACTS }${PAPER_STYLE_WEIGHT:+PAPER_STYLE_WEIGHT=$PAPER_STYLE_WEIGHT }bench/paper_tables.sh $build $iterations\`;"
  echo "wall time $((end - start)) s ($((finetune_end - start)) s for the ${#runs[@]} fine-tuning runs of $iterations iterations each)."
  run_options=("${method_options[@]}" "${imitator_options[@]}" "${extra[@]}")
  common="${run_options[*]}"
  echo "Every run: \`launch local --actors 2 --iterations $iterations${common:+ ${common# }}\` and its own options:"
  echo
  for spec in "${runs[@]}"; do
    IFS='|' read -r id name kind own <<< "$spec"
    echo "- $name: \`$(echo $own)\`"
  done
  echo
  [ "$method" != published ] || protocol
  cat "$dir/table.md"
  echo
  echo "Held-out evaluation during fine-tuning: the evaluator's fixed-seed 5 s windows of the"
  echo "test tracks (\`${eval_options[*]}\`: windows per track and versions between evaluations;"
  echo "\`dancerl query --db $db eval\`, a few columns). They are 5 s windows, not the table's 20 s dances,"
  echo "and their mean rests on the few windows that penetrate a lot:"
  echo
  "$dancerl" query --db "$db" eval --csv | python3 -c '
import csv, sys
rows = list(csv.DictReader(sys.stdin))
cols = ["penetration_rate", "pfc", "fgd", "bas", "magnitude", "mean_r_imit", "mean_r_anti", "div_k", "div_g"]
print("| run | version | " + " | ".join(cols) + " |")
print("| --- | --- |" + " --- |" * len(cols))
for r in rows:
    print("| " + r["run_id"] + " | " + r["version"] + " | " + " | ".join("%.4g" % float(r.get(c) or "nan") for c in cols) + " |")
'
  echo
  echo "![penetration rate and magnitude over fine-tuning](paper_tables.png)"
} > experiments/paper-table/paper_tables.md
echo
echo "wrote experiments/paper-table/paper_tables.md, experiments/paper-table/paper_tables.png, $dir/side_by_side.mp4"
