"""Type stubs of the package `attitude` (the native module `attitude._attitude` and its helpers).

Units and frames: gyro rad/s, accelerometer m/s², magnetometer any unit, time steps s
(``dt[k] = t[k] - t[k-1]``); quaternions ``w, x, y, z``, ``q_nav_body``, ENU navigation frame.
"""

import enum
from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.floating[Any]]
Dt = Union[float, ArrayLike]
DType = Union[str, type, np.dtype[Any], None]

class _Filter:
    def __init__(self, *, dtype: DType = ..., **params: Any) -> None: ...
    def update(
        self, gyr: ArrayLike, acc: Optional[ArrayLike], mag: Optional[ArrayLike] = None, *, dt: float
    ) -> int:
        """One sample; returns its status (bits of `Status`)."""
    @overload
    def update_batch(
        self,
        gyr: ArrayLike,
        acc: Optional[ArrayLike],
        mag: Optional[ArrayLike] = None,
        *,
        dt: Dt,
        return_sigma: Literal[False] = ...,
    ) -> Tuple[FloatArray, npt.NDArray[np.uint16]]:
        """N samples ((N, 3) each); returns (quat (N, 4) w,x,y,z, status (N,) uint16)."""
    @overload
    def update_batch(
        self,
        gyr: ArrayLike,
        acc: Optional[ArrayLike],
        mag: Optional[ArrayLike] = None,
        *,
        dt: Dt,
        return_sigma: Literal[True],
    ) -> Tuple[FloatArray, npt.NDArray[np.uint16], FloatArray, FloatArray]:
        """With return_sigma=True also sigma_tilt_deg, sigma_heading_deg (N,): the 1σ after
        each sample, degrees (NaN for filters without an uncertainty model)."""
    @property
    def sigma_deg(self) -> Tuple[float, float]:
        """(sigma_tilt_deg, sigma_heading_deg) after the last update, degrees; (nan, nan) for
        Mahony and Madgwick, which model none."""
    @property
    def quat(self) -> FloatArray:
        """q_nav_body, w, x, y, z, shape (4,)."""
    def set_quat(self, q: Sequence[float]) -> None: ...
    def reset(self) -> None: ...
    def state(self) -> Dict[str, Any]:
        """The whole state, plain Python values (picklable)."""
    def set_state(self, state: Dict[str, Any]) -> None: ...
    @property
    def params(self) -> Dict[str, Any]: ...
    @property
    def dtype(self) -> Literal["float64", "float32"]: ...

class Mahony(_Filter):
    """Mahony's PI complementary filter (keywords: kp, ki, mag_weight, use_mag, declination_rad,
    gravity_m_s2, acc_rejection_m_s2, bias_limit_rad_s, init_kp, init_period_s, propagation)."""

class Madgwick(_Filter):
    """Madgwick's gradient-descent filter (keywords: beta_rad_s, use_mag, declination_rad,
    gravity_m_s2, acc_rejection_m_s2, init_beta_rad_s, init_period_s, propagation)."""

class Robust(_Filter):
    """The project's filter, the CLI's default (keywords: the fields of RobustParams)."""
    @property
    def bias(self) -> FloatArray:
        """Gyro bias estimate, rad/s, body frame, (3,)."""
    @property
    def bias_std(self) -> FloatArray:
        """Standard deviation of each bias component, rad/s, (3,)."""
    @property
    def bias_covariance(self) -> FloatArray:
        """Bias covariance, (rad/s)², (3, 3)."""
    @property
    def gyr_scale_error(self) -> tuple[FloatArray, FloatArray]:
        """The gyro's scale-factor error per body axis and its 1σ, dimensionless, (3,) each."""
    @property
    def mag_delay_s(self) -> float:
        """The magnetometer latency in use, s (online estimate; mag_delay_sigma_s=0: mag_delay_s)."""

class Status(enum.IntFlag):
    GYR_USED = 1 << 0
    ACC_USED = 1 << 1
    MAG_USED = 1 << 2
    GYR_INVALID = 1 << 3
    ACC_INVALID = 1 << 4
    ACC_ZERO = 1 << 5
    ACC_REJECTED = 1 << 6
    MAG_INVALID = 1 << 7
    MAG_ZERO = 1 << 8
    MAG_REJECTED = 1 << 9
    DT_INVALID = 1 << 10
    INITIALIZED = 1 << 11
    REST = 1 << 12
    GYR_SATURATED = 1 << 13
    ACC_SATURATED = 1 << 14
    RECOVERING = 1 << 15
    @staticmethod
    def text(status: Union[int, ArrayLike]) -> Any:
        """The CLI's status text ("gyr|acc|mag") of a value (str) or an array (object array)."""
    @staticmethod
    def names(status: int) -> List[str]: ...
    @staticmethod
    def counts(status: ArrayLike) -> Dict[str, int]: ...

@overload
def robust_offline(
    gyr: ArrayLike,
    acc: Optional[ArrayLike],
    mag: Optional[ArrayLike] = None,
    *,
    dt: Dt,
    return_sigma: Literal[False] = ...,
    vel_sigma_m_s: Optional[float] = ...,
    **params: Any,
) -> Tuple[FloatArray, npt.NDArray[np.uint16]]:
    """The offline smoother (`attitude run --offline`); latency estimated unless mag_delay_s given."""
@overload
def robust_offline(
    gyr: ArrayLike,
    acc: Optional[ArrayLike],
    mag: Optional[ArrayLike] = None,
    *,
    dt: Dt,
    return_sigma: Literal[True],
    vel_sigma_m_s: Optional[float] = ...,
    **params: Any,
) -> Tuple[FloatArray, npt.NDArray[np.uint16], FloatArray, FloatArray]:
    """With return_sigma=True also the smoother's sigma_tilt_deg, sigma_heading_deg (N,), degrees."""

def estimate_mag_delay_s(gyr: ArrayLike, mag: Optional[ArrayLike], *, dt: Dt) -> Optional[float]:
    """The magnetometer latency behind the gyro, s, from the log alone (None: no clear minimum)."""

def integrate(
    method: str,
    gyr: Optional[ArrayLike] = None,
    dth: Optional[ArrayLike] = None,
    *,
    dt: Dt,
    q0: Optional[ArrayLike] = None,
    samples: int = 1,
) -> FloatArray:
    """Gyro-only propagation with an attitude-update method; (M, 4) attitudes w, x, y, z."""

def broad_errors(
    quat: ArrayLike,
    quat_true: ArrayLike,
    mask: Optional[ArrayLike] = None,
    mode: Literal["9d", "6d"] = "9d",
) -> Dict[str, Any]:
    """BROAD's metric: total_rmse_deg, heading_rmse_deg, inclination_rmse_deg, evaluated
    (and heading_offset_deg in 6D)."""

def allan(
    x: Union[ArrayLike, Sequence[ArrayLike]],
    dt: Optional[float] = None,
    *,
    t: Optional[ArrayLike] = None,
    per_decade: int = 10,
) -> Dict[str, Any]:
    """Overlapping Allan deviation of each column (or of pooled segments) and its noise terms,
    as ``attitude noise``: tau_s, cluster_size, rel_error, clusters, adev; white (ARW/VRW),
    bias_instability (+ _tau_s, _upper_bound), random_walk (+ _rel_error, _upper_bound),
    white_rel_error; dt_s, segments, samples."""

def read_log(path: Union[str, PathLike[str]], **column_options: Any) -> Dict[str, Optional[FloatArray]]:
    """A log as arrays: t, dt, gyr, acc, mag (None when absent); quat, movement, dth if present.

    Flight logs (.ulg, DataFlash .bin, ROS 2 bags) also give mag_t/mag_samples at the
    magnetometer's own time stamps, quat_t/quat_ref (the reference attitude), reference,
    declination_rad, resets, notes and format; with GNSS (3D fixes) gnss_t (time of validity),
    gnss_t_arrival, vel_enu (G, 3) m/s, pos_lla (G, 3), vel_sigma (G,), gnss_source; with
    airspeed airspeed_t, airspeed. A CSV with FORMAT.md's GNSS/airspeed columns gives the same
    keys (col_vel, col_pos, col_vel_sigma, col_airspeed, gnss_delay_s)."""

def run_log(
    path: Union[str, PathLike[str]],
    filter: Literal["robust", "default", "mahony", "madgwick"] = "robust",
    *,
    offline: bool = False,
    nav: Literal["enu", "ned"] = "enu",
    calibration: Optional[Union[str, PathLike[str]]] = None,
    vel_sigma_m_s: Optional[float] = None,
    instance: Optional[int] = None,
    imu_topic: Optional[str] = None,
    mag_topic: Optional[str] = None,
    imu_rotation: Optional[str] = None,
    mag_rotation: Optional[str] = None,
    aiding: bool = True,
    **options: Any,
) -> Dict[str, Any]:
    """``attitude run LOG`` in one call, the CLI's own pipeline, for a CSV or a flight log
    (ULog, DataFlash, ROS 2 bag): on a flight log the robust filter takes the magnetometer at
    its own time stamps (update_mag), Mahony and Madgwick with the next IMU row; offline=True
    is ``--offline`` (robust only), vel_sigma_m_s ``--offline-vel-sigma-m-s``, calibration
    ``--calibration``, imu_rotation/mag_rotation ``--imu-rotation``/``--mag-rotation`` (an
    alignment name such as "-Y+X+Z" or "roll,pitch,yaw" in degrees, docs/mounting.md), aiding=False
    ``--no-aiding`` (online, the log's GNSS velocity and airspeed aid the filter by default);
    options: read_log's column options and the filter class's keywords (use_mag=False is
    --no-mag).

    Returns one (N,) array per output column of the CLI, bit for bit: t, q_w, q_x, q_y, q_z,
    roll_deg, pitch_deg, yaw_deg, sigma_tilt_deg, sigma_heading_deg (float64) and status
    (uint16 bits); also row (the reader's verdict per row), quat (N, 4), aid_status (uint16
    per row: the GNSS/airspeed aiding's flags, 0 without them), aiding (the summary line of
    the GNSS and airspeed samples, or None), mag_status (uint16 per
    separate magnetometer update; empty offline), mag_delay_s (offline: measured latency or
    None) and notes."""

def dcm_from_quat(q: ArrayLike) -> FloatArray: ...
def quat_from_dcm(c: ArrayLike) -> FloatArray: ...
def rotvec_from_quat(q: ArrayLike) -> FloatArray: ...
def quat_from_rotvec(phi: ArrayLike) -> FloatArray: ...
def euler_from_quat(q: ArrayLike) -> FloatArray:
    """ZYX Euler angles [roll, pitch, yaw], rad."""
def quat_from_euler(euler: ArrayLike) -> FloatArray: ...
def convert_nav(q: ArrayLike, from_frame: str = "enu", to_frame: str = "ned") -> FloatArray: ...
def convert_nav_vec(v: ArrayLike, from_frame: str = "enu", to_frame: str = "ned") -> FloatArray: ...
def enu_flu_to_ned_frd(q: ArrayLike) -> FloatArray: ...
def ned_frd_to_enu_flu(q: ArrayLike) -> FloatArray: ...
