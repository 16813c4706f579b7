//! Sensor calibration from a log, and the calibration file (`attitude calibrate`, TOML).
//!
//! The model, applied to body-frame samples in SI units (after a log reader's frame and unit
//! conversion; for a CSV, in the file's axes):
//!
//! ```text
//! gyr_cal = gyr_raw − b_g                  [gyr] bias, rad/s
//! mag_cal = S·(mag_raw − o)                [mag] offset, µT; soft_iron S, 3×3 row-major
//! acc_cal = A·(acc_raw − b_a)              [acc] bias, m/s²; matrix A, 3×3 row-major
//! ```
//!
//! - **Rest segments** ([`rest_segments`]): blocks of [`REST_BLOCK_S`] whose gyro and
//!   accelerometer standard deviations are below [`REST_GYR_STD_RAD_S`] and
//!   [`REST_ACC_STD_M_S2`], merged when adjacent, kept when at least [`REST_MIN_S`] long.
//! - **Gyro bias**: the mean rate over all rest samples (the rate of a resting body is the
//!   Earth's rotation, ≤ 7.3·10⁻⁵ rad/s, below any MEMS gyro's bias stability).
//! - **Magnetometer hard and soft iron** ([`fit_ellipsoid`]): the raw field of a rotating body
//!   lies on the ellipsoid `(m − o)ᵀ M (m − o) = 1`. Its algebraic least-squares fit, the
//!   quadric `mᵀ Q m + 2 pᵀ m = 1` linear in the 9 unknowns of the symmetric `Q` and `p`
//!   (the general-quadric fit of Li & Griffiths, *Least squares ellipsoid specific fitting*,
//!   GMAP 2004, without their ellipsoid constraint: a result that is not an ellipsoid is
//!   refused instead), gives `o = −Q⁻¹p`, `M = Q / (1 + oᵀ Q o)`; then `S = r·M^{1/2}`
//!   (symmetric square root; the rotation part of the soft iron is unobservable from the
//!   magnitude alone, Vasconcelos et al., *Geometric approach to strapdown magnetometer
//!   calibration in sensor frame*, IEEE TAES 47(2), 2011) with `r = det(M)^{−1/6}`, the radius
//!   of the sphere of the same volume, so the calibrated field keeps the raw field's size.
//! - **Accelerometer** bias, scale and misalignment: the mean specific force of each rest
//!   segment has magnitude g, so the same ellipsoid fit over the rest means at different
//!   orientations gives `b_a` and `A` (scaled so that ‖A(a − b_a)‖ = g): the full symmetric
//!   model from 9 orientations on, a diagonal (bias + scale) model from 6 (the six-position
//!   method: each axis up and down).
//!
//! **Quality**: the relative RMS spread of ‖S(m − o)‖ about `r`, and the orientation coverage
//! `3·λ_min(Cov(u))` of the calibrated directions `u` (1 for directions spread uniformly over
//! the sphere, 0 for rotations about one axis only). A fit is refused, with the reason, when
//! the coverage is below [`MIN_COVERAGE`], the quadric is not an ellipsoid, or its axes differ
//! by more than [`MAX_AXIS_RATIO`] (no real soft iron distorts that much: such a fit follows
//! noise along a direction the data do not constrain).

use anyhow::{anyhow, bail, Context, Result};
use attitude::Vec3;
use nalgebra::{Matrix3, SMatrix, SVector};
use std::path::Path;

/// Length of a rest-detection block, s.
pub const REST_BLOCK_S: f64 = 0.5;
/// Largest gyro standard deviation (norm of the three axes) of a resting block, rad/s.
pub const REST_GYR_STD_RAD_S: f64 = 0.02;
/// Largest accelerometer standard deviation (norm) of a resting block, m/s².
pub const REST_ACC_STD_M_S2: f64 = 0.2;
/// Shortest rest segment used, s.
pub const REST_MIN_S: f64 = 1.0;
/// Smallest orientation coverage a fit accepts.
pub const MIN_COVERAGE: f64 = 0.15;
/// Largest relative RMS residual a fit accepts (a calibrated Earth field is constant to ~1–3 %
/// in practice; a larger spread means the points are not on one ellipsoid: noise around a
/// resting sensor, or a field that changed during the log).
pub const MAX_RESIDUAL_REL: f64 = 0.05;
/// Largest ratio of the fitted ellipsoid's longest to shortest axis.
pub const MAX_AXIS_RATIO: f64 = 2.0;
/// Rest orientations closer than this are one orientation (accelerometer fit), rad (20°).
pub const MIN_ORIENTATION_SEPARATION_RAD: f64 = 0.35;
/// Standard gravity, m/s².
pub const G_M_S2: f64 = 9.80665;

/// Gyro calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GyrCal {
    /// Bias, rad/s (subtracted).
    pub bias: [f64; 3],
}

/// Magnetometer calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MagCal {
    /// Hard-iron offset, µT (subtracted).
    pub offset: [f64; 3],
    /// Soft-iron matrix `S`, row-major (dimensionless).
    pub soft_iron: [[f64; 3]; 3],
}

/// Accelerometer calibration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AccCal {
    /// Bias, m/s² (subtracted).
    pub bias: [f64; 3],
    /// Scale and misalignment matrix `A`, row-major (dimensionless).
    pub matrix: [[f64; 3]; 3],
}

/// A calibration file: each section optional.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// `[gyr]`.
    pub gyr: Option<GyrCal>,
    /// `[mag]`.
    pub mag: Option<MagCal>,
    /// `[acc]`.
    pub acc: Option<AccCal>,
}

fn m3(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]))
}

fn finite_matrix(m: &[[f64; 3]; 3]) -> bool {
    m.iter().flatten().all(|v| v.is_finite())
}

impl Calibration {
    /// Reads and checks a calibration file ([`Self::from_toml`], the error naming the file).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Self::from_toml(&text).map_err(|e| anyhow!("{}: {e}", path.display()))
    }

    /// Parses and checks the text of a calibration file: TOML with at least one of the
    /// sections `[gyr]`, `[mag]`, `[acc]`, every value finite.
    pub fn from_toml(text: &str) -> Result<Self> {
        let c: Calibration =
            toml::from_str(text).map_err(|e| anyhow!("not a calibration file: {e}"))?;
        let ok = c
            .gyr
            .as_ref()
            .map_or(true, |g| g.bias.iter().all(|v| v.is_finite()))
            && c.mag.as_ref().map_or(true, |m| {
                m.offset.iter().all(|v| v.is_finite()) && finite_matrix(&m.soft_iron)
            })
            && c.acc.as_ref().map_or(true, |a| {
                a.bias.iter().all(|v| v.is_finite()) && finite_matrix(&a.matrix)
            });
        if !ok {
            bail!("a calibration value is not finite");
        }
        if c.gyr.is_none() && c.mag.is_none() && c.acc.is_none() {
            bail!("no [gyr], [mag] or [acc] section");
        }
        Ok(c)
    }

    /// The calibrated rate, rad/s.
    pub fn gyr(&self, g: &Vec3<f64>) -> Vec3<f64> {
        match &self.gyr {
            Some(c) => g - Vec3::from(c.bias),
            None => *g,
        }
    }
    /// The calibrated field, µT.
    pub fn mag(&self, m: &Vec3<f64>) -> Vec3<f64> {
        match &self.mag {
            Some(c) => m3(&c.soft_iron) * (m - Vec3::from(c.offset)),
            None => *m,
        }
    }
    /// The calibrated specific force, m/s².
    pub fn acc(&self, a: &Vec3<f64>) -> Vec3<f64> {
        match &self.acc {
            Some(c) => m3(&c.matrix) * (a - Vec3::from(c.bias)),
            None => *a,
        }
    }

    /// The file's text: TOML with the units and the model in comments, and `extra` (quality
    /// figures, as comment lines) after each section's header.
    pub fn to_toml(&self, extra: &CalibReport) -> String {
        let v = |a: &[f64; 3]| format!("[{:e}, {:e}, {:e}]", a[0], a[1], a[2]);
        let m =
            |r: &[[f64; 3]; 3]| format!("[\n  {},\n  {},\n  {},\n]", v(&r[0]), v(&r[1]), v(&r[2]));
        let mut s = String::from(
            "# Sensor calibration written by `attitude calibrate`; applied by `attitude run \
             --calibration`.\n# Body frame of the log after conversion (FLU), SI units:\n\
             #   gyr_cal = gyr_raw - bias\n#   mag_cal = soft_iron * (mag_raw - offset)\n\
             #   acc_cal = matrix * (acc_raw - bias)\n# Matrices are 3x3, row-major.\n",
        );
        for (sec, lines) in [
            ("gyr", &extra.gyr),
            ("mag", &extra.mag),
            ("acc", &extra.acc),
        ] {
            let body = match sec {
                "gyr" => self
                    .gyr
                    .as_ref()
                    .map(|g| format!("bias = {}  # rad/s\n", v(&g.bias))),
                "mag" => self.mag.as_ref().map(|c| {
                    format!(
                        "offset = {}  # µT\nsoft_iron = {}  # dimensionless\n",
                        v(&c.offset),
                        m(&c.soft_iron)
                    )
                }),
                _ => self.acc.as_ref().map(|c| {
                    format!(
                        "bias = {}  # m/s²\nmatrix = {}  # dimensionless\n",
                        v(&c.bias),
                        m(&c.matrix)
                    )
                }),
            };
            s += "\n";
            match body {
                Some(b) => {
                    s += &format!("[{sec}]\n");
                    for l in lines {
                        s += &format!("# {l}\n");
                    }
                    s += &b;
                }
                None => {
                    s += &format!("# [{sec}] not written:\n");
                    for l in lines {
                        s += &format!("#   {l}\n");
                    }
                }
            }
        }
        s
    }
}

/// What the fits found, line by line per section (for the file's comments and the terminal).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CalibReport {
    /// Gyro lines.
    pub gyr: Vec<String>,
    /// Magnetometer lines.
    pub mag: Vec<String>,
    /// Accelerometer lines.
    pub acc: Vec<String>,
}

/// A rest segment: sample index range and its mean rate and specific force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestSegment {
    /// First and one-past-last sample index.
    pub range: (usize, usize),
    /// Duration, s.
    pub duration_s: f64,
    /// Mean rate, rad/s.
    pub gyr_mean_rad_s: Vec3<f64>,
    /// Mean specific force, m/s².
    pub acc_mean_m_s2: Vec3<f64>,
}

fn mean_std(v: &[Vec3<f64>]) -> (Vec3<f64>, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().fold(Vec3::zeros(), |a, b| a + b) / n;
    let var = v.iter().map(|x| (x - mean).norm_squared()).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Rest segments of an IMU series (see the module docs). `t_s` increasing.
pub fn rest_segments(t_s: &[f64], gyr: &[Vec3<f64>], acc: &[Vec3<f64>]) -> Vec<RestSegment> {
    let n = t_s.len().min(gyr.len()).min(acc.len());
    let mut blocks: Vec<(usize, usize)> = vec![];
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        while end < n && t_s[end] - t_s[start] < REST_BLOCK_S {
            end += 1;
        }
        let ok = end - start >= 3
            && gyr[start..end]
                .iter()
                .chain(&acc[start..end])
                .all(|v| v.iter().all(|x| x.is_finite()))
            && mean_std(&gyr[start..end]).1 < REST_GYR_STD_RAD_S
            && mean_std(&acc[start..end]).1 < REST_ACC_STD_M_S2;
        if ok {
            match blocks.last_mut() {
                Some(b) if b.1 == start => b.1 = end,
                _ => blocks.push((start, end)),
            }
        }
        start = end;
    }
    blocks
        .into_iter()
        .filter_map(|(a, b)| {
            let d = t_s[b - 1] - t_s[a];
            (d >= REST_MIN_S).then(|| RestSegment {
                range: (a, b),
                duration_s: d,
                gyr_mean_rad_s: mean_std(&gyr[a..b]).0,
                acc_mean_m_s2: mean_std(&acc[a..b]).0,
            })
        })
        .collect()
}

/// The ellipsoid model of [`fit_ellipsoid`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EllipsoidModel {
    /// Symmetric `M` (6 + 3 unknowns, needs ≥ 9 well-spread points).
    Full,
    /// Axis-aligned `M` (3 + 3 unknowns, ≥ 6 points: the six-position method).
    AxisAligned,
}

/// A fitted ellipsoid: `‖S(m − offset)‖ = radius` for points on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipsoidFit {
    /// Centre.
    pub offset: Vec3<f64>,
    /// Symmetric matrix `S` (`det S = 1`·scale so that the radius is the equal-volume radius).
    pub matrix: Matrix3<f64>,
    /// Radius of the calibrated sphere (same unit as the points).
    pub radius: f64,
    /// Relative RMS of `‖S(m − o)‖/radius − 1` over the points.
    pub residual_rel: f64,
    /// Orientation coverage `3·λ_min(Cov(u))`, `u` the calibrated unit directions.
    pub coverage: f64,
    /// Longest over shortest axis of the ellipsoid.
    pub axis_ratio: f64,
    /// Points used.
    pub n: usize,
}

/// Fits an ellipsoid to `points` (see the module docs); errors, with the reason, when the fit
/// is refused.
pub fn fit_ellipsoid(points: &[Vec3<f64>], model: EllipsoidModel) -> Result<EllipsoidFit> {
    let pts: Vec<Vec3<f64>> = points
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .copied()
        .collect();
    let need = match model {
        EllipsoidModel::Full => 9,
        EllipsoidModel::AxisAligned => 6,
    };
    if pts.len() < need {
        bail!("{} points, the fit needs at least {need}", pts.len());
    }
    // Centre and scale the points first (conditioning); undone below.
    let c0 = pts.iter().fold(Vec3::zeros(), |a, b| a + b) / pts.len() as f64;
    let s0 = (pts.iter().map(|p| (p - c0).norm_squared()).sum::<f64>() / pts.len() as f64).sqrt();
    if s0.is_nan() || s0 <= 0.0 {
        bail!("all points are equal");
    }
    let mut ata = SMatrix::<f64, 9, 9>::zeros();
    let mut atb = SVector::<f64, 9>::zeros();
    for p in &pts {
        let q = (p - c0) / s0;
        let (x, y, z) = (q.x, q.y, q.z);
        let row = SVector::<f64, 9>::from([
            x * x,
            y * y,
            z * z,
            2.0 * y * z,
            2.0 * x * z,
            2.0 * x * y,
            2.0 * x,
            2.0 * y,
            2.0 * z,
        ]);
        ata += row * row.transpose();
        atb += row;
    }
    if model == EllipsoidModel::AxisAligned {
        for k in 3..6 {
            for j in 0..9 {
                ata[(k, j)] = 0.0;
                ata[(j, k)] = 0.0;
            }
            ata[(k, k)] = 1.0;
            atb[k] = 0.0;
        }
    }
    let sol = ata
        .cholesky()
        .map(|c| c.solve(&atb))
        .ok_or_else(|| anyhow!("the points do not determine an ellipsoid (degenerate)"))?;
    let q = Matrix3::new(
        sol[0], sol[5], sol[4], //
        sol[5], sol[1], sol[3], //
        sol[4], sol[3], sol[2],
    );
    let p = Vec3::new(sol[6], sol[7], sol[8]);
    let qi = q
        .try_inverse()
        .ok_or_else(|| anyhow!("the fitted quadric is degenerate"))?;
    let o = -(qi * p);
    let k = 1.0 + o.dot(&(q * o));
    let m = q / k;
    let eig = m.symmetric_eigen();
    if !eig.eigenvalues.iter().all(|l| *l > 0.0) {
        bail!("the fitted quadric is not an ellipsoid (the points do not surround a centre)");
    }
    let lmin = eig.eigenvalues.min();
    let lmax = eig.eigenvalues.max();
    let axis_ratio = (lmax / lmin).sqrt();
    let sqrt_m = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
        * eig.eigenvectors.transpose();
    let r = m.determinant().powf(-1.0 / 6.0);
    // Back to the raw units: m_raw = c0 + s0·q, so S(m_raw − o_raw) = s0·S_n(q − o).
    let offset = c0 + o * s0;
    let matrix = sqrt_m * r;
    let radius = r * s0;
    let cal: Vec<Vec3<f64>> = pts.iter().map(|p| matrix * (p - offset)).collect();
    let residual_rel = (cal
        .iter()
        .map(|c| (c.norm() / radius - 1.0).powi(2))
        .sum::<f64>()
        / cal.len() as f64)
        .sqrt();
    let dirs: Vec<Vec3<f64>> = cal.iter().map(|c| c / c.norm()).collect();
    let mu = dirs.iter().fold(Vec3::zeros(), |a, b| a + b) / dirs.len() as f64;
    let cov = dirs
        .iter()
        .fold(Matrix3::zeros(), |a, d| a + (d - mu) * (d - mu).transpose())
        / dirs.len() as f64;
    let coverage = 3.0 * cov.symmetric_eigen().eigenvalues.min().max(0.0);
    let fit = EllipsoidFit {
        offset,
        matrix,
        radius,
        residual_rel,
        coverage,
        axis_ratio,
        n: pts.len(),
    };
    if coverage < MIN_COVERAGE {
        bail!(
            "orientation coverage {coverage:.3} < {MIN_COVERAGE} (the log rotates about too few \
             axes; rotate the sensor through all orientations); residual {:.2} %",
            residual_rel * 100.0
        );
    }
    if residual_rel > MAX_RESIDUAL_REL {
        bail!(
            "residual {:.2} % RMS > {} % (the points are not on one ellipsoid: too little \
             rotation for the noise, or a field that changed); coverage {coverage:.3}",
            residual_rel * 100.0,
            MAX_RESIDUAL_REL * 100.0
        );
    }
    if axis_ratio > MAX_AXIS_RATIO {
        bail!(
            "ellipsoid axes differ by ×{axis_ratio:.2} > ×{MAX_AXIS_RATIO} (implausible: the data \
             do not constrain one direction); coverage {coverage:.3}"
        );
    }
    Ok(fit)
}

/// The inputs of [`calibrate`]: an IMU series and a magnetometer series (own times).
pub struct CalibInput<'a> {
    /// IMU times, s.
    pub t_s: &'a [f64],
    /// Rates, rad/s.
    pub gyr_rad_s: &'a [Vec3<f64>],
    /// Specific force, m/s².
    pub acc_m_s2: &'a [Vec3<f64>],
    /// Magnetic field samples, µT.
    pub mag_ut: &'a [Vec3<f64>],
}

/// Estimates every calibration the data allow (see the module docs); sections whose data are
/// missing or insufficient are left out with the reason in the report.
pub fn calibrate(input: &CalibInput) -> (Calibration, CalibReport) {
    let mut cal = Calibration::default();
    let mut rep = CalibReport::default();
    let rest = rest_segments(input.t_s, input.gyr_rad_s, input.acc_m_s2);
    let rest_s: f64 = rest.iter().map(|r| r.duration_s).sum();
    if rest.is_empty() {
        rep.gyr.push(format!(
            "no rest segment (≥ {REST_MIN_S} s with gyro std < {REST_GYR_STD_RAD_S} rad/s and \
             accelerometer std < {REST_ACC_STD_M_S2} m/s²)"
        ));
    } else {
        let n: usize = rest.iter().map(|r| r.range.1 - r.range.0).sum();
        let sum = rest.iter().fold(Vec3::zeros(), |a, r| {
            a + input.gyr_rad_s[r.range.0..r.range.1]
                .iter()
                .fold(Vec3::zeros(), |b, g| b + g)
        });
        let bias = sum / n as f64;
        let var = rest
            .iter()
            .flat_map(|r| &input.gyr_rad_s[r.range.0..r.range.1])
            .map(|g| (g - bias).norm_squared())
            .sum::<f64>()
            / n as f64;
        rep.gyr.push(format!(
            "rest: {} segments, {rest_s:.2} s, {n} samples; |bias| {:.5} rad/s ({:.3} °/s), \
             noise {:.5} rad/s per sample",
            rest.len(),
            bias.norm(),
            bias.norm().to_degrees(),
            (var / 3.0).sqrt()
        ));
        cal.gyr = Some(GyrCal { bias: bias.into() });
    }
    if input.mag_ut.is_empty() {
        rep.mag.push("the log has no magnetometer".into());
    } else {
        let norms: Vec<f64> = input
            .mag_ut
            .iter()
            .map(|m| m.norm())
            .filter(|n| n.is_finite())
            .collect();
        let mean = norms.iter().sum::<f64>() / norms.len().max(1) as f64;
        let sd = (norms.iter().map(|n| (n - mean).powi(2)).sum::<f64>()
            / norms.len().max(1) as f64)
            .sqrt();
        rep.mag.push(format!(
            "before calibration: |m| = {mean:.3} µT mean, {:.2} % relative spread (RMS)",
            100.0 * sd / mean
        ));
        match fit_ellipsoid(input.mag_ut, EllipsoidModel::Full) {
            Ok(f) => {
                rep.mag.push(fit_line(&f, "µT"));
                cal.mag = Some(MagCal {
                    offset: f.offset.into(),
                    soft_iron: rows(&f.matrix),
                });
            }
            Err(e) => rep.mag.push(format!("fit refused: {e}")),
        }
    }
    // Distinct rest orientations.
    let mut orient: Vec<Vec3<f64>> = vec![];
    for r in &rest {
        let a = r.acc_mean_m_s2;
        if orient
            .iter()
            .all(|o| o.angle(&a) > MIN_ORIENTATION_SEPARATION_RAD)
        {
            orient.push(a);
        }
    }
    let model = if orient.len() >= 9 {
        Some(EllipsoidModel::Full)
    } else if orient.len() >= 6 {
        Some(EllipsoidModel::AxisAligned)
    } else {
        None
    };
    match model {
        None => rep.acc.push(format!(
            "{} distinct rest orientations (≥ 6 needed: each axis up and down)",
            orient.len()
        )),
        Some(m) => match fit_ellipsoid(&orient, m) {
            Ok(f) => {
                let a = f.matrix * (G_M_S2 / f.radius);
                rep.acc.push(format!(
                    "{} rest orientations, {:?} model; {}",
                    orient.len(),
                    m,
                    fit_line(&f, "m/s²")
                ));
                cal.acc = Some(AccCal {
                    bias: f.offset.into(),
                    matrix: rows(&a),
                });
            }
            Err(e) => rep.acc.push(format!("fit refused: {e}")),
        },
    }
    (cal, rep)
}

fn fit_line(f: &EllipsoidFit, unit: &str) -> String {
    format!(
        "{} samples; radius {:.3} {unit}; residual {:.3} % RMS; coverage {:.3} (1 = all \
         orientations); axis ratio {:.3}",
        f.n,
        f.radius,
        f.residual_rel * 100.0,
        f.coverage,
        f.axis_ratio
    )
}

impl Calibration {
    /// Calibrates a filter sample in place (missing sensors stay missing).
    pub fn apply(&self, s: &mut attitude::filter::ImuSample<f64>) {
        s.gyr_rad_s = self.gyr(&s.gyr_rad_s);
        s.acc_m_s2 = s.acc_m_s2.map(|a| self.acc(&a));
        s.mag = s.mag.map(|m| self.mag(&m));
    }
}
