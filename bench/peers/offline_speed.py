#!/usr/bin/env python3
"""The offline estimate's cost against official VQF's, in one process on the same data:
`attitude.robust_offline` (the whole-log smoother of `attitude run --offline`, docs/offline.md;
magnetometer-latency search included) and `vqf.offlineVQF` (official VQF's acausal estimate,
several passes of its filter), 9D and 6D. CPU time of the process (`time.process_time`), best of
5, divided by the number of samples; both include their Python call and output arrays.

Needs the `attitude` package (README, "Python") and `vqf` in the same environment, e.g.
`python3 -m venv --system-site-packages v && v/bin/pip install ./python`.

Usage: v/bin/python bench/peers/offline_speed.py FILE.csv[.gz]
"""
import sys
import time

import numpy as np

from native_speed import best as best_of, load


def best(fn, n):
    return best_of(fn, n, repeats=5, clock=time.process_time)


def main():
    import attitude
    import vqf

    t, gyr, acc, mag = load(sys.argv[1])
    ts = float(np.median(np.diff(t)))
    n = len(t)
    print("estimator,mode,ns_per_sample")
    for mode, m in (("9d", mag), ("6d", None)):
        ours = best(lambda: attitude.robust_offline(gyr, acc, m, dt=ts), n)
        peer = best(lambda: vqf.offlineVQF(gyr, acc, m, ts), n)
        print(f"attitude_robust_offline,{mode},{ours:.0f}")
        print(f"vqf_offline,{mode},{peer:.0f}")
        print(f"ratio,{mode},{ours / peer:.2f}")


if __name__ == "__main__":
    main()
