//! Configuration errors. Run-time faults are not errors: they are [`crate::Fault`] values
//! reported in [`crate::ControlOutput::stop`].

use thiserror::Error;

/// A configuration the controller refuses. Every variant names the offending field and says
/// what would be valid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// The control period must be finite and strictly positive.
    #[error("control period must be a finite duration > 0 s, got {0} s")]
    BadPeriod(f64),
    /// The low-pass cutoff must lie strictly between 0 and the Nyquist frequency (with margin).
    #[error("low-pass cutoff must be in (0, {max_hz}) Hz for this period, got {got_hz} Hz")]
    BadCutoff { got_hz: f64, max_hz: f64 },
    /// A parameter that must be finite and >= 0 (a gain, a damping, a threshold...).
    #[error("`{field}` must be finite and >= 0, got {value}")]
    Negative { field: &'static str, value: f64 },
    /// A parameter that must be finite and > 0 (a speed limit, a mass, a period...).
    #[error("`{field}` must be finite and > 0, got {value}")]
    NonPositive { field: &'static str, value: f64 },
    /// A parameter that is NaN or infinite.
    #[error("`{field}` must be finite, got {value}")]
    NonFinite { field: &'static str, value: f64 },
    /// A pose (task frame, TCP offset) with non-finite components.
    #[error("`{0}` must be a finite pose")]
    NonFinitePose(&'static str),
    /// Contact hysteresis needs `threshold_on > threshold_off`.
    #[error("contact hysteresis needs threshold_on ({on} N) > threshold_off ({off} N) >= 0")]
    BadHysteresis { on: f64, off: f64 },
    /// Stiffness range for gain scheduling needs `0 < min <= max`.
    #[error("`{field}` stiffness range needs 0 < min <= max, got [{min}, {max}]")]
    BadStiffnessRange {
        field: &'static str,
        min: f64,
        max: f64,
    },
    /// The approach (free-space) speed may not exceed the in-contact speed limit.
    #[error("axis {axis}: approach speed {approach} exceeds the speed limit {max}")]
    ApproachFasterThanLimit {
        axis: usize,
        approach: f64,
        max: f64,
    },
    /// The virtual mass-spring-damper of an admittance axis would be unstable or badly
    /// resolved at this period (semi-implicit Euler needs omega_n*dt <= 0.5 and D*dt/M <= 1).
    #[error(
        "axis {axis}: admittance M={mass}, D={damping}, K={stiffness} is not resolved at dt={period} s \
         (need sqrt(K/M)*dt <= 0.5 and D*dt/M <= 1: raise M or lower K, D)"
    )]
    UnstableAdmittance {
        axis: usize,
        mass: f64,
        damping: f64,
        stiffness: f64,
        period: f64,
    },
    /// A direction vector (displacement stop condition) that has zero length.
    #[error("`{0}` must be a non-zero, finite direction")]
    ZeroDirection(&'static str),
    /// A parameter outside its valid interval.
    #[error("`{field}` must be in {valid}, got {value}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        valid: &'static str,
    },
    /// `force_reached` needs at least one [`crate::AxisMode::Force`] axis.
    #[error("stop.force_reached needs at least one axis in Force mode")]
    NoForceAxis,
    /// An operation that needs a configured task was called while the controller is idle.
    #[error("no force task is configured (call `configure` first)")]
    NotConfigured,
    /// An operation that needs a non-force axis was given another mode.
    #[error("axis {0:?} is not in Force mode; its force setpoint cannot be changed")]
    NotForceAxis(crate::Axis),
}

pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NonFinite { field, value })
    }
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::Negative { field, value })
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::NonPositive { field, value })
    }
}
