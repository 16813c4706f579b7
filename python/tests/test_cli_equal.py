"""Bit-exact equality with the Rust CLI on BROAD trials: `attitude run` (each filter, 9D and
6D, and --offline; the attitude, the status and the sigma columns), `attitude eval` (BROAD's
errors), `attitude integrate`, and the status column. Skips (with the reason printed) when the BROAD data or the CLI binary is absent."""

import os

import numpy as np
import pytest

import attitude
from conftest import quat_of, read_cli_csv, run_cli, status_text

# A slow and a fast rotation, and one with magnetic disturbances: enough to exercise rest,
# motion and rejection, within a few seconds each.
TRIALS = ["02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B", "32_disturbed_attached_magnet_1cm"]


def trial(broad, name):
    for p in broad:
        if os.path.basename(p).startswith(name):
            return p
    pytest.skip(f"BROAD trial {name} not present")


def status_codes(text_col):
    """The status column's text back to bits, through the Rust names."""
    bit = {text: b for (_, text, b) in attitude._BITS}
    out = np.zeros(len(text_col), dtype=np.uint16)
    for i, t in enumerate(text_col):
        if t != "none":
            for name in t.split("|"):
                out[i] |= bit[name]
    return out


def ours(d, filt, no_mag=False, offline=False, return_sigma=False):
    mag = None if no_mag else d["mag"]
    if offline:
        return attitude.robust_offline(d["gyr"], d["acc"], mag, dt=d["dt"], return_sigma=return_sigma)
    cls = {"default": attitude.Robust, "robust": attitude.Robust, "mahony": attitude.Mahony, "madgwick": attitude.Madgwick}[filt]
    return cls().update_batch(d["gyr"], d["acc"], mag, dt=d["dt"], return_sigma=return_sigma)


CASES = [
    ("default", False, False),
    ("mahony", False, False),
    ("madgwick", False, False),
    ("robust", True, False),
    ("default", False, True),
]


@pytest.mark.parametrize("name", TRIALS)
@pytest.mark.parametrize("filt,no_mag,offline", CASES)
def test_run_and_eval_equal_cli(broad, cli, tmp_path, name, filt, no_mag, offline):
    path = trial(broad, name)
    est = tmp_path / "est.csv"
    args = ["run", path, "-o", est, "--filter", filt]
    if no_mag:
        args.append("--no-mag")
    if offline:
        args.append("--offline")
    run_cli(cli, *args)
    c = read_cli_csv(est)
    d = attitude.read_log(path)
    q, st = ours(d, filt, no_mag, offline)
    assert np.array_equal(c["t"], d["t"])
    assert np.array_equal(quat_of(c), q), "quaternions differ from attitude run"
    assert np.array_equal(status_codes(c["status"]), st)
    assert list(attitude.Status.text(st)) == list(c["status"])

    # The per-sample 1σ: the CLI's sigma columns bit for bit (NaN for Mahony and Madgwick,
    # which model none), and asking for it changes neither the attitude nor the status.
    q2, st2, sig_tilt, sig_head = ours(d, filt, no_mag, offline, return_sigma=True)
    assert np.array_equal(q2, q) and np.array_equal(st2, st)
    assert np.array_equal(sig_tilt, c["sigma_tilt_deg"], equal_nan=True), "sigma_tilt_deg differs from attitude run"
    assert np.array_equal(sig_head, c["sigma_heading_deg"], equal_nan=True), "sigma_heading_deg differs from attitude run"
    models_sigma = filt in ("default", "robust")
    assert np.all(np.isfinite(sig_tilt)) == models_sigma and np.all(np.isfinite(sig_head)) == models_sigma
    if not models_sigma:
        assert np.all(np.isnan(sig_tilt)) and np.all(np.isnan(sig_head))

    mode = "6d" if no_mag else "9d"
    ev = run_cli(cli, "eval", est, "--truth", path, "--csv", "--mode", mode).stdout.splitlines()
    head, row = ev[0].split(","), ev[1].split(",")
    want = dict(zip(head, row))
    got = attitude.broad_errors(q, d["quat"], d["movement"], mode=mode)
    assert got["evaluated"] == int(want["evaluated"])
    for k in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
        assert got[k] == float(want[k]), k
    if mode == "6d":
        assert got["heading_offset_deg"] == float(want["heading_offset_deg"])


@pytest.mark.parametrize("method,samples", [("rk1", 1), ("rk4", 1), ("exp", 1), ("euler-angles", 1), ("dcm", 1), ("rotvec", 3), ("rotvec:4:poly", 1)])
def test_integrate_equal_cli(broad, cli, tmp_path, method, samples):
    path = trial(broad, TRIALS[0])
    out = tmp_path / "int.csv"
    args = ["integrate", path, "-o", out, "--method", method.split(":")[0]]
    if method.startswith("rotvec"):
        parts = method.split(":")
        n = parts[1] if len(parts) > 1 else str(samples)
        args += ["--samples", n]
        if len(parts) > 2:
            args += ["--family", {"poly": "polynomial", "optimal": "optimal"}[parts[2]]]
    run_cli(cli, *args)
    c = read_cli_csv(out)
    d = attitude.read_log(path)
    first = int(np.argmax(np.all(np.isfinite(d["quat"]), axis=1)))  # the CLI starts at the first truth
    q = attitude.integrate(method, d["gyr"][first:], dt=d["dt"][first:], q0=d["quat"][first], samples=samples)
    assert q.shape == (len(c["t"]), 4)
    assert np.array_equal(quat_of(c), q)


def test_read_log_values(broad):
    """The reader gives the file's numbers (a plain parse of the same file) and the CLI's dt."""
    import gzip

    path = trial(broad, TRIALS[0])
    d = attitude.read_log(path)
    with gzip.open(path, "rt") as f:
        head = f.readline().strip().split(",")
        raw = np.genfromtxt(f, delimiter=",", filling_values=np.nan)
    col = {h: raw[:, i] for i, h in enumerate(head)}
    assert np.array_equal(d["t"], col["t"])
    for g in ("gyr", "acc", "mag"):
        assert np.array_equal(d[g], np.stack([col[f"{g}_{a}"] for a in "xyz"], axis=1))
    assert np.array_equal(d["movement"], col["movement"] == 1)
    assert np.array_equal(np.isnan(d["quat"][:, 0]), np.isnan(col["q_w"]))
    assert np.array_equal(d["dt"][1:], np.diff(d["t"])) and d["dt"][0] == d["t"][1] - d["t"][0]


def test_offline_velocity_bound_equals_cli(broad, cli, tmp_path):
    """`robust_offline(vel_sigma_m_s=V)` is `attitude run --offline --offline-vel-sigma-m-s V`,
    bit for bit, and the bound changes the estimate; an invalid bound is a ValueError."""
    path = trial(broad, TRIALS[0])
    est = tmp_path / "est.csv"
    run_cli(cli, "run", path, "-o", est, "--offline", "--offline-vel-sigma-m-s", "5")
    c = read_cli_csv(est)
    d = attitude.read_log(path)
    q, st, sig_tilt, _ = attitude.robust_offline(d["gyr"], d["acc"], d["mag"], dt=d["dt"], return_sigma=True, vel_sigma_m_s=5.0)
    assert np.array_equal(quat_of(c), q), "quaternions differ from attitude run"
    assert np.array_equal(status_codes(c["status"]), st)
    assert np.array_equal(sig_tilt, c["sigma_tilt_deg"], equal_nan=True)
    q0, _ = attitude.robust_offline(d["gyr"], d["acc"], d["mag"], dt=d["dt"])
    assert not np.array_equal(q0, q), "the velocity bound changed nothing"
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="vel_sigma_m_s must be finite and > 0"):
            attitude.robust_offline(d["gyr"], d["acc"], d["mag"], dt=d["dt"], vel_sigma_m_s=bad)


RUN_COLUMNS = ["t", "q_w", "q_x", "q_y", "q_z", "roll_deg", "pitch_deg", "yaw_deg", "sigma_tilt_deg", "sigma_heading_deg"]


def assert_run_log_is_cli(ours, c):
    """Every column of `attitude run`'s file, and its status text (the reader's verdict for a
    rejected row, else the filter's flags)."""
    assert len(ours["t"]) == len(c["t"]) > 0
    for col in RUN_COLUMNS:
        assert np.array_equal(ours[col], c[col], equal_nan=True), col
    text = [r if r != "ok" else attitude.Status.text(s) for r, s in zip(ours["row"], ours["status"])]
    assert text == list(c["status"])


@pytest.mark.parametrize(
    "kw,cli_args",
    [
        ({}, []),
        ({"filter": "mahony"}, ["-f", "mahony"]),
        ({"use_mag": False, "tau_acc_s": 2.0}, ["--no-mag", "--tau-acc-s", "2"]),
        ({"offline": True, "vel_sigma_m_s": 5.0}, ["--offline", "--offline-vel-sigma-m-s", "5"]),
        ({"nav": "ned", "filter": "madgwick"}, ["--nav", "ned", "-f", "madgwick"]),
        (
            {"imu_rotation": "-Y+X+Z", "mag_rotation": "10,0,-90", "offline": True},
            ["--imu-rotation", "-Y+X+Z", "--mag-rotation", "10,0,-90", "--offline"],
        ),
    ],
)
def test_run_log_on_csv_equals_cli(broad, cli, tmp_path, kw, cli_args):
    """`run_log` takes a CSV log through the CLI's pipeline: `attitude run` bit for bit."""
    path = trial(broad, TRIALS[0])
    est = tmp_path / "est.csv"
    run_cli(cli, "run", path, "-o", est, *cli_args)
    kw = dict(kw)
    ours = attitude.run_log(path, kw.pop("filter", "robust"), **kw)
    assert_run_log_is_cli(ours, read_cli_csv(est))


def test_run_log_calibration_and_bad_rows_equal_cli(broad, cli, tmp_path):
    """`calibration=` is `--calibration` online and offline; a CSV with bad rows (wrong cell
    count, missing and repeated times, text in a cell) gives the CLI's rows, the rejected ones
    marked in `row`; the column options are the reader's (`read_log`'s)."""
    import gzip

    path = trial(broad, TRIALS[0])
    cal = tmp_path / "cal.toml"
    run_cli(cli, "calibrate", path, "-o", cal)
    with gzip.open(path, "rt") as f:
        lines = [next(f) for _ in range(3001)]
    head = lines[0].strip().split(",")
    rows = [l.strip().split(",") for l in lines[1:]]
    rows[4] = rows[4][:-2]  # row_invalid
    rows[99][0] = ""  # dt_invalid: no time
    rows[200][0] = rows[198][0]  # dt_invalid: not after the previous time
    rows[1500][5] = "abc"  # acc_invalid
    # Renamed columns, the time in ms: the reader's options reach run_log.
    t = head.index("t")
    head[t] = "time_ms"
    for r in rows:
        if r[t]:
            r[t] = repr(float(r[t]) * 1e3)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(",".join(r) for r in [head] + rows) + "\n")
    opts = ["--col-t", "time_ms", "--time-unit", "ms"]
    for extra, kw in [([], {}), (["--offline"], {"offline": True})]:
        est = tmp_path / "est.csv"
        run_cli(cli, "run", bad, "-o", est, "--calibration", cal, *opts, *extra)
        ours = attitude.run_log(bad, calibration=cal, col_t="time_ms", time_unit="ms", **kw)
        assert_run_log_is_cli(ours, read_cli_csv(est))
        assert list(ours["row"]).count("row_invalid") == 1
        assert list(ours["row"]).count("dt_invalid") == 2
        assert any("row_invalid" in n for n in ours["notes"])
    # The calibration changes the estimate (the test can fail).
    plain = attitude.run_log(bad, col_t="time_ms", time_unit="ms", offline=True)
    assert not np.array_equal(plain["q_w"], ours["q_w"])



@pytest.mark.parametrize("aiding,cli_args", [(True, []), (False, ["--no-aiding"])])
def test_run_log_with_gnss_equals_cli(cli, tmp_path, aiding, cli_args):
    """A simulated coordinated turn with GNSS velocity and airspeed: `run_log` aids the filter
    as `attitude run` does (bit for bit), `aid_status` has the flags the CLI appends to the
    status text, and `aiding=False` is `--no-aiding`."""
    log = tmp_path / "turn.csv"
    run_cli(cli, "simulate", "flight", "--vehicle", "fixed-wing-turn", "--duration-s", "45", "-o", log)
    est = tmp_path / "est.csv"
    run_cli(cli, "run", log, "-o", est, *cli_args)
    c = read_cli_csv(est)
    ours = attitude.run_log(log, aiding=aiding)
    for col in RUN_COLUMNS:
        assert np.array_equal(ours[col], c[col], equal_nan=True), col
    assert [status_text(s, a) for s, a in zip(ours["status"], ours["aid_status"])] == list(c["status"])
    aided = np.array(["gnss" in t.split("|") for t in c["status"]])
    assert np.array_equal(aided, (ours["aid_status"] & 1) == 1)
    if aiding:
        assert aided.mean() > 0.9
        assert "matched at their time of validity" in ours["aiding"]
    else:
        assert not aided.any()
        assert "--no-aiding" in ours["aiding"]
