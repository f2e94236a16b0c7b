"""Summary of hold_easing.sh: per folder of <track>_<seed>.{score,bvh,played.bvh}, the mean PFC
(dancerl score) with its standard error, the largest root acceleration |a| (z clipped at 0, as
PFC's) of the dance and of its simulated performance, and the paired t of PFC against the
first folder."""
import glob
import os
import sys

import numpy as np


def root_positions(bvh):
    lines = open(bvh).read().split("\n")
    start = next(i for i, l in enumerate(lines) if l.startswith("Frame Time")) + 1
    return np.array([[float(v) for v in l.split()[:3]] for l in lines[start:] if l.strip()])


def largest_root_acceleration(bvh, fps=30.0):
    p = root_positions(bvh)
    a = (p[2:] - 2 * p[1:-1] + p[:-2]) * fps * fps
    a[:, 1] = np.maximum(a[:, 1], 0)  # the BVH is y up
    return np.linalg.norm(a, axis=1).max()


def se(x):
    return np.std(x, ddof=1) / np.sqrt(len(x))


pfcs = {}
print("| dances | n | PFC | largest root acceleration, dance (m/s²) | the same, simulated |")
print("| --- | --- | --- | --- | --- |")
for folder in sys.argv[1:]:
    scores = sorted(glob.glob(os.path.join(folder, "t*_*[0-9].score")))
    pfc = []
    for f in scores:
        values = dict(l.split()[:2] for l in open(f) if len(l.split()) >= 2)
        pfc.append(float(values["pfc"]))
    kin = [largest_root_acceleration(f[: -len(".score")] + ".bvh") for f in scores]
    sim = [largest_root_acceleration(f[: -len(".score")] + ".played.bvh") for f in scores]
    pfcs[folder] = np.array(pfc)
    print(f"| {os.path.basename(folder)} | {len(pfc)} | {np.mean(pfc):.4f} ± {se(pfc):.4f} | "
          f"{np.mean(kin):.1f} ± {se(kin):.1f} | {np.mean(sim):.1f} ± {se(sim):.1f} |")
first = sys.argv[1]
for folder in sys.argv[2:]:
    d = pfcs[folder] - pfcs[first]
    print(f"{os.path.basename(folder)} against {os.path.basename(first)}: PFC "
          f"{100 * np.mean(d) / np.mean(pfcs[first]):+.1f} %, paired t {np.mean(d) / se(d):+.2f}")
