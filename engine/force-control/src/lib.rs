//! `force-control`: the shared position-based explicit force controller (paper, Section III-E).
//!
//! The commanded pose is the reference plus a perturbation driven by the force error,
//! `ẋ_f = kp·f_e + kv·ḟ_e`, integrated once per control period, with per-axis selection in a
//! task frame (hybrid force/position), an admittance mode, saturations, contact detection with
//! hysteresis and stop conditions. Its input is compensated: bias and end-effector gravity are
//! removed ([`WrenchCompensator`]), then the wrench is low-passed ([`Butterworth2`]) and
//! differentiated ([`Differentiator`]).
//!
//! Pure and deterministic: time comes in as `now`, nothing reads a clock, spawns a thread or
//! allocates in [`ForceController::update`]. Bad configuration is a [`ConfigError`]; bad input
//! at run time is a [`Fault`] that stops the controller and holds the last safe pose.
//!
//! See `docs/force-control.md` for the equations, the gain choice and the measured figures.

mod compensation;
mod controller;
mod dynamics;
mod error;
mod filter;
mod motion;
mod task;

pub use compensation::{
    CompensationModel, Payload, STANDARD_GRAVITY, SensorRange, WrenchCompensator, pose_is_finite,
    wrench_is_finite,
};
pub use controller::{
    ControlOutput, ControlState, Fault, ForceController, Phase, StopReason, apply_perturbation,
};
pub use dynamics::{
    INERTIAL_PARAMETERS, InertialParameters, PARAMETER_NAMES, Regressor, SensorMotion, regressor,
};
pub use error::ConfigError;
pub use filter::{Butterworth2, Differentiator, MAX_CUTOFF_FRACTION};
pub use motion::{MOTION_DERIVATIVE_TAU, MOTION_FILTER_HZ, MOTION_REST_AFTER, MotionEstimator};
pub use task::{
    AXIS_NAMES, AdaptiveGains, Admittance, Axis, AxisMode, ContactDetection, ControllerConfig,
    DisplacementReached, DropAmount, DropReference, ForceDrop, ForceGains, ForceReached, ForceTask,
    Limits, StiffnessRange, StopConditions,
};
