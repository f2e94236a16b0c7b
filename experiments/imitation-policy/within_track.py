#!/usr/bin/env python3
"""AUC of the window's r_imit (mean over its frames of eq. 5's four weighted terms), artifact
windows against clean ones: over the whole corpus, and within each music track (each artifact
window against the clean windows of its own track, pooled), from `physics_bench study --dump`."""
import csv, json, sys, collections, statistics

dump, manifest = sys.argv[1], sys.argv[2]
track_of = {c["id"]: c["track"] for c in json.load(open(manifest))["clips"]}
win = {}
for row in csv.DictReader(open(dump)):
    w = win.setdefault(row["window"], {"clip": row["clip"], "type": row["type"], "r": []})
    w["r"].append(sum(float(row[k]) for k in ("rot", "vel", "pos", "glob")))
for w in win.values():
    w["mean"] = statistics.fmean(w["r"])
    w["track"] = track_of[w["clip"]]

def auc(pos, neg):  # P(clean > artifact), ties half
    n = 0.0
    for a in pos:
        for c in neg:
            n += 1.0 if c > a else 0.5 if c == a else 0.0
    return n / (len(pos) * len(neg))

clean = [w for w in win.values() if w["type"] == "clean"]
art = [w for w in win.values() if w["type"] != "clean"]
print(f"windows: {len(clean)} clean, {len(art)} artifact")
print(f"corpus AUC: {auc([a['mean'] for a in art], [c['mean'] for c in clean]):.3f}")
by_track = collections.defaultdict(list)
for c in clean: by_track[c["track"]].append(c["mean"])
kinds = collections.defaultdict(lambda: [0.0, 0])
tot, n = 0.0, 0
for a in art:
    same = by_track[a["track"]]
    x = auc([a["mean"]], same)
    tot += x * len(same); n += len(same)
    k = kinds[a["type"]]; k[0] += x * len(same); k[1] += len(same)
print(f"within-track AUC (pooled pairs): {tot / n:.3f}; " +
      ", ".join(f"{t} {v[0] / v[1]:.3f}" for t, v in sorted(kinds.items())))
sd_all = statistics.pstdev([c["mean"] for c in clean])
sd_in = statistics.fmean([statistics.pstdev(v) for v in by_track.values() if len(v) > 1])
print(f"clean r_imit spread: corpus sd {sd_all:.3f}, mean within-track sd {sd_in:.3f}")
