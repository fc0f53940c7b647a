//! The position-based explicit force controller.

use crate::compensation::{pose_is_finite, wrench_is_finite};
use crate::dynamics::SensorMotion;
use crate::error::ConfigError;
use crate::filter::{Butterworth2, Differentiator};
use crate::motion::MotionEstimator;
use crate::task::{
    AdaptiveGains, Axis, AxisMode, ControllerConfig, DropAmount, DropReference, ForceGains,
    ForceTask,
};
use driver_api::{Pose, Timestamp, Wrench};
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use std::time::Duration;

/// Where the controller is in a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// No task: the commanded pose is the reference (pure position control).
    #[default]
    Idle,
    /// A task is running and no contact is detected (guarded approach).
    FreeSpace,
    /// A task is running in contact.
    Contact,
    /// A stop condition fired; the perturbation is frozen.
    Stopped,
    /// A fault fired; the last safe commanded pose is held.
    Faulted,
}

/// A run-time fault: the controller stops and holds the last safe commanded pose. The host
/// should stop the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A NaN or infinite wrench component.
    NonFiniteWrench,
    /// A NaN or infinite sensor or reference pose.
    NonFinitePose,
    /// A raw reading beyond the sensor's declared range (`axis` in `[fx, fy, fz, tx, ty, tz]`).
    SensorOverRange { axis: usize, value: f64, limit: f64 },
    /// `now` did not advance since the previous update.
    ClockNotMonotonic { previous: Timestamp, now: Timestamp },
}

/// Why the task stopped. Latched: reported on every update until the next `configure`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// Force within tolerance for the hold time.
    ForceReached,
    /// Measured displacement along the configured direction reached the distance.
    DisplacementReached { displacement: f64 },
    /// The contact force dropped below the reference minus the configured amount.
    ForceDrop { reference: f64, force: f64 },
    /// The contact force exceeded the task's force limit.
    ForceLimit { force: f64 },
    /// The task ran for its timeout.
    Timeout,
    /// A fault (see [`Fault`]).
    Fault(Fault),
}

impl StopReason {
    /// `true` for faults (as opposed to stop conditions of the task).
    pub fn is_fault(&self) -> bool {
        matches!(self, StopReason::Fault(_))
    }
}

/// What the controller knows after an update. Vectors are in the task frame,
/// `[x, y, z, rx, ry, rz]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlState {
    pub phase: Phase,
    /// Time since the task's first update.
    pub elapsed: Duration,
    pub in_contact: bool,
    /// Filtered compensated wrench that the tool applies to the environment, about the TCP.
    pub contact_wrench: Vector6<f64>,
    /// Magnitude of the contact force (N).
    pub contact_force: f64,
    /// `f_r − f_s` on compliant axes, 0 on position axes.
    pub force_error: Vector6<f64>,
    /// Perturbation `x_f` (m, rad).
    pub perturbation: Vector6<f64>,
    /// Perturbation rate applied this period (m/s, rad/s).
    pub perturbation_rate: Vector6<f64>,
    /// Stiffness estimate used for gain scheduling (N/m, N·m/rad); 0 where unused.
    pub stiffness_estimate: Vector6<f64>,
    /// Measured displacement of the TCP since the task's first update (m, rad).
    pub displacement: Vector6<f64>,
    /// The speed limit clipped an axis this period.
    pub speed_limited: bool,
    /// The perturbation limit clipped the step this period.
    pub perturbation_limited: bool,
    /// Updates that came more than 1.5 periods after the previous one, counted in periods.
    pub missed_periods: u64,
}

/// The result of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// The pose to send to the position-controlled arm: `x_c = x_r ⊕ x_f`.
    pub commanded_pose: Pose,
    pub state: ControlState,
    /// `Some` once a stop condition or fault has fired (latched).
    pub stop: Option<StopReason>,
}

#[derive(Debug, Clone, Copy)]
struct ContactDetector {
    in_contact: bool,
    pending_since: Option<Timestamp>,
}

impl ContactDetector {
    fn update(&mut self, now: Timestamp, force: f64, on: f64, off: f64, dwell: Duration) -> bool {
        let wants = if self.in_contact {
            force >= off
        } else {
            force > on
        };
        if wants == self.in_contact {
            self.pending_since = None;
        } else {
            let since = *self.pending_since.get_or_insert(now);
            if now.saturating_sub(since) >= dwell {
                self.in_contact = wants;
                self.pending_since = None;
            }
        }
        self.in_contact
    }
}

#[derive(Debug, Clone, Copy)]
struct Running {
    task: ForceTask,
    started: Option<Timestamp>,
    last_now: Option<Timestamp>,
    start_centre: Pose,
    perturbation: Vector6<f64>,
    rate: Vector6<f64>,
    contact: ContactDetector,
    /// (filtered displacement, filtered contact wrench) at contact onset.
    anchor: Option<(Vector6<f64>, Vector6<f64>)>,
    stiffness: Vector6<f64>,
    peak_force: f64,
    drop_armed: bool,
    force_ok_since: Option<Timestamp>,
    stop: Option<StopReason>,
    state: ControlState,
}

/// One position-based explicit force controller per arm.
///
/// Call [`configure`](Self::configure) with a task, then [`update`](Self::update) once per
/// control period with the injected clock's `now`. `update` never fails and never allocates:
/// faults are reported in [`ControlOutput::stop`].
#[derive(Debug, Clone)]
pub struct ForceController {
    config: ControllerConfig,
    dt: f64,
    wrench_filter: [Butterworth2; 6],
    position_filter: [Butterworth2; 6],
    derivative: [Differentiator; 6],
    running: Option<Running>,
    last_commanded: Option<Pose>,
    /// The sensor's motion, for the dynamic compensation; fed every period by
    /// [`observe_pose`](Self::observe_pose), with or without a task.
    motion: MotionEstimator,
}

impl ForceController {
    /// A controller for one arm. Validates the configuration.
    pub fn new(config: ControllerConfig) -> Result<Self, ConfigError> {
        let dt = config.validate()?;
        let lp = Butterworth2::low_pass(config.filter_cutoff_hz, dt)?;
        let d = Differentiator::new(dt, config.derivative_time_constant)?;
        Ok(Self {
            config,
            dt,
            wrench_filter: [lp; 6],
            position_filter: [lp; 6],
            derivative: [d; 6],
            running: None,
            last_commanded: None,
            motion: MotionEstimator::new(dt)?,
        })
    }

    /// The sensor's pose (base frame) this period, from the arm's joint state: call it every
    /// period, whether a task runs or not, so the sensor's motion is known when one starts.
    pub fn observe_pose(&mut self, now: Timestamp, sensor_pose: &Pose) {
        self.motion.observe(now, sensor_pose);
    }

    /// The sensor's motion as last estimated (sensor frame).
    pub fn sensor_motion(&self) -> SensorMotion {
        self.motion.motion()
    }

    /// The per-arm configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The control period in seconds.
    pub fn period(&self) -> f64 {
        self.dt
    }

    /// Starts a task. The perturbation starts at zero, so pass as reference the pose the arm
    /// should hold (typically the last commanded pose). Replaces any running task.
    pub fn configure(&mut self, task: ForceTask) -> Result<(), ConfigError> {
        let task = task.validated(self.dt)?;
        self.running = Some(Running {
            task,
            started: None,
            last_now: None,
            start_centre: Pose::identity(),
            perturbation: Vector6::zeros(),
            rate: Vector6::zeros(),
            contact: ContactDetector {
                in_contact: false,
                pending_since: None,
            },
            anchor: None,
            stiffness: Vector6::zeros(),
            peak_force: 0.0,
            drop_armed: false,
            force_ok_since: None,
            stop: None,
            state: ControlState::default(),
        });
        Ok(())
    }

    /// Ends the task: back to pure position control (`commanded = reference`).
    pub fn release(&mut self) {
        self.running = None;
    }

    /// The running task, if any.
    pub fn task(&self) -> Option<&ForceTask> {
        self.running.as_ref().map(|r| &r.task)
    }

    /// The state after the last update (default when idle).
    pub fn state(&self) -> ControlState {
        self.running.map(|r| r.state).unwrap_or_default()
    }

    /// Changes the force setpoint of a Force axis of the running task (N or N·m applied by the tool).
    pub fn set_force_setpoint(&mut self, axis: Axis, setpoint: f64) -> Result<(), ConfigError> {
        crate::error::finite("setpoint", setpoint)?;
        let run = self.running.as_mut().ok_or(ConfigError::NotConfigured)?;
        match &mut run.task.axes[axis.index()] {
            AxisMode::Force { setpoint: s } => {
                *s = setpoint;
                Ok(())
            }
            _ => Err(ConfigError::NotForceAxis(axis)),
        }
    }

    /// Tares the sensor: `raw` (read with no contact at `sensor_pose`) becomes the bias.
    pub fn tare(&mut self, raw: &Wrench, sensor_pose: &Pose) -> Result<(), ConfigError> {
        self.config.compensator.tare(raw, sensor_pose)
    }

    /// The compensated external wrench (sensor frame, about the sensor origin) for a raw
    /// reading: bias, weight and, with the dynamic model, the inertial load of the sensor's
    /// motion as last observed.
    pub fn compensate(&self, raw: &Wrench, sensor_pose: &Pose) -> Wrench {
        self.config
            .compensator
            .compensate_moving(raw, sensor_pose, &self.motion.motion())
    }

    /// One control period.
    ///
    /// - `now`: the injected clock; must increase from call to call.
    /// - `raw_wrench`: the sensor reading, sensor frame, not compensated.
    /// - `sensor_pose`: the measured sensor pose in the base frame (from the arm's joint state).
    /// - `reference`: the reference pose `x_r` in the base frame.
    pub fn update(
        &mut self,
        now: Timestamp,
        raw_wrench: &Wrench,
        sensor_pose: &Pose,
        reference: &Pose,
    ) -> ControlOutput {
        let Some(mut run) = self.running else {
            // Idle: pure position control.
            if pose_is_finite(reference) {
                self.last_commanded = Some(*reference);
            }
            return ControlOutput {
                commanded_pose: self.safe_pose(reference, sensor_pose),
                state: ControlState::default(),
                stop: None,
            };
        };
        let out = self.step(&mut run, now, raw_wrench, sensor_pose, reference);
        self.running = Some(run);
        self.last_commanded = Some(out.commanded_pose);
        out
    }

    fn safe_pose(&self, reference: &Pose, sensor_pose: &Pose) -> Pose {
        if let Some(p) = self.last_commanded {
            p
        } else if pose_is_finite(reference) {
            *reference
        } else if pose_is_finite(sensor_pose) {
            *sensor_pose
        } else {
            Pose::identity()
        }
    }

    fn fault(
        &self,
        run: &mut Running,
        fault: Fault,
        reference: &Pose,
        sensor: &Pose,
    ) -> ControlOutput {
        let reason = StopReason::Fault(fault);
        run.stop = Some(reason);
        run.state.phase = Phase::Faulted;
        run.rate = Vector6::zeros();
        run.state.perturbation_rate = Vector6::zeros();
        ControlOutput {
            commanded_pose: self.safe_pose(reference, sensor),
            state: run.state,
            stop: Some(reason),
        }
    }

    fn step(
        &mut self,
        run: &mut Running,
        now: Timestamp,
        raw: &Wrench,
        sensor_pose: &Pose,
        reference: &Pose,
    ) -> ControlOutput {
        // Latched stop.
        if let Some(reason) = run.stop {
            let commanded = if reason.is_fault() || !pose_is_finite(reference) {
                self.safe_pose(reference, sensor_pose)
            } else {
                apply_perturbation_about(
                    reference,
                    &run.task.frame,
                    &run.task.compliance_centre,
                    &run.perturbation,
                )
            };
            return ControlOutput {
                commanded_pose: commanded,
                state: run.state,
                stop: Some(reason),
            };
        }

        // Input validation: faults, not panics.
        if !wrench_is_finite(raw) {
            return self.fault(run, Fault::NonFiniteWrench, reference, sensor_pose);
        }
        if !pose_is_finite(sensor_pose) || !pose_is_finite(reference) {
            return self.fault(run, Fault::NonFinitePose, reference, sensor_pose);
        }
        if let Some(previous) = run.last_now {
            if now <= previous {
                return self.fault(
                    run,
                    Fault::ClockNotMonotonic { previous, now },
                    reference,
                    sensor_pose,
                );
            }
            let gap = (now - previous).as_secs_f64() / self.dt;
            if gap > 1.5 {
                run.state.missed_periods += (gap.round() as u64).saturating_sub(1);
            }
        }
        if let Err((axis, value, limit)) = self.config.sensor_range.check(raw) {
            return self.fault(
                run,
                Fault::SensorOverRange { axis, value, limit },
                reference,
                sensor_pose,
            );
        }
        run.last_now = Some(now);

        let cfg = &self.config;
        let frame_rot = run.task.frame.rotation;
        // The point displacements are measured at: the centre of compliance.
        let centre = sensor_pose
            * cfg.tcp_in_sensor
            * Pose::from_parts(
                nalgebra::Translation3::from(run.task.compliance_centre),
                UnitQuaternion::identity(),
            );
        let first = run.started.is_none();
        if first {
            run.started = Some(now);
            run.start_centre = centre;
        }
        let started = run.started.unwrap_or(now);
        let elapsed = now.saturating_sub(started);

        // Compensation chain: raw -> bias -> gravity -> about the centre of compliance (the
        // TCP unless the task moves it) -> task frame -> filter.
        let external = cfg
            .compensator
            .compensate_moving(raw, sensor_pose, &self.motion.motion());
        let r = cfg.tcp_in_sensor.translation.vector
            + cfg.tcp_in_sensor.rotation * run.task.compliance_centre;
        let torque_centre = external.torque - r.cross(&external.force);
        let to_task = frame_rot.inverse() * sensor_pose.rotation;
        let f_task = to_task * (-external.force);
        let t_task = to_task * (-torque_centre);
        let applied = Vector6::new(f_task.x, f_task.y, f_task.z, t_task.x, t_task.y, t_task.z);
        let unfiltered_force = f_task.norm();

        // Measured displacement of the centre since the start, task frame.
        let dp = frame_rot.inverse_transform_vector(
            &(centre.translation.vector - run.start_centre.translation.vector),
        );
        let dr = frame_rot.inverse_transform_vector(
            &(centre.rotation * run.start_centre.rotation.inverse()).scaled_axis(),
        );
        let displacement = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);

        let mut fs = Vector6::zeros();
        let mut xs = Vector6::zeros();
        let mut dfs = Vector6::zeros();
        for i in 0..6 {
            if first {
                self.wrench_filter[i].reset(applied[i]);
                self.position_filter[i].reset(displacement[i]);
                self.derivative[i].reset();
            }
            fs[i] = self.wrench_filter[i].step(applied[i]);
            xs[i] = self.position_filter[i].step(displacement[i]);
            dfs[i] = self.derivative[i].step(fs[i]);
        }
        let contact_force = Vector3::new(fs[0], fs[1], fs[2]).norm();

        // Contact detection with hysteresis and dwell.
        let c = run.task.contact;
        let was_in_contact = run.contact.in_contact;
        let in_contact =
            run.contact
                .update(now, contact_force, c.threshold_on, c.threshold_off, c.dwell);
        if in_contact && !was_in_contact {
            run.anchor = Some((xs, fs));
            run.peak_force = contact_force;
        }
        if !in_contact {
            run.anchor = None;
        }
        if in_contact {
            run.peak_force = run.peak_force.max(contact_force);
        }

        // The force law, axis by axis.
        let task = run.task;
        let mut error = Vector6::zeros();
        let mut rate = Vector6::zeros();
        let mut speed_limited = false;
        for i in 0..6 {
            let limit = if in_contact {
                task.limits.max_speed[i]
            } else {
                task.limits.approach_speed[i]
            };
            match task.axes[i] {
                AxisMode::Position => {
                    run.stiffness[i] = 0.0;
                }
                AxisMode::Force { setpoint } => {
                    let fe = setpoint - fs[i];
                    // Derivative on the measurement (no kick on setpoint changes): ḟ_e ≈ −ḟ_s.
                    let dfe = -dfs[i];
                    let (kp, kv) = match task.gains {
                        ForceGains::Fixed { kp, kv } => {
                            run.stiffness[i] = 0.0;
                            (kp[i], kv[i])
                        }
                        ForceGains::Adaptive(g) => {
                            let k =
                                estimate_stiffness(&g, i, run.anchor, &xs, &fs, run.stiffness[i]);
                            run.stiffness[i] = k;
                            (g.bandwidth / k, g.bandwidth * g.derivative_time / k)
                        }
                    };
                    error[i] = fe;
                    let v = kp * fe + kv * dfe;
                    let clipped = v.clamp(-limit, limit);
                    speed_limited |= clipped != v;
                    rate[i] = clipped;
                }
                AxisMode::Admittance(a) => {
                    let fe = a.setpoint - fs[i];
                    error[i] = fe;
                    let acc =
                        (fe - a.damping * run.rate[i] - a.stiffness * run.perturbation[i]) / a.mass;
                    let v = run.rate[i] + acc * self.dt;
                    let lim = task.limits.max_speed[i];
                    let clipped = v.clamp(-lim, lim);
                    speed_limited |= clipped != v;
                    rate[i] = clipped;
                    run.stiffness[i] = 0.0;
                }
            }
        }

        // Integrate, with the perturbation limit applied to each block by shortening the step
        // (never lengthening it), so both the speed and the perturbation bounds hold exactly.
        let mut step = rate * self.dt;
        let s_t = step_fraction(
            &run.perturbation.fixed_rows::<3>(0).into_owned(),
            &step.fixed_rows::<3>(0).into_owned(),
            task.limits.max_translation,
        );
        let s_r = step_fraction(
            &run.perturbation.fixed_rows::<3>(3).into_owned(),
            &step.fixed_rows::<3>(3).into_owned(),
            task.limits.max_rotation,
        );
        for i in 0..6 {
            let s = if i < 3 { s_t } else { s_r };
            step[i] *= s;
            rate[i] *= s;
        }
        let perturbation_limited = s_t < 1.0 || s_r < 1.0;
        run.perturbation += step;
        run.rate = rate;

        let commanded = apply_perturbation_about(
            reference,
            &task.frame,
            &task.compliance_centre,
            &run.perturbation,
        );

        run.state = ControlState {
            phase: if in_contact {
                Phase::Contact
            } else {
                Phase::FreeSpace
            },
            elapsed,
            in_contact,
            contact_wrench: fs,
            contact_force,
            force_error: error,
            perturbation: run.perturbation,
            perturbation_rate: rate,
            stiffness_estimate: run.stiffness,
            displacement,
            speed_limited,
            perturbation_limited,
            missed_periods: run.state.missed_periods,
        };

        // Stop conditions, in priority order.
        let stop = check_stops(
            run,
            now,
            unfiltered_force,
            contact_force,
            &displacement,
            &error,
        );
        if let Some(reason) = stop {
            run.stop = Some(reason);
            run.state.phase = Phase::Stopped;
        }
        ControlOutput {
            commanded_pose: commanded,
            state: run.state,
            stop,
        }
    }
}

/// Stiffness estimate on axis `i`: the largest, since contact onset, of
/// `|f − f0| / max(|x − x0|, min_displacement)` over the (identically filtered) force and
/// measured position, clamped to the configured range. In free space it is the range's minimum.
fn estimate_stiffness(
    g: &AdaptiveGains,
    i: usize,
    anchor: Option<(Vector6<f64>, Vector6<f64>)>,
    xs: &Vector6<f64>,
    fs: &Vector6<f64>,
    previous: f64,
) -> f64 {
    let range = if i < 3 { g.translational } else { g.rotational };
    match anchor {
        None => range.min,
        Some((x0, f0)) => {
            let bound = (fs[i] - f0[i]).abs() / (xs[i] - x0[i]).abs().max(range.min_displacement);
            bound.max(previous).clamp(range.min, range.max)
        }
    }
}

/// The fraction `s` in [0, 1] of `step` that keeps `|x + s·step| <= limit` (given `|x| <= limit`);
/// if `x` is already outside, only steps that shrink the norm are allowed.
fn step_fraction(x: &Vector3<f64>, step: &Vector3<f64>, limit: f64) -> f64 {
    let next = x + step;
    if next.norm() <= limit {
        return 1.0;
    }
    let c = x.norm_squared() - limit * limit;
    if c > 0.0 {
        return if next.norm() < x.norm() { 1.0 } else { 0.0 };
    }
    let a = step.norm_squared();
    let b = 2.0 * x.dot(step);
    let disc = (b * b - 4.0 * a * c).max(0.0);
    let s = (-b + disc.sqrt()) / (2.0 * a);
    // A hair inside, so rounding never puts the result beyond the limit.
    (s * (1.0 - 1e-12)).clamp(0.0, 1.0)
}

/// `x_c = x_r ⊕ x_f`: translate by `R_t x_f[0..3]` and rotate (about the reference position,
/// base-frame axes) by `R_t x_f[3..6]`.
pub fn apply_perturbation(reference: &Pose, task_frame: &Pose, xf: &Vector6<f64>) -> Pose {
    apply_perturbation_about(reference, task_frame, &Vector3::zeros(), xf)
}

/// [`apply_perturbation`] with the rotation about the point `centre` of the tool (tool frame,
/// from the TCP) instead of the TCP: the TCP also moves by `(I − R)·R_r·centre`.
pub fn apply_perturbation_about(
    reference: &Pose,
    task_frame: &Pose,
    centre: &Vector3<f64>,
    xf: &Vector6<f64>,
) -> Pose {
    let rt = task_frame.rotation;
    let dt = rt * Vector3::new(xf[0], xf[1], xf[2]);
    let dr = rt * Vector3::new(xf[3], xf[4], xf[5]);
    let mut out = *reference;
    out.translation.vector += dt;
    if dr != Vector3::zeros() {
        let turn = UnitQuaternion::from_scaled_axis(dr);
        out.rotation = turn * reference.rotation;
        if *centre != Vector3::zeros() {
            let arm = reference.rotation * centre;
            out.translation.vector += arm - turn * arm;
        }
    }
    out
}

fn check_stops(
    run: &mut Running,
    now: Timestamp,
    unfiltered_force: f64,
    contact_force: f64,
    displacement: &Vector6<f64>,
    error: &Vector6<f64>,
) -> Option<StopReason> {
    let s = run.task.stop;
    let elapsed = run.state.elapsed;
    if let Some(limit) = s.force_limit
        && unfiltered_force > limit
    {
        return Some(StopReason::ForceLimit {
            force: unfiltered_force,
        });
    }
    if let Some(fr) = s.force_reached {
        let within = run.state.in_contact
            && run
                .task
                .axes
                .iter()
                .enumerate()
                .filter(|(_, m)| matches!(m, AxisMode::Force { .. }))
                .all(|(i, _)| error[i].abs() <= fr.tolerance);
        if within {
            let since = *run.force_ok_since.get_or_insert(now);
            if now.saturating_sub(since) >= fr.hold {
                return Some(StopReason::ForceReached);
            }
        } else {
            run.force_ok_since = None;
        }
    }
    if let Some(d) = s.displacement {
        let along =
            Vector3::new(displacement[0], displacement[1], displacement[2]).dot(&d.direction);
        if along >= d.distance {
            return Some(StopReason::DisplacementReached {
                displacement: along,
            });
        }
    }
    if let Some(fd) = s.force_drop {
        let reference = match fd.reference {
            DropReference::Setpoint => {
                let sp = Vector3::from_fn(|i, _| match run.task.axes[i] {
                    AxisMode::Force { setpoint } => setpoint,
                    _ => 0.0,
                });
                sp.norm()
            }
            DropReference::Peak => run.peak_force,
        };
        let level = match fd.amount {
            DropAmount::Relative(r) => reference * (1.0 - r),
            DropAmount::Absolute(a) => reference - a,
        };
        let armed_now = match fd.reference {
            DropReference::Setpoint => contact_force >= reference,
            DropReference::Peak => run.state.in_contact && contact_force > level,
        };
        run.drop_armed |= armed_now && reference > 0.0;
        if run.drop_armed && contact_force < level {
            return Some(StopReason::ForceDrop {
                reference,
                force: contact_force,
            });
        }
    }
    if let Some(t) = s.timeout
        && elapsed >= t
    {
        return Some(StopReason::Timeout);
    }
    None
}
