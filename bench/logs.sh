#!/usr/bin/env bash
# Reproduces the table of docs/logs.md: the project's filters and the Python peers on the real
# flight logs of ../shared/testdata/logs (or $ATTITUDE_TESTDATA/logs), each scored by
# `attitude eval EST --truth LOG` against the log's reference (simulator ground truth, else the
# onboard estimate; the log's declination applied in 9D).
#
#   bash bench/logs.sh            # ours + Python peers (needs bench/peers/setup.sh)
#   SKIP_PY=1 bash bench/logs.sh  # ours only
#
# Prints one CSV line per (log, estimator, mode): RMSE in degrees. Outputs in out/logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${ATTITUDE_TESTDATA:-../shared/testdata}/logs"
if [ ! -d "$DATA" ]; then echo "flight logs not found at $DATA (set ATTITUDE_TESTDATA); nothing to do"; exit 0; fi
if [ -z "${ATTITUDE_BIN:-}" ]; then cargo build --release -q -p attitude-cli; fi
A="${ATTITUDE_BIN:-target/release/attitude}"
OUT=out/logs
mkdir -p "$OUT"

score() { # log est mode name
  "$A" eval "$2" --truth "$1" --mode "$3" | awk -v lg="$(basename "$1")" -v name="$4" -v mode="$3" '
    $1 == "total" && $2 ~ /^[0-9.]+$/ {t = $2}
    $1 == "heading" && $2 ~ /^[0-9.]+$/ {h = $2}
    $1 == "inclination" && $2 ~ /^[0-9.]+$/ {i = $2}
    END {printf "%s,%s,%s,%.3f,%.3f,%.3f\n", lg, name, mode, t, h, i}'
}

echo "log,estimator,mode,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg"
for f in px4/sample.ulg px4/sitl_with_groundtruth.ulg px4/sample-small.ulg ardupilot/test.BIN; do
  log="$DATA/$f"
  n=$(basename "$f")
  d="$OUT/$n"
  mkdir -p "$d"
  for filt in robust madgwick mahony; do
    "$A" run -f "$filt" "$log" -o "$d/${filt}_9d.csv" 2>/dev/null
    "$A" run -f "$filt" --no-mag "$log" -o "$d/${filt}_6d.csv" 2>/dev/null
    score "$log" "$d/${filt}_9d.csv" 9d "$filt"
    score "$log" "$d/${filt}_6d.csv" 6d "$filt"
  done
  if [ -z "${SKIP_PY:-}" ]; then
    "$A" export "$log" -o "$d/samples.csv" 2>/dev/null
    python3 bench/peers/log_peers.py "$d/samples.csv" "$d/peers"
    for p in vqf fusion; do
      score "$log" "$d/peers/${p}_9d.csv" 9d "$p"
      score "$log" "$d/peers/${p}_6d.csv" 6d "$p"
    done
  fi
done
