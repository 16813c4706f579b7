#!/usr/bin/env python3
"""Turns the per-trial CSVs of `bench/accuracy.sh` (out/accuracy/<estimator>.csv, written by
`attitude eval --truth-dir ... --est-dir ... --csv`) into the markdown tables of docs/accuracy.md,
replacing the text between `<!-- BEGIN TABLES -->` and `<!-- END TABLES -->`.

Usage: python3 bench/accuracy_tables.py [--dir out/accuracy] [--doc docs/accuracy.md] [--stdout]
"""
import argparse
import csv
import json
import os
import sys

# Display order and labels; estimators that are absent are skipped.
ROWS = [
    ("robust", "attitude `robust` (online)"),
    ("robust_offline", "attitude `robust --offline`"),
    ("madgwick", "attitude `madgwick` (β 0.1)"),
    ("mahony", "attitude `mahony` (the tutorial's: Kp 2, Ki 0.1)"),
    ("mahony_ki0.001", "attitude `mahony --ki 0.001`"),
    ("vqf_online", "official VQF 2.1.2, online (Python `vqf`)"),
    ("vqf_offline", "official VQF 2.1.2, offline (Python `vqf`)"),
    ("fusion", "Fusion 1.3.3 (Python `imufusion`)"),
    ("vqf_rs", "Rust `vqf` 0.4 crate (no magnetometer)"),
    ("ahrs_madgwick", "Rust `ahrs` 0.8 Madgwick (β 0.1)"),
    ("ahrs_mahony", "Rust `ahrs` 0.8 Mahony (Kp 2, Ki 0.1)"),
    ("ahrs_mahony_ki0.001", "Rust `ahrs` 0.8 Mahony (Kp 2, Ki 0.001)"),
    ("imu_fusion", "Rust `imu-fusion` 0.2 crate"),
]


def load(path):
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r["trial"] and not r["trial"].startswith("mean")]
    return {r["trial"]: r for r in rows}


def mean(xs):
    xs = [x for x in xs if x == x]
    return sum(xs) / len(xs) if xs else float("nan")


def fmt(x):
    return "—" if x != x else f"{x:.2f}"


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser()
    p.add_argument("--dir", default=os.path.join(root, "out", "accuracy"))
    p.add_argument("--doc", default=os.path.join(root, "docs", "accuracy.md"))
    p.add_argument("--data", default=os.environ.get("ATTITUDE_DATA", os.path.join(root, "..", "shared", "data")))
    p.add_argument("--stdout", action="store_true")
    p.add_argument("--tag", default="", help="marker suffix: <!-- BEGIN TABLES<tag> --> (e.g. ' DEC3')")
    a = p.parse_args()
    res = {}
    for key, _ in ROWS:
        for mode in ("9d", "6d"):
            f = os.path.join(a.dir, f"{key}_{mode}.csv")
            if os.path.exists(f):
                res[(key, mode)] = load(f)
    trials = sorted({t for d in res.values() for t in d})
    groups = {}
    summary = os.path.join(a.data, "broad", "trials_summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            for t, info in json.load(f).items():
                for g in info.get("groups", []):
                    groups.setdefault(g, []).append(t)
    out = []
    out.append(f"Mean over the {len(trials)} trials of the per-trial RMSE (degrees) over the `movement = 1` samples.\n")
    out.append("| estimator | 9D total | 9D heading | 9D inclination | 6D total | 6D heading | 6D inclination |")
    out.append("|---|---:|---:|---:|---:|---:|---:|")
    for key, label in ROWS:
        cells = []
        for mode in ("9d", "6d"):
            d = res.get((key, mode))
            for m in ("total", "heading", "inclination"):
                cells.append(fmt(mean([float(d[t][f"{m}_rmse_deg"] or "nan") for t in trials if t in d])) if d else "—")
        if any(c != "—" for c in cells):
            out.append(f"| {label} | " + " | ".join(cells) + " |")
    for mode, metric, title in (("9d", "total", "9D total error"), ("6d", "inclination", "6D inclination error"), ("6d", "total", "6D total error (one heading offset removed)")):
        keys = [(k, l) for k, l in ROWS if (k, mode) in res]
        if not keys:
            continue
        out.append(f"\n### Per trial: {title}, RMSE in degrees\n")
        out.append("| trial | " + " | ".join(f"`{k}`" for k, _ in keys) + " |")
        out.append("|---|" + "---:|" * len(keys))
        for t in trials:
            out.append(f"| {t} | " + " | ".join(fmt(float(res[(k, mode)][t][f'{metric}_rmse_deg'] or 'nan')) if t in res[(k, mode)] else "—" for k, _ in keys) + " |")
        out.append("| **mean** | " + " | ".join(fmt(mean([float(res[(k, mode)][t][f'{metric}_rmse_deg'] or 'nan') for t in trials if t in res[(k, mode)]])) for k, _ in keys) + " |")
        if groups:
            for g in ("undisturbed", "disturbed", "rotation", "translation", "combined", "slow", "fast", "with_breaks", "tapping", "vibration", "stationary_magnet", "attached_magnet"):
                ts = [t for t in groups.get(g, []) if t in trials]
                if ts:
                    out.append(f"| *{g}* ({len(ts)}) | " + " | ".join(fmt(mean([float(res[(k, mode)][t][f'{metric}_rmse_deg'] or 'nan') for t in ts if t in res[(k, mode)]])) for k, _ in keys) + " |")
    text = "\n".join(out) + "\n"
    if a.stdout:
        sys.stdout.write(text)
        return 0
    with open(a.doc) as f:
        doc = f.read()
    b, e = f"<!-- BEGIN TABLES{a.tag} -->", f"<!-- END TABLES{a.tag} -->"
    i, j = doc.index(b) + len(b), doc.index(e)
    with open(a.doc, "w") as f:
        f.write(doc[:i] + "\n" + text + doc[j:])
    print(f"updated {a.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
