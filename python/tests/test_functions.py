"""integrate, broad_errors, conversions, robust_offline, read_log: against closed-form truth and
invariants (the CLI equality is in test_cli_equal.py)."""

import gzip
import os

import numpy as np
import pytest

import attitude
from conftest import run_cli, synthetic


def angle_deg(q1, q2):
    """Distance of attitudes, degrees: 2·min(|q1 − q2|, |q1 + q2|) (the rotation angle to first
    order, and accurate near 0 where 2·acos(|q1·q2|) is not)."""
    q1, q2 = np.atleast_2d(q1), np.atleast_2d(q2)
    d = np.minimum(np.linalg.norm(q1 - q2, axis=1), np.linalg.norm(q1 + q2, axis=1))
    return np.degrees(2 * d)


def rot_z(a):
    return np.stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)], axis=-1)


METHODS = ["rk1", "rk1-normalized", "rk2", "rk4", "exp", "euler-angles", "dcm", "rotvec", "rotvec:3:poly", "rotvec:4:optimal"]


@pytest.mark.parametrize("method", METHODS)
def test_integrate_constant_rate(method):
    # Constant rate about z: the exact attitude is a rotation by w·t.
    n, dt, w = 401, 0.01, 0.5
    gyr = np.tile([0.0, 0.0, w], (n, 1))
    q = attitude.integrate(method, gyr, dt=dt)
    per = {"rk4": 2, "rotvec": 1, "rotvec:3:poly": 3, "rotvec:4:optimal": 4}.get(method, 1)
    assert q.shape == (1 + (n - 1) // per, 4)
    t = np.arange(q.shape[0]) * per * dt
    # exp and the rotation vector are exact for a constant rate (rounding only); RK4 and the
    # Euler-angle equation nearly so at w·dt = 0.005; RK2, normalized RK1 and the DCM equation
    # have their truncation error (1e-4°..1e-3° here); plain RK1 also leaves the unit sphere.
    exact = method == "exp" or method.startswith("rotvec")
    tol = {"rk1": 1e-2, "rk1-normalized": 2e-3, "rk2": 2e-3, "dcm": 2e-3}.get(method, 1e-8 if exact else 1e-5)
    assert np.max(angle_deg(q, rot_z(w * t))) < tol


def test_integrate_increments_and_errors():
    n, dt = 101, 0.01
    dth = np.tile([0.0, 0.0, 0.005], (n, 1))
    q = attitude.integrate("exp", dth=dth, dt=dt, q0=[1, 0, 0, 0])
    assert np.max(angle_deg(q, rot_z(0.005 * np.arange(n)))) < 1e-9
    with pytest.raises(ValueError, match="unknown method"):
        attitude.integrate("rk5", np.zeros((3, 3)), dt=0.01)
    with pytest.raises(ValueError, match="increment methods"):
        attitude.integrate("rk4", dth=dth, dt=dt)
    with pytest.raises(ValueError, match="samples"):
        attitude.integrate("rk4", np.zeros((3, 3)), dt=0.01, samples=3)
    with pytest.raises(ValueError, match="samples must be 1..=4"):
        attitude.integrate("rotvec", np.zeros((3, 3)), dt=0.01, samples=5)
    with pytest.raises(ValueError, match=r"gyr must have shape \(N, 3\)"):
        attitude.integrate("rk4", np.zeros(3), dt=0.01)
    # A NaN gyro row holds the attitude over its update (as the CLI does).
    gyr = np.tile([0.0, 0.0, 1.0], (5, 1))
    gyr[2] = np.nan
    q = attitude.integrate("exp", gyr, dt=0.1)
    assert np.array_equal(q[1], q[2]) and np.array_equal(q[2], q[3])
    # Pitch 90°: the Euler-angle equation is singular.
    with pytest.raises(ValueError, match="update ending at row"):
        attitude.integrate("euler-angles", np.tile([0.0, 1.0, 0.0], (400, 1)), dt=0.01)


def test_broad_errors_closed_form():
    n = 100
    q_true = rot_z(np.linspace(0, 3, n))
    # A constant heading error of 10°: 9D sees 10° heading, 0 inclination; 6D removes it.
    q_est = attitude.quat_from_euler(attitude.euler_from_quat(q_true) + [0, 0, np.radians(10)])
    e9 = attitude.broad_errors(q_est, q_true)
    assert e9["evaluated"] == n
    assert abs(e9["total_rmse_deg"] - 10) < 1e-9 and abs(e9["heading_rmse_deg"] - 10) < 1e-9
    assert e9["inclination_rmse_deg"] < 1e-9
    e6 = attitude.broad_errors(q_est, q_true, mode="6d")
    assert e6["total_rmse_deg"] < 1e-9 and abs(e6["heading_offset_deg"] - 10) < 1e-9
    # A 5° tilt about x: pure inclination error.
    tilt = np.array([np.cos(np.radians(2.5)), np.sin(np.radians(2.5)), 0, 0])
    q_tilt = np.array([attitude.quat_from_dcm(attitude.dcm_from_quat(q) @ attitude.dcm_from_quat(tilt)) for q in q_true])
    e = attitude.broad_errors(q_tilt, q_true)
    assert abs(e["inclination_rmse_deg"] - 5) < 1e-9 and e["heading_rmse_deg"] < 1e-9
    # Mask and NaN rows are left out; the counts say so.
    mask = np.arange(n) % 2 == 0
    bad = q_est.copy()
    bad[::4] = np.nan
    e = attitude.broad_errors(bad, q_true, mask)
    assert e["evaluated"] == n // 2 - n // 4
    assert attitude.broad_errors(q_est, q_true, np.zeros(n, bool))["total_rmse_deg"] is None
    with pytest.raises(ValueError, match="mode"):
        attitude.broad_errors(q_est, q_true, mode="3d")
    with pytest.raises(ValueError, match="rows"):
        attitude.broad_errors(q_est[:5], q_true)
    with pytest.raises(ValueError, match="mask"):
        attitude.broad_errors(q_est, q_true, mask[:5])


def test_conversions_round_trip():
    rng = np.random.default_rng(5)
    q = rng.standard_normal((200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    c = attitude.dcm_from_quat(q)
    assert c.shape == (200, 3, 3)
    assert np.allclose(c @ np.transpose(c, (0, 2, 1)), np.eye(3), atol=1e-12)
    assert np.max(angle_deg(attitude.quat_from_dcm(c), q)) < 1e-6
    assert np.max(angle_deg(attitude.quat_from_rotvec(attitude.rotvec_from_quat(q)), q)) < 1e-6
    e = attitude.euler_from_quat(q)
    assert np.max(angle_deg(attitude.quat_from_euler(e), q)) < 1e-6
    # v_nav = C v_body: the body x axis of a yaw of 90° points north (ENU y).
    qz = rot_z(np.pi / 2)
    assert np.allclose(attitude.dcm_from_quat(qz) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(attitude.euler_from_quat(qz), [0, 0, np.pi / 2])
    # ENU -> NED: facing north is yaw 0 in NED; vectors (x, y, z) -> (y, x, -z).
    assert np.allclose(attitude.euler_from_quat(attitude.enu_flu_to_ned_frd(qz)), 0, atol=1e-12)
    assert np.allclose(attitude.convert_nav_vec([1, 2, 3]), [2, 1, -3])
    back = attitude.convert_nav(attitude.convert_nav(q), "ned", "enu")
    assert np.max(angle_deg(back, q)) < 1e-6
    assert np.max(angle_deg(attitude.ned_frd_to_enu_flu(attitude.enu_flu_to_ned_frd(q)), q)) < 1e-6
    with pytest.raises(ValueError, match=r"q must have shape \(4,\) or \(N, 4\)"):
        attitude.dcm_from_quat(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="not a quaternion"):
        attitude.dcm_from_quat([0, 0, 0, 0])
    with pytest.raises(ValueError, match="enu"):
        attitude.convert_nav(q, "ecef", "ned")


def test_robust_offline_and_latency():
    gyr, acc, mag, dt = synthetic(n=3000)
    q, st = attitude.robust_offline(gyr, acc, mag, dt=dt)
    assert q.shape == (3000, 4) and st.shape == (3000,) and st.dtype == np.uint16
    assert np.allclose(np.linalg.norm(q, axis=1), 1)
    # Given a latency, it is used (the result changes); the estimate is what is used otherwise.
    d = attitude.estimate_mag_delay_s(gyr, mag, dt=dt)
    q_given, _ = attitude.robust_offline(gyr, acc, mag, dt=dt, mag_delay_s=0.0 if d is None else d)
    assert np.array_equal(q_given, q)
    assert attitude.estimate_mag_delay_s(gyr, None, dt=dt) is None
    with pytest.raises(ValueError, match="unknown parameter"):
        attitude.robust_offline(gyr, acc, mag, dt=dt, kp=1.0)
    # 6D works (heading from the gyro only).
    q6, _ = attitude.robust_offline(gyr, acc, None, dt=dt)
    assert np.all(np.isfinite(q6))


def test_read_log_options_and_errors(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("time_ms,gx,gy,gz,ax,ay,az\n0,0,0,90,0,0,1\n10,0,0,90,0,0,1\n20,,0,90,0,0,1\n")
    d = attitude.read_log(p, col_t="time_ms", time_unit="ms", col_gyr=["gx", "gy", "gz"], col_acc="ax,ay,az", gyr_unit="deg/s", acc_unit="g")
    assert np.allclose(d["t"], [0, 0.01, 0.02])
    assert np.allclose(d["gyr"][0], [0, 0, np.pi / 2]) and np.all(np.isnan(d["gyr"][2]))
    assert np.allclose(d["acc"][0], [0, 0, 9.80665])
    assert d["mag"] is None and "quat" not in d and "movement" not in d
    g = tmp_path / "log.csv.gz"
    with gzip.open(g, "wt") as f:
        f.write(p.read_text())
    assert np.array_equal(attitude.read_log(g, col_t="time_ms", time_unit="ms", col_gyr="gx,gy,gz", col_acc="ax,ay,az")["t"], d["t"])
    m = tmp_path / "mag.csv"
    m.write_text("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n0,0,0,0,0,0,9.8,0.2,-0.45,3\n")
    assert np.array_equal(attitude.read_log(m)["mag"][0], [0.2, -0.45, 3])
    assert np.array_equal(attitude.read_log(m, mag_unit="G")["mag"][0], np.array([0.2, -0.45, 3]) * 100)
    assert np.array_equal(attitude.read_log(m, mag_unit="mG")["mag"][0], np.array([0.2, -0.45, 3]) * 0.1)
    with pytest.raises(ValueError, match="mag_unit"):
        attitude.read_log(m, mag_unit="gauss")
    with pytest.raises(FileNotFoundError):
        attitude.read_log(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="unknown option"):
        attitude.read_log(p, colt="x")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,gyr_x,gyr_y,gyr_z\n0,0,0,0\n1,x,0,0\n0.5,0,0,0\n2,0,0\n3,0,0,1\n")
    # As the CLI: every row kept; a bad cell is NaN, a time that goes back or a short row marks
    # the row, and dt skips it (to the previous valid row).
    d = attitude.read_log(bad)
    assert len(d["t"]) == 5 and list(d["row"]) == ["ok", "ok", "dt_invalid", "row_invalid", "ok"]
    assert np.all(np.isnan(d["gyr"][1]))  # a group with a bad cell is missing as a whole
    assert np.isnan(d["dt"][2]) and np.isnan(d["dt"][3]) and d["dt"][4] == 2.0
    with pytest.raises(ValueError, match="bad.csv:3"):
        attitude.read_log(bad, strict=True)


def test_allan_recovers_white_noise_and_random_walk():
    # White rate noise of density N and a rate random walk K crossing at 3 s, 1.2e6 samples at
    # 100 Hz: the slope fits give both within 10 % on each of three axes (as the Rust test).
    rng = np.random.default_rng(3)
    fs, n, white = 100.0, 1_200_000, 0.003
    walk = np.sqrt(3.0) * white / 3.0
    x = white * np.sqrt(fs) * rng.standard_normal((n, 3))
    x += np.cumsum(walk / np.sqrt(fs) * rng.standard_normal((n, 3)), axis=0) + [0.01, -0.02, 0.0]
    r = attitude.allan(x, 1.0 / fs)
    assert r["adev"].shape == (len(r["tau_s"]), 3) and r["samples"] == n and r["segments"] == 1
    assert np.all(np.abs(r["white"] / white - 1) < 0.1), r["white"]
    assert np.all(np.abs(r["random_walk"] / walk - 1) < 0.1), r["random_walk"]
    assert not np.any(r["random_walk_upper_bound"])
    # One column, and segments: a 1-D input gives floats; a NaN row splits the series.
    one = attitude.allan(x[:100_000, 0], dt=0.01)
    assert isinstance(one["white"], float) and one["adev"].ndim == 1
    y = x[:100_000, 0].copy()
    y[50_000] = np.nan
    assert attitude.allan(y, dt=0.01)["segments"] == 2
    assert attitude.allan([x[:1000], x[1000:3000]], dt=0.01)["segments"] == 2
    with pytest.raises(ValueError, match="dt"):
        attitude.allan(y)
    with pytest.raises(ValueError, match="columns"):
        attitude.allan([x[:100], x[:100, :2]], dt=0.01)


def test_allan_equals_the_cli(tmp_path, cli):
    # The same curve as `attitude noise --curve` on the same log, bit for bit.
    rng = np.random.default_rng(5)
    n, fs = 6000, 100.0
    t = np.arange(n) / fs
    gyr = 0.001 * rng.standard_normal((n, 3))
    acc = 0.05 * rng.standard_normal((n, 3)) + [0, 0, 9.81]
    log = tmp_path / "static.csv"
    np.savetxt(log, np.column_stack([t, gyr, acc]), delimiter=",", header="t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z", comments="", fmt="%.17g")
    curve = tmp_path / "curve.csv"
    run_cli(cli, "noise", log, "--curve", curve)
    rows = [l.split(",") for l in curve.read_text().splitlines()[1:]]
    d = attitude.read_log(log)
    for sensor, x in [("gyr", d["gyr"]), ("acc", d["acc"])]:
        r = attitude.allan(x, t=d["t"])
        for j, axis in enumerate("xyz"):
            got = [float(c[4]) for c in rows if c[0] == sensor and c[1] == axis]
            assert np.array_equal(np.array(got), r["adev"][:, j]), (sensor, axis)


def test_params_file_is_the_cli_parameter_file(tmp_path):
    # params_file= reads the CLI's --params file: the section of the class, under the keywords.
    f = tmp_path / "p.toml"
    f.write_text("[robust]\ntau_acc_s = 5.0\n\n[mahony]\nkp = 1.5\n\n[offline]\nvel_sigma_m_s = 4.0\nvel_sigma_max_m_s = 4.0\n\n[gyr]\narw_rad_s_sqrt_hz = [1e-4, 1e-4, 1e-4]\n")
    r = attitude.Robust(params_file=f)
    assert r.params["tau_acc_s"] == 5.0 and r.params["tau_mag_s"] == 9.0
    assert attitude.Robust(params_file=str(f), tau_acc_s=2.0).params["tau_acc_s"] == 2.0
    assert attitude.Mahony(params_file=f).params["kp"] == 1.5
    assert attitude.Madgwick(params_file=f).params == attitude.Madgwick().params
    gyr, acc, mag, dt = synthetic(300)
    # The file's [offline] fixes the bound as the keyword does (vel_sigma_max_m_s = vel_sigma_m_s:
    # no search from the log; with vel_sigma_m_s alone the file sets the search's lower bound).
    q_file, _ = attitude.robust_offline(gyr, acc, mag, dt=dt, params_file=f)
    q_kw, _ = attitude.robust_offline(gyr, acc, mag, dt=dt, tau_acc_s=5.0, vel_sigma_m_s=4.0)
    assert np.array_equal(q_file, q_kw)
    bad = tmp_path / "bad.toml"
    bad.write_text("[robust]\ntau_acc = 4\n")
    with pytest.raises(ValueError, match="bad.toml.*tau_acc.*did you mean `tau_acc_s`"):
        attitude.Robust(params_file=bad)
    with pytest.raises(ValueError, match="missing.toml"):
        attitude.Mahony(params_file=tmp_path / "missing.toml")
