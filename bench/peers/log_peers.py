#!/usr/bin/env python3
"""Run the Python peers on a flight log's samples, exported by `attitude export LOG -o X.csv`
(body FLU, rad/s, m/s², µT; the magnetometer on the first IMU row at or after its own time stamp,
NaN elsewhere), and write their estimates for `attitude eval EST --truth LOG`.

Peers (bench/peers/setup.sh), settings as in broad_peers.py:
  - official VQF (`vqf`), online, default parameters, 9D (`quat9D`) and 6D (`quat6D`). VQF needs
    one sample time: the median IMU interval. Rows without a new magnetometer sample get a zero
    vector, which VQF skips (its magnetometer update returns on an all-zero sample), so VQF sees
    each magnetometer sample once.
  - Fusion (`imufusion`): its update takes a magnetometer sample on every call, so the last one
    is held (sample-and-hold) between new samples; 6D: `update_no_magnetometer`.
VQF's and Fusion's earth frame is ENU with y to magnetic north, the project's: no conversion.

Usage: python3 bench/peers/log_peers.py SAMPLES.csv OUTDIR   (writes OUTDIR/<peer>_<mode>.csv)
"""
import os
import sys

import numpy as np


def main():
    src, out = sys.argv[1], sys.argv[2]
    with open(src) as f:
        header = f.readline().strip().split(",")
        d = np.genfromtxt(f, delimiter=",", dtype=np.float64)
    c = {n: d[:, i] for i, n in enumerate(header)}
    g = lambda p: np.ascontiguousarray(np.stack([c[f"{p}_{a}"] for a in "xyz"], axis=1))
    t, gyr, acc, mag = c["t"], g("gyr"), g("acc"), g("mag")
    ts = float(np.median(np.diff(t)))
    os.makedirs(out, exist_ok=True)

    def write(name, q):
        with open(os.path.join(out, name + ".csv"), "w") as f:
            f.write("t,q_w,q_x,q_y,q_z\n")
            for k in range(len(t)):
                f.write(",".join(repr(float(v)) for v in (t[k], *q[k])) + "\n")

    import vqf

    mag0 = np.ascontiguousarray(np.where(np.isfinite(mag), mag, 0.0))
    r = vqf.VQF(ts).updateBatch(gyr, acc, mag0)
    write("vqf_9d", r["quat9D"])
    write("vqf_6d", r["quat6D"])

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from broad_peers import fusion_setup

    held = mag.copy()
    last = np.array([np.nan] * 3)
    for k in range(len(held)):
        if np.all(np.isfinite(held[k])):
            last = held[k]
        held[k] = last
    for mode in ("9d", "6d"):
        ahrs, bias = fusion_setup(1.0 / ts)
        q = np.empty((len(t), 4))
        for k in range(len(t)):
            gk = bias.update(np.degrees(gyr[k]))
            if mode == "9d" and np.all(np.isfinite(held[k])):
                ahrs.update(gk, acc[k] / 9.81, held[k])
            else:
                ahrs.update_no_magnetometer(gk, acc[k] / 9.81)
            q[k] = ahrs.get_quaternion()
        write(f"fusion_{mode}", q)


if __name__ == "__main__":
    main()
