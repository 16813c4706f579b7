#!/usr/bin/env bash
# Instructions per update of every probe workload (callgrind's Ir over the `probe::run_*` loop,
# divided by the number of updates the probe prints). Stable on a shared, noisy machine.
#
#   cargo build --release -p attitude-bench --bin probe
#   bash crates/attitude-bench/tools/callgrind.sh [NAME...]
set -euo pipefail
cd "$(dirname "$0")/../../.."
probe=target/release/probe
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
    names=(mahony6 mahony9 madgwick6 madgwick9 mahony6_rk1 mahony9_rk1 madgwick6_rk1 madgwick9_rk1 mahony6_f64 madgwick6_f64 mahony6_batch
        bank6 bank9 ahrs_mahony6 ahrs_mahony9 ahrs_mahony6_tutorial ahrs_mahony9_tutorial ahrs_madgwick6 ahrs_madgwick9 imu_fusion6 vqf6 dcmimu6)
fi
printf '| workload | instructions | updates | instructions/update |\n|---|---|---|---|\n'
for n in "${names[@]}"; do
    out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
        --toggle-collect='probe::run_*' "$probe" "$n" 1 2>&1)
    ir=$(echo "$out" | sed -n 's/.*Collected : \([0-9]*\).*/\1/p')
    updates=$(echo "$out" | grep -v '^==' | tail -1)
    printf '| %s | %s | %s | %s |\n' "$n" "$ir" "$updates" "$((ir / updates))"
done
