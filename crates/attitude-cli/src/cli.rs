//! Command-line arguments (clap derive).

use crate::io::InputOptions;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Attitude estimation from IMU logs: simulate, integrate and evaluate.
#[derive(Debug, Parser)]
#[command(name = "attitude", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The command line as parsed: [`Cli`] with the tuning options' defaults from the Rust
/// defaults in `run`'s help ([`crate::registry::Tuning::show_defaults`]).
pub fn command() -> clap::Command {
    <Cli as clap::CommandFactory>::command()
        .mut_subcommand("run", crate::registry::Tuning::show_defaults)
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a synthetic IMU log with exact ground truth.
    Simulate(SimulateArgs),
    /// Gyro-only attitude propagation with one attitude-update method.
    Integrate(IntegrateArgs),
    /// Compare estimated attitudes with a ground truth (BROAD's metric).
    Eval(EvalArgs),
    /// Run an orientation filter (gyro + accelerometer [+ magnetometer]) over a log or a folder.
    Run(RunArgs),
    /// Plot roll, pitch, yaw and the error angle of estimates against the truth (PNG or SVG).
    Plot(PlotArgs),
    /// ns per filter update on a log's samples (or a seeded simulated flight), f32 and f64,
    /// 6D and 9D, as CSV: filter,precision,mode,ns_per_update.
    Bench(BenchArgs),
    /// The main demo: a simulated quadcopter flight, every filter and method, an error table
    /// and a plot. Needs no input files.
    Demo(DemoArgs),
    /// What a flight log (PX4 ULog, ArduPilot DataFlash, ROS 2 bag) holds: topics, instances,
    /// counts, rates, duration, and which streams `run` would use.
    Info(InfoArgs),
    /// Estimate sensor calibration from a log (gyro bias at rest, magnetometer hard and soft
    /// iron, accelerometer bias and matrix from rest orientations) and write it as TOML.
    Calibrate(CalibrateArgs),
    /// A flight log's IMU and magnetometer samples (converted to FLU, SI, µT) as a FORMAT.md CSV.
    Export(ExportArgs),
    /// Sensor noise of a static log: overlapping Allan deviation of each gyro and accelerometer
    /// axis, the angle/velocity random walk, bias instability and rate random walk with their
    /// confidence, a log-log plot, and a TOML file of the figures and the filter parameters they
    /// imply (read by `run --params`).
    Noise(NoiseArgs),
}

/// `attitude noise`.
#[derive(Debug, Args)]
#[command(after_long_help = NOISE_HELP)]
pub struct NoiseArgs {
    /// Static logs of one sensor (CSV or flight logs), pooled: each contributes its own
    /// segments (runs without gaps), all at one sample rate.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Write the noise figures and the implied filter parameters here (TOML).
    #[arg(short, long, value_name = "NOISE.toml")]
    pub output: Option<PathBuf>,
    /// Draw the Allan deviation, log-log (`.png` or `.svg`).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the curves as CSV: sensor,axis,cluster_size,tau_s,adev,rel_error,clusters.
    #[arg(long, value_name = "FILE.csv")]
    pub curve: Option<PathBuf>,
    /// Use only the rest segments of the logs (found as `calibrate` finds them: 0.5-s blocks
    /// with a gyro spread below 0.02 rad/s and an accelerometer spread below 0.2 m/s², at least
    /// 1 s long), for logs that are not static throughout.
    #[arg(long)]
    pub rest: bool,
    /// Cluster sizes per decade of τ.
    #[arg(long, default_value_t = 10)]
    pub per_decade: usize,
    /// Input format options (CSV).
    #[command(flatten)]
    pub input_opts: InputOptions,
    /// Flight-log stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
}

const NOISE_HELP: &str = "\
Overlapping Allan deviation (IEEE Std 952-1997 Annex C; El-Sheimy, Hou & Niu, IEEE TIM 57(1),
2008) of each axis, cluster sizes on a logarithmic grid, the mean of each segment removed.
Read off the curve (only points with at least ~6.5 independent clusters, error <= 30 %):
  ARW / VRW N      the line of slope -1/2 through the points whose slope is within 0.1 of it, at 1 s
  bias instab. B   the curve's minimum / 0.664 (an upper bound while the curve still falls)
  RRW K            the line of slope +1/2 likewise, at 3 s (else an upper bound, printed with <=)
+- is the 1-sigma relative error 1/sqrt(2(N/m - 1)) of the points used (N samples, clusters of m).
The TOML (-o) has [gyr] arw_rad_s_sqrt_hz, bias_instability_rad_s, rrw_rad_s2_sqrt_hz, [acc]
vrw_m_s2_sqrt_hz, bias_instability_m_s2, rrw_m_s3_sqrt_hz (each [x, y, z]; nan where not
determined), their errors, and the implied [robust] and [offline] parameters (docs/cli.md).";

/// `attitude export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The flight log.
    pub input: PathBuf,
    /// The CSV to write (`.gz` → gzip, `-` → stdout).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Flight-log stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
}

/// `attitude calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A flight log, or a CSV log (FORMAT.md columns; mag read into µT by `--mag-unit`).
    pub input: PathBuf,
    /// The calibration file to write (TOML).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Input format options (CSV).
    #[command(flatten)]
    pub input_opts: InputOptions,
    /// Flight-log stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
}

/// `attitude info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The flight log (`.ulg`, `.bin`, `.mcap`, or a ROS 2 bag folder); format found by content.
    pub input: PathBuf,
    /// Stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
    /// The mountings `run` would apply (said in the report).
    #[command(flatten)]
    pub mounting: crate::io::pipeline::MountingOptions,
    /// The declination `eval` would use (shown with its source): as `eval --declination-deg`.
    #[arg(long, allow_hyphen_values = true)]
    pub declination_deg: Option<f64>,
    /// The position and date for the World Magnetic Model (as `eval`'s).
    #[command(flatten)]
    pub geo: crate::io::wmm::GeoArgs,
}

/// The navigation frame of output attitudes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum NavArg {
    /// x east, y north, z up (the ground truth's frame in FORMAT.md).
    #[default]
    Enu,
    /// x north, y east, z down (q_ned_body = q_ned_enu ⊗ q_enu_body; body axes unchanged).
    Ned,
}

impl From<NavArg> for attitude::rotation::NavFrame {
    fn from(n: NavArg) -> Self {
        match n {
            NavArg::Enu => attitude::rotation::NavFrame::Enu,
            NavArg::Ned => attitude::rotation::NavFrame::Ned,
        }
    }
}

/// The format of `attitude run`'s output file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// `attitude run`'s CSV columns.
    Csv,
    /// MCAP for Foxglove Studio and ROS 2 tools: `sensor_msgs/Imu` with the estimate, the
    /// input and the covariance of its σ, `foxglove.FrameTransform` (docs/cli.md, "MCAP output").
    Mcap,
}

/// `attitude run`.
#[derive(Debug, Args)]
#[command(after_long_help = RUN_HELP)]
pub struct RunArgs {
    /// The filter; `default` is the most accurate online filter of the project.
    #[arg(long, short, value_enum, default_value = "default")]
    pub filter: crate::registry::FilterName,
    /// Filter tuning.
    #[command(flatten)]
    pub tuning: crate::registry::Tuning,
    /// Navigation frame of the output attitude.
    #[arg(long, value_enum, default_value = "enu")]
    pub nav: NavArg,
    /// Offline (whole-log) estimation: a fixed-interval smoother over attitude, gyro bias
    /// and velocity (docs/offline.md), with the robust filter's rest and magnetic-disturbance
    /// flags and the magnetometer latency estimated from the log (printed; `--mag-delay-s`
    /// overrides it). Keeps the whole log in memory (about 0.6 kB per row: 35 MB for a 56 000-row
    /// log at 286 Hz). On a flight log the magnetometer goes with the next IMU row (docs/cli.md, flight
    /// logs).
    #[arg(long)]
    pub offline: bool,
    /// With `--offline`: the smoother's velocity bound in motion, m/s (the 1σ of the
    /// navigation-frame velocity averaged over 1 s; `SmootherParams::vel_sigma_m_s`). The default,
    /// 0.5 m/s, is for handheld and lab motion (BROAD); a vehicle that moves at several m/s for
    /// seconds needs about its own speed, e.g. 5 for a multirotor flight (docs/offline.md, "The
    /// velocity bound").
    #[arg(long, value_name = "M_S", requires = "offline")]
    pub offline_vel_sigma_m_s: Option<f64>,
    /// Do not use the log's GNSS velocity and airspeed. By default (online) they aid the
    /// filter: the body's acceleration they give is removed from the specific force before the
    /// inclination correction, each GNSS fix at its time of validity (docs/vehicles.md,
    /// "GNSS and airspeed aiding"). A log without them runs the same either way.
    #[arg(long)]
    pub no_aiding: bool,
    /// Input IMU log (`.csv`, `.csv.gz`, or a flight log: ULog, DataFlash, ROS 2 bag), or a
    /// folder of logs (processed in parallel; flight logs found by content, output
    /// `<name>.csv`, e.g. `flight.ulg` → `flight.ulg.csv`); or a live input of CSV lines: `-`
    /// (standard input), `udp://HOST:PORT` (datagrams received on exactly that address),
    /// `tcp://HOST:PORT` (a connection to a sender), a growing file with --follow; each output
    /// row is written and flushed as soon as it is computed, Ctrl-C or the end of the stream
    /// ends the run with the output complete (docs/cli.md, "Live inputs").
    pub input: PathBuf,
    /// Follow a growing CSV file: read it to its end, then the rows appended to it, until
    /// Ctrl-C (a live input).
    #[arg(long)]
    pub follow: bool,
    /// The `udp://HOST:PORT` input carries MAVLink (1 or 2) from a live autopilot:
    /// HIGHRES_IMU, SCALED_IMU/2/3 or RAW_IMU, with their units, FRD turned to FLU
    /// (docs/cli.md, "MAVLink").
    #[arg(long)]
    pub mavlink: bool,
    /// Output file (`.gz` → gzip, `-` → stdout), or a folder when the input is a folder.
    /// Columns: t,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg,sigma_tilt_deg,sigma_heading_deg,status
    /// (the 1σ of inclination and heading, degrees, from the robust filter and `--offline`; NaN
    /// for filters without an uncertainty model).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The output's format; default by -o's name: `.mcap` → mcap (`sensor_msgs/Imu` with the
    /// estimate, its input and the covariance of its σ, a `foxglove.FrameTransform`, and a
    /// flight log's own IMU and reference attitude; docs/cli.md, "MCAP output"), else csv.
    #[arg(long, value_enum)]
    pub format: Option<OutputFormat>,
    /// Folder input: worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Input format options.
    #[command(flatten)]
    pub input_opts: InputOptions,
    /// Flight-log stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
    /// Apply a calibration file (from `attitude calibrate`) to every sample first.
    #[arg(long, value_name = "CALIB.toml")]
    pub calibration: Option<PathBuf>,
    /// The sensors' mounting in the body (applied after the calibration).
    #[command(flatten)]
    pub mounting: crate::io::pipeline::MountingOptions,
}

const RUN_HELP: &str = "\
One output row per input row. dt of row k is t_k − t_(k−1) (row 0: t_1 − t_0); the filter
initializes its attitude from the first valid accelerometer (+ magnetometer) sample.
The status column lists what the filter did with the row, joined by '|' (what the default
filter, robust, does; mahony and madgwick where they differ):
  gyr, acc, mag          the sensor was used
  gyr_invalid            gyro missing/NaN: the last valid rate is extrapolated over the row
                         (mahony, madgwick: attitude held)
  gyr_saturated          gyro at its full scale (--gyr-range-dps): the rate is unknown, the
                         last valid rate is extrapolated and a recovery starts
  acc_invalid, acc_zero  accelerometer missing/NaN or (near) zero: skipped
  acc_saturated          accelerometer (or magnetometer) at its full scale (--acc-range-g):
                         skipped
  acc_rejected           linear acceleration, skipped: |‖a‖ − g| above --acc-rejection-m-s2
                         (off by default), or robust's accelerometer gate (sustained linear
                         acceleration the gyro does not confirm; --no-acc-gate turns it off)
  mag_invalid, mag_zero  magnetometer missing/NaN, or (near) zero or (nearly) parallel to
                         gravity: skipped
  mag_rejected           magnetometer judged disturbed (norm or dip off its reference): skipped
  rest                   rest detected (gyro and accelerometer steady): the gyro bias is learned
                         (robust only)
  recovering             after a clipped gyro or a data gap that left the attitude uncertain:
                         the accelerometer and magnetometer correct with raised gains
  dt_invalid             dt NaN, below 1 µs or above 1 s (robust: its max_dt_s), or the row's
                         time missing or not after the previous valid time: row rejected, state
                         unchanged, the previous valid time kept
  row_invalid            the row has another number of cells than the header: no value used,
                         attitude held (a row-level status of the CLI, printed alone)
  init                   this row initialized the attitude
With GNSS velocity or airspeed in the input (online, unless --no-aiding), the row also lists
what the aiding did:
  gnss                   the specific force was corrected with a GNSS reference
  gnss_update            a GNSS fix was matched at its time of validity on this row
  airspeed               the centripetal term from airspeed was removed (no fresh GNSS)
  gnss_stale             the GNSS reference is too old (an outage): not used
  gnss_rejected          a fix failed the jump gate; gnss_reset: the GNSS history restarted
  gnss_delay_suspect     the fixes do not fit the GNSS delay (--gnss-delay-s)
  gnss_invalid           a fix was non-finite or out of order; gnss_history_short: its window
                         was older than the kept IMU history
  gnss_resumed           first GNSS-corrected row after an outage (the tilt may be re-levelled)
A cell that is not a number is a missing value of its sensor (counted). A summary on stderr counts
each kind of row problem with its first line numbers; --strict makes the first one an error with
file:line:column. The output is written atomically: a failed run leaves no file at -o.
A missing sensor column (e.g. no mag_* in the file) is the same as --no-mag.";

/// `attitude plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Log with the ground truth (q_* columns), or an estimate file when there is no truth.
    pub input: PathBuf,
    /// Estimate files (t,q_w,q_x,q_y,q_z as written by `run` and `integrate`).
    pub estimates: Vec<PathBuf>,
    /// Output picture: `.png` or `.svg`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Title [default: the input file name].
    #[arg(long)]
    pub title: Option<String>,
    /// Flight-log stream selection (INPUT a flight log: its reference is the truth; without
    /// ESTIMATES the default filter is run on it).
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
    /// Input format options (apply to INPUT).
    #[command(flatten)]
    pub input_opts: InputOptions,
}

/// `attitude bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The filter to time (`default` is the default filter) [default: every filter].
    #[arg(long, short, value_enum)]
    pub filter: Option<crate::registry::FilterName>,
    /// A log whose samples are timed [default: the seeded simulated flight of `demo`].
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Minimum time of one measurement, seconds.
    #[arg(long, default_value_t = 0.2)]
    pub min_time_s: f64,
    /// Measurements per filter, precision and mode; the best is printed.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// The filters' tuning, the options and names of `run` (`--method rk1`, `--kp`, `--ki`,
    /// `--beta`, `--params FILE`, ...), so that any configuration is timed as it runs.
    /// `--no-mag` times 6D only. Without `--filter`, a filter-specific option (`--kp`) restricts
    /// the timing to the filters it belongs to.
    #[command(flatten)]
    pub tuning: crate::registry::Tuning,
    /// Input format options (apply to --input).
    #[command(flatten)]
    pub input_opts: InputOptions,
}

/// `attitude demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The plot to write (`.png` or `.svg`).
    #[arg(short, long, default_value = "attitude-demo.png")]
    pub output: PathBuf,
    /// Also write the simulated log here (FORMAT.md columns with GNSS velocity, then dth_* and
    /// gnss_delay_s; no GNSS position: the demo's field is not the World Magnetic Model's).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also print the table as CSV on stdout.
    #[arg(long)]
    pub csv: bool,
}

/// `attitude simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The motion.
    #[command(subcommand)]
    pub motion: MotionCmd,
}

/// The simulated motions.
#[derive(Debug, Subcommand)]
pub enum MotionCmd {
    /// Classical coning: the body axis sweeps a cone; rate, increments and attitude in closed form.
    ///
    /// Columns: t, gyr_* (exact rate, rad/s), acc_* (9.81·up in body, m/s²; no linear
    /// acceleration), mag_* (with --mag: (0, 20, −40) µT ENU in body), q_* (exact truth),
    /// dth_* (exact ∫ω dt over the interval ending at the row; row 0: (t0 − 1/R, t0]).
    Coning(ConingArgs),
    /// A fault scenario with exact truth: glitches, saturation, gaps, bad rows,
    /// jitter, linear-acceleration bursts, fast spin, vibration, gyro bias.
    ///
    /// Columns: t (the time stamp; NaN in `nan-row`'s bad row, jittered in `jitter-drop`),
    /// gyr_* (rad/s), acc_* (m/s²), mag_* (µT), q_* (exact truth at the true sample time), then
    /// t_true (the true sample time, s) and fault (1 on rows that carry an injected fault).
    /// `--list` prints every scenario's name and duration (the targets the filters are held to
    /// on each: docs/robustness.md).
    Faults(FaultsArgs),
    /// A vehicle flight with exact truth (docs/vehicles.md): IMU, GNSS velocity and position,
    /// airspeed.
    ///
    /// Vehicles: `multirotor` (the demo's 90 s quadcopter flight, 200 Hz), `fixed-wing` (260 s
    /// of coordinated flight in wind: climb, turns, a loiter, S-turns; 100 Hz), `fixed-wing-turn`
    /// (20 m/s, a 60 s coordinated left turn at 0.2 rad/s, 22° bank; 100 Hz), `car` (150 s:
    /// corners, braking, a hill, bumps, a speed bump; 100 Hz). The magnetic field is the World
    /// Magnetic Model's at the origin (`--lat-deg/--lon-deg/--alt-m`, default PX4's simulator
    /// home 47.397742°, 8.545594°, 488 m) on `--date` (default 2026-01-01); stderr gives its
    /// declination for `run --declination-deg`.
    ///
    /// Columns: t, gyr_*, acc_*, mag_* (µT), q_* (exact truth), vel_e, vel_n, vel_u (GNSS
    /// velocity, m/s), vel_sigma_m_s, lat_deg, lon_deg, alt_m (GNSS position), airspeed_m_s
    /// (true airspeed along body x), then dth_* (angle increments) and gnss_delay_s. GNSS and
    /// airspeed cells only on the rows of a new sample, empty elsewhere. With `--gnss-stamp
    /// validity` (the default, FORMAT.md's meaning) a GNSS sample is on the row of its time of
    /// validity and `gnss_delay_s` says when it arrived (`t + gnss_delay_s`: when an online
    /// filter may use it); with `--gnss-stamp arrival` it is on the first row at or after its
    /// arrival, as a logger that stamps on arrival writes it (valid at `t − gnss_delay_s`).
    Flight(Box<FlightArgs>),
}

/// Which row a simulated GNSS sample is written on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GnssStamp {
    /// The row of its time of validity (FORMAT.md).
    Validity,
    /// The first row at or after its arrival (`validity + delay`).
    Arrival,
}

/// `attitude simulate flight`.
#[derive(Debug, Args)]
pub struct FlightArgs {
    /// The vehicle.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(attitude::sim::flight::presets::PRESET_NAMES))]
    pub vehicle: String,
    /// Length, s (default: the vehicle's flight).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// IMU sample rate, Hz (default: the vehicle's, 100 or 200).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// GNSS rate, Hz (default 10; 0: no GNSS).
    #[arg(long)]
    pub gnss_hz: Option<f64>,
    /// GNSS latency, s: a sample valid at t arrives at t + delay (default 0.1).
    #[arg(long)]
    pub gnss_delay_s: Option<f64>,
    /// GNSS velocity white noise, 1σ per axis, m/s (default 0.1; also written as
    /// vel_sigma_m_s).
    #[arg(long)]
    pub gnss_vel_noise_m_s: Option<f64>,
    /// GNSS horizontal position white noise, 1σ per axis, m (default 0.5).
    #[arg(long)]
    pub gnss_pos_noise_m: Option<f64>,
    /// GNSS height white noise, 1σ, m (default 1).
    #[arg(long)]
    pub gnss_alt_noise_m: Option<f64>,
    /// The row a GNSS sample is written on.
    #[arg(long, value_enum, default_value_t = GnssStamp::Validity)]
    pub gnss_stamp: GnssStamp,
    /// Airspeed rate, Hz (default: 20 for the fixed-wing, none for the others; 0: none).
    #[arg(long)]
    pub airspeed_hz: Option<f64>,
    /// Airspeed white noise, 1σ, m/s (default 0.3).
    #[arg(long)]
    pub airspeed_noise_m_s: Option<f64>,
    /// Constant wind `east,north,up`, m/s (default: the vehicle's; the fixed-wing's is 3,2,0).
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    pub wind_enu_m_s: Option<Vec<f64>>,
    /// The Earth's field `east,north,up` in µT instead of the World Magnetic Model's.
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    pub mag_enu_ut: Option<Vec<f64>>,
    /// The origin of the flight and the World Magnetic Model's date.
    #[command(flatten)]
    pub geo: crate::io::wmm::GeoArgs,
    /// Output file (`.csv`, or `.csv.gz` for gzip; `-` for stdout).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `attitude simulate faults`.
#[derive(Debug, Args)]
pub struct FaultsArgs {
    /// Scenario name (see `--list`).
    #[arg(long, required_unless_present = "list")]
    pub scenario: Option<String>,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Output file (`.csv`, or `.csv.gz` for gzip; `-` for stdout).
    #[arg(short, long, required_unless_present = "list")]
    pub output: Option<PathBuf>,
    /// Print the scenarios (name, duration) and exit.
    #[arg(long)]
    pub list: bool,
}

/// `attitude simulate coning`.
#[derive(Debug, Args)]
pub struct ConingArgs {
    /// Cone half angle, degrees.
    #[arg(long)]
    pub half_angle_deg: f64,
    /// Coning frequency, Hz.
    #[arg(long)]
    pub freq_hz: f64,
    /// Sample rate, Hz.
    #[arg(long)]
    pub rate_hz: f64,
    /// Duration, seconds (samples at t = k/R for k = 0 ..= floor(T·R)).
    #[arg(long)]
    pub duration_s: f64,
    /// Add magnetometer columns.
    #[arg(long)]
    pub mag: bool,
    /// Output file (`.csv`, or `.csv.gz` for gzip; `-` for stdout).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Coning-compensation family for `--method rotvec`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FamilyArg {
    /// Coefficients optimal for pure coning.
    Optimal,
    /// Coefficients from a polynomial (Taylor) rate model.
    Polynomial,
}

/// `attitude integrate`.
#[derive(Debug, Args)]
#[command(after_long_help = INTEGRATE_HELP)]
pub struct IntegrateArgs {
    /// Attitude-update method: rk1, rk1-normalized, rk2, rk4, exp, euler-angles, dcm, rotvec
    /// (also rotvec:N or rotvec:N:optimal|poly).
    #[arg(long, short)]
    pub method: String,
    /// rotvec: samples (gyro intervals) per update, 1..=4 [default: 2].
    #[arg(long)]
    pub samples: Option<u8>,
    /// rotvec: coning-compensation coefficient family [default: optimal].
    #[arg(long, value_enum)]
    pub family: Option<FamilyArg>,
    /// Initial attitude w,x,y,z (default: the ground truth of the first row that has one,
    /// else identity).
    #[arg(long, value_name = "W,X,Y,Z", allow_hyphen_values = true)]
    pub initial: Option<String>,
    /// Ignore dth_* columns: increment methods use the trapezoid rule on the rates.
    #[arg(long)]
    pub ignore_dth: bool,
    /// Input IMU log (`.csv` or `.csv.gz`).
    pub input: PathBuf,
    /// Output file: t,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg (`.gz` → gzip, `-` → stdout).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Input format options.
    #[command(flatten)]
    pub input_opts: InputOptions,
}

const INTEGRATE_HELP: &str = "\
How the gyro data are used:
  Rows k and k+1 bound the interval [t_k, t_(k+1)], dt = t_(k+1) − t_k from the data.
  Rate methods (rk1, rk1-normalized, rk2, euler-angles) step from row k to row k+1 with
  the rates of both rows; rk4 steps from row k to row k+2 with row k+1 as the mid-step.
  Increment methods (exp, dcm, rotvec) use the dth_x,dth_y,dth_z columns when the file has them
  (dth on row k+1 = ∫ω dt over (t_k, t_(k+1)]; the dth of the first row is not used),
  otherwise the trapezoid rule (ω_k + ω_(k+1))/2·dt. rotvec consumes --samples intervals per
  update. One output row per update; the first is the initial attitude at t0.
  A row with a missing gyro value holds the attitude over its update (counted on stderr).
  A row rejected by the row rules (wrong number of cells, time missing or not increasing) is
  skipped; the update over it holds the attitude.
  Rows that do not fill a whole update at the end are reported on stderr, not integrated.
  Rows before the first ground-truth attitude (when it is the initial attitude) are skipped.";

/// 6D or 9D evaluation: the core's [`attitude::metrics::EvalMode`], by its names.
pub use attitude::metrics::EvalMode;

/// `--mode`: `9d` or `6d` (the names of [`EvalMode::as_str`]), with their help.
fn eval_mode_parser() -> impl clap::builder::TypedValueParser<Value = EvalMode> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new([
        PossibleValue::new(EvalMode::NineD.as_str())
            .help("With magnetometer: heading compared as is"),
        PossibleValue::new(EvalMode::SixD.as_str())
            .help("Without magnetometer: one constant heading offset removed first"),
    ])
    .map(|s| EvalMode::from_name(&s).unwrap_or_default())
}

/// `attitude eval`.
#[derive(Debug, Args)]
#[command(after_long_help = EVAL_HELP)]
pub struct EvalArgs {
    /// Estimate file (t,q_w,q_x,q_y,q_z,... as written by `attitude integrate`), or a flight
    /// log (ULog, DataFlash, ROS 2 bag) without --truth: the default filter is run on it and
    /// compared with the log's reference attitude.
    #[arg(required_unless_present = "est_dir")]
    pub est: Option<PathBuf>,
    /// Ground-truth IMU log (q_* columns; movement column optional), or a flight log whose
    /// reference attitude (simulator ground truth, else the onboard estimate) is the truth.
    #[arg(long, conflicts_with = "truth_dir")]
    pub truth: Option<PathBuf>,
    /// Batch: directory of ground-truth logs (`*.csv`, `*.csv.gz`).
    #[arg(long, requires = "est_dir", conflicts_with = "est")]
    pub truth_dir: Option<PathBuf>,
    /// Batch: directory of estimates, one per truth file with the same base name
    /// (`<name>.csv` or `<name>.csv.gz`).
    #[arg(long, requires = "truth_dir")]
    pub est_dir: Option<PathBuf>,
    /// Only evaluate samples with movement = 1 (error when the truth has no movement column).
    /// Default: use the mask when the column exists.
    #[arg(long, conflicts_with = "all_samples")]
    pub movement_only: bool,
    /// Ignore the movement column: evaluate every sample.
    #[arg(long)]
    pub all_samples: bool,
    /// 9d: compare as is; 6d: remove one constant heading offset first.
    #[arg(long, value_parser = eval_mode_parser(), default_value = "9d")]
    pub mode: EvalMode,
    /// Time-matching tolerance, seconds (default: half the truth's local sample interval).
    #[arg(long)]
    pub time_tol_s: Option<f64>,
    /// Time column of the estimate files (name or 0-based position) [default: t].
    #[arg(long, value_name = "COL")]
    pub est_col_t: Option<String>,
    /// Quaternion columns w,x,y,z of the estimate files [default: q_w,q_x,q_y,q_z].
    #[arg(long, value_name = "W,X,Y,Z")]
    pub est_col_q: Option<String>,
    /// Machine-readable CSV on stdout instead of the table.
    #[arg(long)]
    pub csv: bool,
    /// Batch: worker threads (default: available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Input format options (apply to the truth file).
    #[command(flatten)]
    pub input_opts: InputOptions,
    /// Flight-log stream selection.
    #[command(flatten)]
    pub log_opts: crate::io::log::LogOptions,
    /// Flight logs, 9d: magnetic declination, degrees east, turning the estimate (magnetic
    /// north) to the reference's true north [default: the World Magnetic Model at
    /// --lat-deg/--lon-deg or the log's first 3D GNSS fix, on --date or the log's GNSS date,
    /// else the log's parameter (`EKF2_MAG_DECL`, `COMPASS_DEC`), else 0; 0 = none].
    #[arg(long, allow_hyphen_values = true)]
    pub declination_deg: Option<f64>,
    /// Flight logs, 9d: the position and date for the World Magnetic Model's declination
    /// instead of the log's GNSS fix and date.
    #[command(flatten)]
    pub geo: crate::io::wmm::GeoArgs,
}

const EVAL_HELP: &str = "\
Matching: every truth row is matched with the estimate row nearest in time, if it is closer
than half the truth's local sample interval (min of the intervals to its neighbours) or
--time-tol-s; times written by `attitude integrate` match exactly.
Metric (BROAD): e = q_est ⊗ q_gt⁻¹ (reference frame); total 2·acos|e_w|, heading
2·atan|e_z/e_w|, inclination 2·acos√(e_w²+e_z²); RMSE over evaluated samples (movement = 1
when the truth has a movement column; samples without truth or estimate drop out, counted).
6d: the heading offset δ = circular mean of the per-sample signed heading errors 2·atan2(e_z,e_w)
is removed (e ← R_z(−δ) ⊗ e) before total and heading are computed; inclination is unaffected.";
