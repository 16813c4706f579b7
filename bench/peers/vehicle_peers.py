#!/usr/bin/env python3
"""Run the Python peers on a simulated vehicle flight (`attitude simulate flight -o F.csv`) and
write their estimates for `attitude eval EST --truth F.csv`.

Peers and settings as in broad_peers.py (bench/peers/setup.sh): official VQF (`vqf`) online
(`updateBatch`) and offline (`offlineVQF`), default parameters, 9D and 6D; Fusion (`imufusion`)
with its README's settings and gyroscope-bias estimator, 9D and 6D. The flights have a
magnetometer sample on every row. The peers reference heading to magnetic north (their earth
frame is ENU with y to magnetic north); the flights' truth is against true north, so their 9D
estimates are turned by the field's declination D (east positive): q_true = R_z(−D) ⊗ q_mag, as
`attitude run --declination-deg D` does for the project's filters.

Usage: python3 bench/peers/vehicle_peers.py FLIGHT.csv DECLINATION_DEG OUTDIR
       (writes OUTDIR/<peer>_<online|offline>_<9d|6d>.csv)
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from broad_peers import qmul, run_fusion, run_vqf, write  # noqa: E402


def main():
    src, decl_deg, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    with open(src) as f:
        header = f.readline().strip().split(",")
        d = np.genfromtxt(f, delimiter=",", dtype=np.float64, filling_values=np.nan)
    c = {n: d[:, i] for i, n in enumerate(header)}
    g = lambda p: np.ascontiguousarray(np.stack([c[f"{p}_{a}"] for a in "xyz"], axis=1))
    t, gyr, acc, mag = c["t"], g("gyr"), g("acc"), g("mag")
    ts = float(np.median(np.diff(t)))
    est = run_vqf(gyr, acc, mag, ts)
    est.update({k.replace("fusion_", "fusion_online_"): v for k, v in run_fusion(gyr, acc, mag, ts).items()})
    half = np.radians(decl_deg) / 2.0
    rz = np.array([np.cos(half), 0.0, 0.0, -np.sin(half)])  # R_z(−D)
    for name, q in est.items():
        if name.endswith("_9d"):
            q = qmul(np.tile(rz, (len(q), 1)), np.asarray(q))
        write(os.path.join(out, name + ".csv"), t, np.asarray(q))


if __name__ == "__main__":
    main()
