//! How a sensor is mounted in the body: the 24 right-angle alignments by name, or a rotation by
//! roll, pitch and yaw.
//!
//! A mounting maps a vector measured in the sensor's axes into the body axes the filters
//! estimate the attitude of:
//!
//! ```text
//! v_body = C_body_sensor · v_sensor
//! ```
//!
//! **Names.** An [`AxisAlignment`] is named by where each body axis points, in sensor axes: three
//! signed sensor axes for body x, y, z in that order (the scheme of x-io's Fusion library,
//! `FusionAxesAlignment`). `+Y-X+Z` says body x = sensor +Y, body y = sensor −X, body z = sensor
//! +Z, so `v_body = (v_y, −v_x, v_z)`: a board turned −90° about z (its x axis along the body's
//! −y). Each output component is exactly ± one input component, so the alignment changes no bit of
//! a sample but signs ([`AxisAlignment::apply`]). Of the 48 signed permutations, the 24 with
//! determinant +1 are rotations; the other 24 (e.g. `+X+Y-Z`) are mirror images, which no
//! mounting can produce, and are refused ([`MountingError::Mirror`]). The table of all 24, with
//! the equivalent roll, pitch and yaw, is in `docs/mounting.md` (a test checks it against this
//! module).
//!
//! **Angles.** `roll,pitch,yaw` in degrees ([`Mounting::parse`]) is the sensor frame's
//! orientation in the body, ZYX as everywhere in the project ([`super::EulerZyx`]):
//! `C_body_sensor = Rz(ψ)·Ry(θ)·Rx(φ)` (PX4's `SENS_BOARD_ROT` and ArduPilot's
//! `AHRS_ORIENTATION` describe a board the same way). `0,0,90` is `-Y+X+Z` (the board's x axis
//! along body y). When every angle is a multiple of 90° the mounting is the exact alignment, so
//! `0,0,90` and `-Y+X+Z` give the same bits.
//!
//! ```
//! use attitude::rotation::mounting::{AxisAlignment, Mounting};
//! use attitude::Vec3;
//! let a = AxisAlignment::from_name("+Y-X+Z").unwrap();
//! assert_eq!(a.apply(&Vec3::new(1.0_f64, 2.0, 3.0)), Vec3::new(2.0, -1.0, 3.0));
//! assert_eq!(a.to_string(), "+Y-X+Z");
//! let m = Mounting::<f64>::parse("0,0,-90").unwrap();
//! assert_eq!(m, Mounting::Aligned(a));
//! assert!(AxisAlignment::from_name("+X+Y-Z").is_err()); // a mirror image
//! ```

use crate::{Mat3, Quat, Real, Vec3};
use core::fmt;

/// One of the 24 right-angle alignments: body component `i` is `±` sensor component `axis[i]`
/// (see the [module docs](self) for the naming).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AxisAlignment {
    /// For each body axis, the sensor axis (0 = x, 1 = y, 2 = z) it points along.
    axis: [u8; 3],
    /// For each body axis, whether it points along the negative sensor axis.
    negative: [bool; 3],
}

/// Why a mounting string or matrix is not a mounting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MountingError {
    /// Neither three signed axes (`+Y-X+Z`) nor three numbers `roll,pitch,yaw`.
    Syntax,
    /// A sensor axis named twice (e.g. `+X+X+Z`).
    RepeatedAxis,
    /// Determinant −1: a mirror image (one axis sign or one swap too many), not a rotation.
    Mirror,
    /// An angle that is not a finite number.
    NotFinite,
    /// A matrix that is not a signed permutation (entries exactly 0 and ±1, one per row and
    /// column).
    NotRightAngle,
}

impl fmt::Display for MountingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MountingError::Syntax => {
                "expected where body x, y, z point in sensor axes (e.g. +Y-X+Z) or \
                 roll,pitch,yaw in degrees (e.g. 0,0,90)"
            }
            MountingError::RepeatedAxis => "a sensor axis is named twice (each of X, Y, Z once)",
            MountingError::Mirror => {
                "these axes are a mirror image (left-handed), not a rotation: flip the sign of \
                 one axis"
            }
            MountingError::NotFinite => "roll, pitch and yaw must be finite numbers of degrees",
            MountingError::NotRightAngle => "not a right-angle alignment (a signed permutation)",
        })
    }
}

impl core::error::Error for MountingError {}

const AXES: [char; 3] = ['X', 'Y', 'Z'];

impl AxisAlignment {
    /// `+X+Y+Z`: the sensor's axes are the body's.
    pub const IDENTITY: AxisAlignment = AxisAlignment {
        axis: [0, 1, 2],
        negative: [false; 3],
    };

    /// The alignment from its parts, `None` for a repeated axis or a mirror image.
    const fn from_parts(axis: [u8; 3], negative: [bool; 3]) -> Option<Self> {
        if axis[0] > 2 || axis[1] > 2 || axis[2] > 2 {
            return None;
        }
        if axis[0] == axis[1] || axis[0] == axis[2] || axis[1] == axis[2] {
            return None;
        }
        // det = sign of the permutation · product of the signs.
        let odd_perm = (axis[0] > axis[1]) ^ (axis[0] > axis[2]) ^ (axis[1] > axis[2]);
        let odd_signs = negative[0] ^ negative[1] ^ negative[2];
        if odd_perm ^ odd_signs {
            return None;
        }
        Some(Self { axis, negative })
    }

    /// All 24, in a fixed order: the permutations of (x, y, z) in lexicographic order, each with
    /// its four sign patterns of determinant +1 (`+X+Y+Z` first).
    pub fn all() -> [AxisAlignment; 24] {
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut out = [Self::IDENTITY; 24];
        let mut n = 0;
        for axis in perms {
            for bits in 0..8u8 {
                let negative = [bits & 4 != 0, bits & 2 != 0, bits & 1 != 0];
                if let Some(a) = Self::from_parts(axis, negative) {
                    out[n] = a;
                    n += 1;
                }
            }
        }
        out
    }

    /// Parses three signed sensor axes for body x, y, z: `+Y-X+Z` (case-insensitive; `P`/`N`
    /// may stand for `+`/`-`, as in Fusion's enumerator names such as `PYNXPZ`).
    pub fn from_name(name: &str) -> Result<Self, MountingError> {
        let b = name.trim().as_bytes();
        if b.len() != 6 {
            return Err(MountingError::Syntax);
        }
        let mut axis = [0u8; 3];
        let mut negative = [false; 3];
        for i in 0..3 {
            negative[i] = match b[2 * i] {
                b'+' | b'P' | b'p' => false,
                b'-' | b'N' | b'n' => true,
                _ => return Err(MountingError::Syntax),
            };
            axis[i] = match b[2 * i + 1] {
                b'X' | b'x' => 0,
                b'Y' | b'y' => 1,
                b'Z' | b'z' => 2,
                _ => return Err(MountingError::Syntax),
            };
        }
        if axis[0] == axis[1] || axis[0] == axis[2] || axis[1] == axis[2] {
            return Err(MountingError::RepeatedAxis);
        }
        Self::from_parts(axis, negative).ok_or(MountingError::Mirror)
    }

    /// `v_body`: component `i` is `±v_sensor[axis[i]]`, exactly (a sign change, no rounding).
    #[inline]
    pub fn apply<T: Real>(&self, v_sensor: &Vec3<T>) -> Vec3<T> {
        let c = |i: usize| {
            let x = v_sensor[self.axis[i] as usize];
            if self.negative[i] {
                -x
            } else {
                x
            }
        };
        Vec3::new(c(0), c(1), c(2))
    }

    /// `C_body_sensor`: row `i` has `±1` in column `axis[i]`, zeros elsewhere.
    pub fn matrix<T: Real>(&self) -> Mat3<T> {
        let mut m = Mat3::zeros();
        for i in 0..3 {
            m[(i, self.axis[i] as usize)] = if self.negative[i] {
                -T::one()
            } else {
                T::one()
            };
        }
        m
    }

    /// The alignment whose [`matrix`](Self::matrix) is `m` (every entry exactly 0 or ±1, one
    /// non-zero per row and column, determinant +1).
    pub fn from_matrix<T: Real>(m: &Mat3<T>) -> Result<Self, MountingError> {
        let mut axis = [3u8; 3];
        let mut negative = [false; 3];
        for i in 0..3 {
            for j in 0..3 {
                let x = m[(i, j)];
                if x == T::zero() {
                    continue;
                }
                if axis[i] != 3 || (x != T::one() && x != -T::one()) {
                    return Err(MountingError::NotRightAngle);
                }
                axis[i] = j as u8;
                negative[i] = x < T::zero();
            }
        }
        if axis.contains(&3) || axis[0] == axis[1] || axis[0] == axis[2] || axis[1] == axis[2] {
            return Err(MountingError::NotRightAngle);
        }
        Self::from_parts(axis, negative).ok_or(MountingError::Mirror)
    }

    /// `self ∘ other`: first `other`, then `self` (the matrix product `self.matrix() ·
    /// other.matrix()`).
    pub fn compose(&self, other: &AxisAlignment) -> AxisAlignment {
        let mut axis = [0u8; 3];
        let mut negative = [false; 3];
        for i in 0..3 {
            let k = self.axis[i] as usize;
            axis[i] = other.axis[k];
            negative[i] = self.negative[i] ^ other.negative[k];
        }
        AxisAlignment { axis, negative }
    }

    /// The inverse alignment (`C_sensor_body`, the transpose).
    pub fn inverse(&self) -> AxisAlignment {
        let mut axis = [0u8; 3];
        let mut negative = [false; 3];
        for i in 0..3 {
            let k = self.axis[i] as usize;
            axis[k] = i as u8;
            negative[k] = self.negative[i];
        }
        AxisAlignment { axis, negative }
    }

    /// `q_body_sensor`, the quaternion of [`matrix`](Self::matrix).
    pub fn to_quat<T: Real>(&self) -> Quat<T> {
        super::quat_from_dcm(&self.matrix())
    }

    /// For body axis `i` (0 = x): the sensor axis it points along and whether negated.
    pub fn body_axis(&self, i: usize) -> (usize, bool) {
        (self.axis[i] as usize, self.negative[i])
    }

    /// The rotation about body `x` (0), `y` (1) or `z` (2) by `quarter_turns`·90°, right-handed:
    /// `Rx(90°)` is `+X-Z+Y`.
    pub fn quarter_turns(about: usize, quarter_turns: i32) -> AxisAlignment {
        // One positive quarter turn about each axis: Rx = +X-Z+Y, Ry = +Z+Y-X, Rz = -Y+X+Z.
        let one = match about {
            0 => AxisAlignment {
                axis: [0, 2, 1],
                negative: [false, true, false],
            },
            1 => AxisAlignment {
                axis: [2, 1, 0],
                negative: [false, false, true],
            },
            _ => AxisAlignment {
                axis: [1, 0, 2],
                negative: [true, false, false],
            },
        };
        let mut r = Self::IDENTITY;
        for _ in 0..quarter_turns.rem_euclid(4) {
            r = one.compose(&r);
        }
        r
    }
}

impl fmt::Display for AxisAlignment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for i in 0..3 {
            let sign = if self.negative[i] { '-' } else { '+' };
            write!(f, "{sign}{}", AXES[self.axis[i] as usize])?;
        }
        Ok(())
    }
}

/// How a sensor sits in the body: an exact right-angle [`AxisAlignment`], or any rotation given
/// by roll, pitch and yaw (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mounting<T> {
    /// A right-angle alignment (exact: each component is ± one input component).
    Aligned(AxisAlignment),
    /// Any other rotation.
    Rotated {
        /// The angles as given, degrees: roll φ, pitch θ, yaw ψ.
        roll_pitch_yaw_deg: [f64; 3],
        /// `C_body_sensor = Rz(ψ)·Ry(θ)·Rx(φ)`.
        c_body_sensor: Mat3<T>,
    },
}

impl<T: Real> Default for Mounting<T> {
    fn default() -> Self {
        Mounting::Aligned(AxisAlignment::IDENTITY)
    }
}

impl<T: Real> Mounting<T> {
    /// Parses `+Y-X+Z` ([`AxisAlignment::from_name`]) or `roll,pitch,yaw` in degrees
    /// ([`Mounting::from_roll_pitch_yaw_deg`]).
    pub fn parse(s: &str) -> Result<Self, MountingError> {
        let s = s.trim();
        if s.contains(',') {
            let mut it = s.split(',').map(|x| x.trim().parse::<f64>());
            match (it.next(), it.next(), it.next(), it.next()) {
                (Some(Ok(r)), Some(Ok(p)), Some(Ok(y)), None) => {
                    Self::from_roll_pitch_yaw_deg(r, p, y)
                }
                _ => Err(MountingError::Syntax),
            }
        } else {
            AxisAlignment::from_name(s).map(Mounting::Aligned)
        }
    }

    /// `C_body_sensor = Rz(ψ)·Ry(θ)·Rx(φ)` from degrees; the exact [`AxisAlignment`] when every
    /// angle is a multiple of 90°.
    pub fn from_roll_pitch_yaw_deg(
        roll_deg: f64,
        pitch_deg: f64,
        yaw_deg: f64,
    ) -> Result<Self, MountingError> {
        let a = [roll_deg, pitch_deg, yaw_deg];
        if !a.iter().all(|x| x.is_finite()) {
            return Err(MountingError::NotFinite);
        }
        let quarter = |x: f64| (x % 90.0 == 0.0).then(|| ((x / 90.0) % 4.0) as i32);
        if let (Some(r), Some(p), Some(y)) =
            (quarter(roll_deg), quarter(pitch_deg), quarter(yaw_deg))
        {
            let m = AxisAlignment::quarter_turns(2, y)
                .compose(&AxisAlignment::quarter_turns(1, p))
                .compose(&AxisAlignment::quarter_turns(0, r));
            return Ok(Mounting::Aligned(m));
        }
        let e = super::EulerZyx::new(
            T::lit(roll_deg.to_radians()),
            T::lit(pitch_deg.to_radians()),
            T::lit(yaw_deg.to_radians()),
        );
        Ok(Mounting::Rotated {
            roll_pitch_yaw_deg: a,
            c_body_sensor: e.to_dcm(),
        })
    }

    /// `v_body = C_body_sensor · v_sensor` (exact for an alignment).
    #[inline]
    pub fn apply(&self, v_sensor: &Vec3<T>) -> Vec3<T> {
        match self {
            Mounting::Aligned(a) => a.apply(v_sensor),
            Mounting::Rotated { c_body_sensor, .. } => c_body_sensor * v_sensor,
        }
    }

    /// `C_body_sensor`.
    pub fn matrix(&self) -> Mat3<T> {
        match self {
            Mounting::Aligned(a) => a.matrix(),
            Mounting::Rotated { c_body_sensor, .. } => *c_body_sensor,
        }
    }

    /// Whether the sensor's axes are the body's (nothing to apply).
    pub fn is_identity(&self) -> bool {
        *self == Mounting::Aligned(AxisAlignment::IDENTITY)
    }
}

impl<T: Real> fmt::Display for Mounting<T> {
    /// `+Y-X+Z`, or `roll 10°, pitch 0°, yaw 45°`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mounting::Aligned(a) => write!(f, "{a}"),
            Mounting::Rotated {
                roll_pitch_yaw_deg: [r, p, y],
                ..
            } => write!(f, "roll {r}°, pitch {p}°, yaw {y}°"),
        }
    }
}
