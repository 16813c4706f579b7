#!/usr/bin/env python3
"""How much of BROAD's inclination error is the time offset between the IMU and the optical truth.

BROAD's README (shared/data/broad/README.md) measures the IMU gyro lagging the optical rate by
about 1.2 samples (4.3 ms). An estimator cannot know the truth's clock, so every estimate scores
that offset as error on the fast trials. This script scores the estimates of `bash
bench/accuracy.sh` (out/accuracy/est/<name>/<trial>.csv[.gz]) with BROAD's inclination metric
(2·acos√(e_w² + e_z²) of e = q_est ⊗ q_gt⁻¹, the movement samples with truth) against the truth of
the same sample and of one and two samples (3.5, 7 ms) earlier: the mean over the trials of the
per-trial RMSE, degrees. A diagnostic of the data, not a metric to tune to.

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
SHIFTS = (0, 1, 2)


def rows(path, cols):
    with (gzip.open(path, "rt") if path.endswith(".gz") else open(path)) as f:
        r = csv.reader(f)
        head = next(r)
        idx = [head.index(c) for c in cols]
        return [[float(row[i]) if row[i] != "" else math.nan for i in idx] for row in r]


def inclination_deg(e, g):
    # e = q_est ⊗ q_gt⁻¹ (Hamilton, w first); inclination = 2·acos√(e_w² + e_z²).
    ew, ex, ey, ez = e
    gw, gx, gy, gz = g[0], -g[1], -g[2], -g[3]
    w = ew * gw - ex * gx - ey * gy - ez * gz
    z = ew * gz + ex * gy - ey * gx + ez * gw
    return math.degrees(2.0 * math.acos(min(1.0, math.sqrt(w * w + z * z))))


Q = ["q_w", "q_x", "q_y", "q_z"]
trials = sorted(glob.glob(os.path.join(a.truth, "*.csv.gz")))
if not trials:
    raise SystemExit(f"no BROAD trials in {a.truth}")
print("estimator," + ",".join(f"truth_{s}_earlier_deg" for s in SHIFTS))
for name in a.names.split(","):
    per_shift = {s: [] for s in SHIFTS}
    for f in trials:
        t = os.path.basename(f)
        # Ours write .csv.gz, the Python peers .csv.
        cands = [os.path.join(a.est, name, t), os.path.join(a.est, name, t[: -len(".gz")])]
        est_path = next((c for c in cands if os.path.exists(c)), None)
        if est_path is None:
            continue
        truth = rows(f, Q + ["movement"])
        est = rows(est_path, Q)
        for s in SHIFTS:
            sq = [
                inclination_deg(est[k], truth[k - s]) ** 2
                for k in range(s, min(len(est), len(truth)))
                if truth[k][4] == 1 and not math.isnan(truth[k - s][0]) and not math.isnan(est[k][0])
            ]
            per_shift[s].append(math.sqrt(sum(sq) / len(sq)))
    if per_shift[0]:
        n = len(per_shift[0])
        print(name + "," + ",".join(f"{sum(v) / n:.4f}" for v in per_shift.values()) + f"  # {n} trials")
