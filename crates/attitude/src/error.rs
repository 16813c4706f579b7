//! Errors of construction (parameter validation) and of restoring a saved state. The update path
//! never returns errors: it reports the health of each sample as [`crate::filter::Status`]
//! flags.

/// A filter parameter is out of its valid range. Returned by `Params::validate` and by the
/// filters' `new`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ParamError {
    /// The parameter's field name, e.g. `"kp"`.
    pub name: &'static str,
    /// The offending value (as `f64`; `NaN` shows as NaN).
    pub value: f64,
    /// What the value must satisfy, e.g. `"finite and >= 0"`.
    pub requirement: &'static str,
}

impl ParamError {
    /// A new error for the parameter `name`.
    pub const fn new(name: &'static str, value: f64, requirement: &'static str) -> Self {
        Self {
            name,
            value,
            requirement,
        }
    }
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "invalid parameter `{}` = {}: must be {}",
            self.name, self.value, self.requirement
        )
    }
}

impl core::error::Error for ParamError {}

/// A saved filter state that `set_state` refuses (the restore policy of every filter and front
/// end: [`crate::filter`], "Saving and restoring a state"): it holds a non-finite number, or a
/// quaternion whose norm is off 1 by more than [`crate::filter::common::RESTORE_UNIT_TOL`]. The
/// filter keeps the state it had.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct StateError {
    /// What is wrong with the state.
    pub reason: &'static str,
}

impl StateError {
    /// A state with a NaN or an infinity.
    pub const NON_FINITE: Self = Self {
        reason: "a non-finite number",
    };
    /// A state with a quaternion that is not a rotation.
    pub const NOT_A_ROTATION: Self = Self {
        reason: "a quaternion whose norm is off 1 by more than 1e-3",
    };
}

impl core::fmt::Display for StateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "not a valid saved state: {}", self.reason)
    }
}

impl core::error::Error for StateError {}
