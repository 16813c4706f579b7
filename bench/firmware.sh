#!/usr/bin/env bash
# Firmware figures of docs/firmware.md: flash, RAM and instructions per update of each float
# filter on a Cortex-M4F (thumbv7em-none-eabihf), beside Fusion's C AHRS built for the same target
# with the same C flags, and whether the filters give the host's float results under emulation.
#
#   FUSION_DIR=/path/to/Fusion OPT=2 bash bench/firmware.sh
#
# OPT (2, 3 or s; default 2): the optimization level of both languages — gcc -O$OPT for the C code,
# Rust opt-level $OPT for the library (built in target/firmware-cargo so the CI cache stays).
# FUSION_DIR: a checkout of https://github.com/xioTechnologies/Fusion (the folder holding
# Fusion/FusionAhrs.c); without it only this library is measured. Needs rustup's
# thumbv7em-none-eabihf target, Debian's gcc-arm-none-eabi and libnewlib-arm-none-eabi, and for
# the run, qemu-system-arm (machine mps2-an386, semihosting, -icount shift=0: one instruction per
# nanosecond of virtual time, read with SysTick and calibrated against a loop of known length).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fw="$root/bench/firmware"
opt="${OPT:-2}"
out="${OUT:-$root/target/firmware/O$opt}"
mkdir -p "$out"
target="${CARGO_TARGET_DIR:-$root/target}"

CARGO_PROFILE_RELEASE_OPT_LEVEL="$opt" cargo build --release --manifest-path "$root/Cargo.toml" \
    -p attitude-c --target thumbv7em-none-eabihf --no-default-features --target-dir "$target/firmware-cargo"
cargo build --release --manifest-path "$root/Cargo.toml" -p attitude-c
arm_lib="$target/firmware-cargo/thumbv7em-none-eabihf/release/libattitude_c.a"
host_lib="$target/release/libattitude_c.a"

cflags=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O"$opt" -std=c99
        -ffunction-sections -fdata-sections -ffp-contract=off -Wall)
ldflags=(-T "$fw/mps2_an386.ld" -nostartfiles --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections)
inc=(-I "$root/crates/attitude-c/include")

names=(none robust mahony madgwick fusion)
filters=(0 1 2 3)
if [ -n "${FUSION_DIR:-}" ] && [ -f "$FUSION_DIR/Fusion/FusionAhrs.c" ]; then
    filters+=(4)
    fusion_src=("$FUSION_DIR"/Fusion/*.c)
    inc+=(-I "$FUSION_DIR/Fusion")
    echo "Fusion: $FUSION_DIR ($(git -C "$FUSION_DIR" log -1 --format='%h %cs' 2>/dev/null || echo 'not a git checkout'))"
else
    echo "FUSION_DIR not set (or no Fusion/FusionAhrs.c in it): measuring this library only"
fi
echo "arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion), $(rustc --version)"
echo "C flags: ${cflags[*]}; Rust: cargo --release with opt-level $opt, panic=abort, no std"

have_qemu=0
if command -v qemu-system-arm >/dev/null && qemu-system-arm -machine help | grep -q mps2-an386; then
    have_qemu=1
fi

printf '\n| filter | flash .text+.rodata, B | filter object (RAM), B | instructions / update 6D | 9D | emulated = host f32 |\n|---|---|---|---|---|---|\n'
for f in "${filters[@]}"; do
    name=${names[$f]}
    src=("$fw/startup.c" "$fw/fw.c")
    libs=()
    if [ "$f" = 4 ]; then src+=("${fusion_src[@]}"); elif [ "$f" != 0 ]; then libs=("$arm_lib"); fi
    # the minimal image: flash and the filter object's size
    arm-none-eabi-gcc "${cflags[@]}" "${inc[@]}" -DFILTER="$f" "${src[@]}" "${libs[@]}" -lm \
        "${ldflags[@]}" -o "$out/fw_$name.elf"
    flash=$(arm-none-eabi-size -A "$out/fw_$name.elf" | awk '$1==".text"||$1==".rodata"{s+=$2} END{print s}')
    ram=$(arm-none-eabi-nm -S "$out/fw_$name.elf" | awk '$4=="f"{print $2}'); ram=$((16#${ram:-0}))
    i6=-; i9=-; same=-
    if [ "$have_qemu" = 1 ] && [ "$f" != 0 ]; then
        arm-none-eabi-gcc "${cflags[@]}" "${inc[@]}" -DFILTER="$f" -DSEMIHOSTING "${src[@]}" "${libs[@]}" -lm \
            "${ldflags[@]}" -o "$out/run_$name.elf"
        timeout 300 qemu-system-arm -machine mps2-an386 -nographic -monitor none -serial none \
            -semihosting-config enable=on,target=native -icount shift=0 \
            -kernel "$out/run_$name.elf" > "$out/run_$name.txt" 2>&1
        i6=$(awk '/^6d instructions/{print $NF}' "$out/run_$name.txt")
        i9=$(awk '/^9d instructions/{print $NF}' "$out/run_$name.txt")
        # the same program on the host, float build of the same sources
        hsrc=("$fw/fw.c"); hlibs=("$host_lib" -lpthread -ldl)
        if [ "$f" = 4 ]; then hsrc+=("${fusion_src[@]}"); hlibs=(); fi
        cc -std=c99 -O2 -ffp-contract=off "${inc[@]}" -DFILTER="$f" -DHOST "${hsrc[@]}" "${hlibs[@]}" -lm \
            -o "$out/host_$name"
        "$out/host_$name" > "$out/host_$name.txt"
        same=$(python3 - "$out/run_$name.txt" "$out/host_$name.txt" <<'PY'
import struct, sys
def rows(p):
    return {tuple(l.split()[:2]): [struct.unpack('<f', bytes.fromhex(h)[::-1])[0] for h in l.split()[2:6]]
            for l in open(p) if l.startswith('q')}
a, b = rows(sys.argv[1]), rows(sys.argv[2])
assert a.keys() == b.keys() and a, "different rows"
exact = sum(a[k] == b[k] for k in a)
diff = max(abs(x - y) for k in a for x, y in zip(a[k], b[k]))
print(f"{exact}/{len(a)} rows bit-identical, max diff {diff:.1e}")
PY
)
    fi
    printf '| %s | %s | %s | %s | %s | %s |\n' "$name" "$flash" "${ram:-?}" "$i6" "$i9" "$same"
done
if [ "$have_qemu" = 1 ]; then
    echo; grep -h calibration "$out"/run_robust.txt
else
    echo; echo "qemu-system-arm with mps2-an386 not found: no instruction counts, no emulated run"
fi
