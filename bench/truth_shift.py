#!/usr/bin/env python3
"""How much of BROAD's inclination error is the time offset between the IMU and the optical truth.

BROAD's README (shared/data/broad/README.md) measures the IMU gyro lagging the optical rate by
about 1.2 samples (4.3 ms). An estimator cannot know the truth's clock, so every estimate scores
that offset as error on the fast trials. This script scores the estimates of `bash
bench/accuracy.sh` (out/accuracy/est/<name>/<trial>.csv[.gz]) by BROAD's inclination (the angle
between the estimated and the true vertical in the body frame, = 2·acos√(e_w² + e_z²) of
e = q_est ⊗ q_gt⁻¹; the movement samples with truth) against the truth `s` samples earlier, for
s = 0, 0.25, …, 2 (the true vertical interpolated linearly between samples and normalized): the
mean over the trials of the per-trial RMSE, degrees. A diagnostic of the data, not a metric to
tune to.

Usage: python3 bench/truth_shift.py [--est out/accuracy/est] [--truth ../shared/data/broad]
           [--names robust_offline_6d,vqf_offline_6d,robust_6d,vqf_online_6d]
"""
import argparse
import csv
import glob
import gzip
import math
import os

p = argparse.ArgumentParser()
p.add_argument("--est", default="out/accuracy/est")
p.add_argument("--truth", default=os.environ.get("ATTITUDE_DATA", "../shared/data") + "/broad")
p.add_argument("--names", default="robust_offline_6d,vqf_offline_6d,robust_6d,vqf_online_6d")
a = p.parse_args()
SHIFTS = [i / 4 for i in range(9)]


def rows(path, cols):
    with (gzip.open(path, "rt") if path.endswith(".gz") else open(path)) as f:
        r = csv.reader(f)
        head = next(r)
        idx = [head.index(c) for c in cols]
        return [[float(row[i]) if row[i] != "" else math.nan for i in idx] for row in r]


def up_in_body(q):
    # The navigation frame's z axis in the body frame: the third row of R(q) (Hamilton, w first).
    w, x, y, z = q
    return (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


Q = ["q_w", "q_x", "q_y", "q_z"]
trials = sorted(glob.glob(os.path.join(a.truth, "*.csv.gz")))
if not trials:
    raise SystemExit(f"no BROAD trials in {a.truth}")
truth = {}
for f in trials:
    t = rows(f, Q + ["movement"])
    truth[os.path.basename(f)] = ([up_in_body(r[:4]) for r in t], [r[4] == 1 for r in t])
print("estimator," + ",".join(f"truth_{s:g}_samples_earlier_deg" for s in SHIFTS))
for name in a.names.split(","):
    per_shift = [[] for _ in SHIFTS]
    for t, (ug, moving) in truth.items():
        # Ours write .csv.gz, the Python peers .csv.
        cands = [os.path.join(a.est, name, t), os.path.join(a.est, name, t[: -len(".gz")])]
        path = next((c for c in cands if os.path.exists(c)), None)
        if path is None:
            continue
        ue = [up_in_body(r) for r in rows(path, Q)]
        n = min(len(ue), len(ug))
        for i, s in enumerate(SHIFTS):
            k0, fr = int(s), s - int(s)
            sq = []
            for k in range(k0 + 1, n):
                if not moving[k]:
                    continue
                g0, g1, e = ug[k - k0], ug[k - k0 - 1], ue[k]
                g = [(1 - fr) * u + fr * v for u, v in zip(g0, g1)]
                ng = math.sqrt(sum(c * c for c in g))
                if not (ng > 0) or math.isnan(e[0]):
                    continue
                c = sum(u * v for u, v in zip(g, e)) / ng
                sq.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))) ** 2)
            per_shift[i].append(math.sqrt(sum(sq) / len(sq)))
    if per_shift[0]:
        n = len(per_shift[0])
        print(name + "," + ",".join(f"{sum(v) / n:.3f}" for v in per_shift) + f"  # {n} trials")
