//! What a primitive asks of the controller: a [`ForceTask`] (task frame, per-axis modes, gains,
//! limits, contact detection, stop conditions), and the per-arm [`ControllerConfig`].

use crate::compensation::{SensorRange, WrenchCompensator, pose_is_finite};
use crate::error::{ConfigError, finite, non_negative, positive};
use driver_api::Pose;
use nalgebra::{Vector3, Vector6};
use std::time::Duration;

/// The farthest the centre of compliance may lie from the TCP (m): a tool is shorter, and a
/// base-frame position passed by mistake is refused rather than turned about.
pub const MAX_COMPLIANCE_CENTRE: f64 = 0.5;

/// Axis names, in the order used by every `Vector6` of this crate: translations along the task
/// frame's x, y, z, then rotations about them.
pub const AXIS_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// One axis of the task frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
    Rx,
    Ry,
    Rz,
}

impl Axis {
    /// All six, in `Vector6` order.
    pub const ALL: [Axis; 6] = [Axis::X, Axis::Y, Axis::Z, Axis::Rx, Axis::Ry, Axis::Rz];

    /// Index into a `Vector6` / `[AxisMode; 6]`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// `true` for x, y, z.
    pub const fn is_translation(self) -> bool {
        (self as usize) < 3
    }
}

/// Per-arm settings that do not change from task to task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Control period (default 1 ms = 1 kHz). `update` must be called once per period.
    pub period: Duration,
    /// Cutoff of the 2nd-order Butterworth on the compensated wrench (default 50 Hz).
    pub filter_cutoff_hz: f64,
    /// Smoothing time constant of the force-derivative estimate (default 5 ms).
    pub derivative_time_constant: f64,
    /// Declared range of the sensor; a raw reading beyond it is a fault (default ATI Gamma SI-32-2.5).
    pub sensor_range: SensorRange,
    /// Bias and end-effector gravity compensation.
    pub compensator: WrenchCompensator,
    /// Tool centre point in the sensor frame; torques are controlled about this point.
    pub tcp_in_sensor: Pose,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            period: Duration::from_millis(1),
            filter_cutoff_hz: 50.0,
            derivative_time_constant: 0.005,
            sensor_range: SensorRange::ATI_GAMMA_SI_32_2_5,
            compensator: WrenchCompensator::default(),
            tcp_in_sensor: Pose::identity(),
        }
    }
}

/// How one axis of the task frame is controlled.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AxisMode {
    /// Track the reference exactly (no perturbation on this axis).
    #[default]
    Position,
    /// Explicit force control to `setpoint`: the force (N) or torque (N·m) that the tool applies
    /// to the environment along/about this axis.
    Force { setpoint: f64 },
    /// Virtual mass-spring-damper driven by the force error.
    Admittance(Admittance),
}

/// `M ẍ_f + D ẋ_f + K x_f = f_r − f_s` on one axis (SI units; for rotations kg·m², N·m·s/rad,
/// N·m/rad). With `setpoint = 0` the right-hand side is the external force on the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Admittance {
    pub mass: f64,
    pub damping: f64,
    pub stiffness: f64,
    pub setpoint: f64,
}

/// Gains of the explicit force law `ẋ_f = kp f_e + kv ḟ_e`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceGains {
    /// The paper's fixed gains, per axis: `kp` in (m/s)/N (or (rad/s)/(N·m)), `kv` in m/N.
    /// The loop bandwidth is `kp·k` for an environment of stiffness `k`.
    Fixed { kp: Vector6<f64>, kv: Vector6<f64> },
    /// Gains scheduled on an online stiffness estimate: `kp = bandwidth / k̂`,
    /// `kv = bandwidth · derivative_time / k̂` (the default).
    Adaptive(AdaptiveGains),
}

impl Default for ForceGains {
    fn default() -> Self {
        Self::Adaptive(AdaptiveGains::default())
    }
}

/// Stiffness-scheduled gains: the loop bandwidth stays `bandwidth` whatever the stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGains {
    /// Target force-loop bandwidth `kp·k` (rad/s). Default 12 rad/s: critically damped with a
    /// ~20 ms effective lag (servo + filter), so well damped for servo lags of 8–20 ms.
    pub bandwidth: f64,
    /// Derivative time (s): `kv = kp · derivative_time`. Default 0.
    pub derivative_time: f64,
    /// Stiffness range and resolution for the translational axes (N/m, m).
    pub translational: StiffnessRange,
    /// Stiffness range and resolution for the rotational axes (N·m/rad, rad).
    pub rotational: StiffnessRange,
}

impl Default for AdaptiveGains {
    fn default() -> Self {
        Self {
            bandwidth: 12.0,
            derivative_time: 0.0,
            translational: StiffnessRange {
                min: 100.0,
                max: 1e7,
                min_displacement: 20e-6,
            },
            rotational: StiffnessRange {
                min: 0.1,
                max: 1e4,
                min_displacement: 1e-3,
            },
        }
    }
}

/// Bounds of the stiffness estimate. `min` is also the stiffness assumed in free space (it sets
/// the free-space gain, which the approach speed then saturates); `min_displacement` is the
/// displacement below which a force change is not divided by the displacement but by this floor
/// (a conservative lower bound on the stiffness).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessRange {
    pub min: f64,
    pub max: f64,
    pub min_displacement: f64,
}

/// Saturations applied to the perturbation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest perturbation rate per axis in contact (m/s, rad/s).
    pub max_speed: Vector6<f64>,
    /// Largest perturbation rate per axis in free space, i.e. the guarded-approach speed. It
    /// bounds the impact: peak force ≈ f_on + k·v·(servo lag + detection delay).
    pub approach_speed: Vector6<f64>,
    /// Largest norm of the translational perturbation (m).
    pub max_translation: f64,
    /// Largest norm of the rotational perturbation (rad).
    pub max_rotation: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_speed: Vector6::new(0.01, 0.01, 0.01, 0.1, 0.1, 0.1),
            approach_speed: Vector6::new(0.002, 0.002, 0.002, 0.02, 0.02, 0.02),
            max_translation: 0.02,
            max_rotation: 0.1,
        }
    }
}

/// Contact detection on the magnitude of the contact force, with hysteresis and dwell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactDetection {
    /// Contact is declared when |f| > threshold_on (N)...
    pub threshold_on: f64,
    /// ...and lost when |f| < threshold_off (N)...
    pub threshold_off: f64,
    /// ...each condition holding for at least this long.
    pub dwell: Duration,
}

impl Default for ContactDetection {
    fn default() -> Self {
        Self {
            threshold_on: 1.0,
            threshold_off: 0.5,
            dwell: Duration::from_millis(2),
        }
    }
}

/// Succeeds when every [`AxisMode::Force`] axis is within `tolerance` of its setpoint, in contact,
/// continuously for `hold` (Epson Force Guide style).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceReached {
    pub tolerance: f64,
    pub hold: Duration,
}

/// Fires when the measured tool displacement since the task started, projected on `direction`
/// (task frame, normalised at configure), reaches `distance` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplacementReached {
    pub direction: Vector3<f64>,
    pub distance: f64,
}

/// How much of a drop fires [`ForceDrop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DropAmount {
    /// A fraction of the reference, in (0, 1].
    Relative(f64),
    /// Newtons below the reference.
    Absolute(f64),
}

/// What the drop is measured from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DropReference {
    /// The magnitude of the force setpoint (of the Force axes); armed once the contact force
    /// has reached it. Suits sliding (edge detection).
    #[default]
    Setpoint,
    /// The peak contact force since contact. Suits pulling (extraction: the force rises, then
    /// drops when the part comes free).
    Peak,
}

/// Fires when the contact force magnitude falls below `reference − amount`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceDrop {
    pub amount: DropAmount,
    pub reference: DropReference,
}

/// Stop conditions; `None` disables one. On a tie within one update the order is:
/// fault, force limit, force reached, displacement reached, force drop, timeout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StopConditions {
    pub force_reached: Option<ForceReached>,
    pub displacement: Option<DisplacementReached>,
    pub force_drop: Option<ForceDrop>,
    /// Stop when the contact force magnitude exceeds this (N): a task-level safety limit, below
    /// the sensor's range.
    pub force_limit: Option<f64>,
    /// Stop this long after the first update of the task.
    pub timeout: Option<Duration>,
}

/// One force-control task, as a primitive configures it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTask {
    /// Task frame in the base frame; axis modes, setpoints, limits and displacements are
    /// expressed in its axes (only its rotation is used: the frame rides on the tool).
    pub frame: Pose,
    /// Centre of compliance, in the tool frame relative to the TCP (m). Torques are controlled
    /// about this point, rotations turn about it, and displacements are measured at it. Zero
    /// is the TCP; for a peg, its tip, so a wedged peg turns about the point that is in the
    /// hole (Whitney's remote centre of compliance) instead of swinging it into the wall.
    pub compliance_centre: Vector3<f64>,
    /// Mode of each axis `[x, y, z, rx, ry, rz]` of the task frame.
    pub axes: [AxisMode; 6],
    pub gains: ForceGains,
    pub limits: Limits,
    pub contact: ContactDetection,
    pub stop: StopConditions,
}

impl Default for ForceTask {
    fn default() -> Self {
        Self {
            frame: Pose::identity(),
            compliance_centre: Vector3::zeros(),
            axes: [AxisMode::Position; 6],
            gains: ForceGains::default(),
            limits: Limits::default(),
            contact: ContactDetection::default(),
            stop: StopConditions::default(),
        }
    }
}

impl ForceTask {
    /// Force control along the task frame's z to `setpoint` (N applied by the tool, so
    /// `-5.0` pushes down along −z), position control on the five other axes.
    pub fn force_along_z(frame: Pose, setpoint: f64) -> Self {
        Self::default()
            .with_frame(frame)
            .with_axis(Axis::Z, AxisMode::Force { setpoint })
    }

    pub fn with_frame(mut self, frame: Pose) -> Self {
        self.frame = frame;
        self
    }

    /// Sets the centre of compliance (tool frame, from the TCP).
    pub fn with_compliance_centre(mut self, centre: Vector3<f64>) -> Self {
        self.compliance_centre = centre;
        self
    }

    /// Sets the mode of one axis.
    pub fn with_axis(mut self, axis: Axis, mode: AxisMode) -> Self {
        self.axes[axis.index()] = mode;
        self
    }

    pub fn with_gains(mut self, gains: ForceGains) -> Self {
        self.gains = gains;
        self
    }

    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    pub fn with_contact(mut self, contact: ContactDetection) -> Self {
        self.contact = contact;
        self
    }

    pub fn with_stop(mut self, stop: StopConditions) -> Self {
        self.stop = stop;
        self
    }

    /// `true` if the axis has a perturbation (force or admittance).
    pub fn is_compliant(&self, axis: Axis) -> bool {
        !matches!(self.axes[axis.index()], AxisMode::Position)
    }

    /// Checks everything against the control period `dt` (s). Returns the normalised task.
    pub(crate) fn validated(mut self, dt: f64) -> Result<Self, ConfigError> {
        if !pose_is_finite(&self.frame) {
            return Err(ConfigError::NonFinitePose("task.frame"));
        }
        let c = self.compliance_centre;
        if !(c.iter().all(|v| v.is_finite()) && c.norm() <= MAX_COMPLIANCE_CENTRE) {
            return Err(ConfigError::OutOfRange {
                field: "task.compliance_centre",
                value: c.norm(),
                valid: "a finite offset within 0.5 m of the TCP",
            });
        }
        for (i, mode) in self.axes.iter().enumerate() {
            match *mode {
                AxisMode::Position => {}
                AxisMode::Force { setpoint } => {
                    finite("axes.force.setpoint", setpoint)?;
                }
                AxisMode::Admittance(a) => {
                    positive("admittance.mass", a.mass)?;
                    non_negative("admittance.damping", a.damping)?;
                    non_negative("admittance.stiffness", a.stiffness)?;
                    finite("admittance.setpoint", a.setpoint)?;
                    if (a.stiffness / a.mass).sqrt() * dt > 0.5 || a.damping * dt / a.mass > 1.0 {
                        return Err(ConfigError::UnstableAdmittance {
                            axis: i,
                            mass: a.mass,
                            damping: a.damping,
                            stiffness: a.stiffness,
                            period: dt,
                        });
                    }
                }
            }
        }
        match self.gains {
            ForceGains::Fixed { kp, kv } => {
                for i in 0..6 {
                    non_negative("gains.kp", kp[i])?;
                    non_negative("gains.kv", kv[i])?;
                }
            }
            ForceGains::Adaptive(g) => {
                positive("gains.bandwidth", g.bandwidth)?;
                non_negative("gains.derivative_time", g.derivative_time)?;
                for (field, r) in [
                    ("gains.translational", g.translational),
                    ("gains.rotational", g.rotational),
                ] {
                    if !(r.min.is_finite() && r.max.is_finite() && r.min > 0.0 && r.min <= r.max) {
                        return Err(ConfigError::BadStiffnessRange {
                            field,
                            min: r.min,
                            max: r.max,
                        });
                    }
                    positive("gains.*.min_displacement", r.min_displacement)?;
                }
            }
        }
        let l = &self.limits;
        for i in 0..6 {
            positive("limits.max_speed", l.max_speed[i])?;
            positive("limits.approach_speed", l.approach_speed[i])?;
            if l.approach_speed[i] > l.max_speed[i] {
                return Err(ConfigError::ApproachFasterThanLimit {
                    axis: i,
                    approach: l.approach_speed[i],
                    max: l.max_speed[i],
                });
            }
        }
        positive("limits.max_translation", l.max_translation)?;
        positive("limits.max_rotation", l.max_rotation)?;
        let c = &self.contact;
        non_negative("contact.threshold_off", c.threshold_off)?;
        if !(c.threshold_on.is_finite() && c.threshold_on > c.threshold_off) {
            return Err(ConfigError::BadHysteresis {
                on: c.threshold_on,
                off: c.threshold_off,
            });
        }
        let has_force_axis = self
            .axes
            .iter()
            .any(|m| matches!(m, AxisMode::Force { .. }));
        let s = &mut self.stop;
        if let Some(fr) = s.force_reached {
            positive("stop.force_reached.tolerance", fr.tolerance)?;
            if !has_force_axis {
                return Err(ConfigError::NoForceAxis);
            }
        }
        if let Some(d) = s.displacement.as_mut() {
            positive("stop.displacement.distance", d.distance)?;
            let n = d.direction.norm();
            if !(n.is_finite() && n > 0.0) {
                return Err(ConfigError::ZeroDirection("stop.displacement.direction"));
            }
            d.direction /= n;
        }
        if let Some(fd) = s.force_drop {
            match fd.amount {
                DropAmount::Relative(r) => {
                    positive("stop.force_drop.relative", r)?;
                    if r > 1.0 {
                        return Err(ConfigError::OutOfRange {
                            field: "stop.force_drop.relative",
                            value: r,
                            valid: "(0, 1]",
                        });
                    }
                }
                DropAmount::Absolute(a) => {
                    positive("stop.force_drop.absolute", a)?;
                }
            }
        }
        if let Some(fl) = s.force_limit {
            positive("stop.force_limit", fl)?;
        }
        Ok(self)
    }
}

impl ControllerConfig {
    pub(crate) fn validate(&self) -> Result<f64, ConfigError> {
        let dt = self.period.as_secs_f64();
        if dt <= 0.0 {
            return Err(ConfigError::BadPeriod(dt));
        }
        non_negative("derivative_time_constant", self.derivative_time_constant)?;
        self.sensor_range.validate()?;
        self.compensator.validate()?;
        if !pose_is_finite(&self.tcp_in_sensor) {
            return Err(ConfigError::NonFinitePose("tcp_in_sensor"));
        }
        Ok(dt)
    }
}
