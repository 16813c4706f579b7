//! `attitude simulate coning|faults|flight`: synthetic logs with exact ground truth.

use crate::cli::{ConingArgs, FaultsArgs, FlightArgs, GnssStamp, MotionCmd, SimulateArgs};
use crate::io::CsvWriter;
use anyhow::{bail, Result};
use attitude::rotation::{quat_to_wxyz, up_in_body};
use attitude::sim::{Coning, Motion};
use attitude::Vec3;

pub use attitude::sim::{GRAVITY_M_S2, MAG_ENU_UT};

/// Runs `attitude simulate`.
pub fn run(a: &SimulateArgs) -> Result<()> {
    match &a.motion {
        MotionCmd::Coning(c) => coning(c),
        MotionCmd::Faults(f) => faults(f),
        MotionCmd::Flight(f) => flight(f),
    }
}

fn faults(a: &FaultsArgs) -> Result<()> {
    use attitude::sim::faults::Scenario;
    if a.list {
        for s in Scenario::all() {
            println!("{}\t{} s", s.name(), s.duration_s());
        }
        return Ok(());
    }
    let name = a.scenario.as_deref().unwrap_or_default();
    let Some(sc) = Scenario::from_name(name) else {
        let names: Vec<&str> = Scenario::all().map(|s| s.name()).collect();
        bail!("unknown scenario `{name}`; one of: {}", names.join(", "));
    };
    if !(a.rate_hz.is_finite() && a.rate_hz >= 1.0 && a.rate_hz <= 1e5) {
        bail!("--rate-hz must be within 1 ..= 100000");
    }
    let Some(out) = &a.output else {
        bail!("-o/--output is required");
    };
    let header = [
        "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
        "q_w", "q_x", "q_y", "q_z", "t_true", "fault",
    ];
    let mut w = CsvWriter::create(out, &header)?;
    let mut row = Vec::with_capacity(header.len());
    for r in sc.rows::<f64>(a.rate_hz) {
        row.clear();
        row.push(r.t_s);
        row.extend(r.gyr_rad_s.iter());
        row.extend(r.acc_m_s2.iter());
        row.extend(r.mag_ut.iter());
        row.extend(quat_to_wxyz(&r.q_nav_body));
        row.push(r.t_true_s);
        row.push(if r.faulty { 1.0 } else { 0.0 });
        w.write_row(&row)?;
    }
    w.finish()
}

fn coning(a: &ConingArgs) -> Result<()> {
    let checks = [
        (
            a.half_angle_deg.is_finite(),
            "--half-angle-deg must be finite",
        ),
        (a.freq_hz.is_finite(), "--freq-hz must be finite"),
        (
            a.rate_hz.is_finite() && a.rate_hz > 0.0,
            "--rate-hz must be > 0",
        ),
        (
            a.duration_s.is_finite() && a.duration_s >= 0.0,
            "--duration-s must be >= 0",
        ),
    ];
    for (ok, msg) in checks {
        if !ok {
            bail!("{msg}");
        }
    }
    let n_f = (a.duration_s * a.rate_hz + 1e-9).floor() + 1.0;
    if n_f > 1e8 {
        bail!("{n_f} samples is too many (limit 1e8)");
    }
    let n = n_f as u64;
    let motion = Coning {
        half_angle_rad: a.half_angle_deg.to_radians(),
        freq_hz: a.freq_hz,
    };
    write_motion(&motion, a.rate_hz, n, a.mag, &a.output)
}

/// Writes `n` samples at `t = k / rate_hz` of a motion with closed-form truth.
pub fn write_motion(
    motion: &impl Motion<f64>,
    rate_hz: f64,
    n: u64,
    mag: bool,
    out: &std::path::Path,
) -> Result<()> {
    let mut header = vec!["t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"];
    if mag {
        header.extend(["mag_x", "mag_y", "mag_z"]);
    }
    header.extend(["q_w", "q_x", "q_y", "q_z", "dth_x", "dth_y", "dth_z"]);
    let mut w = CsvWriter::create(out, &header)?;
    let m_nav = Vec3::from(MAG_ENU_UT);
    let mut row = Vec::with_capacity(header.len());
    for k in 0..n {
        let t = k as f64 / rate_hz;
        let t_prev = (k as f64 - 1.0) / rate_hz;
        let q = motion.attitude(t);
        let gyr = motion.rate_body(t);
        let acc = up_in_body(&q) * GRAVITY_M_S2;
        let dth = motion.increment_body(t_prev, t);
        row.clear();
        row.push(t);
        row.extend(gyr.iter());
        row.extend(acc.iter());
        if mag {
            row.extend((q.inverse() * m_nav).iter());
        }
        row.extend(quat_to_wxyz(&q));
        row.extend(dth.iter());
        w.write_row(&row)?;
    }
    w.finish()
}

/// The CSV header of [`write_flight_csv`]: FORMAT.md's columns (IMU, truth, GNSS, airspeed),
/// then the angle increments and the GNSS latency.
pub const FLIGHT_CSV_HEADER: [&str; 26] = [
    "t",
    "gyr_x",
    "gyr_y",
    "gyr_z",
    "acc_x",
    "acc_y",
    "acc_z",
    "mag_x",
    "mag_y",
    "mag_z",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "vel_e",
    "vel_n",
    "vel_u",
    "vel_sigma_m_s",
    "lat_deg",
    "lon_deg",
    "alt_m",
    "airspeed_m_s",
    "dth_x",
    "dth_y",
    "dth_z",
    "gnss_delay_s",
];

/// How [`write_flight_csv`] writes the GNSS samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GnssCells {
    /// The row a sample goes on.
    pub stamp: GnssStamp,
    /// Write the position (`lat_deg, lon_deg, alt_m`); without it only the velocity (the demo's
    /// flight, whose field is not the World Magnetic Model's at its origin, so that a reader
    /// does not take WMM's declination at a position for it).
    pub positions: bool,
}

/// Writes a simulated flight as CSV ([`FLIGHT_CSV_HEADER`]), every value with full `f64`
/// precision (shortest round-trip representation), through the project's one writer (gzip by
/// name, atomic). GNSS and airspeed cells are empty on rows without a new sample. Returns the
/// number of GNSS samples not written because they arrive after the last row
/// (`GnssStamp::Arrival` only).
pub fn write_flight_csv(
    samples: &[attitude::sim::flight::FlightSample],
    path: &std::path::Path,
    gnss: GnssCells,
) -> Result<usize> {
    // The GNSS sample of each row: at its validity, or at the first free row at or after its
    // arrival.
    let mut rows: Vec<Option<attitude::sim::flight::GnssSample>> = vec![None; samples.len()];
    let mut late = 0;
    for (k, g) in samples
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.gnss.map(|g| (k, g)))
    {
        let mut r = match gnss.stamp {
            GnssStamp::Validity => k,
            GnssStamp::Arrival => samples.partition_point(|s| s.t_s < g.t_arrival_s - 1e-9),
        };
        while r < rows.len() && rows[r].is_some() {
            r += 1;
        }
        match rows.get_mut(r) {
            Some(cell) => *cell = Some(g),
            None => late += 1,
        }
    }
    let mut w = CsvWriter::create(path, &FLIGHT_CSV_HEADER)?;
    let mut row: Vec<Option<f64>> = Vec::with_capacity(FLIGHT_CSV_HEADER.len());
    for (s, g) in samples.iter().zip(&rows) {
        row.clear();
        row.push(Some(s.t_s));
        for v in [&s.gyr_rad_s, &s.acc_m_s2, &s.mag_ut] {
            row.extend(v.iter().map(|x| Some(*x)));
        }
        row.extend(quat_to_wxyz(&s.q_nav_body_true).map(Some));
        let pos = g.filter(|_| gnss.positions).map(|g| g.pos);
        row.extend(
            g.map(|g| g.vel_enu_m_s)
                .map_or([None; 3], |v| [v.x, v.y, v.z].map(Some)),
        );
        row.push(g.map(|g| g.vel_sigma_m_s));
        row.extend([
            pos.map(|p| p.lat_deg),
            pos.map(|p| p.lon_deg),
            pos.map(|p| p.alt_m),
        ]);
        row.push(s.airspeed_m_s);
        row.extend(s.dtheta_rad.iter().map(|x| Some(*x)));
        row.push(g.map(|g| g.delay_s));
        w.write_row_cells(&row)?;
    }
    w.finish()?;
    Ok(late)
}

/// The default date of the simulated flights' magnetic field (a fixed date, so that a flight is
/// the same file whenever it is made).
pub const FLIGHT_DEFAULT_DATE: &str = "2026-01-01";

/// The flight's configuration from the command line (preset, then the options).
fn flight_config(a: &FlightArgs) -> Result<attitude::sim::flight::FlightConfig> {
    use attitude::sim::flight::{AirspeedConfig, FlightConfig, GnssConfig, DEFAULT_ORIGIN};
    let Some(mut cfg) = FlightConfig::preset(&a.vehicle) else {
        bail!("unknown vehicle `{}`", a.vehicle);
    };
    cfg.seed = a.seed;
    if let Some(d) = a.duration_s {
        cfg.duration_s = d;
    }
    if let Some(r) = a.rate_hz {
        cfg.rate_hz = r;
    }
    match a.gnss_hz {
        Some(0.0) => cfg.gnss = None,
        Some(r) => cfg.gnss.get_or_insert_with(GnssConfig::default).rate_hz = r,
        None => {}
    }
    if let Some(g) = &mut cfg.gnss {
        let set = |x: &mut f64, v: Option<f64>| *x = v.unwrap_or(*x);
        set(&mut g.delay_s, a.gnss_delay_s);
        set(&mut g.vel_noise_m_s, a.gnss_vel_noise_m_s);
        set(&mut g.pos_noise_m, a.gnss_pos_noise_m);
        set(&mut g.alt_noise_m, a.gnss_alt_noise_m);
    }
    match a.airspeed_hz {
        Some(0.0) => cfg.airspeed = None,
        Some(r) => {
            cfg.airspeed
                .get_or_insert_with(AirspeedConfig::default)
                .rate_hz = r
        }
        None => {}
    }
    if let (Some(s), Some(n)) = (&mut cfg.airspeed, a.airspeed_noise_m_s) {
        s.noise_m_s = n;
    }
    let three = |v: &Vec<f64>, name: &str| -> Result<[f64; 3]> {
        <[f64; 3]>::try_from(v.as_slice())
            .map_err(|_| anyhow::anyhow!("{name} takes three values east,north,up"))
    };
    if let Some(w) = &a.wind_enu_m_s {
        cfg.wind_enu_m_s = three(w, "--wind-enu-m-s")?;
    }
    cfg.origin = a.geo.position()?.unwrap_or(DEFAULT_ORIGIN);
    cfg.mag_nav_ut = match &a.mag_enu_ut {
        Some(m) => three(m, "--mag-enu-ut")?,
        None => {
            let date = match a.geo.date {
                Some(d) => d,
                None => crate::io::wmm::parse_date(FLIGHT_DEFAULT_DATE)?,
            };
            let f = crate::io::wmm::field_at(&cfg.origin, date)?;
            eprintln!(
                "magnetic field from {} at {:.6}°, {:.6}°, {} m on {date}: declination {:.3}° ± \
                 {:.3}°, inclination {:.3}°, intensity {:.2} µT (9D heading against true north: \
                 `attitude run --declination-deg {:.3}`)",
                f.model,
                cfg.origin.lat_deg,
                cfg.origin.lon_deg,
                cfg.origin.alt_m,
                f.declination_deg,
                f.declination_sigma_deg,
                f.inclination_deg,
                f.intensity_ut,
                f.declination_deg
            );
            f.enu_ut
        }
    };
    Ok(cfg)
}

fn flight(a: &FlightArgs) -> Result<()> {
    let cfg = flight_config(a)?;
    let flight = attitude::sim::flight::Flight::new(cfg)?;
    let samples = flight.samples();
    let cfg = flight.config();
    let fixes = samples.iter().filter(|s| s.gnss.is_some()).count();
    let airspeed = samples.iter().filter(|s| s.airspeed_m_s.is_some()).count();
    let late = write_flight_csv(
        &samples,
        &a.output,
        GnssCells {
            stamp: a.gnss_stamp,
            positions: true,
        },
    )?;
    eprintln!(
        "{}: {:.0} s at {} Hz ({} rows), {fixes} GNSS samples{}, {airspeed} airspeed samples",
        a.vehicle,
        cfg.duration_s,
        cfg.rate_hz,
        samples.len(),
        if late > 0 {
            format!(" ({late} arriving after the last row not written)")
        } else {
            String::new()
        }
    );
    Ok(())
}
