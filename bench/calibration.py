#!/usr/bin/env python3
"""Calibration of the 1σ that `attitude run` reports (`sigma_tilt_deg`, `sigma_heading_deg`)
against BROAD's truth, for the robust filter online and `--offline`.

Per trial, over the `movement = 1` samples with truth (BROAD's metric, shared/data/broad/README.md:
e = q_est ⊗ q_gt⁻¹, inclination 2·acos√(e_w²+e_z²), heading 2·atan|e_z/e_w|): the share of samples
whose error is within 2σ; the table gives the mean over trials (and per group). 6D: the heading σ
at the first and the last movement sample (it must grow without a magnetometer). Writes the table
between `<!-- BEGIN CALIBRATION<tag> -->` and `<!-- END CALIBRATION<tag> -->` of docs/accuracy.md and
an SVG: RMS error against σ, samples binned by σ.

Usage: python3 bench/calibration.py --est out/accuracy/est --truth ../shared/data/broad [--tag ''] [--svg F]
"""
import argparse
import glob
import gzip
import json
import math
import os
import sys

import numpy as np


NEEDED = ("q_w", "q_x", "q_y", "q_z", "movement", "sigma_tilt_deg", "sigma_heading_deg")


def read_csv(path):
    """The numeric columns of NEEDED that the file has (empty cells and NaN → NaN)."""
    op = gzip.open if path.endswith(".gz") else open
    with op(path, "rt") as f:
        header = f.readline().strip().split(",")
        idx = [i for i, h in enumerate(header) if h in NEEDED]
        data = np.genfromtxt(f, delimiter=",", usecols=idx, dtype=np.float64, filling_values=np.nan)
    return {header[i]: data[:, k] for k, i in enumerate(idx)}


def errors(est, gt):
    """Inclination and heading error (rad) per sample, BROAD's definitions."""
    qe = np.stack([est["q_w"], est["q_x"], est["q_y"], est["q_z"]], 1)
    qg = np.stack([gt["q_w"], gt["q_x"], gt["q_y"], gt["q_z"]], 1)
    # e = q_est ⊗ q_gt⁻¹
    w1, x1, y1, z1 = qe.T
    w2, x2, y2, z2 = qg.T * np.array([[1], [-1], [-1], [-1]])
    ew = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    ez = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    n = np.sqrt((qe**2).sum(1) * (qg**2).sum(1))
    ew, ez = ew / n, ez / n
    incl = 2 * np.arccos(np.clip(np.sqrt(ew**2 + ez**2), 0, 1))
    head = 2 * np.abs(np.arctan(ez / ew))
    return incl, head


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser()
    p.add_argument("--est", required=True)
    p.add_argument("--truth", required=True)
    p.add_argument("--doc", default=os.path.join(root, "docs", "accuracy.md"))
    p.add_argument("--tag", default="")
    p.add_argument("--svg", default=None)
    p.add_argument("--stdout", action="store_true")
    a = p.parse_args()
    groups = {}
    summ = os.path.join(a.truth, "trials_summary.json")
    if os.path.exists(summ):
        with open(summ) as f:
            for t, info in json.load(f).items():
                for g in info.get("groups", []):
                    groups.setdefault(g, []).append(t)
    est_sets = [("robust", "online"), ("robust_offline", "offline")]
    res = {}
    bins = {}
    for key, _ in est_sets:
        for mode in ("9d", "6d"):
            d = os.path.join(a.est, f"{key}_{mode}")
            if not os.path.isdir(d):
                continue
            for tf in sorted(glob.glob(os.path.join(a.truth, "*.csv.gz"))):
                trial = os.path.basename(tf)[: -len(".csv.gz")]
                ef = [f for f in glob.glob(os.path.join(d, trial + ".*"))]
                if not ef:
                    continue
                gt, est = read_csv(tf), read_csv(ef[0])
                if "sigma_tilt_deg" not in est:
                    continue
                m = (gt["movement"] == 1) & np.isfinite(gt["q_w"])
                incl, head = errors(est, gt)
                st = np.radians(est["sigma_tilt_deg"])
                sh = np.radians(est["sigma_heading_deg"])
                r = {
                    "incl_in": float(np.mean(incl[m] <= 2 * st[m])),
                    "head_in": float(np.mean(head[m] <= 2 * sh[m])),
                    "incl_rmse": float(np.degrees(np.sqrt(np.mean(incl[m] ** 2)))),
                    "sig_tilt": float(np.degrees(np.sqrt(np.mean(st[m] ** 2)))),
                    "sig_head_first": float(np.degrees(sh[m][0])),
                    "sig_head_last": float(np.degrees(sh[m][-1])),
                }
                res[(key, mode, trial)] = r
                bins.setdefault((key, mode, "incl"), []).append((st[m], incl[m]))
                bins.setdefault((key, mode, "head"), []).append((sh[m], head[m]))
    if not res:
        print("calibration: no estimates with sigma columns found", file=sys.stderr)
        return 0
    trials = sorted({t for (_, _, t) in res})

    def mean(key, mode, field, ts):
        xs = [res[(key, mode, t)][field] for t in ts if (key, mode, t) in res]
        return sum(xs) / len(xs) if xs else float("nan")

    out = [
        "Share of movement samples whose error is within 2σ (mean over trials; target 0.90–0.98), and the",
        "6D heading σ at the first / last movement sample (median over trials, degrees).\n",
        "| estimator | trials | 9D inclination within 2σ | 9D heading within 2σ | 6D inclination within 2σ | 6D heading σ first → last |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for key, label in est_sets:
        for gname in ["all"] + ["slow", "fast", "rotation", "translation", "disturbed"]:
            ts = trials if gname == "all" else [t for t in groups.get(gname, []) if t in trials]
            if not ts:
                continue
            f6 = [res[(key, "6d", t)]["sig_head_first"] for t in ts if (key, "6d", t) in res]
            l6 = [res[(key, "6d", t)]["sig_head_last"] for t in ts if (key, "6d", t) in res]
            g = f"{label}" if gname == "all" else f"{label}, *{gname}*"
            out.append(
                f"| {g} | {len(ts)} | {mean(key, '9d', 'incl_in', ts):.3f} | {mean(key, '9d', 'head_in', ts):.3f} | "
                f"{mean(key, '6d', 'incl_in', ts):.3f} | "
                + (f"{np.median(f6):.2f} → {np.median(l6):.2f}" if f6 else "—")
                + " |"
            )
    text = "\n".join(out) + "\n"
    if a.svg:
        write_svg(a.svg, bins, est_sets)
        text += f"\n![RMS error against the reported σ](img/{os.path.basename(a.svg)})\n"
    if a.stdout:
        sys.stdout.write(text)
        return 0
    with open(a.doc) as f:
        doc = f.read()
    b, e = f"<!-- BEGIN CALIBRATION{a.tag} -->", f"<!-- END CALIBRATION{a.tag} -->"
    if b not in doc:
        doc += f"\n{b}\n{e}\n"
    i, j = doc.index(b) + len(b), doc.index(e)
    with open(a.doc, "w") as f:
        f.write(doc[:i] + "\n" + text + doc[j:])
    print(f"updated {a.doc} (calibration{a.tag})")
    return 0


def write_svg(path, bins, est_sets):
    """RMS error per σ bin (quantile bins) against the bin's RMS σ; a calibrated σ lies on y = x."""
    series = []
    colors = {"robust": "#1f77b4", "robust_offline": "#d62728"}
    for key, label in est_sets:
        for what, name, dash in (("incl", "inclination", ""), ("head", "heading (9D)", "6,3")):
            parts = bins.get((key, "9d", what))
            if not parts:
                continue
            s = np.concatenate([x[0] for x in parts])
            e = np.concatenate([x[1] for x in parts])
            ok = np.isfinite(s) & np.isfinite(e)
            s, e = s[ok], e[ok]
            edges = np.quantile(s, np.linspace(0, 1, 21))
            pts = []
            for lo, hi in zip(edges[:-1], edges[1:]):
                sel = (s >= lo) & (s <= hi)
                if sel.sum() > 50:
                    pts.append((np.degrees(np.sqrt(np.mean(s[sel] ** 2))), np.degrees(np.sqrt(np.mean(e[sel] ** 2)))))
            series.append((f"{label} {name}", colors[key], dash, pts))
    W, H, M = 640, 460, 60
    mx = max([max(max(p[0], p[1]) for p in pts) for *_, pts in series if pts] + [1.0])
    mx = min(mx, 10.0)
    sx = lambda v: M + (W - 2 * M) * min(v, mx) / mx
    sy = lambda v: H - M - (H - 2 * M) * min(v, mx) / mx
    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
         f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<line x1="{sx(0)}" y1="{sy(0)}" x2="{sx(mx)}" y2="{sy(mx)}" stroke="#999" stroke-dasharray="2,2"/>',
         f'<line x1="{M}" y1="{H-M}" x2="{W-M}" y2="{H-M}" stroke="black"/>',
         f'<line x1="{M}" y1="{M}" x2="{M}" y2="{H-M}" stroke="black"/>',
         f'<text x="{W/2}" y="{H-20}" text-anchor="middle">reported 1σ (RMS in bin), degrees</text>',
         f'<text x="15" y="{H/2}" transform="rotate(-90 15 {H/2})" text-anchor="middle">RMS error in bin, degrees</text>',
         f'<text x="{W/2}" y="25" text-anchor="middle">BROAD, 30 trials, movement samples: error against σ (dotted: error = σ)</text>']
    for k in range(0, 11):
        v = mx * k / 10
        o.append(f'<text x="{sx(v)}" y="{H-M+15}" text-anchor="middle">{v:.1f}</text>')
        o.append(f'<text x="{M-5}" y="{sy(v)+4}" text-anchor="end">{v:.1f}</text>')
    for i, (name, col, dash, pts) in enumerate(series):
        if not pts:
            continue
        d = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in pts)
        o.append(f'<polyline points="{d}" fill="none" stroke="{col}" stroke-width="2" stroke-dasharray="{dash}"/>')
        for x, y in pts:
            o.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5" fill="{col}"/>')
        o.append(f'<line x1="{M+20}" y1="{M+15+18*i}" x2="{M+50}" y2="{M+15+18*i}" stroke="{col}" stroke-width="2" stroke-dasharray="{dash}"/>')
        o.append(f'<text x="{M+55}" y="{M+19+18*i}">{name}</text>')
    o.append("</svg>")
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as f:
        f.write("\n".join(o))


if __name__ == "__main__":
    sys.exit(main())
