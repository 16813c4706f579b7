#!/usr/bin/env python3
"""The TyREX tables from the per-file CSVs of `attitude eval --csv` (written by bench/tyrex.sh).

Metric (../shared/data/tyrex/README.md, BROAD's): per file the RMSE of the error angle over the
rows with truth; the mean over files. 6D inclination from the estimators' 6D runs (`*_6d`), 9D
total from their 9D runs (`*_9d`) over the files listed in `files_9d.txt` (40 of 41). Groups from
`summary.json`: the phone (`device`), the motion, and the disturbance (`Dist`/`NoDist`).

Usage: python3 bench/tyrex_table.py --dir out/tyrex [--data ../shared/data/tyrex]
       [--ref vqf_online] [--per-file] [--only NAME,...]
       python3 bench/tyrex_table.py --broad-eval A.txt [B.txt ...]
Each estimator NAME is the pair of files DIR/NAME_6d.csv and DIR/NAME_9d.csv (either may be
missing). `--ref` adds the ratio to that estimator (the issue's targets are ratios to official
VQF in the same run); `--per-file` prints every file's two figures.

`--broad-eval` takes instead the outputs of `cargo run --release -p attitude-bench --example
broad_eval -- --data ../shared/data/tyrex [--no-offline] [--set NAME=VALUE]...` (the robust
filter in-process, for comparing parameter variants in seconds): each file is one estimator
(named after the file) with its online and, if present, offline columns.
"""
import argparse
import csv
import json
import os
import sys


def read_eval(path):
    """{file name: (total, inclination) RMSE in degrees} of an `attitude eval --csv` output."""
    out = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            if row.get("total_rmse_deg"):
                out[row["trial"]] = (float(row["total_rmse_deg"]), float(row["inclination_rmse_deg"]))
    return out


def read_broad_eval(path):
    """{estimator: ({file: (6D total, 6D incl)}, {file: (9D total, 9D incl)})} of a broad_eval output."""
    name = os.path.splitext(os.path.basename(path))[0]
    on6, on9, off6, off9 = {}, {}, {}, {}
    for line in open(path):
        cells = line.split("|")
        if len(cells) < 3 or cells[0].startswith(("trial", "(deg", "MEAN")):
            continue
        v = " ".join(cells[1:]).split()
        try:
            v = [float(x) for x in v]
        except ValueError:
            continue
        f = cells[0].strip()
        on9[f], on6[f] = (v[0], v[2]), (v[3], v[5])
        if len(v) >= 12:
            off9[f], off6[f] = (v[6], v[8]), (v[9], v[11])
    out = {name: (on6, on9)}
    if off9:
        out[name + "_offline"] = (off6, off9)
    return out


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    data = os.environ.get("ATTITUDE_DATA", os.path.join(root, "..", "shared", "data"))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dir", default=os.path.join(root, "out", "tyrex"))
    p.add_argument("--data", default=os.path.join(data, "tyrex"))
    p.add_argument("--ref", default="vqf_online")
    p.add_argument("--per-file", action="store_true")
    p.add_argument("--only", default="", help="comma-separated estimator names to print")
    p.add_argument("--broad-eval", nargs="+", metavar="OUT", help="broad_eval outputs instead of --dir")
    a = p.parse_args()
    summary = json.load(open(os.path.join(a.data, "summary.json")))["files"]
    meta = {k[: -len(".csv.gz")]: v for k, v in summary.items()}
    files_9d = set(open(os.path.join(a.data, "files_9d.txt")).read().split())
    est = {}
    if a.broad_eval:
        for path in a.broad_eval:
            est.update(read_broad_eval(path))
        names = list(est)
    else:
        names = sorted({f[: -len("_6d.csv")] for f in os.listdir(a.dir) if f.endswith(("_6d.csv", "_9d.csv"))})
        for n in names:
            six = os.path.join(a.dir, n + "_6d.csv")
            nine = os.path.join(a.dir, n + "_9d.csv")
            est[n] = (read_eval(six) if os.path.exists(six) else {}, read_eval(nine) if os.path.exists(nine) else {})
    if a.only:
        names = [n for n in a.only.split(",") if n in names]

    def groups():
        yield "all", lambda m: True
        for d in sorted({m["device"] for m in meta.values()}):
            yield d, lambda m, d=d: m["device"] == d
        for mo in sorted({m["motion"] for m in meta.values()}):
            yield mo, lambda m, mo=mo: m["motion"] == mo
        yield "NoDist", lambda m: not m["magnetic_disturbance"]
        yield "Dist", lambda m: m["magnetic_disturbance"]

    def cell(n, sel, which):
        six, nine = est[n]
        if which == 0:
            vals = [six[f][1] for f in six if f in meta and sel(meta[f])]
        else:
            vals = [nine[f][0] for f in nine if f in meta and f in files_9d and sel(meta[f])]
        return mean(vals), len(vals)

    ref = a.ref if a.ref in est else None
    for which, title in ((0, "6D inclination"), (1, "9D total")):
        print(f"\n{title} (mean of per-file RMSE, degrees; ratio to {ref})" if ref else f"\n{title}")
        print("| group (files) | " + " | ".join(names) + " |")
        print("|---|" + "---:|" * len(names))
        for g, sel in groups():
            cells = [cell(n, sel, which) for n in names]
            count = max(c[1] for c in cells)
            if count == 0:
                continue
            r = cell(ref, sel, which)[0] if ref else None
            txt = []
            for n, (v, k) in zip(names, cells):
                s = f"{v:.2f}" if k == count else (f"{v:.2f} ({k})" if k else "–")
                if ref and n != ref and k and r == r and r > 0:
                    s += f" ({v / r:.2f}×)"
                txt.append(s)
            print(f"| {g} ({count}) | " + " | ".join(txt) + " |")
    if a.per_file:
        print("\nper file: 6D inclination / 9D total")
        print("| file | " + " | ".join(names) + " |")
        print("|---|" + "---:|" * len(names))
        for f in sorted(meta):
            row = []
            for n in names:
                six, nine = est[n]
                x = f"{six[f][1]:.2f}" if f in six else "–"
                y = f"{nine[f][0]:.2f}" if f in nine and f in files_9d else "–"
                row.append(f"{x} / {y}")
            print(f"| {f} | " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
