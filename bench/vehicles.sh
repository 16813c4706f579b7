#!/usr/bin/env bash
# Reproduces the tables of docs/vehicles.md: every filter of the project (robust online and
# offline, mahony, madgwick; 9D and 6D; online with the flight's GNSS/airspeed aiding, the
# default, and with --no-aiding) and the Python peers (official VQF online and offline,
# Fusion; bench/peers/setup.sh) on the simulated vehicle flights of `attitude simulate flight`,
# scored against their exact truth by `attitude eval` (bench/vehicles_table.py: whole flight,
# during the turns, 5–15 s after them).
#
#   bash bench/vehicles.sh                      # all flights, ours + peers
#   SKIP_PY=1 bash bench/vehicles.sh            # ours only
#   FLIGHTS="fixed-wing-turn" bash bench/vehicles.sh
#
# 9D runs take the declination of the World Magnetic Model's field that the flight was simulated
# with (printed by `simulate flight`), so 9D heading is scored against true north. Outputs in
# out/vehicles/ (table.csv, the flights and the estimates).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${ATTITUDE_BIN:-}" ]; then cargo build --release -q -p attitude-cli; fi
A="${ATTITUDE_BIN:-target/release/attitude}"
export ATTITUDE_BIN="$A"
OUT=out/vehicles
FLIGHTS="${FLIGHTS:-fixed-wing-turn fixed-wing multirotor car}"
mkdir -p "$OUT"

for v in $FLIGHTS; do
  f="$OUT/$v.csv"
  decl=$("$A" simulate flight --vehicle "$v" -o "$f" 2>&1 | sed -n 's/.*--declination-deg \([-0-9.]*\)`.*/\1/p')
  d="$OUT/$v"
  mkdir -p "$d"
  for filt in robust mahony madgwick; do
    "$A" run -f "$filt" "$f" --declination-deg "$decl" -o "$d/${filt}_9d.csv" 2>/dev/null
    "$A" run -f "$filt" "$f" --no-mag -o "$d/${filt}_6d.csv" 2>/dev/null
    "$A" run -f "$filt" "$f" --no-aiding --declination-deg "$decl" -o "$d/${filt}_noaid_9d.csv" 2>/dev/null
    "$A" run -f "$filt" "$f" --no-aiding --no-mag -o "$d/${filt}_noaid_6d.csv" 2>/dev/null
  done
  "$A" run "$f" --offline --declination-deg "$decl" -o "$d/robust_offline_9d.csv" 2>/dev/null
  "$A" run "$f" --offline --no-mag -o "$d/robust_offline_6d.csv" 2>/dev/null
  if [ -z "${SKIP_PY:-}" ]; then
    python3 bench/peers/vehicle_peers.py "$f" "$decl" "$d"
  fi
done
python3 bench/vehicles_table.py "$OUT" $FLIGHTS
