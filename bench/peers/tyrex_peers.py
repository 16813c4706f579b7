#!/usr/bin/env python3
"""Run the Python peers on the TyREX smartphone recordings and write their estimates.

The recordings (`../shared/data/tyrex/README.md`) have one row per gyro sample with irregular
iOS time stamps, the accelerometer interpolated onto the gyro rows, and the magnetometer on the
first row at or after each of its samples (empty elsewhere, at a quarter to a third of the gyro's
rate). The peers take a fixed sample time, so each gets the mean step of the file
(`(t_end − t_0)/(N − 1)`, which keeps the integrated rotation), and the magnetometer as each
peer is meant to be given a slower sensor:

  - official VQF (`vqf`, Laidig & Seel 2023), defaults, online (`VQF.updateBatch`) and offline
    (`offlineVQF`), both with the last magnetometer sample held on every row (`offlineVQF` has
    one sample time for all sensors, and its heading pass would read a zero row as a heading of
    atan2(0, 0)). `--mag-multirate` gives the online filter VQF's multi-rate form instead
    (`VQF(gyrTs, accTs, magTs)` with `magTs` the file's mean magnetometer interval and
    `[0, 0, 0]` on the rows without a new sample, which `VQF::updateMag` skips): on the 41 files
    9D 22.10° against 21.97° held, so the held rows, the better for VQF, are the default.
  - Fusion (`imufusion`), the settings of `broad_peers.py` (its README's), its gyroscope-bias
    estimator; a zero magnetometer row skips its magnetometer correction. `--skip-fusion` (its
    per-sample Python loop takes about a minute for the 41 files).

Output: OUT/<peer>/<name>.csv with columns t,q_w,q_x,q_y,q_z (one row per input row), scored by
`attitude eval` exactly like our own filters (`bench/tyrex.sh`).

Usage: python3 bench/peers/tyrex_peers.py [--data DIR] [--out DIR] [--files SUBSTR,...]
       [--skip-fusion] [--mag-multirate]
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from broad_peers import fusion_setup, load, stack, write  # noqa: E402


def hold(mag):
    """The last magnetometer sample on every row (zeros before the first one)."""
    out = np.zeros_like(mag)
    last = np.zeros(3)
    for k in range(len(mag)):
        if np.all(np.isfinite(mag[k])):
            last = mag[k]
        out[k] = last
    return out


def run_vqf(gyr, acc, mag, ts, mag_ts, multirate):
    import vqf

    have = np.all(np.isfinite(mag), axis=1)
    held = hold(mag)
    sparse = np.where(have[:, None], mag, 0.0)
    out = {}
    if multirate:
        v = vqf.VQF(ts, ts, mag_ts)
        r = v.updateBatch(gyr, acc, np.ascontiguousarray(sparse))
    else:
        v = vqf.VQF(ts)
        r = v.updateBatch(gyr, acc, np.ascontiguousarray(held))
    out["vqf_online_9d"] = r["quat9D"]
    out["vqf_online_6d"] = r["quat6D"]
    r = vqf.offlineVQF(gyr, acc, np.ascontiguousarray(held), ts)
    out["vqf_offline_9d"] = r["quat9D"]
    out["vqf_offline_6d"] = r["quat6D"]
    return out


def run_fusion(gyr, acc, mag, ts):
    rate = 1.0 / ts
    mag = np.where(np.all(np.isfinite(mag), axis=1)[:, None], mag, 0.0)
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


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    data = os.environ.get("ATTITUDE_DATA", os.path.join(root, "..", "shared", "data"))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", default=os.path.join(data, "tyrex"), help="the folder of recordings")
    p.add_argument("--out", default=os.path.join(root, "out", "tyrex", "est"))
    p.add_argument("--files", default="", help="comma-separated substrings of the names to run")
    p.add_argument("--skip-fusion", action="store_true")
    p.add_argument("--mag-multirate", action="store_true",
                   help="online VQF: its multi-rate form (magTs, zero rows skipped) instead of the held field")
    a = p.parse_args()
    if not os.path.isdir(a.data):
        print(f"TyREX data not found at {a.data}; nothing to do")
        return 0
    files = sorted(f for f in os.listdir(a.data) if f.endswith(".csv.gz"))
    if a.files:
        keep = a.files.split(",")
        files = [f for f in files if any(k in f for k in keep)]
    for f in files:
        name = f[:-len(".csv.gz")]
        t0 = time.time()
        c = load(os.path.join(a.data, f))
        t = c["t"]
        ts = float((t[-1] - t[0]) / (len(t) - 1))
        gyr, acc, mag = stack(c, "gyr"), stack(c, "acc"), stack(c, "mag")
        t_mag = t[np.all(np.isfinite(mag), axis=1)]
        mag_ts = float((t_mag[-1] - t_mag[0]) / (len(t_mag) - 1)) if len(t_mag) > 1 else ts
        est = run_vqf(gyr, acc, mag, ts, mag_ts, a.mag_multirate)
        if not a.skip_fusion:
            est.update(run_fusion(gyr, acc, mag, ts))
        for peer, q in est.items():
            write(os.path.join(a.out, peer, name + ".csv"), t, q)
        print(f"{name}: {len(t)} rows, {time.time() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
