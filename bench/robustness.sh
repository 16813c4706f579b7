#!/usr/bin/env bash
# Reproduces the table of docs/robustness.md: every fault scenario (attitude simulate faults) at
# 100 and 400 Hz × mahony, madgwick, robust (9D, defaults; and with its accelerometer gate off) and
# the official VQF on the same files.
#
#   bash bench/robustness.sh          # needs bench/peers/setup.sh for VQF
#   SKIP_PY=1 bash bench/robustness.sh
#
# Outputs: out/robustness/ (scenario files, VQF estimates, table.md).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=out/robustness
rm -rf "$OUT/files" "$OUT/vqf"
mkdir -p "$OUT/files"
cargo build --release -q -p attitude-cli -p attitude-bench
A=target/release/attitude
RATES="100 400"
for s in $($A simulate faults --list | cut -f1); do
  for r in $RATES; do
    $A simulate faults --scenario "$s" --rate-hz "$r" -o "$OUT/files/${s}_${r}.csv"
  done
done
VQF_ARGS=()
if [ -z "${SKIP_PY:-}" ]; then
  python3 bench/peers/robustness_vqf.py "$OUT/files" "$OUT/vqf"
  VQF_ARGS=(--vqf-dir "$OUT/vqf")
fi
target/release/robustness "${VQF_ARGS[@]}" --rates "${RATES// /,}" | tee "$OUT/table.md"
