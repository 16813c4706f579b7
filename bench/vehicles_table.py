#!/usr/bin/env python3
"""The tables of docs/vehicles.md from the estimates that bench/vehicles.sh writes.

For each flight (OUT/<flight>.csv, the truth) and estimate (OUT/<flight>/<name>_<9d|6d>.csv) the
errors come from `attitude eval EST --truth TRUTH --csv` (the project's one metric), over:
  - the whole flight: total RMSE (6D: one constant heading offset removed, `--mode 6d`);
  - the turns: the truth's rows where the true yaw rate (from the truth quaternions, d/dt of the
    unwrapped ZYX yaw) is at least 0.1 rad/s, merged across gaps under 2 s, segments of 3 s or
    more; inclination error mean and max (`eval --movement-only` on a copy of the truth with that
    `movement` mask);
  - after the turns: 5 to 15 s after each turn segment ends (cut at the next turn): the largest
    inclination error there, i.e. what is left 5 s after the turn.

Usage: python3 bench/vehicles_table.py OUT FLIGHT... (prints markdown, writes OUT/table.csv)
"""
import csv
import os
import subprocess
import sys

import numpy as np

A = os.environ.get("ATTITUDE_BIN", "target/release/attitude")

ESTIMATORS = [
    # file stem, label
    ("robust", "`robust` online (GNSS/airspeed aiding, the default)"),
    ("robust_noaid", "`robust` online `--no-aiding`"),
    ("robust_offline", "`robust --offline`"),
    ("mahony", "`mahony` (aided)"),
    ("mahony_noaid", "`mahony --no-aiding`"),
    ("madgwick", "`madgwick` (aided)"),
    ("madgwick_noaid", "`madgwick --no-aiding`"),
    ("vqf_online", "official VQF online"),
    ("vqf_offline", "official VQF offline"),
    ("fusion_online", "Fusion (imufusion)"),
]


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        d = np.genfromtxt(f, delimiter=",", dtype=np.float64, filling_values=np.nan)
    return header, d


def turn_windows(t, q):
    w, x, y, z = q.T
    yaw = np.unwrap(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    rate = np.gradient(yaw, t)
    on = np.abs(rate) >= 0.1
    segs, k = [], 0
    while k < len(t):
        if on[k]:
            j = k
            while j + 1 < len(t) and on[j + 1]:
                j += 1
            if segs and t[k] - segs[-1][1] < 2.0:
                segs[-1][1] = t[j]
            else:
                segs.append([t[k], t[j]])
            k = j + 1
        else:
            k += 1
    segs = [s for s in segs if s[1] - s[0] >= 3.0]
    turn = np.zeros(len(t), bool)
    after = np.zeros(len(t), bool)
    for i, (a, b) in enumerate(segs):
        turn |= (t >= a) & (t <= b)
        nxt = segs[i + 1][0] if i + 1 < len(segs) else np.inf
        after |= (t >= b + 5.0) & (t <= min(b + 15.0, nxt))
    return segs, turn, after


def masked_truth(path, header, d, mask, name):
    out = path[:-4] + f".{name}.csv"
    cols = [c for c in header if c in ("t", "q_w", "q_x", "q_y", "q_z")]
    idx = [header.index(c) for c in cols]
    with open(out, "w") as f:
        f.write(",".join(cols + ["movement"]) + "\n")
        for k in range(len(d)):
            f.write(",".join(repr(float(d[k, i])) for i in idx) + f",{int(mask[k])}\n")
    return out


def evaluate(est, truth, mode, masked):
    args = [A, "eval", est, "--truth", truth, "--mode", mode, "--csv"]
    if masked:
        args.append("--movement-only")
    r = subprocess.run(args, check=True, capture_output=True, text=True).stdout.splitlines()
    row = dict(zip(r[0].split(","), r[1].split(",")))
    return {k: float(v) for k, v in row.items() if k.endswith("_deg") and v}


def main():
    out, flights = sys.argv[1], sys.argv[2:]
    rows = []
    for fl in flights:
        truth = os.path.join(out, fl + ".csv")
        header, d = load(truth)
        t = d[:, header.index("t")]
        q = d[:, [header.index(c) for c in ("q_w", "q_x", "q_y", "q_z")]]
        segs, turn, after = turn_windows(t, q)
        tt = masked_truth(truth, header, d, turn, "turns")
        ta = masked_truth(truth, header, d, after, "after")
        print(f"\n### {fl}\n\nturns (|yaw rate| ≥ 0.1 rad/s, ≥ 3 s): "
              + ", ".join(f"{a:.1f}–{b:.1f} s" for a, b in segs) + "\n")
        print("| estimator | mode | inclination during turns, mean / max ° | inclination 5–15 s after, max ° | total RMSE ° | inclination RMSE ° |")
        print("|---|---|---|---|---|---|")
        for stem, label in ESTIMATORS:
            for mode in ("9d", "6d"):
                est = os.path.join(out, fl, f"{stem}_{mode}.csv")
                if not os.path.exists(est):
                    continue
                whole = evaluate(est, truth, mode, False)
                dur = evaluate(est, tt, mode, True) if turn.any() else {}
                aft = evaluate(est, ta, mode, True) if after.any() else {}
                r = {
                    "flight": fl, "estimator": stem, "mode": mode,
                    "turn_incl_mean_deg": dur.get("inclination_mean_deg", np.nan),
                    "turn_incl_max_deg": dur.get("inclination_max_deg", np.nan),
                    "after_incl_max_deg": aft.get("inclination_max_deg", np.nan),
                    "total_rmse_deg": whole["total_rmse_deg"],
                    "inclination_rmse_deg": whole["inclination_rmse_deg"],
                }
                rows.append(r)
                print(f"| {label} | {mode.upper()} | {r['turn_incl_mean_deg']:.2f} / {r['turn_incl_max_deg']:.2f} "
                      f"| {r['after_incl_max_deg']:.2f} | {r['total_rmse_deg']:.2f} | {r['inclination_rmse_deg']:.2f} |")
    with open(os.path.join(out, "table.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
