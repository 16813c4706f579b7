#!/usr/bin/env python3
"""Ground-truth check of a BROAD trial's gyro and magnetometer (docs/offline.md, "Gyro scale
factor"). Uses the optical truth, so it is a diagnosis, not an estimator.

1. The magnetometer rotated into the reference frame with the true attitude: heading (atan2(x, y),
   degrees), norm (µT) and dip (degrees) in the initial rest, the movement phase and the final
   rest; and the same after a hard-iron fit m = Cᵀ r + b over the whole trial (least squares in
   r and b): if the field differs between rest and movement after the fit, it is the place, not
   a calibration residual.
2. The rotation of the movement phase, ∫ C (ω − b_rest) dt in the reference frame (degrees; z is
   the turn about the vertical, what a scale-factor error turns into heading).
3. Gyro-only integration q ← q ⊗ exp((1 + k)(ω − b_rest)·dt) from the true attitude at the start
   of the movement (b_rest = mean gyro of the last 3000 initial-rest samples), for a few common
   scale-factor errors k: the attitude error vector e = log(q ⊗ q_gt⁻¹) (reference frame,
   degrees; z = heading) at the end of the movement phase, and its norm.

    python3 bench/gyro_drift_check.py 01_undisturbed_slow_rotation_A [more trials]
Data: $ATTITUDE_DATA/broad or ../shared/data/broad. Needs numpy.
"""
import gzip
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "peers"))
from broad_peers import qmul  # noqa: E402  (the one numpy Hamilton product of the bench scripts)

DATA = os.path.join(os.environ.get("ATTITUDE_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data")), "broad")


def conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rot(q, v):
    qv = np.concatenate([np.zeros((len(v), 1)), v], 1)
    return qmul(qmul(q, qv), conj(q))[:, 1:]


def field_stats(label, psi, nrm, dip, sel):
    return (f"  {label:8s} heading {psi[sel].mean():+6.2f}° ± {psi[sel].std():.2f}°, "
            f"norm {nrm[sel].mean():5.2f} µT, dip {dip[sel].mean():+6.2f}°")


def main():
    for name in sys.argv[1:]:
        d = np.genfromtxt(gzip.open(os.path.join(DATA, name + ".csv.gz")), delimiter=",", names=True)
        t = d["t"]
        g = np.stack([d["gyr_x"], d["gyr_y"], d["gyr_z"]], 1)
        m = np.stack([d["mag_x"], d["mag_y"], d["mag_z"]], 1)
        q = np.stack([d["q_w"], d["q_x"], d["q_y"], d["q_z"]], 1)
        mv = d["movement"] > 0.5
        ok = np.isfinite(q).all(1)
        i0, i1 = np.where(mv & ok)[0][[0, -1]]
        rest0 = ok & ~mv & (t < t[i0])
        rest1 = ok & ~mv & (t > t[i1])
        print(name)
        for lab, mb in (("measured", m), ("hard-iron fit", None)):
            if mb is None:
                idx = np.where(ok)[0]
                qc = conj(q[idx])
                a = np.zeros((3 * len(idx), 6))
                for i, e in enumerate(np.eye(3)):
                    a[:, i] = rot(qc, np.tile(e, (len(idx), 1))).reshape(-1)
                    u = np.zeros((len(idx), 3))
                    u[:, i] = 1.0
                    a[:, 3 + i] = u.reshape(-1)
                x, *_ = np.linalg.lstsq(a, m[idx].reshape(-1), rcond=None)
                mb = m - x[3:]
                print(f" magnetometer after a hard-iron fit (offset {np.round(x[3:], 2)} µT):")
            else:
                print(" magnetometer with the true attitude:")
            mn = np.full_like(mb, np.nan)
            mn[ok] = rot(q[ok], mb[ok])
            nrm = np.linalg.norm(mb, axis=1)
            psi = np.degrees(np.arctan2(mn[:, 0], mn[:, 1]))
            dip = np.degrees(np.arcsin(mn[:, 2] / nrm))
            for lab2, sel in (("rest", rest0), ("movement", mv & ok), ("rest", rest1)):
                print(field_stats(lab2, psi, nrm, dip, sel))
        b = g[rest0][-3000:].mean(0)
        dt = t[1] - t[0]
        qf = q.copy()
        for i in range(1, len(qf)):
            if not ok[i]:
                qf[i] = qf[i - 1]
        turn = np.degrees((rot(qf[i0:i1], g[i0:i1] - b) * dt).sum(0))
        print(f" rotation in the movement phase, ∫ C (ω − b) dt in the reference frame (deg): x {turn[0]:+.0f}, y {turn[1]:+.0f}, z {turn[2]:+.0f}")
        print(" gyro-only from the truth at the movement start, error at its end (deg; x, y, z=heading | norm):")
        for k in (0.0, 0.002, 0.004, 0.006):
            w = (g[i0 + 1:i1 + 1] - b) * (1.0 + k) * dt
            an = np.maximum(np.linalg.norm(w, axis=1, keepdims=True), 1e-15)
            dq = np.concatenate([np.cos(an / 2), np.sin(an / 2) * w / an], 1)
            qi = q[i0].copy()
            for r in dq:
                qi = qmul(qi[None], r[None])[0]
            e = qmul(qi[None], conj(q[i1])[None])[0]
            e = -e if e[0] < 0 else e
            v = np.degrees(2 * np.arctan2(np.linalg.norm(e[1:]), e[0]) * e[1:] / max(np.linalg.norm(e[1:]), 1e-15))
            print(f"  k = {k * 100:.1f} %: {v[0]:+6.1f} {v[1]:+6.1f} {v[2]:+6.1f} | {np.linalg.norm(v):5.1f}")


if __name__ == "__main__":
    main()
