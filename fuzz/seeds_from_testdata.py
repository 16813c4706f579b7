#!/usr/bin/env python3
"""Seed corpora for the flight-log fuzz targets, cut from the real logs of ../shared/testdata.

    python3 fuzz/seeds_from_testdata.py OUT_DIR

writes OUT_DIR/<target>/ for ulog_reader, dataflash_reader, mcap_reader and ros2_metadata: for
each real log a small valid log of the same format (the records a reader needs, and only the
first messages of the streams it uses), so that a fuzz input of a few kilobytes starts from a
file every layer of the reader accepts. The logs themselves stay in ../shared (never committed;
their licences are in testdata/README.md); these cuts are made at fuzz time. The testdata
folder is ../shared/testdata from the repository, or $ATTITUDE_TESTDATA. Without it the script
fails (CI must not fuzz from nothing without saying so).
"""

import os
import struct
import sys
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTDATA = Path(os.environ.get("ATTITUDE_TESTDATA", ROOT.parent / "shared" / "testdata"))

# ---------------------------------------------------------------- PX4 ULog

ULOG_TOPICS = {
    "sensor_combined": 40,
    "vehicle_imu": 10,
    "vehicle_magnetometer": 10,
    "sensor_mag": 10,
    "vehicle_attitude": 15,
    "vehicle_attitude_groundtruth": 10,
}
ULOG_PARAMS = (b"EKF2_MAG_DECL", b"ATT_MAG_DECL", b"SYS_AUTOSTART")


def ulog_records(b):
    p = 16
    while p + 3 <= len(b):
        size, typ = struct.unpack_from("<HB", b, p)
        if p + 3 + size > len(b):
            return
        yield chr(typ), b[p : p + 3 + size]
        p += 3 + size


def ulog_format_closure(formats, names):
    """The formats of `names` and of every message type nested in them."""
    keep, todo = set(), list(names)
    while todo:
        n = todo.pop()
        if n in keep or n not in formats:
            continue
        keep.add(n)
        for field in formats[n].split(":", 1)[1].split(";"):
            if field.strip():
                typ = field.split(" ")[0].split("[")[0]
                todo.append(typ)
    return keep


def ulog_mini(b):
    formats = {}
    for typ, rec in ulog_records(b):
        if typ == "F":
            text = rec[3:].decode("utf-8", "replace")
            formats[text.split(":", 1)[0]] = text
    keep_formats = ulog_format_closure(formats, ULOG_TOPICS)
    out = bytearray(b[:16])
    msg_topic, left = {}, dict(ULOG_TOPICS)
    syncs = 0
    for typ, rec in ulog_records(b):
        body = rec[3:]
        if typ == "B":
            rec = bytearray(rec)
            rec[3 + 16 : 3 + 40] = bytes(24)  # no appended data in the cut
            out += rec
        elif typ == "F" and body.decode("utf-8", "replace").split(":", 1)[0] in keep_formats:
            out += rec
        elif typ == "P" and any(name in body for name in ULOG_PARAMS):
            out += rec
        elif typ == "A":
            name = body[3:].decode("utf-8", "replace")
            if name in ULOG_TOPICS:
                msg_topic[struct.unpack_from("<H", body, 1)[0]] = name
                out += rec
        elif typ == "D":
            name = msg_topic.get(struct.unpack_from("<H", body, 0)[0])
            if name and left[name] > 0:
                left[name] -= 1
                out += rec
        elif typ in "SO" and syncs < 3:
            syncs += 1
            out += rec
        if all(v == 0 for v in left.values()):
            break
    return bytes(out)


# ---------------------------------------------------------------- ArduPilot DataFlash

DF_KEEP = {"FMT": 0, "PARM": 20, "IMU": 40, "IMU2": 10, "MAG": 10, "MAG2": 5, "ATT": 15}


def dataflash_mini(b):
    lengths = {0x80: 89}
    names = {0x80: "FMT"}
    out = bytearray()
    left = dict(DF_KEEP)
    p = 0
    while p + 3 <= len(b):
        if b[p] != 0xA3 or b[p + 1] != 0x95:
            p += 1
            continue
        typ = b[p + 2]
        n = lengths.get(typ)
        if n is None or p + n > len(b):
            p += 1
            continue
        rec = b[p : p + n]
        if typ == 0x80:
            t, length = rec[3], rec[4]
            name = rec[5:9].split(b"\0")[0].decode("ascii", "replace")
            lengths[t], names[t] = length, name
            if name in DF_KEEP:
                out += rec
        else:
            name = names.get(typ, "")
            if left.get(name, 0) > 0:
                left[name] -= 1
                out += rec
        p += n
    return bytes(out)


# ---------------------------------------------------------------- MCAP

MCAP_MAGIC = b"\x89MCAP0\r\n"


def mcap_records(b, p, end):
    while p + 9 <= end:
        op = b[p]
        (n,) = struct.unpack_from("<Q", b, p + 1)
        if p + 9 + n > end:
            return
        yield op, b[p + 9 : p + 9 + n]
        p += 9 + n


def record(op, body):
    return bytes([op]) + struct.pack("<Q", len(body)) + body


def mcap_string(s):
    return struct.pack("<I", len(s)) + s


def mcap_mini(b, per_channel, chunked, keep_crc):
    schemas, channels, messages, count = [], [], [], {}
    header = None

    def take(op, body):
        nonlocal header
        if op == 0x01 and header is None:
            header = body
        elif op == 0x03:
            schemas.append(body)
        elif op == 0x04:
            channels.append(body)
        elif op == 0x05:
            (ch,) = struct.unpack_from("<H", body, 0)
            if count.get(ch, 0) < per_channel:
                count[ch] = count.get(ch, 0) + 1
                messages.append(body)

    for op, body in mcap_records(b, 8, len(b)):
        if op == 0x06:
            (clen,) = struct.unpack_from("<I", body, 28)
            compression = body[32 : 32 + clen]
            if compression:
                continue  # only uncompressed chunks are cut here
            start = 32 + clen + 8
            for iop, ibody in mcap_records(body, start, len(body)):
                take(iop, ibody)
        else:
            take(op, body)
        if op == 0x0F:
            break
    out = bytearray(MCAP_MAGIC)
    out += record(0x01, header or mcap_string(b"") + mcap_string(b""))
    defs = b"".join(record(0x03, s) for s in schemas) + b"".join(record(0x04, c) for c in channels)
    msgs = b"".join(record(0x05, m) for m in messages)
    if chunked:
        inner = defs + msgs
        times = [struct.unpack_from("<Q", m, 6)[0] for m in messages] or [0]
        crc = zlib.crc32(inner) if keep_crc else 0
        body = struct.pack("<QQQI", min(times), max(times), len(inner), crc)
        body += mcap_string(b"") + struct.pack("<Q", len(inner)) + inner
        out += record(0x06, body)
    else:
        out += defs + msgs
    out += record(0x0F, struct.pack("<I", 0))
    out += record(0x02, struct.pack("<QQI", 0, 0, 0))
    out += MCAP_MAGIC
    return bytes(out)


# ---------------------------------------------------------------- main


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    logs = TESTDATA / "logs"
    if not logs.is_dir():
        sys.exit(f"{logs} not found (../shared/testdata or $ATTITUDE_TESTDATA)")
    written = {}

    def put(target, name, data):
        d = out / target
        d.mkdir(parents=True, exist_ok=True)
        (d / name).write_bytes(data)
        written[target] = written.get(target, 0) + 1

    for f in sorted(logs.rglob("*")):
        if not f.is_file():
            continue
        b = f.read_bytes()
        stem = f.stem.replace("-", "_")
        if b.startswith(b"ULog"):
            put("ulog_reader", f"{stem}_mini", ulog_mini(b))
        elif b.startswith(b"\xa3\x95"):
            put("dataflash_reader", f"{stem}_mini", dataflash_mini(b))
        elif b.startswith(MCAP_MAGIC):
            put("mcap_reader", f"{stem}_chunk_crc", mcap_mini(b, 12, True, True))
            put("mcap_reader", f"{stem}_chunk", mcap_mini(b, 12, True, False))
            put("mcap_reader", f"{stem}_flat", mcap_mini(b, 6, False, False))
        elif f.name == "metadata.yaml":
            put("ros2_metadata", f"{f.parent.name}_metadata", b)
    for t in ("ulog_reader", "dataflash_reader", "mcap_reader", "ros2_metadata"):
        if not written.get(t):
            sys.exit(f"no seed for {t} from {logs}")
    sizes = ", ".join(f"{t}: {n}" for t, n in sorted(written.items()))
    print(f"seeds from {logs} in {out} ({sizes})")


if __name__ == "__main__":
    main()
