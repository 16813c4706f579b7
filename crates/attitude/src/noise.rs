//! Sensor noise from a static recording: the overlapping Allan deviation and the noise terms
//! read off it (feature `alloc`).
//!
//! **Allan variance** (IEEE Std 952-1997, *IEEE Standard Specification Format Guide and Test
//! Procedure for Single-Axis Interferometric Fiber Optic Gyros*, Annex C; N. El-Sheimy, H. Hou,
//! X. Niu, *Analysis and Modeling of Inertial Sensors Using Allan Variance*, IEEE Trans.
//! Instrum. Meas. 57(1), 2008, eqs. 8–13). For `n` samples `Ω_k` at the interval `τ₀`, the
//! integral `θ_k = τ₀·Σ_{i<k} (Ω_i − Ω̄)` (`θ_0 = 0`, `k = 0..=n`; the mean `Ω̄` is removed first,
//! which changes nothing below but keeps the cumulative sum small), and a cluster of `m`
//! samples, `τ = m·τ₀`:
//!
//! ```text
//! σ²(τ) = 1 / (2 τ² (n − 2m + 1)) · Σ_{k=0}^{n−2m} (θ_{k+2m} − 2 θ_{k+m} + θ_k)²
//! ```
//!
//! the *overlapping* estimator (every start `k`, not only multiples of `m`). Each `τ` costs
//! `O(n)` from the cumulative sum, and the cluster sizes lie on a logarithmic grid
//! ([`cluster_sizes`], `per_decade` sizes per decade of `m`), so the whole curve costs
//! `O(n log n)`. Several segments (the rest periods of one recording, or several recordings of
//! one sensor) are pooled: each contributes the differences that lie inside it.
//!
//! **Confidence.** The relative 1σ error of `σ(τ)` is about `1/√(2(N/m − 1))` with `N/m` the
//! number of independent clusters (El-Sheimy et al., eq. 13); over segments the
//! `(N_s/m − 1)` are summed ([`AllanPoint::rel_error`]).
//!
//! **Noise terms** ([`noise_terms`]), for the model `σ²(τ) = N²/τ + (2 ln 2/π)·B² + K²·τ/3`
//! (IEEE Std 952 Annex C, Table C.1; the terms add in variance):
//!
//! | term | where it shows | read off as |
//! |---|---|---|
//! | white noise `N` (gyro: angle random walk, rad/s/√Hz = rad/√s; accelerometer: velocity random walk, m/s²/√Hz) | slope −½ | the line of slope −½ through the points whose log-log slope is within ±0.1 of −½, at `τ = 1 s` |
//! | bias instability `B` (rad/s, m/s²) | the flat minimum | `B = σ_min / √(2 ln 2/π) = σ_min / 0.6643` |
//! | rate random walk `K` (rad/s²/√Hz = rad/s/√s, m/s³/√Hz) | slope +½ | the line of slope +½ through the points whose slope is within ±0.1 of +½, at `τ = 3 s` |
//!
//! Only points with a relative error of at most [`MAX_FIT_REL_ERROR`] are used. The lines are
//! least-squares fits of `log σ` with the slope fixed, weighted by `1/rel_error²`. When the curve
//! never rises with slope +½ (a recording too short for the random walk to dominate), `K` is the
//! tightest upper bound the curve gives, `min σ(τ)·√(3/τ)` over the points right of the
//! minimum, and says so ([`Slope::upper_bound`]); when the curve still falls at its last
//! usable point, `B` is an upper bound likewise.
//!
//! `N` is the continuous-time noise density of Kalibr's and ROS's IMU noise models: white noise
//! of density `N` sampled at `f_s` has a per-sample standard deviation `N·√f_s`.
//!
//! ```
//! use attitude::noise::{allan_deviation, cluster_sizes, noise_terms};
//! use attitude::sim::rng::SplitMix64;
//! // 200 s of white noise at 100 Hz with a density of 0.01 rad/s/√Hz.
//! let (fs, n_density) = (100.0, 0.01);
//! let mut rng = SplitMix64::new(7);
//! let x: Vec<f64> = (0..20_000).map(|_| rng.normal() * n_density * f64::sqrt(fs)).collect();
//! let curve = allan_deviation(&[&x], 1.0 / fs, &cluster_sizes(x.len(), 10));
//! let white = noise_terms(&curve).white.unwrap();
//! assert!((white.coefficient / n_density - 1.0).abs() < 0.05);
//! ```

use alloc::vec::Vec;
use nalgebra::ComplexField;

/// Points with a larger relative error (fewer than about 6.5 independent clusters) are not used
/// by [`noise_terms`].
pub const MAX_FIT_REL_ERROR: f64 = 0.3;
/// A point belongs to a slope region when its log-log slope is within this of the region's
/// slope (±½).
pub const SLOPE_TOLERANCE: f64 = 0.1;
/// `√(2 ln 2 / π)`: the Allan deviation's flat floor is this times the bias instability.
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664_282_4;

/// The nominal sample interval of a series: the median of its positive finite time steps, s
/// (`None` without one).
pub fn nominal_interval(t_s: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = t_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// The runs of a series that the Allan deviation may treat as uniformly sampled at `dt_s`:
/// index ranges `(start, end)` (end exclusive) of consecutive usable samples whose time steps
/// lie within `[0.5, 1.5]·dt_s`. A longer step (a gap), a shorter one (a repeated or jittered
/// stamp) or an unusable sample (`usable[i] == false`: a non-finite value) ends a run; runs of
/// fewer than 3 samples are dropped.
pub fn uniform_runs(t_s: &[f64], usable: &[bool], dt_s: f64) -> Vec<(usize, usize)> {
    let n = t_s.len().min(usable.len());
    let mut runs = Vec::new();
    let mut start: Option<usize> = None;
    for i in 0..=n {
        let continues = i < n
            && usable[i]
            && match start {
                Some(_) => {
                    let d = t_s[i] - t_s[i - 1];
                    d >= 0.5 * dt_s && d <= 1.5 * dt_s
                }
                None => true,
            };
        match (start, continues) {
            (None, true) => start = Some(i),
            (Some(a), false) => {
                if i - a >= 3 {
                    runs.push((a, i));
                }
                start = (i < n && usable[i]).then_some(i);
            }
            _ => {}
        }
    }
    runs
}

/// One point of an Allan-deviation curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanPoint {
    /// Cluster size `m`, samples.
    pub cluster_size: usize,
    /// Averaging time `τ = m·τ₀`, s.
    pub tau_s: f64,
    /// Allan deviation `σ(τ)`, in the unit of the samples (NaN when no segment is `2m` long).
    pub adev: f64,
    /// Independent clusters, `Σ_s N_s/m` over the segments that contribute.
    pub clusters: f64,
    /// Relative 1σ error of `adev`, `1/√(2·Σ_s (N_s/m − 1))`.
    pub rel_error: f64,
}

/// Cluster sizes `m` on a logarithmic grid: `round(10^(j/per_decade))` for `j = 0, 1, …`,
/// without repeats, up to `longest/2` (`longest` = samples of the longest segment).
pub fn cluster_sizes(longest: usize, per_decade: usize) -> Vec<usize> {
    let per_decade = per_decade.max(1) as f64;
    let mut out: Vec<usize> = Vec::new();
    let mut j = 0.0;
    loop {
        let m = ComplexField::round(ComplexField::powf(10.0_f64, j / per_decade)) as usize;
        if m > longest / 2 {
            break;
        }
        if out.last() != Some(&m) {
            out.push(m);
        }
        j += 1.0;
    }
    out
}

/// `θ_k = τ₀·Σ_{i<k} (x_i − x̄)`, `k = 0..=n` (Neumaier's compensated sum keeps it exact to
/// rounding over millions of samples).
fn integral(x: &[f64], dt_s: f64) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let mut theta = Vec::with_capacity(x.len() + 1);
    let (mut sum, mut carry) = (0.0_f64, 0.0_f64);
    theta.push(0.0);
    for &v in x {
        let d = (v - mean) * dt_s;
        let t = sum + d;
        carry += if ComplexField::abs(sum) >= ComplexField::abs(d) {
            (sum - t) + d
        } else {
            (d - t) + sum
        };
        sum = t;
        theta.push(sum + carry);
    }
    theta
}

/// The overlapping Allan deviation of the segments (each a run of samples at the interval
/// `dt_s`, without gaps) at the cluster sizes `sizes` (see the [module docs](self)). A segment
/// shorter than `2m` samples does not contribute at `m`; a point no segment reaches has NaN
/// deviation and zero clusters. The samples must be finite (split a series at its bad samples).
pub fn allan_deviation(segments: &[&[f64]], dt_s: f64, sizes: &[usize]) -> Vec<AllanPoint> {
    let thetas: Vec<Vec<f64>> = segments.iter().map(|s| integral(s, dt_s)).collect();
    sizes
        .iter()
        .map(|&m| {
            let tau = m as f64 * dt_s;
            let (mut sum, mut terms, mut clusters, mut dof) = (0.0, 0usize, 0.0, 0.0);
            for th in &thetas {
                let n = th.len() - 1;
                if m == 0 || n < 2 * m {
                    continue;
                }
                for k in 0..=n - 2 * m {
                    let d = th[k + 2 * m] - 2.0 * th[k + m] + th[k];
                    sum += d * d;
                }
                terms += n - 2 * m + 1;
                clusters += n as f64 / m as f64;
                dof += n as f64 / m as f64 - 1.0;
            }
            let adev = if terms > 0 {
                ComplexField::sqrt(sum / (2.0 * tau * tau * terms as f64))
            } else {
                f64::NAN
            };
            AllanPoint {
                cluster_size: m,
                tau_s: tau,
                adev,
                clusters,
                rel_error: if dof > 0.0 {
                    1.0 / ComplexField::sqrt(2.0 * dof)
                } else {
                    f64::INFINITY
                },
            }
        })
        .collect()
}

/// A noise term read off a slope region of the curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slope {
    /// The coefficient: `N` (slope −½, the line at `τ = 1 s`) or `K` (slope +½, `√3` times the
    /// line at `τ = 1 s`, i.e. the line at `τ = 3 s`).
    pub coefficient: f64,
    /// Its relative 1σ error: the weighted mean of the used points' errors (they are strongly
    /// correlated, so this is not reduced by their number).
    pub rel_error: f64,
    /// The averaging times of the points used, s (first, last).
    pub tau_range_s: (f64, f64),
    /// `true`: the curve never reaches the slope; `coefficient` is the tightest upper bound
    /// the curve gives.
    pub upper_bound: bool,
}

/// The bias instability from the curve's flat minimum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Minimum {
    /// `B = σ_min / 0.6643`.
    pub bias_instability: f64,
    /// Where the minimum is, s.
    pub tau_s: f64,
    /// The relative 1σ error of `σ_min`.
    pub rel_error: f64,
    /// `true`: the curve still falls at its last usable point; `B` is an upper bound.
    pub upper_bound: bool,
}

/// The three noise terms of a curve; `None` where the curve has no usable point for them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseTerms {
    /// White noise density `N` (angle / velocity random walk).
    pub white: Option<Slope>,
    /// Bias instability `B`.
    pub bias_instability: Option<Minimum>,
    /// Rate random walk `K`.
    pub random_walk: Option<Slope>,
}

/// Log-log slopes of the usable points (central differences, one-sided at the ends).
fn slopes(p: &[AllanPoint]) -> Vec<f64> {
    let l = |i: usize| (ComplexField::ln(p[i].tau_s), ComplexField::ln(p[i].adev));
    (0..p.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(p.len() - 1));
            if a == b {
                return f64::NAN;
            }
            let ((ta, sa), (tb, sb)) = (l(a), l(b));
            (sb - sa) / (tb - ta)
        })
        .collect()
}

/// The fixed-slope weighted fit over `points` (see the module docs): the line's value at 1 s.
fn fit_line(points: &[&AllanPoint], slope: f64) -> Slope {
    let (mut sw, mut swy, mut swe) = (0.0, 0.0, 0.0);
    for p in points {
        let w = 1.0 / (p.rel_error * p.rel_error);
        sw += w;
        swy += w * (ComplexField::ln(p.adev) - slope * ComplexField::ln(p.tau_s));
        swe += w * p.rel_error;
    }
    Slope {
        coefficient: ComplexField::exp(swy / sw),
        rel_error: swe / sw,
        tau_range_s: (points[0].tau_s, points[points.len() - 1].tau_s),
        upper_bound: false,
    }
}

/// Reads the white noise, bias instability and rate random walk off an Allan-deviation curve
/// (see the [module docs](self) for the rules).
pub fn noise_terms(curve: &[AllanPoint]) -> NoiseTerms {
    let p: Vec<AllanPoint> = curve
        .iter()
        .filter(|p| p.adev.is_finite() && p.adev > 0.0 && p.rel_error <= MAX_FIT_REL_ERROR)
        .copied()
        .collect();
    if p.is_empty() {
        return NoiseTerms {
            white: None,
            bias_instability: None,
            random_walk: None,
        };
    }
    let s = slopes(&p);
    let i_min = (0..p.len())
        .min_by(|&a, &b| p[a].adev.total_cmp(&p[b].adev))
        .unwrap_or(0);
    let near = |i: usize, target: f64| ComplexField::abs(s[i] - target) <= SLOPE_TOLERANCE;

    let white_pts: Vec<&AllanPoint> = (0..=i_min)
        .filter(|&i| near(i, -0.5))
        .map(|i| &p[i])
        .collect();
    let white = (!white_pts.is_empty()).then(|| fit_line(&white_pts, -0.5));

    let last = p.len() - 1;
    let bias_instability = Some(Minimum {
        bias_instability: p[i_min].adev / BIAS_INSTABILITY_FACTOR,
        tau_s: p[i_min].tau_s,
        rel_error: p[i_min].rel_error,
        upper_bound: i_min == last && p.len() > 1,
    });

    let rw_pts: Vec<&AllanPoint> = (i_min..p.len())
        .filter(|&i| near(i, 0.5))
        .map(|i| &p[i])
        .collect();
    let sqrt3 = ComplexField::sqrt(3.0_f64);
    let random_walk = if !rw_pts.is_empty() {
        let mut f = fit_line(&rw_pts, 0.5);
        f.coefficient *= sqrt3;
        Some(f)
    } else {
        // σ(τ) ≥ K·√(τ/3) at every τ: the smallest σ(τ)·√(3/τ) right of the minimum bounds K.
        (i_min..p.len())
            .map(|i| (p[i].adev * ComplexField::sqrt(3.0 / p[i].tau_s), &p[i]))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(k, q)| Slope {
                coefficient: k,
                rel_error: q.rel_error,
                tau_range_s: (q.tau_s, q.tau_s),
                upper_bound: true,
            })
    };
    NoiseTerms {
        white,
        bias_instability,
        random_walk,
    }
}
