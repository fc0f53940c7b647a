//! `payload-identification`: excitation trajectories for identifying the end-effector's inertial
//! parameters at the wrist sensor (paper, Section III-D; issue 14 §2).
//!
//! - [`motion`]: the sensor frame's motion from the joints' ([`sensor_motion`]), and gravity in
//!   the sensor frame: the inputs of [`force_control::regressor`].
//! - [`excitation`]: the paper's per-joint Fourier series, rest to rest.
//! - [`file`]: its JSON file, `bt-excitation-v1`.

pub mod excitation;
pub mod file;
pub mod motion;

pub use excitation::{
    DEFAULT_BASE_FREQUENCY_HZ, DEFAULT_HARMONICS, FourierTrajectory, JointSample, JointSeries,
    SeriesError,
};
pub use file::{
    ArmDescription, ArmModelName, DesignSummary, ExcitationFile, FORMAT, JointLimitSet, PoseJson,
    TrajectoryFileError,
};
pub use motion::{
    GRAVITY_IN_BASE, gravity_in_sensor, sensor_motion, sensor_on_flange_axis, sensor_velocity,
};
