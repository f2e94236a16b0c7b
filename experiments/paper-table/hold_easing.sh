#!/usr/bin/env bash
# The contact hold and PFC's normaliser: the base model's dances of the test music (5 tracks x
# 4 seeds, HOLD_SECONDS long, default 5) without FGD guidance and contact hold, and the dances
# of HOLD_MODEL (default the base model; e.g. a fine-tuned runs/RUN/learner.state) with FGD
# guidance 1 alone, and with the hold of BEFORE_BUILD (steps applied as they are) and of BUILD
# (eased); per variant the mean PFC with its standard error, the clip's largest root
# acceleration (what PFC divides by) on the dance and on its simulated performance, and the
# paired t against the unguided dances.
#
#   [HOLD_MODEL=FILE] [HOLD_SECONDS=S] experiments/paper-table/hold_easing.sh BUILD BEFORE_BUILD
#   (in a folder with corpus/ and models/)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
after="$1/dancerl"; before="$2/dancerl"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
model="${HOLD_MODEL:-models/base-small.ckpt}"
seconds="${HOLD_SECONDS:-5}"
variant() {  # variant NAME BINARY MODEL OPTIONS...
  local name="$1" bin="$2" ckpt="$3"; shift 3
  mkdir -p "$out/$name"
  for t in t15 t16 t17 t18 t19; do
    for s in 1 2 3 4; do
      local f="$out/$name/${t}_$s"
      "$bin" generate --ckpt "$ckpt" --music "corpus/music/$t.wav" --seconds "$seconds" \
        --out "$f.motion" --seed "$s" --threads 1 "$@" > /dev/null
      "$bin" score "$f.motion" --music "corpus/music/$t.wav" > "$f.score"
      "$bin" export "$f.motion" --out "$f.bvh" > /dev/null
      "$bin" physics imitate "$f.motion" --out "$f.played.motion" > /dev/null
      "$bin" export "$f.played.motion" --out "$f.played.bvh" > /dev/null
    done
  done
  echo "# $name done" >&2
}
variant "base, unguided" "$after" models/base-small.ckpt
variant "guided, no hold" "$after" "$model" --fgd-guidance 1
variant "guided, hold as applied" "$before" "$model" --fgd-guidance 1 --hold-contacts
variant "guided, hold eased" "$after" "$model" --fgd-guidance 1 --hold-contacts
echo "model $model, $seconds s dances"
/usr/bin/python3 "$here/hold_easing.py" "$out/base, unguided" "$out/guided, no hold" \
  "$out/guided, hold as applied" "$out/guided, hold eased"
