#!/usr/bin/env bash
# Scores a folder of recordings with truth, like ../shared/data/tyrex (41 smartphone recordings,
# README there), against official VQF in one run: our filters online and offline, 6D and 9D, the
# peers (VQF online and offline, Fusion), every estimate scored by `attitude eval` with BROAD's
# metric, tables per group (phone, motion, disturbance) by bench/tyrex_table.py.
#
#   bash bench/tyrex.sh                      # ours (robust online + offline, mahony) + peers
#   SKIP_PEERS=1 bash bench/tyrex.sh         # ours only (the peers' estimates of a previous run stay)
#   SKIP_FUSION=1 bash bench/tyrex.sh        # without Fusion (its Python loop is the slow part)
#   FILTERS="robust" NO_OFFLINE=1 bash bench/tyrex.sh
#   TAG=mine ARGS="--tau-mag-s 3" FILTERS=robust NO_OFFLINE=1 SKIP_PEERS=1 bash bench/tyrex.sh
#                                            # extra `attitude run` options, estimator named robust_mine
#   TYREX=path/to/folder bash bench/tyrex.sh # another folder of the same layout
#
# Data: $TYREX, else $ATTITUDE_DATA/tyrex, else ../shared/data/tyrex. The 9D table takes the files
# listed in the folder's files_9d.txt; groups come from its summary.json. Outputs: out/tyrex/
# (est/<estimator>/<file>.csv, <estimator>.csv = the eval rows); the tables on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA="${TYREX:-${ATTITUDE_DATA:-../shared/data}/tyrex}"
if [ ! -d "$DATA" ]; then echo "TyREX data not found at $DATA (set TYREX or ATTITUDE_DATA); nothing to do"; exit 0; fi
OUT=out/tyrex
mkdir -p "$OUT/est"
cargo build --release -q -p attitude-cli
A=target/release/attitude
SUFFIX="${TAG:+_$TAG}"
read -r -a EXTRA <<< "${ARGS:-}"

# Ours: online 9D and 6D (--no-mag), and the robust filter offline (`run --offline`).
for f in ${FILTERS:-robust mahony}; do
  $A run -f "$f" "${EXTRA[@]}" "$DATA" -o "$OUT/est/${f}${SUFFIX}_9d" 2>/dev/null
  $A run -f "$f" "${EXTRA[@]}" --no-mag "$DATA" -o "$OUT/est/${f}${SUFFIX}_6d" 2>/dev/null
done
if [ -z "${NO_OFFLINE:-}" ]; then
  $A run --offline "${EXTRA[@]}" "$DATA" -o "$OUT/est/robust_offline${SUFFIX}_9d" 2>/dev/null
  $A run --offline "${EXTRA[@]}" --no-mag "$DATA" -o "$OUT/est/robust_offline${SUFFIX}_6d" 2>/dev/null
fi

# Peers (Python), the same files.
if [ -z "${SKIP_PEERS:-}" ]; then
  python3 bench/peers/tyrex_peers.py --data "$DATA" --out "$OUT/est" ${SKIP_FUSION:+--skip-fusion} 2>/dev/null
fi

# Every estimate with the same command.
for d in "$OUT"/est/*/; do
  name=$(basename "$d")
  mode=9d; case "$name" in *6d) mode=6d;; esac
  $A eval --truth-dir "$DATA" --est-dir "$d" --mode "$mode" --csv 2>/dev/null > "$OUT/$name.csv"
done
python3 bench/tyrex_table.py --dir "$OUT" --data "$DATA" ${TABLE_ARGS:-}
