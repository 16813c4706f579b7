"""The filter classes: batch = per sample (bit for bit), shapes and errors, NaN rows, status
bits, state round trip and pickling, float32, parameters."""

import copy
import pickle
import warnings

import numpy as np
import pytest

import attitude
from conftest import synthetic

CLASSES = [attitude.Mahony, attitude.Madgwick, attitude.Robust]


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("nine_d", [True, False])
def test_batch_equals_per_sample(cls, nine_d):
    gyr, acc, mag, dt = synthetic(mag=nine_d)
    q, st = cls().update_batch(gyr, acc, mag, dt=dt)
    assert q.shape == (len(gyr), 4) and q.dtype == np.float64
    assert st.shape == (len(gyr),) and st.dtype == np.uint16
    f = cls()
    for k in range(len(gyr)):
        s = f.update(gyr[k], acc[k], None if mag is None else mag[k], dt=dt)
        assert s == st[k]
        assert np.array_equal(f.quat, q[k])


@pytest.mark.parametrize("cls", CLASSES)
def test_per_sample_dt_array_and_scalar_agree(cls):
    gyr, acc, mag, dt = synthetic(n=500)
    a = cls().update_batch(gyr, acc, mag, dt=dt)
    b = cls().update_batch(gyr, acc, mag, dt=np.full(len(gyr), dt))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize("cls", CLASSES)
def test_outputs_unit_and_finite_on_garbage(cls):
    rng = np.random.default_rng(3)
    n = 3000
    gyr = rng.standard_normal((n, 3)) * 10
    acc = rng.standard_normal((n, 3)) * 20
    mag = rng.standard_normal((n, 3)) * 50
    for a in (gyr, acc, mag):
        a[rng.random((n, 3)) < 0.05] = np.nan
        a[rng.random((n, 3)) < 0.01] = np.inf
    acc[::97] = 0.0
    dt = np.abs(rng.standard_normal(n)) * 0.01
    dt[::53] = np.nan
    dt[::71] = -0.01
    q, st = cls().update_batch(gyr, acc, mag, dt=dt)
    assert np.all(np.isfinite(q))
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    S = attitude.Status
    assert np.all((st[np.isnan(dt) | (dt < 0)] & S.DT_INVALID) != 0)
    bad_acc = ~np.all(np.isfinite(acc), axis=1) & np.isfinite(dt) & (dt > 0)
    assert np.all((st[bad_acc] & (S.ACC_INVALID | S.DT_INVALID)) != 0)


@pytest.mark.parametrize("cls", CLASSES)
def test_nan_mag_rows_are_skipped_and_flagged(cls):
    gyr, acc, mag, dt = synthetic(n=1000)
    mag = mag.copy()
    mag[1::2] = np.nan  # a magnetometer at half the rate
    q, st = cls().update_batch(gyr, acc, mag, dt=dt)
    S = attitude.Status
    assert np.all((st[1::2] & S.MAG_INVALID) != 0)
    assert np.all((st[1::2] & S.MAG_USED) == 0)
    assert np.count_nonzero(st[0::2] & S.MAG_USED) > 0
    assert np.all(np.isfinite(q))


@pytest.mark.parametrize("cls", CLASSES)
def test_shape_errors(cls):
    gyr, acc, mag, dt = synthetic(n=10)
    f = cls()
    with pytest.raises(ValueError, match=r"gyr must have shape \(N, 3\)"):
        f.update_batch(gyr[:, :2], acc, dt=dt)
    with pytest.raises(ValueError, match="acc has 9 rows but gyr has 10"):
        f.update_batch(gyr, acc[:9], dt=dt)
    with pytest.raises(ValueError, match="mag"):
        f.update_batch(gyr, acc, mag[:, :2], dt=dt)
    with pytest.raises(ValueError, match=r"dt must be a float or an array of shape \(10,\)"):
        f.update_batch(gyr, acc, dt=np.ones(9))
    with pytest.raises(ValueError, match="gyr must be a sequence of 3 floats"):
        f.update([1.0, 2.0], acc[0], dt=0.01)
    with pytest.raises(ValueError, match="gyr must have shape"):
        f.update_batch(np.zeros((2, 3, 1)), None, dt=0.01)
    # Nothing was processed by the refused calls.
    assert np.array_equal(f.quat, cls().quat)


def test_parameters():
    assert attitude.Mahony(kp=1).params["kp"] == 1.0
    assert attitude.Madgwick(beta_rad_s=0.2, propagation="rk4").params["propagation"] == "rk4"
    assert attitude.Robust(tau_acc_s=5.0).params["tau_acc_s"] == 5.0
    with pytest.raises(ValueError, match="unknown parameter 'beta'"):
        attitude.Mahony(beta=1.0)
    with pytest.raises(ValueError, match="kp"):
        attitude.Mahony(kp=-1.0)
    with pytest.raises(ValueError, match="tau_acc_s"):
        attitude.Robust(tau_acc_s=0.0)
    with pytest.raises(ValueError):
        attitude.Mahony(propagation="rk3")
    with pytest.raises(ValueError, match="dtype"):
        attitude.Mahony(dtype=np.int32)
    # Parameters change the result (they reach the Rust filter).
    gyr, acc, mag, dt = synthetic(n=300)
    a = attitude.Mahony().update_batch(gyr, acc, mag, dt=dt)[0]
    b = attitude.Mahony(kp=0.5).update_batch(gyr, acc, mag, dt=dt)[0]
    assert not np.array_equal(a, b)


def test_deprecated_keyword_warns_and_is_accepted():
    """acc_gate_ref_tau_s does nothing (RobustParams::DEPRECATED): accepted with a
    DeprecationWarning, and the filter is the default one."""
    gyr, acc, mag, dt = synthetic(n=300)
    with pytest.warns(DeprecationWarning, match="acc_gate_ref_tau_s"):
        f = attitude.Robust(acc_gate_ref_tau_s=5.0)
    a = f.update_batch(gyr, acc, mag, dt=dt)[0]
    b = attitude.Robust().update_batch(gyr, acc, mag, dt=dt)[0]
    assert np.array_equal(a, b)
    # .params leaves it out, so rebuilding from it and unpickling do not warn.
    assert "acc_gate_ref_tau_s" not in f.params
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        attitude.Robust(**f.params)
        pickle.loads(pickle.dumps(f))


def test_deprecated_key_in_a_params_file_warns(tmp_path):
    """The same in params_file= (the file `attitude run --params` reads, which warns on stderr)."""
    gyr, acc, mag, dt = synthetic(n=300)
    path = tmp_path / "old.toml"
    path.write_text("[robust]\nacc_gate_ref_tau_s = 5.0\n")
    with pytest.warns(DeprecationWarning, match=r"\[robust\] acc_gate_ref_tau_s is deprecated"):
        f = attitude.Robust(params_file=str(path))
    a = f.update_batch(gyr, acc, mag, dt=dt)[0]
    b = attitude.Robust().update_batch(gyr, acc, mag, dt=dt)[0]
    assert np.array_equal(a, b)


@pytest.mark.parametrize("cls", CLASSES)
def test_state_round_trip_and_pickle(cls):
    gyr, acc, mag, dt = synthetic(n=1200)
    f = cls()
    f.update_batch(gyr[:600], acc[:600], mag[:600], dt=dt)
    saved = pickle.loads(pickle.dumps(f.state()))
    clone = pickle.loads(pickle.dumps(f))
    deep = copy.deepcopy(f)
    rest = f.update_batch(gyr[600:], acc[600:], mag[600:], dt=dt)
    g = cls()
    g.set_state(saved)
    for other in (g, clone, deep):
        r = other.update_batch(gyr[600:], acc[600:], mag[600:], dt=dt)
        assert np.array_equal(r[0], rest[0]) and np.array_equal(r[1], rest[1])
    with pytest.raises(ValueError, match="set_state"):
        g.set_state({"nonsense": 1})


def _with_nan(state):
    """A copy of a state dict whose first float (depth first) is NaN."""
    s = copy.deepcopy(state)

    def poke(x):
        items = x.items() if isinstance(x, dict) else enumerate(x)
        for k, v in items:
            if isinstance(v, float):
                x[k] = float("nan")
                return True
            if isinstance(v, (dict, list)) and poke(v):
                return True
        return False

    assert poke(s)
    return s


@pytest.mark.parametrize("cls", CLASSES)
def test_set_state_refuses_a_non_finite_state(cls):
    """The restore policy (the core's attitude::filter docs, "Saving and restoring a state"): a
    state with a NaN is refused with ValueError and the filter keeps the state it had, in every
    class (Mahony and Madgwick used to repair it, Robust to refuse it)."""
    gyr, acc, mag, dt = synthetic(n=300)
    f = cls()
    f.update_batch(gyr, acc, mag, dt=dt)
    good = f.state()
    g = cls()
    g.update_batch(gyr[:100], acc[:100], mag[:100], dt=dt)
    before = g.state()
    with pytest.raises(ValueError, match="non-finite"):
        g.set_state(_with_nan(good))
    assert g.state() == before
    g.set_state(good)
    assert g.state() == good


@pytest.mark.parametrize("cls", CLASSES)
def test_reset(cls):
    gyr, acc, mag, dt = synthetic(n=300)
    f = cls()
    a = f.update_batch(gyr, acc, mag, dt=dt)
    f.reset()
    b = f.update_batch(gyr, acc, mag, dt=dt)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize("cls", CLASSES)
def test_float32(cls):
    gyr, acc, mag, dt = synthetic(n=1000)
    q32, st32 = cls(dtype="float32").update_batch(gyr, acc, mag, dt=dt)
    q64, _ = cls().update_batch(gyr, acc, mag, dt=dt)
    assert q32.dtype == np.float32
    assert cls(dtype=np.float32).dtype == "float32"
    # Same filter, other precision: float32 rounding (6e-8 per step) accumulates over 1000
    # updates to hundredths of a degree, far below a filter's error (degrees), far above 0.
    dot = np.abs(np.sum(q32.astype(np.float64) * q64, axis=1))
    err_deg = 2 * np.degrees(np.arccos(np.clip(dot, 0, 1)))
    assert np.max(err_deg) < 0.5
    assert np.max(err_deg) > 0  # it really ran in float32


def test_robust_bias_and_std():
    gyr, acc, mag, dt = synthetic(n=6000)
    f = attitude.Robust()
    s0 = f.bias_std.copy()
    f.update_batch(gyr, acc, mag, dt=dt)
    assert f.bias.shape == (3,) and f.bias_std.shape == (3,)
    assert np.all(f.bias_std < s0)  # the bias became known better than its prior
    assert np.allclose(f.bias_std, np.sqrt(np.diag(f.bias_covariance)))


def test_robust_gyr_scale_error():
    gyr, acc, mag, dt = synthetic(n=6000)
    f = attitude.Robust()
    k0, sd0 = f.gyr_scale_error
    assert np.all(k0 == 0) and np.allclose(sd0, 0.002)  # the prior
    f.update_batch(gyr, acc, mag, dt=dt)
    k, sd = f.gyr_scale_error
    assert k.shape == (3,) and sd.shape == (3,)
    assert np.all(np.abs(k) <= 5 * 0.002) and np.all(sd <= sd0 + 1e-12)
    off = attitude.Robust(gyr_scale_error_sigma=0.0)
    off.update_batch(gyr, acc, mag, dt=dt)
    assert np.all(off.gyr_scale_error[0] == 0) and np.all(off.gyr_scale_error[1] == 0)


def test_robust_mag_delay_estimate():
    # A one-way turn about a tilted axis with the field 12 ms late: the online estimate finds it.
    n, dt, d = 24000, 0.005, 0.012
    t = np.arange(n) * dt
    axis = np.array([0.3, -0.2, 0.93]) / np.linalg.norm([0.3, -0.2, 0.93])
    theta = lambda s: 0.8 * s + 2.0 * np.sin(0.7 * s) + 1.5 * np.sin(0.31 * s)
    rate = 0.8 + 1.4 * np.cos(0.7 * t) + 0.465 * np.cos(0.31 * t)

    def body(v, ang):  # R(axis, ang)ᵀ·v (Rodrigues), the nav vector in the body frame
        c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
        return v * c - np.cross(axis, v) * s + np.outer(1 - c[:, 0], axis) * (axis @ v)

    gyr = np.outer(rate, axis)
    acc = body(np.array([0.0, 0.0, 9.81]), theta(t))
    mag = body(np.array([0.0, 20.0, -40.0]), theta(t - d))
    f = attitude.Robust()
    assert f.mag_delay_s == 0.0  # the prior until the first estimate
    f.update_batch(gyr, acc, mag, dt=dt)
    assert abs(f.mag_delay_s - d) < 0.5e-3, f.mag_delay_s
    fixed = attitude.Robust(mag_delay_sigma_s=0.0, mag_delay_s=0.004)
    fixed.update_batch(gyr, acc, mag, dt=dt)
    assert fixed.mag_delay_s == 0.004


def test_status_names():
    S = attitude.Status
    assert S.GYR_USED == 1 and S.RECOVERING == 1 << 15
    assert S.GYR_SATURATED == 1 << 13 and S.ACC_SATURATED == 1 << 14
    assert S.text(0) == "none"
    assert S.text(int(S.GYR_USED | S.ACC_USED | S.MAG_REJECTED)) == "gyr|acc|mag_rejected"
    assert S.names(int(S.INITIALIZED | S.REST)) == ["init", "rest"]
    arr = np.array([1, 3, 0], dtype=np.uint16)
    assert list(S.text(arr)) == ["gyr", "gyr|acc", "none"]
    c = S.counts(arr)
    assert c["gyr"] == 2 and c["acc"] == 1 and c["mag"] == 0 and len(c) == 16


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_sigma_per_sample(cls, dtype):
    """`update_batch(..., return_sigma=True)`: the same attitude and status as without it, and
    after each sample the `sigma_deg` that per-sample updates give (bit for bit); the default
    call keeps its two-array shape. Robust's σ is finite and positive, the others' NaN."""
    gyr, acc, mag, dt = synthetic(n=1500)
    plain = cls(dtype=dtype).update_batch(gyr, acc, mag, dt=dt)
    assert len(plain) == 2
    q, st, s_tilt, s_head = cls(dtype=dtype).update_batch(gyr, acc, mag, dt=dt, return_sigma=True)
    assert np.array_equal(q, plain[0]) and np.array_equal(st, plain[1])
    assert s_tilt.shape == s_head.shape == (len(gyr),)
    assert s_tilt.dtype == s_head.dtype == np.dtype(dtype)
    f = cls(dtype=dtype)
    assert isinstance(f.sigma_deg, tuple) and len(f.sigma_deg) == 2
    for k in range(len(gyr)):
        f.update(gyr[k], acc[k], mag[k], dt=dt)
        t, h = f.sigma_deg
        assert np.array_equal([t, h], [s_tilt[k], s_head[k]], equal_nan=True), k
    if cls is attitude.Robust:
        assert np.all(np.isfinite(s_tilt)) and np.all(s_tilt > 0)
        assert np.all(np.isfinite(s_head)) and np.all(s_head >= 0)
    else:
        assert np.all(np.isnan(s_tilt)) and np.all(np.isnan(s_head))


@pytest.mark.parametrize("how", ["mag=None", "use_mag=False"])
def test_robust_6d_heading_sigma_grows(how):
    """Without a magnetometer nothing corrects the heading: its σ never falls and grows over
    the run; with one it ends below the 6D value."""
    gyr, acc, mag, dt = synthetic(n=6000)
    if how == "mag=None":
        _, _, t6, h6 = attitude.Robust().update_batch(gyr, acc, None, dt=dt, return_sigma=True)
    else:
        _, _, t6, h6 = attitude.Robust(use_mag=False).update_batch(gyr, acc, mag, dt=dt, return_sigma=True)
    assert np.all(np.diff(h6) >= 0)
    assert h6[-1] > 2 * h6[len(h6) // 10] > 0
    _, _, t9, h9 = attitude.Robust().update_batch(gyr, acc, mag, dt=dt, return_sigma=True)
    assert h9[-1] < h6[-1]
    assert np.all(np.isfinite(t6)) and np.all(np.isfinite(t9))


def test_robust_offline_sigma():
    """`robust_offline(..., return_sigma=True)`: the same attitude and status as without it, and
    the smoother's σ per sample, finite and positive; NaN-dt rows hold the previous row's σ."""
    gyr, acc, mag, dt = synthetic(n=3000)
    dts = np.full(len(gyr), dt)
    dts[1000] = np.nan
    plain = attitude.robust_offline(gyr, acc, mag, dt=dts)
    assert len(plain) == 2
    q, st, s_tilt, s_head = attitude.robust_offline(gyr, acc, mag, dt=dts, return_sigma=True)
    assert np.array_equal(q, plain[0]) and np.array_equal(st, plain[1])
    assert s_tilt.shape == s_head.shape == (len(gyr),) and s_tilt.dtype == np.float64
    assert np.all(np.isfinite(s_tilt)) and np.all(s_tilt > 0) and np.all(np.isfinite(s_head))
    assert s_tilt[1000] == s_tilt[999] and s_head[1000] == s_head[999]
    # 6D offline: the heading σ grows with time without a magnetometer.
    _, _, _, h6 = attitude.robust_offline(gyr, acc, None, dt=dt, return_sigma=True)
    assert h6[-1] > h6[len(h6) // 10]


@pytest.mark.parametrize("cls", CLASSES)
def test_docstring_shows_the_rust_defaults(cls):
    """The docstring's defaults are appended at import from the Rust defaults (the values
    .params gives), every keyword once; the deprecated ones are left out."""
    doc = cls.__doc__
    assert "Defaults (from the Rust defaults):" in doc
    for k, v in cls().params.items():
        assert f"{k}={v!r}" in doc, (k, v)
    assert "acc_gate_ref_tau_s" not in doc
