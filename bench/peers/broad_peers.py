#!/usr/bin/env python3
"""Run the Python peers on BROAD trials and write their estimates in the project's format.

Peers (installed from PyPI by `bench/peers/setup.sh`):
  - official VQF (`vqf`, Laidig & Seel 2023), online (`VQF.updateBatch`) and offline (`offlineVQF`),
    default parameters, 6D (`quat6D`) and 9D (`quat9D`). VQF's earth frame is ENU with y pointing
    to magnetic north (its heading correction drives atan2(m_x, m_y) of the earth-frame field to 0),
    the same frame as BROAD's ground truth: no conversion.
  - Fusion (`imufusion`, xioTechnologies), the settings its README recommends: convention ENU,
    gain 0.5, gyroscope range 2000 °/s, acceleration rejection 10°, magnetic rejection 10°,
    rejection timeout 5 s, plus its gyroscope bias (offset) estimator. Inputs converted to its
    units: gyro °/s, accelerometer g (9.81 m/s²). 6D: `update_no_magnetometer`.

Output: OUT/<peer>/<trial>.csv with columns t,q_w,q_x,q_y,q_z (one row per input row), to be
evaluated by `attitude eval` exactly like our own filters. With --check, the script also computes
the BROAD metric itself (numpy, from shared/data/broad/README.md) and prints per-peer means, an
independent cross-check of `attitude eval`.

Usage: python3 bench/peers/broad_peers.py [--data DIR] [--out DIR] [--check] [--trials 01,02]
"""
import argparse
import gzip
import json
import os
import sys
import time

import numpy as np


def load(path):
    with gzip.open(path, "rt") as f:
        header = f.readline().strip().split(",")
        data = np.genfromtxt(f, delimiter=",", dtype=np.float64, filling_values=np.nan)
    cols = {name: data[:, i] for i, name in enumerate(header)}
    return cols


def stack(cols, prefix, axes=("x", "y", "z")):
    return np.ascontiguousarray(np.stack([cols[f"{prefix}_{a}"] for a in axes], axis=1))


def run_vqf(gyr, acc, mag, ts):
    import vqf

    out = {}
    v = vqf.VQF(ts)
    r = v.updateBatch(gyr, acc, mag)
    out["vqf_online_9d"] = r["quat9D"]
    out["vqf_online_6d"] = r["quat6D"]
    r = vqf.offlineVQF(gyr, acc, mag, ts)
    out["vqf_offline_9d"] = r["quat9D"]
    out["vqf_offline_6d"] = r["quat6D"]
    return out


def fusion_setup(rate):
    """Fusion's AHRS and gyroscope-bias estimator with the settings its README recommends."""
    import imufusion

    ahrs = imufusion.Ahrs()
    s = imufusion.AhrsSettings()
    s.convention = imufusion.CONVENTION_ENU
    s.gain = 0.5
    s.gyroscope_range = 2000.0
    s.acceleration_rejection = 10.0
    s.magnetic_rejection = 10.0
    s.rejection_timeout = int(5 * rate)
    s.sample_rate = rate
    ahrs.set_settings(s)
    bias = imufusion.Bias()
    bs = imufusion.BiasSettings()
    bs.sample_rate = rate
    bias.set_settings(bs)
    return ahrs, bias


def run_fusion(gyr, acc, mag, ts):
    rate = 1.0 / ts
    out = {}
    for mode in ("9d", "6d"):
        ahrs, bias = fusion_setup(rate)
        g_dps = np.degrees(gyr)
        a_g = acc / 9.81
        q = np.empty((len(gyr), 4))
        for k in range(len(gyr)):
            g = bias.update(g_dps[k])
            if mode == "9d":
                ahrs.update(g, a_g[k], mag[k])
            else:
                ahrs.update_no_magnetometer(g, a_g[k])
            q[k] = ahrs.get_quaternion()
        out[f"fusion_{mode}"] = q
    return out


def write(path, t, q):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("t,q_w,q_x,q_y,q_z\n")
        for k in range(len(t)):
            f.write(",".join(repr(float(v)) for v in (t[k], q[k, 0], q[k, 1], q[k, 2], q[k, 3])) + "\n")


def qmul(a, b):
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1*w2 - x1*x2 - y1*y2 - z1*z2, w1*x2 + x1*w2 + y1*z2 - z1*y2,
                     w1*y2 - x1*z2 + y1*w2 + z1*x2, w1*z2 + x1*y2 - y1*x2 + z1*w2], axis=1)


def broad_errors(q_est, q_gt, movement, six_d):
    """BROAD metric (shared/data/broad/README.md): e = q_est ⊗ q_gt⁻¹ in the reference frame."""
    q_est = q_est / np.linalg.norm(q_est, axis=1, keepdims=True)
    q_gt = q_gt / np.linalg.norm(q_gt, axis=1, keepdims=True)
    inv = q_gt * np.array([1, -1, -1, -1])
    e = qmul(q_est, inv)
    m = (movement == 1) & np.all(np.isfinite(q_gt), axis=1)
    e = e[m]
    if six_d:
        # remove one constant heading offset: the circular mean of the per-sample heading error
        yaw = 2 * np.arctan2(e[:, 3], e[:, 0])
        off = np.arctan2(np.mean(np.sin(yaw)), np.mean(np.cos(yaw)))
        qz = np.array([np.cos(off / 2), 0, 0, -np.sin(off / 2)])
        e = qmul(np.tile(qz, (len(e), 1)), e)
    w = np.abs(e[:, 0])
    total = 2 * np.arccos(np.clip(w, 0, 1))
    heading = 2 * np.arctan(np.abs(e[:, 3] / e[:, 0]))
    incl = 2 * np.arccos(np.clip(np.sqrt(e[:, 0]**2 + e[:, 3]**2), 0, 1))
    rmse = lambda x: float(np.degrees(np.sqrt(np.mean(x**2))))
    return rmse(total), rmse(heading), rmse(incl)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", default=os.environ.get("ATTITUDE_DATA", os.path.join(root, "..", "shared", "data")))
    p.add_argument("--out", default=os.path.join(root, "out", "peers"))
    p.add_argument("--check", action="store_true")
    p.add_argument("--trials", default="")
    p.add_argument("--skip-fusion", action="store_true", help="Fusion's per-sample Python loop is slow")
    p.add_argument("--eval-only", nargs="*", metavar="NAME",
                   help="only evaluate existing estimates OUT/NAME/<trial>.csv (names ending in 6d: 6D metric)")
    a = p.parse_args()
    broad = os.path.join(a.data, "broad")
    if not os.path.isdir(broad):
        print(f"BROAD data not found at {broad} (set ATTITUDE_DATA); nothing to do")
        return 0
    files = sorted(f for f in os.listdir(broad) if f.endswith(".csv.gz"))
    if a.trials:
        keep = a.trials.split(",")
        files = [f for f in files if any(f.startswith(k) for k in keep)]
    summary = {}
    for f in files:
        trial = f[:-len(".csv.gz")]
        t0 = time.time()
        c = load(os.path.join(broad, f))
        t = c["t"]
        ts = float(np.median(np.diff(t)))
        gyr, acc, mag = stack(c, "gyr"), stack(c, "acc"), stack(c, "mag")
        q_gt = np.stack([c["q_w"], c["q_x"], c["q_y"], c["q_z"]], axis=1)
        if a.eval_only is not None:
            est = {}
            for name in a.eval_only:
                e = np.genfromtxt(os.path.join(a.out, name, trial + ".csv"), delimiter=",", skip_header=1)
                assert len(e) == len(t), f"{name}/{trial}: {len(e)} rows for {len(t)} samples"
                est[name] = e[:, 1:5]
            a.check = True
        else:
            est = run_vqf(gyr, acc, mag, ts)
            if not a.skip_fusion:
                est.update(run_fusion(gyr, acc, mag, ts))
        for name, q in est.items():
            if a.eval_only is None:
                write(os.path.join(a.out, name, trial + ".csv"), t, q)
            if a.check:
                summary.setdefault(name, []).append(broad_errors(q, q_gt, c["movement"], name.endswith("6d")))
        print(f"{trial}: {len(t)} samples, {time.time() - t0:.1f} s", file=sys.stderr)
    if a.check:
        print("peer,trials,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg")
        for name, rows in summary.items():
            m = np.mean(np.array(rows), axis=0)
            print(f"{name},{len(rows)},{m[0]:.3f},{m[1]:.3f},{m[2]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
