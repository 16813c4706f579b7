#!/usr/bin/env python3
"""Writes every N-th row of each BROAD trial (`<src>/*.csv.gz`) to `<dst>/` (header kept), and
copies trials_summary.json (for the group tables). Used by `DECIMATE=N bash bench/accuracy.sh`.

Usage: python3 bench/decimate.py --every 3 --src ../shared/data/broad --dst out/broad_dec3/broad
"""
import argparse
import glob
import gzip
import os
import shutil

p = argparse.ArgumentParser()
p.add_argument("--every", type=int, required=True)
p.add_argument("--src", required=True)
p.add_argument("--dst", required=True)
a = p.parse_args()
os.makedirs(a.dst, exist_ok=True)
for f in sorted(glob.glob(os.path.join(a.src, "*.csv.gz"))):
    out = os.path.join(a.dst, os.path.basename(f))
    if os.path.exists(out) and os.path.getmtime(out) >= os.path.getmtime(f):
        continue
    with gzip.open(f, "rt") as r, gzip.open(out, "wt") as w:
        w.write(r.readline())
        for i, line in enumerate(r):
            if i % a.every == 0:
                w.write(line)
for extra in ("trials_summary.json", "trials.json"):
    src = os.path.join(a.src, extra)
    if os.path.exists(src):
        shutil.copy(src, os.path.join(a.dst, extra))
