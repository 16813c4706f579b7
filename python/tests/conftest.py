"""Shared fixtures: the BROAD data and the CLI binary the Python results are compared with.

Data: ``$ATTITUDE_DATA`` or ``../shared/data/broad`` beside the repository (tests that need it
skip with a printed reason when it is absent). CLI: ``$ATTITUDE_CLI`` or
``target/release/attitude`` (then ``target/debug/attitude``) of the repository. With
``ATTITUDE_PY_STRICT=1`` (CI) a missing one fails instead of skipping.
"""

import csv
import gzip
import os
import subprocess

import numpy as np
import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def broad_dir():
    d = os.environ.get("ATTITUDE_DATA")
    if d:
        b = os.path.join(d, "broad") if os.path.isdir(os.path.join(d, "broad")) else d
        return b
    return os.path.join(REPO, "..", "shared", "data", "broad")


def cli_path():
    c = os.environ.get("ATTITUDE_CLI")
    if c:
        return c
    for p in ("release", "debug"):
        b = os.path.join(REPO, "target", p, "attitude")
        if os.path.exists(b):
            return b
    return None


def _absent(reason):
    """Skip, or fail under ATTITUDE_PY_STRICT=1 (CI), where the data and the CLI must be there."""
    if os.environ.get("ATTITUDE_PY_STRICT"):
        pytest.fail(reason + " (ATTITUDE_PY_STRICT is set)")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def broad():
    d = broad_dir()
    if not os.path.isdir(d):
        _absent(f"BROAD data not found at {d} (set ATTITUDE_DATA)")
    files = sorted(f for f in os.listdir(d) if f.endswith(".csv.gz"))
    if not files:
        _absent(f"no BROAD trials in {d}")
    return [os.path.join(d, f) for f in files]


@pytest.fixture(scope="session")
def cli():
    c = cli_path()
    if c is None:
        _absent("attitude CLI not built (cargo build --release -p attitude-cli, or set ATTITUDE_CLI)")
    return c


def run_cli(cli, *args):
    r = subprocess.run([cli, *map(str, args)], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"{cli} {' '.join(map(str, args))} failed: {r.stderr}")
    return r


def read_cli_csv(path):
    """The CLI's output CSV, every number parsed exactly (the CLI writes shortest round-trip
    decimals), the status column as text."""
    op = gzip.open if str(path).endswith(".gz") else open
    with op(path, "rt") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    out = {}
    for i, h in enumerate(head):
        col = [r[i] for r in body]
        if h == "status":
            out[h] = np.array(col, dtype=object)
        else:
            out[h] = np.array([float(x) if x != "" else np.nan for x in col])
    return out


def quat_of(cols):
    return np.stack([cols["q_w"], cols["q_x"], cols["q_y"], cols["q_z"]], axis=1)


def synthetic(n=2000, dt=0.01, seed=1, mag=True):
    """A slow rotation with noise: gyr (rad/s), acc (m/s²), mag (µT), in the body frame."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    w = np.stack([0.3 * np.sin(0.5 * t), 0.2 * np.cos(0.3 * t), 0.4 * np.sin(0.2 * t)], axis=1)
    gyr = w + 0.01 * rng.standard_normal((n, 3)) + np.array([0.01, -0.005, 0.008])
    acc = np.array([0.0, 0.0, 9.81]) + 0.05 * rng.standard_normal((n, 3))
    m = np.array([0.0, 20.0, -40.0]) + 0.3 * rng.standard_normal((n, 3))
    return gyr, acc, (m if mag else None), dt


# The aiding flags' names by bit (`attitude::filter::aiding::AidStatus`), as the CLI appends them
# to the status text.
AID_NAMES = [
    "gnss", "gnss_update", "airspeed", "gnss_stale", "gnss_rejected", "gnss_reset",
    "gnss_delay_suspect", "gnss_invalid", "gnss_history_short", "gnss_resumed",
]


def status_text(status, aid):
    """The CLI's status text of a row from run_log's `status` and `aid_status`."""
    import attitude

    base = attitude.Status.text(status)
    names = [n for b, n in enumerate(AID_NAMES) if int(aid) >> b & 1]
    if not names:
        return base
    return "|".join(names) if base == "none" else base + "|" + "|".join(names)
