//! The Earth's magnetic field from the World Magnetic Model: declination, inclination (dip) and
//! total intensity at a WGS-84 position and date, with the model's stated 1σ uncertainty, and
//! the one rule for which declination a run uses ([`declination`]).
//!
//! The model is NOAA/BGS's WMM (Chulliat et al., *The US/UK World Magnetic Model for 2025–2030:
//! Technical Report*, NOAA NCEI, 2025, doi:10.25923/prbc-s316), evaluated by the
//! `world_magnetic_model` crate (MIT OR Apache-2.0; the coefficients are U.S. Government work, not
//! under copyright). That crate bundles WMM2020 and WMM2025 and picks the model by the date: its
//! validity window is 2020-01-01 to 2029-12-31 ([`validity`]); heights −1 km to 850 km. Outside
//! them, and for non-finite input, it returns an error, never panics (checked here by a property
//! test over arbitrary `f64`s). It computes in `f32` (≈ 10⁻⁵ relative), far below the model's own
//! uncertainty: declination `σ_D = √(σ_c² + (σ_v / H)²)` (0.26° plus a term that grows near the
//! magnetic poles, where the horizontal intensity `H` vanishes), inclination 0.20°, intensity
//! 138 nT (WMM2025, the technical report's §3.4 error model, global 1σ).

use anyhow::{bail, Context, Result};
use attitude::geo::Geodetic;
use world_magnetic_model::time::{Date, Month};
use world_magnetic_model::uom::si::angle::degree;
use world_magnetic_model::uom::si::f32::{Angle, Length};
use world_magnetic_model::uom::si::length::meter;
use world_magnetic_model::uom::si::magnetic_flux_density::microtesla;
use world_magnetic_model::{GeomagneticField, WarningZone};

pub use world_magnetic_model::time::Date as WmmDate;

/// The geomagnetic field at one place and date (WMM), with its 1σ uncertainties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoField {
    /// The model that gave it: `WMM2020` (dates in 2020–2024) or `WMM2025` (2025–2029).
    pub model: &'static str,
    /// Declination `D` (from true north to the horizontal field, east positive), degrees.
    pub declination_deg: f64,
    /// 1σ of the declination (location dependent), degrees.
    pub declination_sigma_deg: f64,
    /// Inclination (dip) `I`, positive down, degrees.
    pub inclination_deg: f64,
    /// 1σ of the inclination, degrees.
    pub inclination_sigma_deg: f64,
    /// Total intensity `F`, µT.
    pub intensity_ut: f64,
    /// 1σ of the total intensity, µT.
    pub intensity_sigma_ut: f64,
    /// The field in ENU `[east, north, up]`, µT (the project's navigation frame).
    pub enu_ut: [f64; 3],
    /// WMM's warning near the magnetic poles: `Some("blackout zone")` where `H` < 2 µT (compass
    /// unreliable), `Some("caution zone")` where `H` < 6 µT.
    pub warning: Option<&'static str>,
}

/// The model's field at `pos` on `date`; an error (never a panic) outside the model's validity
/// (date, height) or for an invalid position.
pub fn field_at(pos: &Geodetic, date: Date) -> Result<GeoField> {
    let to_f32 = |x: f64| x as f32; // ±∞ and NaN stay so, and the crate refuses them
    let f = GeomagneticField::new(
        Length::new::<meter>(to_f32(pos.alt_m)),
        Angle::new::<degree>(to_f32(pos.lat_deg)),
        Angle::new::<degree>(to_f32(pos.lon_deg)),
        date,
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "World Magnetic Model at {:.5}°, {:.5}°, {} m on {date}: {e}",
            pos.lat_deg,
            pos.lon_deg,
            pos.alt_m
        )
    })?;
    let ut =
        |b: world_magnetic_model::uom::si::f32::MagneticFluxDensity| b.get::<microtesla>() as f64;
    let deg = |a: Angle| a.get::<degree>() as f64;
    Ok(GeoField {
        model: if date.year() < 2025 {
            "WMM2020"
        } else {
            "WMM2025"
        },
        declination_deg: deg(f.declination()),
        declination_sigma_deg: deg(f.declination_uncertainty()),
        inclination_deg: deg(f.inclination()),
        inclination_sigma_deg: deg(f.inclination_uncertainty()),
        intensity_ut: ut(f.f()),
        intensity_sigma_ut: ut(f.f_uncertainty()),
        enu_ut: [ut(f.y()), ut(f.x()), -ut(f.z())],
        warning: f.declination_warning().map(|w| match w {
            WarningZone::BlackoutZone => "blackout zone",
            WarningZone::CautionZone => "caution zone",
        }),
    })
}

/// The first and last day of the bundled models' validity, inclusive.
pub fn validity() -> (Date, Date) {
    let far = Date::from_calendar_date(9999, Month::January, 1).expect("a valid date");
    match GeomagneticField::new(
        Length::new::<meter>(0.0),
        Angle::new::<degree>(0.0),
        Angle::new::<degree>(0.0),
        far,
    ) {
        Err(world_magnetic_model::Error::DateOutsideOfValidityRange { min_date, max_date }) => {
            (min_date, max_date)
        }
        _ => (Date::MIN, Date::MAX),
    }
}

/// Parses `YYYY-MM-DD` (ISO 8601 calendar date).
pub fn parse_date(s: &str) -> Result<Date> {
    let bad = || format!("date `{s}`: expected YYYY-MM-DD");
    let parts: Vec<&str> = s.trim().split('-').collect();
    let [y, m, d] = parts[..] else {
        bail!(bad());
    };
    let (y, m, d): (i32, u8, u8) = (
        y.parse().with_context(bad)?,
        m.parse().with_context(bad)?,
        d.parse().with_context(bad)?,
    );
    let month = Month::try_from(m).map_err(|_| anyhow::anyhow!(bad()))?;
    Date::from_calendar_date(y, month, d).with_context(bad)
}

/// The UTC date of a Unix time (seconds since 1970-01-01 00:00 UTC), e.g. a GNSS receiver's
/// time (PX4's `time_utc_usec` / 10⁶); `None` when not finite or outside years 1970–9999.
pub fn date_from_unix_s(t_s: f64) -> Option<Date> {
    if !(t_s.is_finite() && (0.0..253_402_300_800.0).contains(&t_s)) {
        return None;
    }
    let days = (t_s / 86_400.0).floor() as i32;
    // 1970-01-01 is Julian day 2 440 588.
    Date::from_julian_day(2_440_588 + days).ok()
}

/// Where the declination of a run came from.
#[derive(Clone, Debug, PartialEq)]
pub enum DeclinationSource {
    /// `--declination-deg` (or the bindings' argument).
    Option,
    /// The World Magnetic Model at a position and date.
    Wmm(GeoField),
    /// The log's own parameter (`EKF2_MAG_DECL`, `COMPASS_DEC`, …).
    LogParameter,
    /// None of them: 0.
    Default,
}

/// The declination a run uses, its 1σ where known, where it came from, and a sentence for
/// stderr and `attitude info`.
#[derive(Clone, Debug, PartialEq)]
pub struct Declination {
    /// Declination, rad (east positive).
    pub rad: f64,
    /// 1σ, rad (WMM's stated uncertainty; `None` for the other sources).
    pub sigma_rad: Option<f64>,
    /// Its source.
    pub source: DeclinationSource,
    /// E.g. `declination 3.12° ± 0.30° from WMM2025 at 47.39774°, 8.54559°, 488 m on
    /// 2026-01-01 (the log's first GNSS fix)`; with the reason when WMM was not usable.
    pub note: String,
}

/// What a run knows that can give a declination ([`declination`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeclinationInputs {
    /// `--declination-deg`.
    pub option_deg: Option<f64>,
    /// `--lat-deg/--lon-deg/--alt-m` (a position given by the user).
    pub position_option: Option<Geodetic>,
    /// The log's first good GNSS fix (3D fix or better).
    pub log_fix: Option<Geodetic>,
    /// `--date`.
    pub date_option: Option<Date>,
    /// The log's GNSS date (of its first good fix).
    pub log_date: Option<Date>,
    /// The log's declination parameter: rad, and its description (`FlightLog::declination`).
    pub log_parameter: Option<(f64, String)>,
}

/// The one precedence rule for the declination of a run:
///
/// 1. `--declination-deg`, when given;
/// 2. the World Magnetic Model at a position — `--lat-deg/--lon-deg/--alt-m` if given, else the
///    log's first good fix — on a date — `--date` if given, else the log's GNSS date, else
///    `today` — when the model covers them;
/// 3. the log's own parameter (`EKF2_MAG_DECL`, `ATT_MAG_DECL`, `COMPASS_DEC`);
/// 4. 0.
///
/// WMM comes before the log's parameter because autopilots fill that parameter from the same
/// model at their fix, or leave it at 0 while they use the model internally (PX4 with
/// `EKF2_DECL_TYPE`); a user who knows better says so with the option.
pub fn declination(inputs: &DeclinationInputs, today: Date) -> Declination {
    if let Some(d) = inputs.option_deg {
        return Declination {
            rad: d.to_radians(),
            sigma_rad: None,
            source: DeclinationSource::Option,
            note: format!("declination {d:.3}° from --declination-deg"),
        };
    }
    let position = inputs
        .position_option
        .map(|p| (p, "--lat-deg/--lon-deg"))
        .or(inputs.log_fix.map(|p| (p, "the log's first GNSS fix")));
    let mut why_not = String::new();
    if let Some((pos, from)) = position {
        let (date, date_from) = match (inputs.date_option, inputs.log_date) {
            (Some(d), _) => (d, "--date"),
            (None, Some(d)) => (d, "the log's GNSS time"),
            (None, None) => (today, "today"),
        };
        match field_at(&pos, date) {
            Ok(f) => {
                return Declination {
                    rad: f.declination_deg.to_radians(),
                    sigma_rad: Some(f.declination_sigma_deg.to_radians()),
                    note: format!(
                        "declination {:.3}° ± {:.3}° from {} at {:.5}°, {:.5}°, {:.0} m ({from}) \
                         on {date} ({date_from}){}",
                        f.declination_deg,
                        f.declination_sigma_deg,
                        f.model,
                        pos.lat_deg,
                        pos.lon_deg,
                        pos.alt_m,
                        f.warning
                            .map(|w| format!("; WMM warns: {w}"))
                            .unwrap_or_default()
                    ),
                    source: DeclinationSource::Wmm(f),
                };
            }
            Err(e) => why_not = format!(" ({e})"),
        }
    }
    if let Some((rad, what)) = &inputs.log_parameter {
        return Declination {
            rad: *rad,
            sigma_rad: None,
            source: DeclinationSource::LogParameter,
            note: format!(
                "declination {:.3}° from the log's {what}{why_not}",
                rad.to_degrees()
            ),
        };
    }
    Declination {
        rad: 0.0,
        sigma_rad: None,
        source: DeclinationSource::Default,
        note: format!("declination 0 (no --declination-deg, position or log parameter){why_not}"),
    }
}

/// Today's UTC date from the system clock (the last date of the rule in [`declination`]);
/// 2026-01-01 if the clock is before 1970.
pub fn today() -> Date {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .ok()
        .and_then(|d| date_from_unix_s(d.as_secs_f64()))
        .unwrap_or_else(|| parse_date("2026-01-01").expect("a valid date"))
}

/// The declination of a flight log by the rule of [`declination`]: `option_deg`
/// (`--declination-deg`), else WMM at `position` (`--lat-deg/--lon-deg`) or the log's first
/// GNSS fix ([`crate::log::FlightLog::first_fix`], a 3D fix) on `date` (`--date`) or the log's
/// GNSS date or `today`, else the log's parameter ([`crate::log::FlightLog::declination`] as
/// the reader found it), else 0.
pub fn log_declination(
    log: &crate::log::FlightLog,
    option_deg: Option<f64>,
    position: Option<Geodetic>,
    date: Option<Date>,
    today: Date,
) -> Declination {
    declination(
        &DeclinationInputs {
            option_deg,
            position_option: position,
            log_fix: log.first_fix().and_then(|g| g.pos),
            date_option: date,
            log_date: log.gnss_date_unix_s.and_then(date_from_unix_s),
            log_parameter: log.declination.clone(),
        },
        today,
    )
}

/// Sets the log's declination ([`crate::log::FlightLog::declination`], what `eval` and `plot`
/// turn the estimate by in 9D) to `d` when it comes from the World Magnetic Model; the other
/// sources leave it as it is (the log's parameter is already there, and `--declination-deg` is
/// given to the evaluation itself).
pub fn apply_to_log(log: &mut crate::log::FlightLog, d: &Declination) {
    if let DeclinationSource::Wmm(_) = d.source {
        // The note without its leading `declination X°` (the value is printed beside it).
        let src = d.note.split_once("° ").map_or(d.note.as_str(), |(_, s)| s);
        log.declination = Some((d.rad, src.to_string()));
    }
}

/// The position and date options, `--lat-deg --lon-deg --alt-m --date`, for the commands that
/// use the World Magnetic Model (`simulate flight` now; `run`, `eval`, `info` through
/// [`declination`]).
#[cfg(feature = "clap")]
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct GeoArgs {
    /// Latitude of the position (WGS-84, degrees, north positive) for the World Magnetic Model.
    #[arg(long, allow_hyphen_values = true)]
    pub lat_deg: Option<f64>,
    /// Longitude (WGS-84, degrees, east positive).
    #[arg(long, allow_hyphen_values = true)]
    pub lon_deg: Option<f64>,
    /// Height above the WGS-84 ellipsoid, m (default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub alt_m: Option<f64>,
    /// Date for the World Magnetic Model, YYYY-MM-DD.
    #[arg(long, value_parser = parse_date)]
    pub date: Option<Date>,
}

#[cfg(feature = "clap")]
impl GeoArgs {
    /// The position given, if any: `--lat-deg` and `--lon-deg` together (`--alt-m` defaults to
    /// 0); an error for one without the other or a `--alt-m` alone.
    pub fn position(&self) -> Result<Option<Geodetic>> {
        match (self.lat_deg, self.lon_deg) {
            (Some(lat), Some(lon)) => Ok(Some(Geodetic::new(lat, lon, self.alt_m.unwrap_or(0.0)))),
            (None, None) if self.alt_m.is_none() => Ok(None),
            _ => bail!("--lat-deg and --lon-deg go together (and --alt-m needs them)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn date(s: &str) -> Date {
        parse_date(s).unwrap()
    }

    #[test]
    fn dates_parse_and_convert() {
        assert_eq!(date("2026-03-04").to_string(), "2026-03-04");
        for bad in ["2026-13-01", "2026-02-30", "2026/01/01", "x", "2026-01", ""] {
            assert!(parse_date(bad).is_err(), "{bad}");
        }
        assert_eq!(date_from_unix_s(0.0), Some(date("1970-01-01")));
        // 2024-02-29 12:00 UTC.
        assert_eq!(date_from_unix_s(1_709_208_000.0), Some(date("2024-02-29")));
        assert_eq!(date_from_unix_s(f64::NAN), None);
        assert_eq!(date_from_unix_s(-1.0), None);
        let (first, last) = validity();
        assert_eq!(
            (first.to_string(), last.to_string()),
            ("2020-01-01".into(), "2029-12-31".into())
        );
    }

    /// Against an independent implementation of WMM2025: pygeomag 1.1.0 (PyPI) with its
    /// `wmm/WMM_2025.COF`, `GeoMag(coefficients_file='wmm/WMM_2025.COF').calculate(glat, glon,
    /// alt_km, decimal_year)`: D, I (degrees), F, X, Y, Z (nT), printed to full precision and
    /// rounded here. The crate computes in `f32`; the agreement is far inside WMM's 1σ.
    #[test]
    fn field_matches_an_independent_implementation() {
        let cases = [
            // lat, lon, alt m, date, D, I, F nT, X, Y, Z nT
            (
                80.0,
                0.0,
                0.0,
                "2025-01-01",
                1.28148,
                83.21058,
                55178.45,
                6521.60,
                145.89,
                54791.51,
            ),
            (
                47.397742,
                8.545594,
                488.0,
                "2026-01-01",
                3.54675,
                63.52031,
                48363.69,
                21523.13,
                1334.04,
                43289.98,
            ),
            (
                -33.9,
                151.2,
                0.0,
                "2029-11-25",
                12.90379,
                -64.43314,
                56940.83,
                23953.04,
                5487.65,
                -51365.32,
            ),
            (
                0.0,
                120.0,
                0.0,
                "2027-07-02",
                -0.24154,
                -14.65431,
                41036.91,
                39701.62,
                -167.37,
                -10381.78,
            ),
        ];
        for (lat, lon, alt, d, dec, inc, f_nt, x, y, z) in cases {
            let f = field_at(&Geodetic::new(lat, lon, alt), date(d)).unwrap();
            assert_eq!(f.model, "WMM2025");
            assert!((f.declination_deg - dec).abs() < 0.01, "{d}: {f:?}");
            assert!((f.inclination_deg - inc).abs() < 0.01, "{d}: {f:?}");
            assert!((f.intensity_ut * 1e3 - f_nt).abs() < 5.0, "{d}: {f:?}");
            let [e, n, u] = f.enu_ut;
            for (got, want) in [(n, x), (e, y), (-u, z)] {
                assert!((got * 1e3 - want).abs() < 5.0, "{d}: {got} µT vs {want} nT");
            }
            assert!(((e * e + n * n + u * u).sqrt() - f.intensity_ut).abs() < 1e-3);
            // σ_D = √(σ_c² + (σ_v/H)²) with WMM2025's σ_c = 0.26°, σ_v = 5417 nT·°.
            let h_nt = (x * x + y * y).sqrt();
            let sigma = (0.26f64.powi(2) + (5417.0 / h_nt).powi(2)).sqrt();
            assert!((f.declination_sigma_deg - sigma).abs() < 1e-3, "{f:?}");
            assert!((f.inclination_sigma_deg - 0.2).abs() < 1e-6);
            assert!((f.intensity_sigma_ut - 0.138).abs() < 1e-6);
        }
    }

    #[test]
    fn out_of_range_is_an_error() {
        let zurich = Geodetic::new(47.4, 8.5, 500.0);
        assert!(field_at(&zurich, date("2019-12-31")).is_err());
        assert!(field_at(&zurich, date("2030-01-01")).is_err());
        for p in [
            Geodetic::new(91.0, 0.0, 0.0),
            Geodetic::new(0.0, 181.0, 0.0),
            Geodetic::new(0.0, 0.0, -2000.0),
            Geodetic::new(0.0, 0.0, 1e6),
            Geodetic::new(f64::NAN, 0.0, 0.0),
            Geodetic::new(0.0, f64::INFINITY, 0.0),
            Geodetic::new(0.0, 0.0, f64::NEG_INFINITY),
            Geodetic::new(1e300, 0.0, 0.0),
        ] {
            assert!(field_at(&p, date("2026-01-01")).is_err(), "{p:?}");
        }
        // The poles themselves are inside the model.
        assert!(field_at(&Geodetic::new(90.0, 0.0, 0.0), date("2026-01-01")).is_ok());
        assert!(field_at(&Geodetic::new(-90.0, 180.0, 0.0), date("2026-01-01")).is_ok());
    }

    #[test]
    fn precedence_option_then_wmm_then_log_then_zero() {
        let today = date("2026-06-01");
        let fix = Geodetic::new(47.397742, 8.545594, 488.0);
        let param = (0.05, "parameter EKF2_MAG_DECL = 2.865°".to_string());
        let all = DeclinationInputs {
            option_deg: Some(-7.5),
            position_option: None,
            log_fix: Some(fix),
            date_option: None,
            log_date: Some(date("2025-03-01")),
            log_parameter: Some(param.clone()),
        };
        let d = declination(&all, today);
        assert_eq!(d.source, DeclinationSource::Option);
        assert_eq!(d.rad, (-7.5f64).to_radians());

        let no_option = DeclinationInputs {
            option_deg: None,
            ..all.clone()
        };
        let d = declination(&no_option, today);
        let wmm = field_at(&fix, date("2025-03-01")).unwrap();
        assert_eq!(d.source, DeclinationSource::Wmm(wmm));
        assert_eq!(d.rad, wmm.declination_deg.to_radians());
        assert_eq!(d.sigma_rad, Some(wmm.declination_sigma_deg.to_radians()));
        assert!(
            d.note.contains("WMM2025") && d.note.contains("the log's GNSS time"),
            "{}",
            d.note
        );
        // --date and --lat-deg/--lon-deg beat the log's date and fix.
        let elsewhere = Geodetic::new(-33.9, 151.2, 0.0);
        let d = declination(
            &DeclinationInputs {
                position_option: Some(elsewhere),
                date_option: Some(date("2029-12-31")),
                ..no_option.clone()
            },
            today,
        );
        assert_eq!(
            d.rad,
            field_at(&elsewhere, date("2029-12-31"))
                .unwrap()
                .declination_deg
                .to_radians()
        );
        // Without a date in the log or options: today.
        let d = declination(
            &DeclinationInputs {
                log_date: None,
                ..no_option.clone()
            },
            today,
        );
        assert!(
            d.note.contains("today") && d.note.contains("2026-06-01"),
            "{}",
            d.note
        );

        // No position: the log's parameter; WMM out of its dates: the parameter, with the reason.
        let no_fix = DeclinationInputs {
            log_fix: None,
            ..no_option.clone()
        };
        let d = declination(&no_fix, today);
        assert_eq!((d.source, d.rad), (DeclinationSource::LogParameter, 0.05));
        let stale = DeclinationInputs {
            log_date: Some(date("2019-06-01")),
            ..no_option.clone()
        };
        let d = declination(&stale, today);
        assert_eq!(d.source, DeclinationSource::LogParameter);
        assert!(d.note.contains("validity"), "{}", d.note);

        let none = DeclinationInputs::default();
        let d = declination(&none, today);
        assert_eq!(
            (d.source, d.rad, d.sigma_rad),
            (DeclinationSource::Default, 0.0, None)
        );
    }

    use proptest::prelude::*;
    proptest! {
        /// Any f64 position and any date in or out of the model: a value or an error, never a
        /// panic, and a value is finite with its angles in range.
        #[test]
        fn never_panics(lat in proptest::num::f64::ANY, lon in proptest::num::f64::ANY,
                        alt in proptest::num::f64::ANY, julian in 2_000_000i32..2_600_000) {
            let date = Date::from_julian_day(julian).unwrap();
            if let Ok(f) = field_at(&Geodetic::new(lat, lon, alt), date) {
                prop_assert!(f.declination_deg.abs() <= 180.0);
                prop_assert!(f.inclination_deg.abs() <= 90.0);
                prop_assert!(f.intensity_ut.is_finite() && f.intensity_ut > 10.0);
                prop_assert!(f.declination_sigma_deg.is_finite());
            }
        }

        /// Valid positions inside the model's dates always give a field.
        #[test]
        fn valid_inputs_give_a_field(lat in -90.0f64..=90.0, lon in -180.0f64..=180.0,
                                     alt in -900.0f64..800_000.0, day in 0i32..3652) {
            let date = Date::from_julian_day(2_458_850 + day).unwrap(); // 2020-01-01 + day
            prop_assert!(field_at(&Geodetic::new(lat, lon, alt), date).is_ok());
        }
    }
}
