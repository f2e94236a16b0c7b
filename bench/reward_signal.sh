#!/usr/bin/env bash
# Does the imitation reward (eq. 5) see penetration beyond speed, does a
# self-contact margin in the simulation make it see more, and does the simulation's
# self-contact force (the `self_contact_force` metric) see it?
#
#   bench/reward_signal.sh BUILD_DIR MOTIONS_DIR [VALUES...]       (default margins: 0 0.02 0.04)
#   SWEEP=fmax bench/reward_signal.sh BUILD_DIR MOTIONS_DIR [VALUES...]  (default 0.05 0.1 0.2 0.4)
#
# SWEEP=margin (the default) varies `dancerl score --self-contact-margin M` (m); SWEEP=fmax
# varies the imitator's residual force bound instead (`dancerl score --fmax F`, x body
# weight; 0.2 is the default): does a tighter or looser bound give eq. 5 a penetration signal?
#
# Scores every 5 s window (frames 0, 150, 300, 450) of every NAME-tTRACK-SEED.motion in
# MOTIONS_DIR (e.g. the 20 s dances `bench/paper_tables --motions` writes) with
# `dancerl score --self-contact-margin M`, then prints, per margin, the within-track Spearman
# rank correlation of r_imit with the penetration rate, with the magnitude of motion, and the
# partial one of r_imit with penetration at a given magnitude (averaged over the tracks);
# the same for minus the self-contact force (the learner's --imitation self_contact) and for r_imit
# minus it (equal weights). A reward
# carries a penetration signal of its own only if its partial one is clearly negative.
# A second table shows the advantage the learner would build from r_imit or minus the force
# (z-scores or ranks, plus beta A_anti) and how it correlates with penetration and magnitude.
set -euo pipefail
usage="usage: [SWEEP=margin|fmax] bench/reward_signal.sh BUILD_DIR MOTIONS_DIR [VALUES...]"
build=${1:?$usage}
motions=${2:?$usage}
shift 2
values=("$@")
case ${SWEEP:-margin} in
  margin) option=--self-contact-margin label="margin (m)"; [ ${#values[@]} -gt 0 ] || values=(0 0.02 0.04) ;;
  fmax) option=--fmax label="residual bound (x body weight)"; [ ${#values[@]} -gt 0 ] || values=(0.05 0.1 0.2 0.4) ;;
  *) echo "reward_signal: SWEEP must be margin or fmax, not '$SWEEP'" >&2; exit 1 ;;
esac
[ -x "$build/dancerl" ] || { echo "reward_signal: $build/dancerl not found" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
shopt -s nullglob
files=("$motions"/*.motion)
[ ${#files[@]} -gt 0 ] || { echo "reward_signal: no .motion files in $motions" >&2; exit 1; }
n=0
for f in "${files[@]}"; do
  b=$(basename "$f" .motion)
  for start in 0 150 300 450; do
    for m in "${values[@]}"; do
      "$build/dancerl" score "$f" --json --start "$start" --frames 150 $option "$m" \
        > "$out/$b-w$start.m$m.json"
    done
  done
  n=$((n + 1))
  echo "reward_signal: $n dances scored" >&2
done
python3 - "$out" "$label" "${values[@]}" <<'PY'
import collections, glob, json, math, os, re, sys
folder, label, values = sys.argv[1], sys.argv[2], sys.argv[3:]
def ranks(v):
    order = sorted(range(len(v)), key=lambda i: v[i]); r = [0.0] * len(v); i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]: j += 1
        for k in range(i, j + 1): r[order[k]] = (i + j) / 2
        i = j + 1
    return r
def corr(a, b):
    n = len(a); ma = sum(a) / n; mb = sum(b) / n
    sa = math.sqrt(sum((x - ma) ** 2 for x in a)); sb = math.sqrt(sum((y - mb) ** 2 for y in b))
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (sa * sb) if sa > 0 and sb > 0 else 0.0
print("| %s | reward |" % label + " windows | tracks | mean | falls | reward ~ penetration | reward ~ magnitude | partial reward ~ penetration given magnitude |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
signals = {"r_imit": lambda d: d["r_imit"], "-self_contact_force": lambda d: -d["metrics"]["self_contact_force"],
           "r_imit-self_contact_force": lambda d: d["r_imit"] - d["metrics"]["self_contact_force"]}
# Every window's score per value, grouped by track, read once for both tables.
scores = {}
for m in values:
    scores[m] = collections.defaultdict(list)
    for f in glob.glob(os.path.join(folder, "*.m%s.json" % m)):
        found = re.search(r"-(t[^-]+)-\d+-w\d+\.m", os.path.basename(f))
        if not found: continue  # not NAME-TRACK-SEED.motion: no track to group by
        scores[m][found.group(1)].append(json.load(open(f)))
for m, (signal, value) in ((m, s) for m in values for s in signals.items()):
    by_track = {track: [(value(d), d["metrics"]["penetration_rate"], d["metrics"]["magnitude"], d["failed"]) for d in v]
                for track, v in scores[m].items()}
    rp, rm, part, rows = [], [], [], []
    for v in by_track.values():
        if len(v) < 4: continue
        a, p, g = (ranks([x[i] for x in v]) for i in range(3))
        rxy, rxz, ryz = corr(a, p), corr(a, g), corr(p, g)
        rp.append(rxy); rm.append(rxz)
        part.append((rxy - rxz * ryz) / math.sqrt(max(1e-12, (1 - rxz ** 2) * (1 - ryz ** 2))))
        rows += v
    if not rp: continue
    k = len(rp)
    print("| %s | %s | %d | %d | %.4f | %d | %+.3f | %+.3f | %+.3f |" % (m, signal, len(rows), k, sum(x[0] for x in rows) / len(rows),
          sum(x[3] for x in rows), sum(rp) / k, sum(rm) / k, sum(part) / k))
# The advantage the learner would step along (per track: z-scores of the rewards, the
# default, or of their mid-ranks, --rank-advantages; clipped at 5; plus beta times A_anti
# made the same way from eq. 6): its Pearson correlation with the penetration rate (a step
# along it lowers penetration when negative) and with the magnitude of motion.
def normalized(v, rank):
    v = ranks(v) if rank else v
    n = len(v); mu = sum(v) / n; sd = math.sqrt(sum((x - mu) ** 2 for x in v) / n)
    return [max(-5.0, min(5.0, (x - mu) / (sd + 1e-6))) for x in v]
print()
print("| %s | A_imit from | normalized | beta | windows | tracks | A ~ penetration | A ~ magnitude |" % label)
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for m in values:
    groups = [v for v in scores[m].values() if len(v) >= 4]
    if not groups: continue
    for (signal, value), rank, beta in ((s, r, b) for s in list(signals.items())[:2] for r in (False, True) for b in (0, 0.5, 1)):
        cp = cm = 0.0
        for v in groups:
            a = [x + beta * y for x, y in zip(normalized([value(d) for d in v], rank), normalized([d["r_anti"] for d in v], rank))]
            cp += corr(a, [d["metrics"]["penetration_rate"] for d in v]); cm += corr(a, [d["metrics"]["magnitude"] for d in v])
        print("| %s | %s | %s | %g | %d | %d | %+.3f | %+.3f |" % (m, signal, "ranks" if rank else "z-scores", beta,
              sum(len(v) for v in groups), len(groups), cp / len(groups), cm / len(groups)))
PY
