#!/usr/bin/env python3
"""Run the official VQF (PyPI `vqf`, Laidig & Seel 2023; installed by bench/peers/setup.sh) on the
fault-scenario files of `attitude simulate faults` and write its 9D estimates.

VQF takes one fixed sample time: we give it the nominal 1/R of the file name; it sees the rows
as they are (NaN, inf, 1e6, flipped rows, gaps, jitter), with no cleaning, as a user would call it.

Usage: python3 bench/peers/robustness_vqf.py IN_DIR OUT_DIR
  IN_DIR holds <scenario>_<rate>.csv; OUT_DIR gets <scenario>_<rate>.csv with q_w,q_x,q_y,q_z,
  one row per input row.
"""
import os
import sys

import numpy as np
import vqf


def main():
    src, dst = sys.argv[1], sys.argv[2]
    os.makedirs(dst, exist_ok=True)
    for name in sorted(os.listdir(src)):
        if not name.endswith(".csv"):
            continue
        rate = float(name.rsplit("_", 1)[1][: -len(".csv")])
        with open(os.path.join(src, name)) as f:
            header = f.readline().strip().split(",")
            data = np.genfromtxt(f, delimiter=",", dtype=np.float64, filling_values=np.nan)
        col = {h: data[:, i] for i, h in enumerate(header)}
        stack = lambda p: np.ascontiguousarray(np.stack([col[f"{p}_{a}"] for a in "xyz"], axis=1))
        v = vqf.VQF(1.0 / rate)
        q = v.updateBatch(stack("gyr"), stack("acc"), stack("mag"))["quat9D"]
        np.savetxt(os.path.join(dst, name), q, delimiter=",", header="q_w,q_x,q_y,q_z", comments="")


if __name__ == "__main__":
    main()
