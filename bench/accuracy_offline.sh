#!/usr/bin/env bash
# The offline estimator (`attitude run --offline`, docs/offline.md) alone on BROAD, with the online
# robust filter for the calibration table: means of the per-trial RMSE over all trials and per
# group (trials_summary.json), 6D and 9D, and the calibration of the reported σ
# (bench/calibration.py; it rewrites docs/accuracy.md's CALIBRATION block, the same rows as
# bench/accuracy.sh). Much faster than bench/accuracy.sh (no peers).
#
#   bash bench/accuracy_offline.sh              # 286 Hz
#   DECIMATE=3 bash bench/accuracy_offline.sh   # every third row (≈ 95 Hz)
#   NO_CAL=1 ...                                # only the group table
#   ONLINE=1 NO_CAL=1 ...                       # the group table of the online filter instead
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${ATTITUDE_DATA:-../shared/data}"
BROAD="$DATA/broad"
if [ ! -d "$BROAD" ]; then echo "BROAD data not found at $BROAD (set ATTITUDE_DATA); nothing to do"; exit 0; fi
OUT=out/accuracy_offline
TAG=""
# The estimator of the group table: the offline one, or with ONLINE=1 the online filter.
RUN=(--offline); NAME=robust_offline
if [ -n "${ONLINE:-}" ]; then RUN=(-f robust); NAME=robust_online; fi
if [ -n "${DECIMATE:-}" ]; then
  DEC="out/broad_dec$DECIMATE"
  python3 bench/decimate.py --every "$DECIMATE" --src "$BROAD" --dst "$DEC/broad"
  BROAD="$DEC/broad"; OUT="out/accuracy_offline_dec$DECIMATE"; TAG=" DEC$DECIMATE"
fi
mkdir -p "$OUT/est"
cargo build --release -q -p attitude-cli
A=target/release/attitude
$A run "${RUN[@]}" "$BROAD" -o "$OUT/est/${NAME}_9d" 2>/dev/null
$A run "${RUN[@]}" --no-mag "$BROAD" -o "$OUT/est/${NAME}_6d" 2>/dev/null
for m in 9d 6d; do
  $A eval --truth-dir "$BROAD" --est-dir "$OUT/est/${NAME}_$m" --mode $m --csv > "$OUT/${NAME}_$m.csv"
done
python3 - "$OUT" "$DATA/broad/trials_summary.json" "$NAME" <<'PY'
import csv, json, sys, os
out, summary, name = sys.argv[1], sys.argv[2], sys.argv[3]
groups = {}
if os.path.exists(summary):
    for t, info in json.load(open(summary)).items():
        for g in info.get("groups", []):
            groups.setdefault(g, []).append(t)
G = ("all", "rotation", "translation", "combined", "slow", "fast", "with_breaks", "tapping", "vibration", "stationary_magnet", "attached_magnet")
res = {m: {r["trial"]: r for r in csv.DictReader(open(os.path.join(out, f"{name}_{m}.csv"))) if r["trial"] != "mean"} for m in ("6d", "9d")}
cols = [("6d", "inclination"), ("6d", "total"), ("9d", "total"), ("9d", "inclination")]
print("| group (trials) | 6D inclination | 6D total | 9D total | 9D inclination |")
print("|---|---:|---:|---:|---:|")
for g in G:
    ts = [t for t in res["6d"] if g == "all" or t in groups.get(g, [])]
    if not ts:
        continue
    cells = []
    for m, met in cols:
        v = [float(res[m][t][f"{met}_rmse_deg"]) for t in ts if t in res[m]]
        cells.append(f"{sum(v) / len(v):.4f}")
    print(f"| {g} ({len(ts)}) | " + " | ".join(cells) + " |")
PY
if [ -z "${NO_CAL:-}" ]; then
  $A run -f robust "$BROAD" -o "$OUT/est/robust_9d" 2>/dev/null
  $A run -f robust --no-mag "$BROAD" -o "$OUT/est/robust_6d" 2>/dev/null
  python3 bench/calibration.py --est "$OUT/est" --truth "$BROAD" --tag "$TAG" --svg "docs/img/sigma_calibration${DECIMATE:+_dec$DECIMATE}.svg"
fi
