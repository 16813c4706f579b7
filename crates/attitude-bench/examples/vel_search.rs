//! The smoother's velocity bound against a log's truth: for each bound (0: chosen from the log,
//! the default), the RMS of the smoothed velocity per axis and the inclination and total RMSE.
//! cargo run --release -p attitude-bench --example vel_search -- FILE [--6d] [--decl DEG] [S1 S2 ...]
use attitude::filter::robust::RobustParams;
use attitude::filter::smoother::{smooth, SmootherParams};
use attitude_io::{InputOptions, RecordReader, SampleRows};
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = Path::new(&a[1]);
    let (mut six, mut decl, mut sigmas) = (false, 0.0f64, Vec::new());
    let mut it = a[2..].iter();
    while let Some(x) = it.next() {
        match x.as_str() {
            "--6d" => six = true,
            "--decl" => decl = it.next().unwrap().parse::<f64>().unwrap().to_radians(),
            v => sigmas.push(v.parse::<f64>().unwrap()),
        }
    }
    if sigmas.is_empty() {
        sigmas = core::iter::once(0.0)
            .chain((0..8).map(|i| 0.5 * f64::from(1u32 << i)))
            .collect();
    }
    let o = InputOptions::default();
    let (rows, _) = SampleRows::read_all(path, &o, false).unwrap();
    let gt: Vec<_> = RecordReader::open(path, &o)
        .unwrap()
        .map(|r| r.unwrap().q)
        .collect();
    let mut samples: Vec<_> = rows.iter().map(|r| r.sample).collect();
    if six {
        for s in &mut samples {
            s.mag = None;
        }
    }
    let mut rp = RobustParams::default();
    rp.common.declination_rad = decl;
    for s in sigmas {
        let sp = if s > 0.0 {
            SmootherParams {
                vel_sigma_m_s: s,
                vel_sigma_max_m_s: s,
                ..SmootherParams::default()
            }
        } else {
            SmootherParams::default()
        };
        let e = smooth(&sp, rp, &samples).unwrap();
        let (mut si, mut st, mut n, mut v2) = (0.0, 0.0, 0usize, 0.0);
        for ((v, q), g) in e.vel_m_s.iter().zip(&e.attitude).zip(&gt) {
            v2 += v.norm_squared() / 3.0;
            if let Some(g) = g {
                let x = attitude::metrics::attitude_errors(q, g);
                si += x.inclination_rad.powi(2);
                st += x.total_rad.powi(2);
                n += 1;
            }
        }
        let rms = |x: f64| (x / n as f64).sqrt().to_degrees();
        println!(
            "sigma {s:6.2} used {:6.2} v_rms {:6.2} incl {:7.3} total {:7.3} g {:.4}",
            e.vel_sigma_m_s,
            (v2 / samples.len() as f64).sqrt(),
            rms(si),
            rms(st),
            e.gravity_m_s2
        );
    }
}
