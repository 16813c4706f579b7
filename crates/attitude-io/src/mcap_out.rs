//! The estimate as an MCAP file for Foxglove Studio, PlotJuggler and ROS 2 tools (`attitude run
//! … -o est.mcap`; feature `ros2`).
//!
//! | topic | schema (encoding) | what |
//! |---|---|---|
//! | `/attitude/imu` | `sensor_msgs/msg/Imu` (ros2msg, CDR) | per input row with a sample: `orientation` = the estimate `q_nav_body`, `orientation_covariance` from the filter's σ (below), `angular_velocity` and `linear_acceleration` = the filter's input (body frame, rad/s and m/s² specific force, after calibration and mounting) |
//! | `/attitude/transform` | `foxglove.FrameTransform` (JSON) | the same attitude from `enu` (or `ned`) to `body`, for the 3D panel |
//! | `/attitude/estimate` | `attitude.Estimate` (JSON) | every output row, as `attitude run`'s CSV: `t`, `q_w…q_z`, `roll_deg`, `pitch_deg`, `yaw_deg`, `sigma_tilt_deg`, `sigma_heading_deg`, `status` (rows the reader rejected included) |
//! | `/log/imu` | `sensor_msgs/msg/Imu` | a flight log's own IMU samples (FLU, SI; `orientation_covariance[0] = −1`: no orientation) |
//! | `/log/reference` | `foxglove.FrameTransform` (JSON) | a flight log's reference attitude (its onboard estimate or the simulator's truth) from `enu` to `body_reference`, beside ours in the 3D panel |
//!
//! **Covariance.** The robust filter and the smoother give the 1σ of the inclination
//! (`σ_tilt`, the RMS length of the horizontal part of the attitude error `δθ`, with
//! `q_true = exp(δθ) ⊗ q_est` in the navigation frame: `σ_tilt² = σ_x² + σ_y²`, the sum of
//! the two horizontal variances, `robust::uncertainty`) and of the heading (`σ_heading`, about
//! the vertical). `sensor_msgs/Imu` wants a 3×3 covariance, row major about x, y, z (roll,
//! pitch, yaw for most consumers, e.g. `robot_localization`): it is
//! `diag(σ_tilt²/2, σ_tilt²/2, σ_heading²)` in rad², the tilt's variance shared equally by the
//! two horizontal axes (the model does not tell them apart; an isotropic horizontal covariance
//! is the same about any pair of horizontal axes, so about east/north as about roll/pitch for a
//! small tilt) and the heading's on the vertical. Where there is no σ (Mahony and Madgwick
//! model none, and the log's own IMU has no orientation) element 0 is −1 and the rest zeros,
//! as the message definition asks for "no estimate". The rate and acceleration covariances
//! are zeros ("unknown"), or −1 in element 0 where the row's sensor value is missing (the
//! vector then zeros).
//!
//! Times: `header.stamp` and the MCAP log time are the row's time (`t` s → ns; a negative
//! time gets log time 0, its stamp keeps the sign). The file is written atomically (a
//! temporary file renamed by [`McapOut::finish`]), as the CSV output is.

use crate::ros2_msg::{to_cdr, Header, Imu, Quaternion, Time};
use anyhow::{anyhow, Context, Result};
use attitude::rotation::quat_to_wxyz;
use attitude::{Quat, Vec3};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// `sensor_msgs/msg/Imu` and the messages it uses (ROS 2 Humble's field lists), in the
/// concatenated `ros2msg` form that MCAP readers parse.
pub const IMU_SCHEMA: &str = "\
std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
";

/// The JSON schema of Foxglove's `foxglove.FrameTransform`.
pub const FRAME_TRANSFORM_SCHEMA: &str = r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

/// The JSON schema of `/attitude/estimate` (the CSV row).
pub const ESTIMATE_SCHEMA: &str = r#"{"title":"attitude.Estimate","type":"object","properties":{"t":{"type":"number"},"q_w":{"type":"number"},"q_x":{"type":"number"},"q_y":{"type":"number"},"q_z":{"type":"number"},"roll_deg":{"type":"number"},"pitch_deg":{"type":"number"},"yaw_deg":{"type":"number"},"sigma_tilt_deg":{"type":["number","null"]},"sigma_heading_deg":{"type":["number","null"]},"status":{"type":"string"}}}"#;

fn q_of(q: &Quat<f64>) -> Quaternion {
    let [w, x, y, z] = quat_to_wxyz(q);
    Quaternion { x, y, z, w }
}

/// The MCAP log time of a row, ns.
fn log_time(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round().min(u64::MAX as f64) as u64
    } else {
        0
    }
}

/// The orientation covariance of a σ pair (see the module docs): `diag(σ_tilt²/2,
/// σ_tilt²/2, σ_heading²)`, or −1 in element 0 (the rest zeros) without a σ.
pub fn orientation_covariance(sigma_rad: Option<(f64, f64)>) -> [f64; 9] {
    match sigma_rad {
        Some((tilt, heading)) if tilt.is_finite() && heading.is_finite() => {
            let h = tilt * tilt / 2.0;
            [h, 0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0, heading * heading]
        }
        _ => NO_ESTIMATE,
    }
}

/// A covariance that says "no estimate" (element 0 = −1, the message definition).
pub const NO_ESTIMATE: [f64; 9] = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// The filter's input of a row: rate and specific force (`None` for a row the reader rejected;
/// a missing specific force `None`, a missing rate NaN, as the filter gets them).
pub type FilterInput = Option<(Vec3<f64>, Option<Vec3<f64>>)>;

/// One output row for [`McapOut::estimate`].
#[derive(Clone, Copy, Debug)]
pub struct McapRow<'a> {
    /// The row's time, s.
    pub t_s: f64,
    /// The estimate in the output's navigation frame.
    pub q_nav_body: Quat<f64>,
    /// The filter's σ of inclination and heading, rad.
    pub sigma_rad: Option<(f64, f64)>,
    /// The filter's input rate and specific force.
    pub input: FilterInput,
    /// `attitude run`'s ten values of the row (`run_row`).
    pub values: [f64; 10],
    /// The status text.
    pub status: &'a str,
}

/// An MCAP file being written (see the module docs).
pub struct McapOut {
    w: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    tmp: PathBuf,
    nav_frame: &'static str,
    imu: u16,
    transform: u16,
    estimate: u16,
    log_imu: Option<u16>,
    reference: Option<u16>,
    seq: u32,
}

impl std::fmt::Debug for McapOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapOut").field("path", &self.path).finish()
    }
}

impl McapOut {
    /// Creates the (temporary) file; `nav_frame` names the navigation frame (`enu`, `ned`);
    /// `flight_log`: also the channels of the log's own IMU and reference.
    pub fn create(path: &Path, nav_frame: &'static str, flight_log: bool) -> Result<Self> {
        if path.as_os_str() == "-" {
            return Err(anyhow!("an MCAP output needs a file, not standard output"));
        }
        let tmp = crate::csv::temp_beside(path);
        let f = File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .create(BufWriter::with_capacity(1 << 16, f))
            .map_err(|e| anyhow!("cannot write {}: {e}", tmp.display()))?;
        let err = |e: mcap::McapError| anyhow!("cannot write {}: {e}", path.display());
        let imu_schema = w
            .add_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_SCHEMA.as_bytes())
            .map_err(err)?;
        let tf_schema = w
            .add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                FRAME_TRANSFORM_SCHEMA.as_bytes(),
            )
            .map_err(err)?;
        let est_schema = w
            .add_schema(
                "attitude.Estimate",
                "jsonschema",
                ESTIMATE_SCHEMA.as_bytes(),
            )
            .map_err(err)?;
        let meta = BTreeMap::new();
        let imu = w
            .add_channel(imu_schema, "/attitude/imu", "cdr", &meta)
            .map_err(err)?;
        let transform = w
            .add_channel(tf_schema, "/attitude/transform", "json", &meta)
            .map_err(err)?;
        let estimate = w
            .add_channel(est_schema, "/attitude/estimate", "json", &meta)
            .map_err(err)?;
        let (log_imu, reference) = if flight_log {
            (
                Some(
                    w.add_channel(imu_schema, "/log/imu", "cdr", &meta)
                        .map_err(err)?,
                ),
                Some(
                    w.add_channel(tf_schema, "/log/reference", "json", &meta)
                        .map_err(err)?,
                ),
            )
        } else {
            (None, None)
        };
        Ok(Self {
            w: Some(w),
            path: path.to_path_buf(),
            tmp,
            nav_frame,
            imu,
            transform,
            estimate,
            log_imu,
            reference,
            seq: 0,
        })
    }

    fn write(&mut self, channel: u16, t_s: f64, data: &[u8]) -> Result<()> {
        let t = log_time(t_s);
        self.seq = self.seq.wrapping_add(1);
        let h = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: t,
            publish_time: t,
        };
        let w = self
            .w
            .as_mut()
            .ok_or_else(|| anyhow!("the MCAP writer is finished"))?;
        w.write_to_known_channel(&h, data)
            .map_err(|e| anyhow!("cannot write {}: {e}", self.path.display()))
    }

    fn imu_message(
        t_s: f64,
        q: Option<&Quat<f64>>,
        cov: [f64; 9],
        gyr: &Vec3<f64>,
        acc: Option<&Vec3<f64>>,
    ) -> Result<Vec<u8>> {
        // A missing or non-finite vector: zeros with "no estimate" (−1) in its covariance.
        let vec_cov = |v: Option<&Vec3<f64>>| match v {
            Some(v) if v.iter().all(|x| x.is_finite()) => (v.into(), [0.0; 9]),
            _ => ((&Vec3::<f64>::zeros()).into(), NO_ESTIMATE),
        };
        let (angular_velocity, angular_velocity_covariance) = vec_cov(Some(gyr));
        let (linear_acceleration, linear_acceleration_covariance) = vec_cov(acc);
        let m = Imu {
            header: Header {
                stamp: Time::from_seconds(t_s),
                frame_id: "body".into(),
            },
            orientation: q.map_or(Quaternion::IDENTITY, q_of),
            orientation_covariance: cov,
            angular_velocity,
            angular_velocity_covariance,
            linear_acceleration,
            linear_acceleration_covariance,
        };
        to_cdr(&m).map_err(|e| anyhow!("cannot encode an Imu message: {e}"))
    }

    fn transform_json(t_s: f64, parent: &str, child: &str, q: &Quat<f64>) -> Vec<u8> {
        let Time { sec, nanosec: nsec } = Time::from_seconds(t_s);
        let [w, x, y, z] = quat_to_wxyz(q);
        serde_json::json!({
            "timestamp": {"sec": sec, "nsec": nsec},
            "parent_frame_id": parent,
            "child_frame_id": child,
            "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
            "rotation": {"x": x, "y": y, "z": z, "w": w},
        })
        .to_string()
        .into_bytes()
    }

    /// One output row: `/attitude/estimate` always, `/attitude/imu` and `/attitude/transform`
    /// when the row had a sample.
    pub fn estimate(&mut self, r: &McapRow<'_>) -> Result<()> {
        let v = &r.values;
        let num = |x: f64| {
            if x.is_finite() {
                serde_json::json!(x)
            } else {
                serde_json::Value::Null
            }
        };
        let row = serde_json::json!({
            "t": num(v[0]), "q_w": num(v[1]), "q_x": num(v[2]), "q_y": num(v[3]), "q_z": num(v[4]),
            "roll_deg": num(v[5]), "pitch_deg": num(v[6]), "yaw_deg": num(v[7]),
            "sigma_tilt_deg": num(v[8]), "sigma_heading_deg": num(v[9]), "status": r.status,
        });
        self.write(self.estimate, r.t_s, row.to_string().as_bytes())?;
        if let Some((gyr, acc)) = &r.input {
            let cov = orientation_covariance(r.sigma_rad);
            let m = Self::imu_message(r.t_s, Some(&r.q_nav_body), cov, gyr, acc.as_ref())?;
            self.write(self.imu, r.t_s, &m)?;
            let tf = Self::transform_json(r.t_s, self.nav_frame, "body", &r.q_nav_body);
            self.write(self.transform, r.t_s, &tf)?;
        }
        Ok(())
    }

    /// One of the flight log's own IMU samples (`/log/imu`).
    pub fn log_imu(&mut self, t_s: f64, gyr: &Vec3<f64>, acc: &Vec3<f64>) -> Result<()> {
        let Some(ch) = self.log_imu else {
            return Ok(());
        };
        let m = Self::imu_message(t_s, None, NO_ESTIMATE, gyr, Some(acc))?;
        self.write(ch, t_s, &m)
    }

    /// One sample of the flight log's reference attitude (`/log/reference`), `q_nav_body` in
    /// the output's navigation frame.
    pub fn reference(&mut self, t_s: f64, q_nav_body: &Quat<f64>) -> Result<()> {
        let Some(ch) = self.reference else {
            return Ok(());
        };
        let tf = Self::transform_json(t_s, self.nav_frame, "body_reference", q_nav_body);
        self.write(ch, t_s, &tf)
    }

    /// Completes the file (summary, index) and moves it to its path.
    pub fn finish(mut self) -> Result<()> {
        if let Some(mut w) = self.w.take() {
            w.finish()
                .map_err(|e| anyhow!("cannot write {}: {e}", self.path.display()))?;
            drop(w);
        }
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

impl Drop for McapOut {
    fn drop(&mut self) {
        if self.w.is_some() {
            self.w = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
