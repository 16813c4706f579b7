"""attitude: IMU attitude estimation from NumPy, computed by the Rust library of the same name.

Conventions (the whole project's): Hamilton quaternions ``w, x, y, z``; the attitude
``q_nav_body`` maps body vectors into the navigation frame; ENU navigation frame (x east,
y north, z up; NED through :func:`convert_nav`); SI units: gyro rad/s, accelerometer m/s²,
time steps ``dt`` in seconds with ``dt[k] = t[k] - t[k-1]``; magnetometer in any consistent unit.

Filters: :class:`Mahony`, :class:`Madgwick`, :class:`Robust` (the default, most accurate), with
``update`` (one sample) and ``update_batch`` (N samples, one call, the GIL released); results
equal the Rust library's and the CLI's bit for bit in float64.

Functions: :func:`robust_offline`, :func:`integrate`, :func:`broad_errors`, :func:`read_log`,
:func:`run_log` (``attitude run LOG`` on a CSV or a flight log, bit for bit),
:func:`estimate_mag_delay_s`, conversions (:func:`dcm_from_quat`, :func:`quat_from_dcm`,
:func:`rotvec_from_quat`, :func:`quat_from_rotvec`, :func:`euler_from_quat`,
:func:`quat_from_euler`, :func:`convert_nav`, :func:`convert_nav_vec`,
:func:`enu_flu_to_ned_frd`, :func:`ned_frd_to_enu_flu`), :class:`Status`, and
:mod:`attitude.distributed` (Dask, optional).
"""

import enum as _enum

import numpy as _np

from . import _attitude
from ._attitude import (
    Madgwick,
    Mahony,
    Robust,
    allan,
    broad_errors,
    convert_nav,
    convert_nav_vec,
    dcm_from_quat,
    enu_flu_to_ned_frd,
    estimate_mag_delay_s,
    euler_from_quat,
    integrate,
    ned_frd_to_enu_flu,
    quat_from_dcm,
    quat_from_euler,
    quat_from_rotvec,
    read_log,
    robust_offline,
    rotvec_from_quat,
    run_log,
)

__all__ = [
    "Madgwick",
    "Mahony",
    "Robust",
    "Status",
    "allan",
    "broad_errors",
    "convert_nav",
    "convert_nav_vec",
    "dcm_from_quat",
    "enu_flu_to_ned_frd",
    "estimate_mag_delay_s",
    "euler_from_quat",
    "integrate",
    "ned_frd_to_enu_flu",
    "quat_from_dcm",
    "quat_from_euler",
    "quat_from_rotvec",
    "read_log",
    "robust_offline",
    "rotvec_from_quat",
    "run_log",
]

_BITS = _attitude.status_bits()  # [(Rust constant name, CLI text, value)], from the Rust Status


Status = _enum.IntFlag("Status", [(name, bit) for (name, _, bit) in _BITS], module=__name__)
Status.__doc__ = """The status flags of one sample: the Rust ``attitude::filter::Status``, same bits.

Members have the Rust constant names (``Status.GYR_USED``, ``Status.MAG_REJECTED``, ...).
``Status.text(s)``: the CLI's ``status`` column text (``"gyr|acc|mag"``) of one value, or of
each element of an array; ``Status.names(s)``: the CLI names of the flags set in one value;
``Status.counts(status_array)``: ``{name: samples carrying the flag}`` for every flag.
"""


def _status_text(status):
    """The CLI's status text of one value (str), or of each element of an array (object array)."""
    if _np.ndim(status) == 0:
        return _attitude.status_text(int(status))
    a = _np.asarray(status, dtype=_np.uint16)
    out = [_attitude.status_text(int(s)) for s in a.ravel()]
    return _np.array(out, dtype=object).reshape(a.shape)


def _status_names(status):
    """The CLI names of the flags set in one status value, in bit order."""
    s = int(status)
    return [text for (_, text, bit) in _BITS if s & bit]


def _status_counts(status):
    """``{cli_name: number of samples with that flag}`` over a status array (every flag)."""
    a = _np.asarray(status, dtype=_np.uint16).ravel()
    return {text: int(_np.count_nonzero(a & bit)) for (_, text, bit) in _BITS}


Status.text = staticmethod(_status_text)
Status.names = staticmethod(_status_names)
Status.counts = staticmethod(_status_counts)


def _restore_filter(cls, args):
    """Unpickles a filter: ``cls(dtype=..., **params)`` then ``set_state(state)``."""
    dtype, params, state = args
    f = cls(dtype=dtype, **params)
    f.set_state(state)
    return f
