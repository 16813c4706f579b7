//! Filter-parameter files (`attitude run --params FILE`, Python's `params_file=`): TOML with one
//! section per filter, each key a field of the filter's Rust parameters (serde names = the Rust
//! field names, units in the names; the embedded `CommonParams` and `SensorLimits` fields sit
//! in the filter's section as they do in the Python keywords).
//!
//! ```toml
//! [robust]                      # RobustParams
//! tau_acc_s = 4.0
//! bias_rw_rad_s_sqrt_s = 2e-5
//! use_mag = false               # a CommonParams field
//!
//! [mahony]                      # MahonyParams
//! kp = 1.5
//!
//! [madgwick]                    # MadgwickParams
//! beta_rad_s = 0.05
//!
//! [offline]                     # SmootherParams (`run --offline`)
//! gyr_noise_rad_s_sqrt_hz = 1.1e-4
//!
//! [gyr]                         # noise figures of `attitude noise -o`: read by no filter
//! arw_rad_s_sqrt_hz = [1.1e-4, 1.0e-4, 1.1e-4]
//! ```
//!
//! A filter's parameters are its Rust defaults with the section's keys on top (and the command
//! line's flags on top of those, in the CLI). A key that is not a field of the section's
//! parameters, a section that is no filter's, a key outside a section or a value of the wrong
//! type is an error naming the file, the section and the key. `[gyr]` and `[acc]` (what
//! `attitude noise -o` writes beside the filter sections) are accepted and read by nothing. A
//! field that is an `Option` (e.g. `acc_rejection_m_s2`) is set by a number; TOML has no
//! "none", so such a field is turned off on the command line, not in the file. The values are
//! validated where the filter is built (`Params::validate`, naming the field).

use anyhow::{anyhow, bail, Context, Result};
use attitude::filter::madgwick::MadgwickParams;
use attitude::filter::mahony::MahonyParams;
use attitude::filter::robust::RobustParams;
use attitude::filter::smoother::SmootherParams;
use attitude::Real;
use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// The sections of a parameter file that belong to no filter: the noise figures of
/// `attitude noise -o`.
pub const NOISE_SECTIONS: [&str; 2] = ["gyr", "acc"];

/// The filter sections, in the order the messages list them.
pub const FILTER_SECTIONS: [&str; 4] = ["robust", "mahony", "madgwick", "offline"];

/// A precision the parameter files can be read in (`f32`, `f64`).
pub trait FileReal: Real + Serialize + DeserializeOwned {}
impl<T: Real + Serialize + DeserializeOwned> FileReal for T {}

/// A parameter struct that a file section describes.
pub trait Section: Default + Serialize + DeserializeOwned {
    /// The section's name.
    const NAME: &'static str;
    /// Its fields that no longer do anything, each with a note: accepted, ignored, and warned
    /// about by the front ends ([`ParamsFile::deprecations`], Python's `DeprecationWarning`).
    const DEPRECATED: &'static [(&'static str, &'static str)] = &[];
}

impl<T: FileReal> Section for RobustParams<T> {
    const NAME: &'static str = "robust";
    const DEPRECATED: &'static [(&'static str, &'static str)] = RobustParams::<T>::DEPRECATED;
}
impl<T: FileReal> Section for MahonyParams<T> {
    const NAME: &'static str = "mahony";
}
impl<T: FileReal> Section for MadgwickParams<T> {
    const NAME: &'static str = "madgwick";
}
impl Section for SmootherParams {
    const NAME: &'static str = "offline";
}

/// The field names of `P` (its serde form, flattened blocks included, fields whose default is
/// `None` too).
pub fn field_names<P: Section>() -> Vec<String> {
    match serde_json::to_value(P::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// The known name nearest to `key` by edit distance, when it is close (at most a third of the
/// key's length away).
fn closest<'a>(key: &str, known: &'a [String]) -> Option<&'a str> {
    let dist = |a: &str, b: &str| {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for j in 0..b.len() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != b[j]))
                    .min(row[j] + 1)
                    .min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    };
    known
        .iter()
        .map(|k| (dist(key, k), k.as_str()))
        .min()
        .filter(|(d, _)| *d <= key.chars().count().div_ceil(3))
        .map(|(_, k)| k)
}

/// A loaded parameter file: its sections, each key checked against its parameters.
#[derive(Clone, Debug)]
pub struct ParamsFile {
    /// Where it was read from (for messages).
    pub path: PathBuf,
    sections: toml::Table,
}

impl ParamsFile {
    /// Reads and checks `path` (see the [module docs](self)).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the parameter file {}", path.display()))?;
        Self::parse(&text, path)
    }

    /// Checks the text of a parameter file (`path` names it in messages).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc: toml::Table = text
            .parse()
            .map_err(|e| anyhow!("{}: not a TOML file: {e}", path.display()))?;
        let mut sections = toml::Table::new();
        for (name, value) in doc {
            let toml::Value::Table(t) = value else {
                bail!(
                    "{}: `{name}` is outside a section; put the filter's parameters under \
                     [robust], [mahony], [madgwick] or [offline]",
                    path.display()
                );
            };
            if NOISE_SECTIONS.contains(&name.as_str()) {
                continue;
            }
            let known = match name.as_str() {
                "robust" => field_names::<RobustParams<f64>>(),
                "mahony" => field_names::<MahonyParams<f64>>(),
                "madgwick" => field_names::<MadgwickParams<f64>>(),
                "offline" => field_names::<SmootherParams>(),
                _ => bail!(
                    "{}: unknown section [{name}]; the sections are [{}] (and [gyr], [acc]: \
                     noise figures, read by no filter)",
                    path.display(),
                    FILTER_SECTIONS.join("], [")
                ),
            };
            if let Some(key) = t.keys().find(|k| !known.contains(k)) {
                let hint = closest(key, &known)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                bail!(
                    "{}: [{name}] has no parameter `{key}`{hint}; its parameters are: {}",
                    path.display(),
                    known.join(", ")
                );
            }
            sections.insert(name, toml::Value::Table(t));
        }
        let file = Self {
            path: path.to_path_buf(),
            sections,
        };
        // Types: every section deserializes (in f64; f32 reads the same TOML).
        file.get::<RobustParams<f64>>()?;
        file.get::<MahonyParams<f64>>()?;
        file.get::<MadgwickParams<f64>>()?;
        file.get::<SmootherParams>()?;
        Ok(file)
    }

    /// The keys the file sets in `P`'s section.
    pub fn keys<P: Section>(&self) -> Vec<String> {
        match self.sections.get(P::NAME) {
            Some(toml::Value::Table(t)) => t.keys().cloned().collect(),
            _ => Vec::new(),
        }
    }

    /// A warning for each deprecated key ([`Section::DEPRECATED`]) the file sets in `P`'s
    /// section: "FILE: [robust] acc_gate_ref_tau_s is deprecated: NOTE".
    pub fn deprecated_in<P: Section>(&self) -> Vec<String> {
        self.keys::<P>()
            .iter()
            .filter_map(|k| P::DEPRECATED.iter().find(|(name, _)| name == k))
            .map(|(name, note)| {
                format!(
                    "{}: [{}] {name} is deprecated: {note}",
                    self.path.display(),
                    P::NAME
                )
            })
            .collect()
    }

    /// [`ParamsFile::deprecated_in`] over every filter section.
    pub fn deprecations(&self) -> Vec<String> {
        let mut w = self.deprecated_in::<RobustParams<f64>>();
        w.extend(self.deprecated_in::<MahonyParams<f64>>());
        w.extend(self.deprecated_in::<MadgwickParams<f64>>());
        w.extend(self.deprecated_in::<SmootherParams>());
        w
    }

    /// `P`'s Rust defaults with the file's section on top (the defaults when it has none).
    pub fn get<P: Section>(&self) -> Result<P> {
        let Some(section) = self.sections.get(P::NAME) else {
            return Ok(P::default());
        };
        section.clone().try_into::<P>().map_err(|e| {
            anyhow!(
                "{}: [{}]: {}",
                self.path.display(),
                P::NAME,
                e.to_string().trim().replace('\n', " ")
            )
        })
    }
}

/// `P` from an optional parameter file: the file's section over the defaults, or the defaults.
pub fn load_or_default<P: Section>(path: Option<&Path>) -> Result<P> {
    match path {
        Some(p) => ParamsFile::load(p)?.get::<P>(),
        None => Ok(P::default()),
    }
}
