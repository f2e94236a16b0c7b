#!/usr/bin/env python3
"""What the fine-tuning's rewards see of penetration, from a metrics database (runs/RUN/metrics.db).

Every accepted sample, grouped by (run, version, music track): the groups eq. 3 normalizes
over. In each group (4 or more samples) the Spearman rank correlations of r_imit with the
sample's penetration rate and with its magnitude, the partial rank correlation of r_imit with
penetration at a given magnitude, and those of eq. 6 (r_anti) and of FGD with penetration;
printed as the mean over a run's groups.

    python3 experiments/paper-table/reward_vs_penetration.py runs/paper-.../metrics.db
"""
import collections
import sqlite3
import statistics
import sys


def ranks(v):
    order = sorted(range(len(v)), key=lambda i: v[i])
    r = [0.0] * len(v)
    i = 0
    while i < len(v):
        j = i
        while j + 1 < len(v) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2  # ties share their mean rank
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    if len(set(ra)) < 2 or len(set(rb)) < 2:
        return None
    return statistics.correlation(ra, rb)


def partial(a, b, c):  # rank correlation of a and b at a given c
    rab, rac, rbc = spearman(a, b), spearman(a, c), spearman(b, c)
    if None in (rab, rac, rbc) or abs(rac) > 0.999 or abs(rbc) > 0.999:
        return None
    return (rab - rac * rbc) / ((1 - rac**2) * (1 - rbc**2)) ** 0.5


def metric(key):
    return f"(select value from sample_metrics m where m.sample_id = s.sample_id and key = '{key}')"


def main(path):
    db = sqlite3.connect(path)
    rows = db.execute(
        f"select s.run_id, s.version, s.track_id, s.r_imit, s.r_anti, {metric('penetration_rate')},"
        f" {metric('magnitude')}, {metric('fgd')} from samples s"
        " where s.accepted = 1 and s.r_imit is not null").fetchall()
    groups = collections.defaultdict(list)
    for run, version, track, *values in rows:
        if None not in values:
            groups[(run, version, track)].append(values)
    out = collections.defaultdict(lambda: collections.defaultdict(list))
    for (run, _, _), samples in groups.items():
        if len(samples) < 4:
            continue
        r, anti, pen, mag, fgd = zip(*samples)
        for name, value in (("r_imit~penetration", spearman(r, pen)),
                            ("r_imit~magnitude", spearman(r, mag)),
                            ("r_imit~penetration|magnitude", partial(r, pen, mag)),
                            ("r_anti~penetration", spearman(anti, pen)),
                            ("fgd~penetration", spearman(fgd, pen))):
            if value is not None:
                out[run][name].append(value)
    for run, d in sorted(out.items()):
        print(run + ": " + ", ".join(f"{k} {statistics.fmean(v):+.3f}" for k, v in d.items()) +
              f" ({len(d['r_imit~penetration'])} groups)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: reward_vs_penetration.py METRICS_DB")
    main(sys.argv[1])
