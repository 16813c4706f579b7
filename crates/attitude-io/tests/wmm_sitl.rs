//! The World Magnetic Model at a real log's GNSS fix against the declination the autopilot
//! saved: PX4 SITL's `sitl_with_groundtruth.ulg` (../shared/testdata, or `$ATTITUDE_TESTDATA`;
//! skipped when absent, a failure under `ATTITUDE_STRICT=1`, as in CI). Its `vehicle_gps_position` is read here
//! straight from the ULog (`px4-ulog`), independently of the project's reader.

use attitude::geo::Geodetic;
use attitude_io::wmm::{date_from_unix_s, field_at};
use px4_ulog::stream_parser::model::{FlattenedFieldType, ParameterMessage};
use px4_ulog::stream_parser::{read_file_with_simple_callback, Message, SimpleCallbackResult};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn testdata(rel: &str) -> Option<PathBuf> {
    let base = std::env::var_os("ATTITUDE_TESTDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata")
        });
    let p = base.join("logs").join(rel);
    if p.exists() {
        return Some(p);
    }
    let strict = std::env::var_os("ATTITUDE_STRICT").is_some_and(|v| !v.is_empty() && v != "0");
    assert!(
        !strict,
        "{} not found, and ATTITUDE_STRICT is set",
        p.display()
    );
    println!("{} not found: skipping", p.display());
    None
}

/// The fields of the first `vehicle_gps_position` sample with a 3D fix (or better), and the
/// log's parameters.
fn first_fix(path: &str) -> (BTreeMap<String, f64>, BTreeMap<String, f64>) {
    let mut fix: BTreeMap<String, f64> = BTreeMap::new();
    let mut params = BTreeMap::new();
    let mut cb = |m: &Message| {
        match m {
            Message::Data(d) if fix.is_empty() => {
                let fmt = d.flattened_format;
                if fmt.message_name() == "vehicle_gps_position" {
                    let mut row = BTreeMap::new();
                    for f in &fmt.fields {
                        let b = &d.data[f.offset as usize..];
                        let v = match f.field_type {
                            FlattenedFieldType::Int32 => {
                                i32::from_le_bytes(b[..4].try_into().unwrap()) as f64
                            }
                            FlattenedFieldType::UInt64 => {
                                u64::from_le_bytes(b[..8].try_into().unwrap()) as f64
                            }
                            FlattenedFieldType::UInt8 => b[0] as f64,
                            FlattenedFieldType::Float => {
                                f32::from_le_bytes(b[..4].try_into().unwrap()) as f64
                            }
                            FlattenedFieldType::Double => {
                                f64::from_le_bytes(b[..8].try_into().unwrap())
                            }
                            _ => f64::NAN,
                        };
                        row.insert(f.flattened_field_name.clone(), v);
                    }
                    if row.get("fix_type").is_some_and(|&t| t >= 3.0) {
                        fix = row;
                    }
                }
            }
            Message::ParameterMessage(ParameterMessage::Float(n, v, _)) => {
                params.insert(n.to_string(), *v as f64);
            }
            _ => {}
        }
        SimpleCallbackResult::KeepReading
    };
    read_file_with_simple_callback(path, &mut cb).unwrap();
    (fix, params)
}

/// WMM's declination at the SITL log's fix agrees with the `EKF2_MAG_DECL` that PX4 saved,
/// within WMM's stated uncertainty (1σ).
#[test]
fn wmm_declination_at_the_sitl_fix_agrees_with_ekf2_mag_decl() {
    let Some(p) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let (fix, params) = first_fix(p.to_str().unwrap());
    println!("first 3D fix: {fix:?}");
    let param = params["EKF2_MAG_DECL"];
    // PX4: lat/lon in 1e-7 degrees, alt_ellipsoid in mm, time_utc_usec in µs.
    let pos = Geodetic::new(
        fix["lat"] * 1e-7,
        fix["lon"] * 1e-7,
        fix.get("alt_ellipsoid").unwrap_or(&fix["alt"]) * 1e-3,
    );
    let date = date_from_unix_s(fix["time_utc_usec"] * 1e-6);
    println!("position {pos:?}, date {date:?}, EKF2_MAG_DECL = {param}°");
    let date = date.expect("the fix carries a UTC time");
    let f = field_at(&pos, date).unwrap();
    println!(
        "WMM: {:.3}° ± {:.3}° ({}), EKF2_MAG_DECL {param:.3}°",
        f.declination_deg, f.declination_sigma_deg, f.model
    );
    assert!(
        (f.declination_deg - param).abs() <= f.declination_sigma_deg,
        "WMM {} ± {} vs EKF2_MAG_DECL {param}",
        f.declination_deg,
        f.declination_sigma_deg
    );
}
