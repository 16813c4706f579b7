#!/usr/bin/env python3
"""Times official VQF's and Fusion's native code through their Python packages on the same data
as `attitude bench --input FILE`, so the ns per update can be compared in one run.

What the timing includes:
  - vqf_online: `VQF(Ts).updateBatch(gyr, acc[, mag])`: one Python call, the C++ loop over all
    samples inside it (no per-sample Python overhead), plus copying the outputs into numpy arrays.
  - vqf_offline: `offlineVQF(gyr, acc, mag, Ts)`: the whole acausal estimate (several passes).
  - fusion: imufusion has no batch call: one Python call per sample (`Ahrs.update` /
    `update_no_magnetometer`), so the Python call overhead (hundreds of ns) dominates; reported
    as is and labelled.
Each is the best of 3 runs, divided by the number of samples.

Usage: python3 bench/peers/native_speed.py FILE.csv[.gz]
"""
import gzip
import sys
import time

import numpy as np


def load(path):
    op = gzip.open if path.endswith(".gz") else open
    with op(path, "rt") as f:
        header = f.readline().strip().split(",")
        data = np.genfromtxt(f, delimiter=",", dtype=np.float64, filling_values=np.nan)
    c = {n: data[:, i] for i, n in enumerate(header)}
    g = lambda p: np.ascontiguousarray(np.stack([c[f"{p}_{a}"] for a in "xyz"], axis=1))
    return c["t"], g("gyr"), g("acc"), g("mag")


def best(fn, n, repeats=3, clock=time.perf_counter):
    """The best of `repeats` runs of `fn` by `clock`, in ns per each of `n` samples."""
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times) / n * 1e9


def main():
    import imufusion
    import vqf

    t, gyr, acc, mag = load(sys.argv[1])
    ts = float(np.median(np.diff(t)))
    n = len(t)
    print("peer,mode,ns_per_update,what")
    print(f"vqf_online,6d,{best(lambda: vqf.VQF(ts).updateBatch(gyr, acc), n):.1f},C++ loop in one batch call")
    print(f"vqf_online,9d,{best(lambda: vqf.VQF(ts).updateBatch(gyr, acc, mag), n):.1f},C++ loop in one batch call")
    print(f"vqf_offline,9d,{best(lambda: vqf.offlineVQF(gyr, acc, mag, ts), n):.1f},whole offline estimate")
    g_dps, a_g = np.degrees(gyr), acc / 9.81

    def fusion(nine):
        ahrs = imufusion.Ahrs()
        s = imufusion.AhrsSettings()
        s.convention = imufusion.CONVENTION_ENU
        s.sample_rate = 1.0 / ts
        ahrs.set_settings(s)
        if nine:
            for k in range(n):
                ahrs.update(g_dps[k], a_g[k], mag[k])
        else:
            for k in range(n):
                ahrs.update_no_magnetometer(g_dps[k], a_g[k])

    print(f"fusion,6d,{best(lambda: fusion(False), n):.1f},one Python call per sample")
    print(f"fusion,9d,{best(lambda: fusion(True), n):.1f},one Python call per sample")


if __name__ == "__main__":
    main()
