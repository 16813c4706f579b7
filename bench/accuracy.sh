#!/usr/bin/env bash
# Reproduces the tables of docs/accuracy.md: every filter of the project and every peer on every
# BROAD trial, evaluated by `attitude eval` with BROAD's metric.
#
#   bash bench/accuracy.sh            # ours + Rust peers + Python peers (needs bench/peers/setup.sh)
#   SKIP_PY=1 bash bench/accuracy.sh  # without the Python peers
#   DECIMATE=3 bash bench/accuracy.sh # the same on BROAD decimated to every third row (≈ 95 Hz)
#
# Data: ../shared/data/broad (or $ATTITUDE_DATA/broad). Outputs: out/accuracy/.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${ATTITUDE_DATA:-../shared/data}"
BROAD="$DATA/broad"
if [ ! -d "$BROAD" ]; then echo "BROAD data not found at $BROAD (set ATTITUDE_DATA); nothing to do"; exit 0; fi
OUT=out/accuracy
TAG=""
if [ -n "${DECIMATE:-}" ]; then
  # Every DECIMATE-th row of each trial (header kept; t, movement and truth stay aligned).
  DEC="out/broad_dec$DECIMATE"
  python3 bench/decimate.py --every "$DECIMATE" --src "$BROAD" --dst "$DEC/broad"
  DATA="$DEC"; BROAD="$DEC/broad"; OUT="out/accuracy_dec$DECIMATE"; TAG=" DEC$DECIMATE"
  export ATTITUDE_DATA="$DATA"   # the Rust peers (attitude-bench broad-peers) read it
fi
mkdir -p "$OUT"
cargo build --release -q -p attitude-cli -p attitude-bench
A=target/release/attitude

# Our filters: online, 9D and 6D (--no-mag), default tuning.
for f in ${FILTERS:-robust madgwick mahony}; do
  $A run -f "$f" "$BROAD" -o "$OUT/est/${f}_9d" 2>/dev/null
  $A run -f "$f" --no-mag "$BROAD" -o "$OUT/est/${f}_6d" 2>/dev/null
done

# The robust filter offline (the whole-log smoother of docs/offline.md, magnetometer latency estimated per log).
$A run --offline "$BROAD" -o "$OUT/est/robust_offline_9d" 2>/dev/null
$A run --offline --no-mag "$BROAD" -o "$OUT/est/robust_offline_6d" 2>/dev/null

# The tutorial's Mahony with an almost-zero integral gain, for the comparison with the issue's
# reference configuration of the `ahrs` crate (Kp 2, Ki 0.001).
$A run -f mahony --ki 0.001 "$BROAD" -o "$OUT/est/mahony_ki0.001_9d" 2>/dev/null
$A run -f mahony --ki 0.001 --no-mag "$BROAD" -o "$OUT/est/mahony_ki0.001_6d" 2>/dev/null

# Peers (Rust crates; then the Python packages), same data, same evaluation.
target/release/attitude-bench broad-peers --out "$OUT/est" 2>/dev/null
target/release/attitude-bench broad-peers --ki 0.001 --out "$OUT/est_ki" 2>/dev/null
for m in 9d 6d; do rm -rf "$OUT/est/ahrs_mahony_ki0.001_$m"; mv "$OUT/est_ki/ahrs_mahony_$m" "$OUT/est/ahrs_mahony_ki0.001_$m"; done
rm -rf "$OUT/est_ki"
if [ -z "${SKIP_PY:-}" ]; then python3 bench/peers/broad_peers.py --data "$DATA" --out "$OUT/est" 2>/dev/null; fi

# Evaluate everything with the same command.
for d in "$OUT"/est/*/; do
  name=$(basename "$d")
  mode=9d; case "$name" in *6d) mode=6d;; esac
  $A eval --truth-dir "$BROAD" --est-dir "$d" --mode "$mode" --csv > "$OUT/$name.csv"
done
echo "per-trial CSVs in $OUT/"
python3 bench/accuracy_tables.py --dir "$OUT" --data "$DATA" --tag "$TAG"
# Calibration of the reported 1σ (robust online and offline) against the truth.
python3 bench/calibration.py --est "$OUT/est" --truth "$BROAD" --tag "$TAG" --svg "docs/img/sigma_calibration${DECIMATE:+_dec$DECIMATE}.svg"
