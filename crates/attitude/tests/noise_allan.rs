//! The Allan deviation and its noise terms (`attitude::noise`) against simulated sensors of known
//! white-noise density and random-walk strength.

use attitude::noise::{
    allan_deviation, cluster_sizes, noise_terms, nominal_interval, uniform_runs, AllanPoint,
    BIAS_INSTABILITY_FACTOR,
};
use attitude::sim::rng::SplitMix64;

/// `n` samples at `fs` of white noise of density `white` (per-sample σ = `white·√fs`) plus a
/// random walk of strength `rw` (its variance grows by `rw²·dt` per sample) and an offset.
fn sensor(seed: u64, n: usize, fs: f64, white: f64, rw: f64, offset: f64) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed);
    let dt = 1.0 / fs;
    let mut b = offset;
    (0..n)
        .map(|_| {
            let x = b + white * fs.sqrt() * rng.normal();
            b += rw * dt.sqrt() * rng.normal();
            x
        })
        .collect()
}

fn curve(x: &[f64], fs: f64) -> Vec<AllanPoint> {
    allan_deviation(&[x], 1.0 / fs, &cluster_sizes(x.len(), 10))
}

/// White noise of density N and a rate random walk K (crossing at τ = √3·N/K = 3 s), 1.2·10⁶
/// samples at 100 Hz (3.3 h): the slope fits give N and K within 10 % for each of four seeds,
/// and their stated 1σ errors are below 10 % too. The offset (a gyro bias) changes nothing.
#[test]
fn white_noise_and_random_walk_within_ten_percent() {
    let (fs, n, white) = (100.0, 1_200_000, 0.003);
    let rw = 3f64.sqrt() * white / 3.0;
    for seed in 1..=4 {
        let x = sensor(seed, n, fs, white, rw, 0.02);
        let t = noise_terms(&curve(&x, fs));
        let w = t.white.expect("a slope −½ region");
        let k = t.random_walk.expect("a slope +½ region");
        assert!(!k.upper_bound, "seed {seed}: {k:?}");
        let (ew, ek) = (w.coefficient / white - 1.0, k.coefficient / rw - 1.0);
        assert!(
            ew.abs() < 0.1 && ek.abs() < 0.1,
            "seed {seed}: N {ew:+.3}, K {ek:+.3}"
        );
        assert!(w.rel_error < 0.1 && k.rel_error < 0.1, "{w:?} {k:?}");
        // The flat minimum of this model is at τc = √3·N/K, σ_min² = 2N²/τc: the bias
        // instability is that floor / 0.664.
        let tau_c = 3f64.sqrt() * white / rw;
        let floor = (2.0 * white * white / tau_c).sqrt();
        let b = t.bias_instability.unwrap();
        assert!(
            !b.upper_bound
                && (b.bias_instability * BIAS_INSTABILITY_FACTOR / floor - 1.0).abs() < 0.1
        );
        assert!(b.tau_s > tau_c / 2.0 && b.tau_s < 2.0 * tau_c, "{b:?}");
        eprintln!(
            "seed {seed}: N {:+.2} %, K {:+.2} %",
            100.0 * ew,
            100.0 * ek
        );
    }
}

/// White noise alone: every point of the curve lies within 3 of its stated σ of the closed form
/// `N/√τ`; the random walk is then only an upper bound (the curve never rises), and it bounds
/// from above a walk too small to see; a constant offset leaves the curve unchanged (to rounding).
#[test]
fn white_noise_follows_the_closed_form() {
    let (fs, white) = (200.0, 0.01);
    let x = sensor(11, 400_000, fs, white, 0.0, 0.0);
    let c = curve(&x, fs);
    assert!(c.len() > 40);
    for p in &c {
        let truth = white / p.tau_s.sqrt();
        if p.rel_error.is_finite() {
            let dev = (p.adev / truth - 1.0).abs();
            assert!(dev < 3.0 * p.rel_error + 1e-3, "{p:?}: {dev}");
        }
    }
    let t = noise_terms(&c);
    let k = t.random_walk.unwrap();
    assert!(k.upper_bound && k.coefficient > 0.0);
    let shifted: Vec<f64> = x.iter().map(|v| v + 0.5).collect();
    for (a, b) in c.iter().zip(&curve(&shifted, fs)) {
        assert!((a.adev / b.adev - 1.0).abs() < 1e-9, "{a:?} {b:?}");
    }
}

/// Pooled segments: a series cut into three segments gives the white noise of the whole (each
/// segment contributes its own differences), a point no segment reaches is NaN with no
/// clusters, and the clusters and the error follow `1/√(2·Σ(N_s/m − 1))`.
#[test]
fn segments_pool_and_confidence_counts_clusters() {
    let fs = 100.0;
    let x = sensor(5, 300_000, fs, 0.002, 0.0, 0.0);
    let parts: Vec<&[f64]> = x.chunks(100_000).collect();
    let sizes = [1, 10, 100, 1000, 50_000, 60_000];
    let whole = allan_deviation(&[&x], 0.01, &sizes);
    let split = allan_deviation(&parts, 0.01, &sizes);
    for (a, b) in whole.iter().zip(&split).take(4) {
        assert!(
            (a.adev / b.adev - 1.0).abs() < 3.0 * b.rel_error,
            "{a:?} {b:?}"
        );
        let dof: f64 = parts
            .iter()
            .map(|p| p.len() as f64 / b.cluster_size as f64 - 1.0)
            .sum();
        assert!((b.rel_error - 1.0 / (2.0 * dof).sqrt()).abs() < 1e-15);
        assert!((b.clusters - 300_000.0 / b.cluster_size as f64).abs() < 1e-9);
    }
    // m = 60 000 needs 120 000 samples in one segment: only the whole series has them.
    assert!(whole[5].adev.is_finite() && split[5].adev.is_nan() && split[5].clusters == 0.0);
    assert!(split[4].adev.is_finite());
}

/// Degenerate inputs give no terms and no panic: no samples, one sample, a constant.
#[test]
fn degenerate_inputs() {
    let empty: [&[f64]; 0] = [];
    assert!(allan_deviation(&empty, 0.01, &[1, 2])
        .iter()
        .all(|p| p.adev.is_nan()));
    assert!(cluster_sizes(1, 10).is_empty());
    let t = noise_terms(&allan_deviation(&[&[1.0]], 0.01, &[1]));
    assert!(t.white.is_none() && t.bias_instability.is_none() && t.random_walk.is_none());
    let flat = vec![3.0; 1000];
    let t = noise_terms(&curve(&flat, 100.0));
    assert!(t.white.is_none() && t.random_walk.is_none());
    assert_eq!(cluster_sizes(100, 10)[..5], [1, 2, 3, 4, 5]);
    assert_eq!(*cluster_sizes(100, 10).last().unwrap(), 50);
}

/// The nominal interval is the median step; the uniform runs end at gaps, at steps far below the
/// interval and at unusable samples, and drop runs shorter than 3.
#[test]
fn uniform_runs_split_at_gaps_and_bad_samples() {
    let mut t: Vec<f64> = (0..20).map(|k| k as f64 * 0.01).collect();
    for x in &mut t[10..] {
        *x += 0.05; // a 50 ms gap after sample 9
    }
    t[15] = t[14] + 0.001; // a repeated-looking stamp
    let mut ok = vec![true; 20];
    ok[3] = false;
    assert!((nominal_interval(&t).unwrap() - 0.01).abs() < 1e-12);
    // Runs: before the bad sample 3, up to the gap, up to the short step, after the long one.
    assert_eq!(
        uniform_runs(&t, &ok, 0.01),
        vec![(0, 3), (4, 10), (10, 15), (16, 20)]
    );
    ok[1] = false;
    assert_eq!(uniform_runs(&t, &ok, 0.01)[0], (4, 10));
    assert_eq!(nominal_interval(&[1.0]), None);
    assert_eq!(nominal_interval(&[1.0, 1.0, f64::NAN]), None);
    assert!(uniform_runs(&[], &[], 0.01).is_empty());
}
