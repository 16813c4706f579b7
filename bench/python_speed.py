#!/usr/bin/env python3
"""Speed of the Python package `attitude` against the Rust batch update and the official Python
peers (vqf, imufusion), all in one run on one log. Prints the markdown table of docs/python.md.

What is timed (CPU time of the calling thread, best of --repeats interleaved rounds, divided by
the samples):
  - ours, batch: `attitude.<Filter>().update_batch(gyr, acc[, mag], dt=dt)`: one Python call,
    including the NumPy → Rust sample conversion and the output arrays;
  - Rust, batch: the Rust `OrientationFilter::update_batch` alone over samples already
    converted (`attitude._attitude._rust_update_batch`: the same library code, same build,
    same process, nothing converted), the same filter, default parameters, f64;
  - vqf, batch: `vqf.VQF(Ts).updateBatch(gyr, acc[, mag])` (official VQF, C++);
  - per-sample loops: a Python `for` loop over the rows calling ours `f.update(g, a, m, dt=Ts)`,
    `vqf.VQF(Ts).update(g, a, m)` and imufusion's `Ahrs.update(g_deg, a_g, m)`
    (`update_no_magnetometer` in 6D); the loop's own cost (row indexing) is in all three.

Usage (from the repository root; the peers as pinned in bench/peers/setup.sh):
  python3 -m venv v && v/bin/pip install ./python "vqf==2.1.2" "imufusion==1.3.3"
  v/bin/python bench/python_speed.py ../shared/data/broad/07_undisturbed_fast_rotation_B.csv.gz
"""

import argparse
import os
import sys
import time

import numpy as np

import attitude


def best_ns(fn, n, repeats):
    """Best of `repeats` runs of `fn`, ns per sample, in CPU time of this thread (a busy shared
    machine stretches wall time, not the CPU time a call uses)."""
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.thread_time_ns()
        fn()
        times.append(time.thread_time_ns() - t0)
    return min(times) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log")
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--loop-samples", type=int, default=20000, help="rows timed in the per-sample loops")
    a = ap.parse_args()

    import imufusion
    import vqf

    d = attitude.read_log(a.log)
    gyr, acc, mag, dt = d["gyr"], d["acc"], d["mag"], d["dt"]
    n = len(gyr)
    ts = float(np.median(dt))
    gyr_c, acc_c, mag_c = (np.ascontiguousarray(x) for x in (gyr, acc, mag))

    print(f"log: {os.path.basename(a.log)}, {n} samples, Ts = {ts * 1e3:.3f} ms; "
          f"best of {a.repeats} interleaved rounds; numpy {np.__version__}, "
          f"python {sys.version.split()[0]}\n")
    print("| what | mode | ns per sample | ratio |")
    print("|---|---|---:|---|")
    classes = [("robust", attitude.Robust), ("mahony", attitude.Mahony), ("madgwick", attitude.Madgwick)]
    # Python batch and Rust batch alternate round by round, and each keeps its best round, so
    # that a busy machine disturbs both alike.
    ours_batch, rust, vqf_batch = {}, {}, {}
    for _ in range(a.repeats):
        for name, cls in classes:
            for mode in ("9d", "6d"):
                m = mag if mode == "9d" else None
                ns = best_ns(lambda: cls().update_batch(gyr, acc, m, dt=dt), n, 1)
                ours_batch[(name, mode)] = min(ns, ours_batch.get((name, mode), np.inf))
                prepared = attitude._attitude._prepare_samples(gyr, acc, m, dt)
                ns = best_ns(lambda: attitude._attitude._rust_update_batch(name, prepared), n, 1)
                rust[(name, mode)] = min(ns, rust.get((name, mode), np.inf))
        for mode in ("9d", "6d"):
            if mode == "9d":
                ns = best_ns(lambda: vqf.VQF(ts).updateBatch(gyr_c, acc_c, mag_c), n, 1)
            else:
                ns = best_ns(lambda: vqf.VQF(ts).updateBatch(gyr_c, acc_c), n, 1)
            vqf_batch[mode] = min(ns, vqf_batch.get(mode, np.inf))
    for name, cls in classes:
        for mode in ("9d", "6d"):
            ns, r = ours_batch[(name, mode)], rust[(name, mode)]
            label = f"`attitude.{cls.__name__}.update_batch`" + (" (default filter)" if name == "robust" else "")
            print(f"| {label} | {mode} | {ns:.1f} | {ns / r:.3f} × Rust `update_batch` ({r:.1f} ns) |")
    for mode in ("9d", "6d"):
        ns = vqf_batch[mode]
        ours = ours_batch[("robust", mode)]
        print(f"| `vqf.VQF.updateBatch` (official VQF) | {mode} | {ns:.1f} | ours (robust) {ours / ns:.3f} × VQF |")

    k = min(a.loop_samples, n)
    rows = [(gyr_c[i], acc_c[i], mag_c[i]) for i in range(k)]
    rows_f = [(np.degrees(g), x / 9.80665, m) for (g, x, m) in rows]

    def ours_loop(nine):
        f = attitude.Robust()
        for g, x, m in rows:
            f.update(g, x, m if nine else None, dt=ts)

    def vqf_loop(nine):
        f = vqf.VQF(ts)
        if nine:
            for g, x, m in rows:
                f.update(g, x, m)
        else:
            for g, x, _ in rows:
                f.update(g, x)

    def fusion_loop(nine):
        ahrs = imufusion.Ahrs()
        s = imufusion.AhrsSettings()
        s.convention = imufusion.CONVENTION_ENU
        s.sample_rate = 1.0 / ts
        ahrs.set_settings(s)
        if nine:
            for g, x, m in rows_f:
                ahrs.update(g, x, m)
        else:
            for g, x, _ in rows_f:
                ahrs.update_no_magnetometer(g, x)

    for mode in ("9d", "6d"):
        nine = mode == "9d"
        o = best_ns(lambda: ours_loop(nine), k, a.repeats)
        v = best_ns(lambda: vqf_loop(nine), k, a.repeats)
        fu = best_ns(lambda: fusion_loop(nine), k, a.repeats)
        print(f"| per-sample loop: `attitude.Robust.update` | {mode} | {o:.1f} | |")
        print(f"| per-sample loop: `vqf.VQF.update` | {mode} | {v:.1f} | ours {o / v:.3f} × |")
        print(f"| per-sample loop: `imufusion.Ahrs.update{'' if nine else '_no_magnetometer'}` | {mode} | {fu:.1f} | ours {o / fu:.3f} × |")


if __name__ == "__main__":
    main()
