#!/usr/bin/env bash
# Soak: `dancerl launch local --actors 2` for MINUTES (default 10) on the shipped
# base model; every 30 s the resident memory (VmRSS) of each process of the run is sampled.
# At the end, per process: the peak RSS of the first and of the last third after warm-up
# (WARMUP seconds, default 120) and the growth between them; exit code 3 when a process grew
# more than 10 % after warm-up.
#
#   bench/soak.sh [BUILD_DIR] [MINUTES] [WARMUP_SECONDS]
#
# Writes runs/soak-<time>/rss.csv (time_s,pid,role,rss_kb) and the run's logs.
set -euo pipefail
build=${1:-build}
minutes=${2:-10}
warmup=${3:-120}
dancerl="$build/dancerl"
[ -x "$dancerl" ] || { echo "soak: $dancerl not found (build first)" >&2; exit 1; }
[ -d corpus ] || "$dancerl" corpus make --out corpus
run="soak-$(date +%Y%m%d-%H%M%S)"
mkdir -p "runs/$run"
csv="runs/$run/rss.csv"
echo "time_s,pid,role,rss_kb" > "$csv"

"$dancerl" launch local --actors 2 --iterations 100000 --run "$run" > "runs/$run/launch.out" 2>&1 &
launcher=$!
start=$(date +%s)
end=$((start + minutes * 60))
# The launcher's children (the roles) and the launcher itself.
while [ "$(date +%s)" -lt "$end" ] && kill -0 "$launcher" 2>/dev/null; do
  now=$(( $(date +%s) - start ))
  for pid in "$launcher" $(pgrep -P "$launcher" || true); do
    role=$(tr '\0' ' ' < "/proc/$pid/cmdline" 2>/dev/null | awk '{print ($2 == "launch" ? "launch" : $2)}')
    rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [ -n "$rss" ] && echo "$now,$pid,$role,$rss" >> "$csv"
  done
  sleep 30
done
kill -TERM "$launcher" 2>/dev/null || true
wait "$launcher" || true
echo "soak: $minutes min, $(grep -c '^iteration' "runs/$run/launch.out" || true) iterations; RSS in $csv"

# The learner's RSS swings with its phase (waiting ~0.4 GB, gradient ~0.65 GB for the small
# model), so growth compares peaks: the largest RSS of the first third after warm-up
# against the largest of the last third.
python3 - "$csv" "$warmup" <<'PY'
import collections, csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
warmup = float(sys.argv[2])
series = collections.defaultdict(list)
for r in rows:
    series[(r["role"], r["pid"])].append((float(r["time_s"]), int(r["rss_kb"])))
bad = False
print(f"{'process':<22}{'first-third peak':>18}{'last-third peak':>17}{'last':>10}{'growth':>9}")
for (role, pid), v in sorted(series.items()):
    after = [(t, kb) for t, kb in v if t >= warmup]
    if len(after) < 3:
        print(f"{role + ' ' + pid:<22} too few samples after warm-up")
        continue
    t0, t1 = after[0][0], after[-1][0]
    third = (t1 - t0) / 3
    early = max(kb for t, kb in after if t <= t0 + third)
    late = max(kb for t, kb in after if t >= t1 - third)
    growth = 100.0 * (late - early) / early
    bad |= growth > 10
    print(f"{role + ' ' + pid:<22}{early:>15} kB{late:>14} kB{after[-1][1]:>7} kB{growth:>8.1f}%")
sys.exit(3 if bad else 0)
PY
