#!/usr/bin/env bash
# Builds the C API's static library and the C examples into examples/c/build/:
#   run_csv      run_csv IN.csv OUT.csv [--filter robust|mahony|madgwick] [--double]
#   flight_loop  the tutorial's fixed-rate IMUupdate loop (1 kHz) with the library inside, simulated sensor
# Usage: bash examples/c/build.sh        (CC overrides the C compiler, default cc)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cargo build --release --manifest-path "$root/Cargo.toml" -p attitude-c
target="${CARGO_TARGET_DIR:-$root/target}"
lib="$target/release/libattitude_c.a"
mkdir -p "$here/build"
cc="${CC:-cc}"
flags=(-std=c99 -O2 -Wall -Wextra -Werror -pedantic -I "$root/crates/attitude-c/include")
libs=("$lib" -lm -lpthread -ldl)
"$cc" "${flags[@]}" "$here/run_csv.c" "${libs[@]}" -o "$here/build/run_csv"
"$cc" "${flags[@]}" "$here/flight_loop.c" "${libs[@]}" -o "$here/build/flight_loop"
echo "built $here/build/run_csv and $here/build/flight_loop"
