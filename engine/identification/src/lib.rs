//! `payload-identification`: excitation trajectories for identifying the end-effector's inertial
//! parameters at the wrist sensor (paper, Section III-D; issue 14 §2).
//!
//! - [`motion`]: the sensor frame's motion from the joints' ([`sensor_motion`]), and gravity in
//!   the sensor frame: the inputs of [`force_control::regressor`].
//! - [`excitation`]: the paper's per-joint Fourier series, rest to rest.
//! - [`file`]: its JSON file, `bt-excitation-v1`.
//! - [`design`]: the d-optimality criterion (16 unknowns: 10 inertial parameters and the
//!   sensor's 6 biases), the constraints (with the cell's collision model, `arm-collision`, and
//!   the certificate of the final trajectory's clearance), the condition number and the
//!   predicted errors.
//! - [`differentiate`], [`estimate`]: a recording of the excitation to the ten parameters and
//!   the bias (weighted least squares through the SVD, standard errors, refusals), and a
//!   payload's check against a second recording.
//! - [`resample`]: a wall-clock recording (joint states and F/T readings, each stamped by its
//!   driver) onto the uniform grid the estimate needs, with its untrusted stretches masked.
//! - [`optimize`]: the planner, a seeded (1+1) evolution strategy with restarts.
//! - [`svg`]: the paper's Fig. 4, the joint trajectories over one period.

pub mod design;
pub mod differentiate;
pub mod estimate;
pub mod excitation;
pub mod file;
pub mod motion;
pub mod optimize;
pub mod resample;
pub mod svg;

pub use design::{
    ClearanceReport, CollisionConstraint, DesignReport, DesignSetup, Evaluation, FloorPlane,
    Information, ParameterError, SensorNoise, UNKNOWN_NAMES, UNKNOWNS, Usage, certify_clearance,
    nominal_payload,
};
pub use estimate::{
    EstimateError, EstimationSetup, Identification, NotExcited, RecordedSample, Refusal,
    Thresholds, Validation, estimate, estimate_masked, validate, validate_masked,
};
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
pub use optimize::{PlannerError, PlannerOutcome, PlannerSettings, plan};
