//! Filter names and construction from command-line tuning: one place that maps `--filter NAME`
//! (and its options) to a filter, so `run`, `demo` and `bench` agree.

use crate::io::pipeline::FilterSpec;
use anyhow::{bail, Result};
use attitude::filter::common::Propagation;
use attitude::filter::madgwick::MadgwickParams;
use attitude::filter::mahony::MahonyParams;
use attitude::filter::robust::RobustParams;
use attitude::filter::{CommonParams, OrientationFilter, SensorLimits};
use attitude::Real;
use clap::ValueEnum;

/// The filters by name: the pipeline's (one list for the CLI and Python).
pub use crate::io::pipeline::FilterName;

/// Propagation method of the filters (`--method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum PropagationArg {
    /// First-order Runge-Kutta (the tutorial's).
    Rk1,
    /// Second-order Runge-Kutta (Heun).
    Rk2,
    /// Fourth-order Runge-Kutta.
    Rk4,
    /// Exponential map, exact for the constant corrected rate (default).
    #[default]
    Exp,
}

impl From<PropagationArg> for Propagation {
    fn from(p: PropagationArg) -> Self {
        match p {
            PropagationArg::Rk1 => Propagation::Rk1,
            PropagationArg::Rk2 => Propagation::Rk2,
            PropagationArg::Rk4 => Propagation::Rk4,
            PropagationArg::Exp => Propagation::Exp,
        }
    }
}

/// Standard gravity, m/s² per g (the unit of `--acc-range-g`; the default range, 16 g, is
/// defined with it too).
const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The help heading of the tuning options.
const H: &str = "Filter tuning";

/// Tuning from the command line; `None` keeps the filter's default.
/// Every number may be negative on the command line (`allow_hyphen_values`), so that an
/// out-of-range value reaches the filter's validation and its `ParamError`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Tuning {
    /// Mahony: proportional gain Kp, 1/s.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub kp: Option<f64>,
    /// Mahony: integral gain Ki, 1/s² (the default is the tutorial's 0.001 per sample at 100 Hz).
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub ki: Option<f64>,
    /// Madgwick: gain β, rad/s.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub beta: Option<f64>,
    /// Ignore the magnetometer (6D): heading from the gyro only (every filter).
    #[arg(long, help_heading = H)]
    pub no_mag: bool,
    /// Attitude-update method inside the filter.
    #[arg(long, value_enum, help_heading = H)]
    pub method: Option<PropagationArg>,
    /// Acceleration rejection: skip the accelerometer when |‖a‖ − g| exceeds this, m/s²
    /// (e.g. 2.0); a negative value turns rejection off.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub acc_rejection_m_s2: Option<f64>,
    /// Magnetic declination, degrees east; heading is then referenced to true north (0:
    /// magnetic north).
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub declination_deg: Option<f64>,
    /// Fast initial convergence for this many seconds after initialization, 0: off (Mahony:
    /// --kp becomes its init_kp, bias learning frozen; Madgwick: β becomes its init_beta_rad_s;
    /// robust: the start-up running mean of the accelerometer lasts at least this long).
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub init_period_s: Option<f64>,
    /// The accelerometer's full scale per axis, g (e.g. 2 for a phone's ±2 g): readings at it
    /// are flagged `acc_saturated` and not used for the inclination; 0 turns the check off
    /// (every filter).
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub acc_range_g: Option<f64>,
    /// The gyro's full scale per axis, °/s (e.g. 250): readings at it are flagged
    /// `gyr_saturated` (the rate is unknown: the filter extrapolates and recovers); 0 turns
    /// the check off (every filter).
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub gyr_range_dps: Option<f64>,
    /// Robust: time constant of the accelerometer low-pass in the almost-inertial frame, s.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub tau_acc_s: Option<f64>,
    /// Robust: time constant of the heading correction from the magnetometer, s.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub tau_mag_s: Option<f64>,
    /// Robust: the magnetometer's latency behind the gyro, s: the starting value (prior) of the
    /// filter's online latency estimate, which takes over as the log shows the latency (its
    /// prior 1σ is `mag_delay_sigma_s`); to keep the latency fixed at this value, set
    /// `mag_delay_sigma_s = 0` in a --params file. `--offline` measures it over the whole log
    /// unless this option gives it.
    #[arg(long, allow_hyphen_values = true, help_heading = H)]
    pub mag_delay_s: Option<f64>,
    /// Deprecated, hidden from the help: the accelerometer gate is on by default, so this flag
    /// only overrides `acc_gate = false` in a `--params` file. Accepted so that older command
    /// lines still run, with a warning on stderr ([`Tuning::deprecations`]).
    #[arg(long, hide = true, conflicts_with = "no_acc_gate")]
    pub acc_gate: bool,
    /// Robust: turn the accelerometer gate off (every specific-force sample goes into the
    /// inclination low-pass, as in VQF).
    #[arg(long, help_heading = "Filter tuning")]
    pub no_acc_gate: bool,
    /// A parameter file (TOML, a section per filter with the Rust field names, e.g.
    /// `[robust] tau_acc_s = 4.0`; the one `attitude noise -o` writes): the filter's parameters
    /// start from its section, the other tuning flags override them (docs/cli.md, "Parameter
    /// files").
    #[arg(long, value_name = "PARAMS.toml", help_heading = H)]
    pub params: Option<std::path::PathBuf>,
}

pub use crate::io::params::FileReal;

/// A default as the help shows it: 6 decimals at most, trailing zeros dropped (`2`, `0.1`).
fn shown(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// The defaults of the tuning options, each as the option's unit shows it, from the filters'
/// Rust defaults (`MahonyParams`, `MadgwickParams`, `RobustParams`, `CommonParams`): the one
/// source of the `[default: …]` of `attitude run --help` ([`Tuning::show_defaults`]).
pub fn tuning_defaults() -> Vec<(&'static str, String)> {
    let m = MahonyParams::<f64>::default();
    let g = MadgwickParams::<f64>::default();
    let r = RobustParams::<f64>::default();
    let c = CommonParams::<f64>::default();
    let range = |x: Option<f64>, unit: f64| x.map_or("off".to_string(), |x| shown(x / unit));
    vec![
        ("kp", shown(m.kp)),
        ("ki", shown(m.ki)),
        ("beta", shown(g.beta_rad_s)),
        (
            "acc_rejection_m_s2",
            c.acc_rejection_m_s2.map_or("off".to_string(), shown),
        ),
        ("declination_deg", shown(c.declination_rad.to_degrees())),
        ("init_period_s", shown(c.init_period_s)),
        (
            "acc_range_g",
            range(c.limits.acc_full_scale_m_s2, STANDARD_GRAVITY_M_S2),
        ),
        (
            "gyr_range_dps",
            range(c.limits.gyr_full_scale_rad_s, core::f64::consts::PI / 180.0),
        ),
        ("tau_acc_s", shown(r.tau_acc_s)),
        ("tau_mag_s", shown(r.tau_mag_s)),
        ("mag_delay_s", shown(r.mag_delay_s)),
    ]
}

impl Tuning {
    /// The options every filter has ([`CommonParams`]) from the command line, the one mapping
    /// for all filters: `--no-mag`, `--declination-deg`, `--acc-rejection-m-s2` (negative: off),
    /// `--init-period-s`, `--method`, `--acc-range-g` and `--gyr-range-dps` (0: no check); the
    /// rest keeps [`CommonParams::default`].
    pub fn common<T: Real>(&self) -> CommonParams<T> {
        self.common_over(CommonParams::default())
    }

    /// [`Tuning::common`] over `d` (a parameter file's values) instead of the defaults.
    pub fn common_over<T: Real>(&self, d: CommonParams<T>) -> CommonParams<T> {
        // A full scale of 0 turns the check off; any other value goes to the validation.
        let range = |x: Option<f64>, unit: f64, default: Option<T>| match x {
            None => default,
            Some(0.0) => None,
            Some(x) => Some(T::lit(x * unit)),
        };
        let limits = SensorLimits {
            acc_full_scale_m_s2: range(
                self.acc_range_g,
                STANDARD_GRAVITY_M_S2,
                d.limits.acc_full_scale_m_s2,
            ),
            gyr_full_scale_rad_s: range(
                self.gyr_range_dps,
                core::f64::consts::PI / 180.0,
                d.limits.gyr_full_scale_rad_s,
            ),
            ..d.limits
        };
        CommonParams {
            limits,
            use_mag: d.use_mag && !self.no_mag,
            declination_rad: self
                .declination_deg
                .map_or(d.declination_rad, |x| T::lit(x.to_radians())),
            acc_rejection_m_s2: match self.acc_rejection_m_s2 {
                None => d.acc_rejection_m_s2,
                Some(x) if x < 0.0 => None,
                Some(x) => Some(T::lit(x)),
            },
            init_period_s: self.init_period_s.map_or(d.init_period_s, T::lit),
            propagation: self.method.map_or(d.propagation, Propagation::from),
            ..d
        }
    }

    /// A filter's parameters before the flags: the `--params` file's section over the Rust
    /// defaults (the defaults without a file).
    pub fn base<P: crate::io::params::Section>(&self) -> Result<P> {
        crate::io::params::load_or_default(self.params.as_deref())
    }

    /// `cmd` (a command that flattens [`Tuning`]) with ` [default: X]` after the help of each
    /// tuning option, X from [`tuning_defaults`] (the Rust defaults), so that the help cannot
    /// drift from the code.
    pub fn show_defaults(cmd: clap::Command) -> clap::Command {
        tuning_defaults().into_iter().fold(cmd, |cmd, (id, value)| {
            cmd.mut_arg(id, |a| {
                let help = a.get_help().map(|h| h.to_string()).unwrap_or_default();
                let a = a.help(format!("{help} [default: {value}]"));
                match a.get_long_help().map(|h| h.to_string()) {
                    Some(long) => a.long_help(format!("{long} [default: {value}]")),
                    None => a,
                }
            })
        })
    }

    /// A warning for each deprecated option given: `--acc-gate` and the deprecated keys of the
    /// `--params` file ([`ParamsFile::deprecations`](crate::io::params::ParamsFile::deprecations)).
    /// Both still work as before; a command prints these once ([`Tuning::warn_deprecations`]).
    pub fn deprecations(&self) -> Result<Vec<String>> {
        let mut w = Vec::new();
        if self.acc_gate {
            w.push(
                "--acc-gate is deprecated: the accelerometer gate is on by default \
                 (--no-acc-gate turns it off); the flag is accepted so that old command lines run"
                    .to_string(),
            );
        }
        if let Some(f) = &self.params {
            w.extend(crate::io::params::ParamsFile::load(f)?.deprecations());
        }
        Ok(w)
    }

    /// Prints [`Tuning::deprecations`] on stderr, one `warning:` line each.
    pub fn warn_deprecations(&self) -> Result<()> {
        for w in self.deprecations()? {
            eprintln!("warning: {w}");
        }
        Ok(())
    }

    /// Refuses the options that belong to another filter than `name` (each filter-specific
    /// option has one owner).
    pub(crate) fn check_owner(&self, name: FilterName) -> Result<()> {
        let owned = [
            ("--kp", self.kp.is_some(), FilterName::Mahony),
            ("--ki", self.ki.is_some(), FilterName::Mahony),
            ("--beta", self.beta.is_some(), FilterName::Madgwick),
            ("--tau-acc-s", self.tau_acc_s.is_some(), FilterName::Robust),
            ("--tau-mag-s", self.tau_mag_s.is_some(), FilterName::Robust),
            (
                "--mag-delay-s",
                self.mag_delay_s.is_some(),
                FilterName::Robust,
            ),
            ("--acc-gate", self.acc_gate, FilterName::Robust),
            ("--no-acc-gate", self.no_acc_gate, FilterName::Robust),
        ];
        match owned
            .iter()
            .find(|(_, given, owner)| *given && *owner != name)
        {
            Some((flag, _, owner)) => bail!(
                "{flag} is an option of the {} filter, not of {}",
                owner.as_str(),
                name.as_str()
            ),
            None => Ok(()),
        }
    }
}

/// The robust filter's parameters from the tuning flags.
pub fn robust_params<T: FileReal>(t: &Tuning) -> Result<RobustParams<T>> {
    t.check_owner(FilterName::Robust)?;
    let d = t.base::<RobustParams<T>>()?;
    Ok(RobustParams {
        tau_acc_s: t.tau_acc_s.map_or(d.tau_acc_s, T::lit),
        tau_mag_s: t.tau_mag_s.map_or(d.tau_mag_s, T::lit),
        mag_delay_s: t.mag_delay_s.map_or(d.mag_delay_s, T::lit),
        acc_gate: t.acc_gate || (d.acc_gate && !t.no_acc_gate),
        common: t.common_over(d.common),
        ..d
    })
}

/// The named filter with the tuning (the `--params` file, then the flags), validated: what
/// `run` hands to the pipeline (`f64`) and [`build`] constructs.
pub fn spec<T: FileReal + 'static>(name: FilterName, t: &Tuning) -> Result<FilterSpec<T>> {
    let name = name.resolve();
    t.check_owner(name)?;
    let spec = match name {
        FilterName::Robust => FilterSpec::Robust(robust_params::<T>(t)?),
        FilterName::Mahony => {
            let d = t.base::<MahonyParams<T>>()?;
            FilterSpec::Mahony(MahonyParams {
                kp: t.kp.map_or(d.kp, T::lit),
                ki: t.ki.map_or(d.ki, T::lit),
                common: t.common_over(d.common),
                ..d
            })
        }
        FilterName::Madgwick => {
            let d = t.base::<MadgwickParams<T>>()?;
            FilterSpec::Madgwick(MadgwickParams {
                beta_rad_s: t.beta.map_or(d.beta_rad_s, T::lit),
                common: t.common_over(d.common),
                ..d
            })
        }
        FilterName::Default => bail!("internal error: `default` did not resolve to a filter"),
    };
    spec.validate().map_err(|e| match &t.params {
        Some(f) => anyhow::anyhow!(
            "{}: {e} (parameters from {} and the flags)",
            name.as_str(),
            f.display()
        ),
        None => anyhow::anyhow!("{}: {e}", name.as_str()),
    })?;
    Ok(spec)
}

/// Builds the named filter in precision `T` (`f64` for `demo`, `f32` and `f64` for `bench`).
pub fn build<T: FileReal + 'static>(
    name: FilterName,
    t: &Tuning,
) -> Result<Box<dyn OrientationFilter<T> + Send>> {
    let spec = spec::<T>(name, t)?;
    spec.build()
        .map_err(|e| anyhow::anyhow!("{}: {e}", name.resolve().as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tuning(args: &[&str]) -> Tuning {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            t: Tuning,
        }
        let argv = std::iter::once("t").chain(args.iter().copied());
        <Cli as clap::Parser>::try_parse_from(argv).unwrap().t
    }

    /// The common options reach every filter through one mapping; robust takes them too.
    #[test]
    fn common_options_map_once_for_every_filter() {
        let t = tuning(&[
            "--declination-deg",
            "12",
            "--no-mag",
            "--acc-rejection-m-s2",
            "2.5",
            "--init-period-s",
            "1.5",
            "--method",
            "rk4",
        ]);
        let c = t.common::<f64>();
        assert_eq!(c.declination_rad, 12f64.to_radians());
        assert!(!c.use_mag);
        assert_eq!(c.acc_rejection_m_s2, Some(2.5));
        assert_eq!(c.init_period_s, 1.5);
        assert_eq!(c.propagation, Propagation::Rk4);
        assert_eq!(robust_params::<f64>(&t).unwrap().common, c);
        for name in FilterName::ALL {
            assert!(build::<f64>(name, &t).is_ok(), "{}", name.as_str());
        }
        let off = tuning(&["--acc-rejection-m-s2", "-1"]);
        assert_eq!(off.common::<f32>().acc_rejection_m_s2, None);
        let r = tuning(&["--acc-range-g", "2", "--gyr-range-dps", "250"]).common::<f64>();
        assert_eq!(r.limits.acc_full_scale_m_s2, Some(2.0 * 9.80665));
        assert_eq!(r.limits.gyr_full_scale_rad_s, Some(250f64.to_radians()));
        let r = tuning(&["--acc-range-g", "0", "--gyr-range-dps", "0"]).common::<f64>();
        assert_eq!(r.limits.acc_full_scale_m_s2, None);
        assert_eq!(r.limits.gyr_full_scale_rad_s, None);
        assert!(build::<f64>(FilterName::Robust, &tuning(&["--acc-range-g", "-2"])).is_err());
        assert_eq!(tuning(&[]).common::<f64>(), CommonParams::default());
    }

    /// A filter-specific option is refused by the other filters, naming its owner; an invalid
    /// common value is refused by every filter with the same parameter name.
    #[test]
    fn options_of_another_filter_and_bad_values_are_refused() {
        let e = build::<f64>(FilterName::Default, &tuning(&["--kp", "3"])).err();
        let e = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("--kp") && e.contains("mahony"), "{e}");
        assert!(build::<f64>(FilterName::Madgwick, &tuning(&["--tau-mag-s", "3"])).is_err());
        assert!(build::<f64>(FilterName::Mahony, &tuning(&["--beta", "0.2"])).is_err());
        let bad = tuning(&["--init-period-s", "-1"]);
        for name in FilterName::ALL {
            let e = build::<f64>(name, &bad).err().map(|e| e.to_string());
            assert!(e.unwrap_or_default().contains("init_period_s"));
        }
    }

    /// The help's defaults are the Rust defaults: every entry names an option of `run` (else
    /// `mut_arg` would panic), and the help shows them ("[default: 2]" for Mahony's kp = 2.0).
    #[test]
    fn help_shows_the_rust_defaults() {
        let cmd = crate::cli::command();
        let run = cmd.find_subcommand("run").expect("run");
        for (id, value) in tuning_defaults() {
            let arg = run
                .get_arguments()
                .find(|a| a.get_id() == id)
                .unwrap_or_else(|| panic!("{id}"));
            let h = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            assert!(h.ends_with(&format!("[default: {value}]")), "{id}: {h}");
        }
        assert_eq!(shown(MahonyParams::<f64>::default().kp), "2");
        assert!(tuning_defaults().contains(&("ki", "0.1".to_string())));
        assert_eq!(
            shown(16.0 * STANDARD_GRAVITY_M_S2 / STANDARD_GRAVITY_M_S2),
            "16"
        );
        assert_eq!(shown(2000f64.to_radians().to_degrees()), "2000");
    }

    /// The accelerometer gate is on by default; `--no-acc-gate` turns it off, `--acc-gate`
    /// (the default since the drift envelope) is still accepted with a deprecation warning, the
    /// two together are refused, and both belong to robust.
    #[test]
    fn acc_gate_flags() {
        assert!(robust_params::<f64>(&tuning(&[])).unwrap().acc_gate);
        assert!(tuning(&[]).deprecations().unwrap().is_empty());
        assert!(tuning(&["--no-acc-gate"])
            .deprecations()
            .unwrap()
            .is_empty());
        let w = tuning(&["--acc-gate"]).deprecations().unwrap();
        assert!(
            w.len() == 1 && w[0].contains("--acc-gate is deprecated"),
            "{w:?}"
        );
        assert!(
            robust_params::<f64>(&tuning(&["--acc-gate"]))
                .unwrap()
                .acc_gate
        );
        assert!(
            !robust_params::<f64>(&tuning(&["--no-acc-gate"]))
                .unwrap()
                .acc_gate
        );
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            t: Tuning,
        }
        let both = ["t", "--acc-gate", "--no-acc-gate"];
        assert!(<Cli as clap::Parser>::try_parse_from(both).is_err());
        let e = build::<f64>(FilterName::Mahony, &tuning(&["--no-acc-gate"])).err();
        assert!(e
            .map(|e| e.to_string())
            .unwrap_or_default()
            .contains("--no-acc-gate"));
    }
}
