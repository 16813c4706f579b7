"""read_log on damaged and crafted flight logs: a log or a Python exception of the kinds a
reader raises (ValueError for an unreadable log, OSError for a file that cannot be read), never
a PanicException (pyo3's, which is not an Exception) and never a crash of the interpreter. The
Rust side of the same rules: crates/attitude-io/tests/salvage.rs and crafted.rs, the mutation
campaign crates/attitude-cli/tests/mutation.rs (docs/robustness.md)."""

import os
import random
import struct

import pytest

import attitude
from test_flight_logs import log_path


def read_or_error(path):
    """read_log's result, or the exception it raised (only ValueError and OSError are allowed:
    anything else, a PanicException included, fails the test)."""
    try:
        return attitude.read_log(str(path))
    except (ValueError, OSError) as e:
        assert str(path) in str(e) or os.path.basename(str(path)) in str(e), str(e)
        return e


def dataflash_records_before(b, name, end):
    """Records of message `name` of a DataFlash log that end before byte `end` (FMT records:
    A3 95 80, type, length, a 4-byte name)."""
    fmts = {}
    i = b.find(b"\xa3\x95\x80")
    while i >= 0:
        fmts[b[i + 5 : i + 9].rstrip(b"\0")] = (b[i + 3], b[i + 4])
        i = b.find(b"\xa3\x95\x80", i + 3)
    typ, length = fmts[name]
    n, i = 0, b.find(bytes([0xA3, 0x95, typ]))
    while i >= 0:
        n += i + length <= end
        i = b.find(bytes([0xA3, 0x95, typ]), i + length)
    return n


def ulog(records):
    """A ULog file: header, flag bits, then (type, payload) records."""
    b = b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 0)
    for typ, payload in [(b"B", bytes(40))] + records:
        b += struct.pack("<H", len(payload)) + typ + payload
    return b


SENSOR_COMBINED = b"sensor_combined:uint64_t timestamp;float[3] gyro_rad;float[3] accelerometer_m_s2;"


def data(t_us):
    return struct.pack("<HQ6f", 0, t_us, 0, 0, 0, 0, 0, -9.81)


def test_crafted_ulog_parameter_is_skipped_not_a_panic(tmp_path):
    # A parameter whose key length runs past its record: px4-ulog panicked on it ("range start
    # index 114 out of range"); the reader now skips the record and says so.
    p = tmp_path / "p.ulg"
    p.write_bytes(
        ulog(
            [(b"F", SENSOR_COMBINED), (b"P", bytes([200]) + b"fl"), (b"A", b"\x00\x00\x00sensor_combined")]
            + [(b"D", data(1_000_000 + k * 10_000)) for k in range(3)]
        )
    )
    d = read_or_error(p)
    assert not isinstance(d, Exception), d
    assert len(d["t"]) == 3


def test_crafted_dataflash_and_bag_are_errors_not_panics(tmp_path):
    # A DataFlash FMT record declaring a length below its 3-byte header.
    fmt = bytes([0xA3, 0x95, 0x80, 11, 2]) + b"BAD\0" + b"B".ljust(16, b"\0") + b"x".ljust(64, b"\0")
    p = tmp_path / "fmt.bin"
    p.write_bytes(fmt + bytes([0xA3, 0x95, 11]) * 10)
    assert isinstance(read_or_error(p), ValueError)
    # An MCAP schema whose name claims 4 GB.
    schema = struct.pack("<HI", 1, 0xFFFFFFF0) + b"sensor_msgs/msg/Imu"
    magic = b"\x89MCAP0\r\n"
    p = tmp_path / "schema.mcap"
    p.write_bytes(magic + b"\x03" + struct.pack("<Q", len(schema)) + schema + magic)
    assert isinstance(read_or_error(p), ValueError)
    # A bag folder whose metadata lists a device.
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n  - /dev/zero\n"
    )
    assert isinstance(read_or_error(bag), ValueError)


def mutated(b, rng):
    b = bytearray(b)
    kind = rng.randrange(4)
    if kind == 0:
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] = rng.randrange(256)
    elif kind == 1:
        del b[rng.randrange(len(b)) :]
    elif kind == 2:
        n = min(len(b), rng.randint(16, 4096))
        src, dst = rng.randrange(len(b) - n + 1), rng.randrange(len(b) - n + 1)
        b[dst : dst + n] = b[src : src + n]
    else:
        at = rng.randrange(0, len(b), 4096)
        b[at : at + 4096] = bytes(len(b[at : at + 4096]))
    return bytes(b)


@pytest.mark.parametrize(
    "rel",
    [("px4", "sample-small.ulg"), ("ardupilot", "test.BIN"), ("ros2", "sample_imu_mag", "sample_imu_mag.mcap")],
)
def test_damaged_real_logs_read_or_raise_value_error(tmp_path, rel):
    src = open(log_path(*rel), "rb").read()
    rng = random.Random(24)
    for k in range(12):
        p = tmp_path / f"m{k}{os.path.splitext(rel[-1])[1]}"
        p.write_bytes(mutated(src, rng))
        d = read_or_error(p)
        if not isinstance(d, Exception):
            assert len(d["t"]) > 0
    # The file cut at 90 %: the rows before the cut, the same as in the whole file.
    cut_at = len(src) * 9 // 10
    p = tmp_path / f"cut{os.path.splitext(rel[-1])[1]}"
    p.write_bytes(src[:cut_at])
    full = attitude.read_log(log_path(*rel))
    cut = read_or_error(p)
    assert not isinstance(cut, Exception), cut
    n = len(cut["t"])
    assert 0 < n < len(full["t"])
    assert (cut["t"] == full["t"][:n]).all() and (cut["gyr"] == full["gyr"][:n]).all()
    if rel[0] == "ardupilot":
        # Every IMU record that ends before the cut, counted here from the bytes (the FMT
        # record of IMU gives its type and length; test.BIN's IMU records sit in its last
        # quarter, so a byte fraction is no row fraction).
        assert n == dataflash_records_before(src, b"IMU", cut_at)
    else:
        assert n >= 0.8 * len(full["t"])
