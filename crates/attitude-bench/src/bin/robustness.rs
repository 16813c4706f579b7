//! The table of docs/robustness.md: every fault scenario of `attitude::sim::faults` × filter
//! (mahony, madgwick, robust, 9D, default parameters; robust also with its accelerometer gate
//! off) and, when given, the official VQF's
//! estimates on the same files (`bench/peers/robustness_vqf.py`).
//!
//! ```sh
//! cargo run --release -p attitude-bench --bin robustness -- [--vqf-dir DIR] [--rates 100,400]
//! ```
//!
//! Our filters run in-process on the generator's rows (the same values as the files that
//! `attitude simulate faults` writes: shortest round-trip formatting), with `dt` from the time
//! stamps as `attitude run` forms it, and are held to the targets of the tests
//! (`crates/attitude/tests/support/fault_targets.rs`: `evaluate`). VQF's files hold one
//! `q_w,q_x,q_y,q_z` row per input row, read back in order.

use anyhow::{bail, Context, Result};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter};
use attitude::rotation::quat_from_wxyz;
use attitude::sim::faults::Scenario;

/// The targets and their evaluation: the tests' own file (test policy, not the core's).
#[path = "../../../attitude/tests/support/fault_targets.rs"]
mod fault_targets;
use fault_targets::{checks, evaluate, Worst};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Builds one filter of the table.
type MakeFilter = fn() -> Box<dyn OrientationFilter<f64>>;

fn vqf_worst(dir: &Path, sc: &Scenario, rate: f64) -> Result<Option<Worst>> {
    let path = dir.join(format!("{}_{}.csv", sc.name(), rate));
    if !path.exists() {
        return Ok(None);
    }
    let f = std::fs::File::open(&path).with_context(|| format!("{}", path.display()))?;
    let mut lines = std::io::BufReader::new(f).lines();
    lines.next();
    let mut worst = Worst::new(sc);
    for (k, r) in sc.rows::<f64>(rate).enumerate() {
        let Some(line) = lines.next() else {
            bail!("{}: {} rows, the scenario has more", path.display(), k);
        };
        let line = line?;
        let v: Vec<f64> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        if v.len() < 4 {
            bail!("{}:{}: expected q_w,q_x,q_y,q_z", path.display(), k + 2);
        }
        // A non-finite estimate is scored as 180° (quat_from_wxyz would normalize NaN away).
        let q = if v[..4].iter().all(|c| c.is_finite()) {
            quat_from_wxyz([v[0], v[1], v[2], v[3]])
        } else {
            attitude::Quat::from_axis_angle(&attitude::Vec3::x_axis(), std::f64::consts::PI)
                * r.q_nav_body
        };
        worst.push(sc, r.t_true_s, &r.q_nav_body, &q);
    }
    Ok(Some(worst))
}

fn cell(sc: &Scenario, w: &Worst) -> String {
    let vals: Vec<String> = w.deg[..w.n].iter().map(|d| format!("{d:.2}")).collect();
    let mark = if w.passed(sc) { "✓" } else { "✗" };
    format!("{} {mark}", vals.join(" / "))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut vqf_dir: Option<PathBuf> = None;
    let mut rates = vec![100.0, 400.0];
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--vqf-dir" => {
                vqf_dir = args.get(i + 1).map(PathBuf::from);
                i += 1;
            }
            "--rates" => {
                let s = args.get(i + 1).context("--rates needs a value")?;
                rates = s
                    .split(',')
                    .map(|x| x.parse::<f64>().context("--rates: numbers"))
                    .collect::<Result<_>>()?;
                i += 1;
            }
            a => bail!("unknown argument {a}; usage: robustness [--vqf-dir DIR] [--rates 100,400]"),
        }
        i += 1;
    }
    let filters: [(&str, MakeFilter); 4] = [
        ("mahony", || {
            Box::new(Mahony::new(MahonyParams::default()).unwrap())
        }),
        ("madgwick", || {
            Box::new(Madgwick::new(MadgwickParams::default()).unwrap())
        }),
        ("robust", || {
            Box::new(Robust::new(RobustParams::default()).unwrap())
        }),
        ("robust, acc_gate off", || {
            let p = RobustParams {
                acc_gate: false,
                ..Default::default()
            };
            Box::new(Robust::new(p).unwrap())
        }),
    ];
    let mut header = "| scenario | Hz | targets (°) |".to_string();
    let mut rule = "|---|---|---|".to_string();
    for (name, _) in &filters {
        header += &format!(" {name} |");
        rule += "---|";
    }
    if vqf_dir.is_some() {
        header += " VQF (official) |";
        rule += "---|";
    }
    println!("{header}\n{rule}");
    let mut passed = vec![0usize; filters.len() + 1];
    let mut total = 0usize;
    for sc in Scenario::all() {
        let targets: Vec<String> = checks(&sc)
            .iter()
            .map(|c| format!("{} < {}", c.label, c.limit_deg))
            .collect();
        for &rate in &rates {
            total += 1;
            let mut line = format!("| {} | {rate} | {} |", sc.name(), targets.join(" / "));
            for (k, (_, make)) in filters.iter().enumerate() {
                let mut f = make();
                let w = evaluate(f.as_mut(), &sc, rate, true);
                passed[k] += w.passed(&sc) as usize;
                line += &format!(" {} |", cell(&sc, &w));
            }
            if let Some(d) = &vqf_dir {
                match vqf_worst(d, &sc, rate)? {
                    Some(w) => {
                        passed[filters.len()] += w.passed(&sc) as usize;
                        line += &format!(" {} |", cell(&sc, &w));
                    }
                    None => line += " – |",
                }
            }
            println!("{line}");
        }
    }
    let mut line = format!("| **all targets met** | | {total} cases |");
    for (k, _) in filters.iter().enumerate() {
        line += &format!(" {}/{total} |", passed[k]);
    }
    if vqf_dir.is_some() {
        line += &format!(" {}/{total} |", passed[filters.len()]);
    }
    println!("{line}");
    Ok(())
}
