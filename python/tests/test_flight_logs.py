"""read_log on real flight logs (../shared/testdata, or $ATTITUDE_TESTDATA): the samples are the
ones the CLI's reader gives (the same ULog through PX4 and through its ROS 2 bag conversion), the
magnetometer keeps its own time stamps, the reference attitude and the onboard resets come with."""

import os

import numpy as np
import pytest

import attitude
from conftest import REPO, _absent, run_cli


def log_path(*parts):
    d = os.environ.get("ATTITUDE_TESTDATA") or os.path.join(REPO, "..", "shared", "testdata")
    p = os.path.join(d, "logs", *parts)
    if not os.path.exists(p):
        _absent(f"flight-log test data not found at {p} (set ATTITUDE_TESTDATA)")
    return p


def test_ulog_arrays_and_own_mag_stamps():
    d = attitude.read_log(log_path("px4", "sample.ulg"))
    n = len(d["t"])
    assert d["format"] == "ulog"
    assert d["gyr"].shape == (n, 3) and d["acc"].shape == (n, 3) and d["mag"].shape == (n, 3)
    assert np.all(np.diff(d["t"]) > 0) and np.all(d["dt"] > 0)
    # At rest before take-off the specific force is ~g on the FLU up axis (FRD converted).
    assert 9.0 < np.linalg.norm(d["acc"][:50].mean(axis=0)) < 10.6
    assert d["acc"][:50, 2].mean() > 9.0
    # The magnetometer at its own stamps (~98 Hz against ~248 Hz IMU), µT (gauss × 100).
    m = len(d["mag_t"])
    assert 0.2 * n < m < 0.6 * n and d["mag_samples"].shape == (m, 3)
    assert 20 < np.median(np.linalg.norm(d["mag_samples"], axis=1)) < 70
    # On the IMU rows: each sample once (no repetition), never interpolated.
    on_rows = ~np.isnan(d["mag"][:, 0])
    assert on_rows.sum() <= m
    assert np.all(np.isin(d["mag"][on_rows, 0], d["mag_samples"][:, 0]))
    assert d["reference"] == "onboard" and d["quat_ref"].shape == (len(d["quat_t"]), 4)
    assert np.allclose(np.linalg.norm(d["quat_ref"], axis=1), 1.0)


def test_ros2_bag_has_the_ulogs_samples():
    u = attitude.read_log(log_path("px4", "sample.ulg"))
    b = attitude.read_log(log_path("ros2", "sample_imu_mag"))
    assert b["format"] == "ros2"
    assert len(b["t"]) == len(u["t"])
    assert np.array_equal(b["gyr"], u["gyr"]) and np.array_equal(b["acc"], u["acc"])
    assert np.allclose(b["mag_samples"], u["mag_samples"], rtol=1e-9, atol=0)


def test_onboard_reset_is_reported():
    d = attitude.read_log(log_path("px4", "sample-small.ulg"))
    assert any(abs(np.degrees(a) - 120) < 10 for (_, _, a) in d["resets"])


def test_dataflash_options():
    d0 = attitude.read_log(log_path("ardupilot", "test.BIN"))
    d1 = attitude.read_log(log_path("ardupilot", "test.BIN"), instance=1)
    assert d0["format"] == "dataflash" and len(d0["t"]) == 45 and len(d0["mag_t"]) == 8
    assert len(d1["t"]) > 0 and not np.array_equal(d0["gyr"][: len(d1["t"])], d1["gyr"][: len(d0["t"])])
    with pytest.raises(ValueError):
        attitude.read_log(log_path("ardupilot", "test.BIN"), instance=7)


def test_gnss_of_a_ulog():
    # Values read with pyulog 1.2 (vehicle_gps_position: 30 of 190 messages with fix_type >= 3;
    # the first at timestamp 9.536 s, 47.3977419, 8.5455939, alt_ellipsoid 488010 mm,
    # s_variance_m_s 0.25); EKF2_GPS_DELAY = 110 ms.
    d = attitude.read_log(log_path("px4", "sitl_with_groundtruth.ulg"))
    g = len(d["gnss_t"])
    assert g == 30 and d["gnss_source"] == "vehicle_gps_position[0]"
    assert d["vel_enu"].shape == (g, 3) and d["pos_lla"].shape == (g, 3) and d["vel_sigma"].shape == (g,)
    assert abs(d["gnss_t_arrival"][0] - 9.536) < 1e-9
    assert np.allclose(d["gnss_t_arrival"] - d["gnss_t"], 0.110, atol=1e-9)
    assert np.allclose(d["pos_lla"][0], [47.3977419, 8.5455939, 488.010], rtol=0, atol=1e-6)
    assert d["vel_sigma"][0] == 0.25
    d2 = attitude.read_log(log_path("px4", "sitl_with_groundtruth.ulg"), gnss_delay_s=0.2, gnss_topic="sensor_gps")
    assert len(d2["gnss_t"]) == 2 and np.allclose(d2["gnss_t_arrival"] - d2["gnss_t"], 0.2)
    assert "gnss_t" not in attitude.read_log(log_path("px4", "sample.ulg"))
    assert "airspeed_t" not in d


def test_gnss_and_airspeed_of_a_csv(cli, tmp_path):
    # The simulated fixed-wing's FORMAT.md columns, read back cell by cell with Python's csv.
    import csv

    log = tmp_path / "fw.csv"
    run_cli(cli, "simulate", "flight", "--vehicle", "fixed-wing", "--duration-s", "3", "-o", log)
    with open(log) as f:
        rows = list(csv.DictReader(f))
    fix = [r for r in rows if r["vel_e"] != ""]
    air = [r for r in rows if r["airspeed_m_s"] != ""]
    assert 20 < len(fix) < len(air) < len(rows)
    d = attitude.read_log(log)
    assert np.array_equal(d["gnss_t"], [float(r["t"]) for r in fix])
    assert np.array_equal(d["vel_enu"], [[float(r[k]) for k in ("vel_e", "vel_n", "vel_u")] for r in fix])
    assert np.array_equal(d["pos_lla"], [[float(r[k]) for k in ("lat_deg", "lon_deg", "alt_m")] for r in fix])
    assert np.array_equal(d["vel_sigma"], [float(r["vel_sigma_m_s"]) for r in fix])
    delay = [float(r["gnss_delay_s"]) for r in fix]
    assert np.allclose(d["gnss_t_arrival"] - d["gnss_t"], delay, rtol=0, atol=1e-12)
    assert np.array_equal(d["airspeed_t"], [float(r["t"]) for r in air])
    assert np.array_equal(d["airspeed"], [float(r["airspeed_m_s"]) for r in air])
    # Columns by other names through the column options, as the CLI's --col-vel / --col-airspeed.
    renamed = tmp_path / "renamed.csv"
    text = log.read_text().split("\n", 1)
    head = text[0].replace("vel_e,vel_n,vel_u", "ve,vn,vu").replace("airspeed_m_s", "tas")
    renamed.write_text(head + "\n" + text[1])
    d2 = attitude.read_log(renamed, col_vel="ve,vn,vu", col_airspeed="tas")
    assert np.array_equal(d2["vel_enu"], d["vel_enu"]) and np.array_equal(d2["airspeed"], d["airspeed"])
    # Without --col-vel the velocity columns are not found: position-only samples.
    d3 = attitude.read_log(renamed, col_airspeed="tas")
    assert np.all(np.isnan(d3["vel_enu"])) and np.array_equal(d3["pos_lla"], d["pos_lla"])
    with pytest.raises(ValueError, match="gnss_delay_s"):
        attitude.read_log(log, gnss_delay_s=-1.0)


RUN_COLUMNS = ["t", "q_w", "q_x", "q_y", "q_z", "roll_deg", "pitch_deg", "yaw_deg", "sigma_tilt_deg", "sigma_heading_deg"]


@pytest.mark.parametrize(
    "log,filt,kw,cli_args",
    [
        (("px4", "sample.ulg"), "robust", {}, []),
        (("px4", "sample.ulg"), "robust", {"use_mag": False}, ["--no-mag"]),
        (("px4", "sample.ulg"), "mahony", {}, ["-f", "mahony"]),
        (("px4", "sample.ulg"), "robust", {"imu_rotation": "+X-Y-Z"}, ["--imu-rotation", "+X-Y-Z"]),
        (("ardupilot", "test.BIN"), "robust", {"nav": "ned"}, ["--nav", "ned"]),
        (("px4", "sitl_with_groundtruth.ulg"), "robust", {"offline": True}, ["--offline"]),
        (
            ("px4", "sample-small.ulg"),
            "robust",
            {"offline": True, "vel_sigma_m_s": 5.0, "use_mag": False},
            ["--offline", "--offline-vel-sigma-m-s", "5", "--no-mag"],
        ),
        (("ros2", "sample_imu_mag"), "madgwick", {"beta_rad_s": 0.05}, ["-f", "madgwick", "--beta", "0.05"]),
    ],
)
def test_run_log_equals_cli_run_log(cli, tmp_path, log, filt, kw, cli_args):
    """attitude.run_log is `attitude run LOG` bit for bit: every column, the status text."""
    from conftest import read_cli_csv, run_cli, status_text

    path = log_path(*log)
    est = tmp_path / "est.csv"
    run_cli(cli, "run", path, "-o", est, *cli_args)
    c = read_cli_csv(est)
    ours = attitude.run_log(path, filt, **kw)
    assert len(ours["t"]) == len(c["t"]) > 0
    for col in RUN_COLUMNS:
        assert np.array_equal(ours[col], c[col], equal_nan=True), col
    text = [status_text(s, a) for s, a in zip(ours["status"], ours["aid_status"])]
    assert text == list(c["status"])
    assert np.array_equal(ours["quat"][:, 0], c["q_w"])
    if filt == "robust" and not kw:
        # The magnetometer at its own stamps: one update per sample, not per IMU row.
        assert len(ours["mag_status"]) == len(attitude.read_log(path)["mag_t"])


def test_run_log_refuses_what_the_cli_refuses():
    path = log_path("ardupilot", "test.BIN")
    with pytest.raises(ValueError, match="offline=True is available for the robust filter"):
        attitude.run_log(path, "mahony", offline=True)
    with pytest.raises(ValueError, match="unknown parameter"):
        attitude.run_log(path, no_such=1)
    with pytest.raises(FileNotFoundError):
        attitude.run_log(path + ".absent")
    with pytest.raises(ValueError, match="vel_sigma_m_s must be finite and > 0"):
        attitude.run_log(path, offline=True, vel_sigma_m_s=0.0)
    with pytest.raises(ValueError, match="give offline=True"):
        attitude.run_log(path, vel_sigma_m_s=5.0)
    with pytest.raises(ValueError, match="imu_rotation \\+X\\+Y-Z: .*mirror"):
        attitude.run_log(path, imu_rotation="+X+Y-Z")
