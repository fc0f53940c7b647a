//! Force tasks on the cell's arms, and the control step that runs them.
//!
//! A force task arrives typed ([`ForceTaskRequest`]: a `force_control::ForceTask` and a
//! reference velocity); the plugin adapter builds it from the ABI's `BtForceTask`. The checks
//! here are the only ones: setpoints within the sensor range and the cell's limits (refused),
//! speeds within the arm's declared limits (clamped down), the force limit capped.

use super::{Cell, SafetyError, SafetyResult, arm_name, safety::check_twist};
use driver_api::{DeviceError, Pose, WrenchReading};
use force_control::{Axis, AxisMode, ControlState, ForceController, ForceTask, StopReason};
use nalgebra::{UnitQuaternion, Vector6};
use std::time::Duration;

/// What a primitive asks for: the task, and how its reference pose moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceTaskRequest {
    pub task: ForceTask,
    /// Twist of the reference pose in the task frame (m/s, rad/s).
    pub reference_velocity: Vector6<f64>,
}

/// Why a force task stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCause {
    ForceReached,
    DisplacementReached,
    ForceDrop,
    ForceLimit,
    Timeout,
    ControllerFault,
    /// The host stopped it: a device fault, a limit, or a protective stop (the reason is logged
    /// and, for a protective stop, in [`Cell::protective_stops`]).
    HostSafety,
}

/// Why a force task stopped, as the primitive reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopInfo {
    pub cause: StopCause,
    /// The measured value that triggered it (displacement m, force N).
    pub value: f64,
    /// The reference it was compared with (a force drop's peak or setpoint).
    pub reference: f64,
}

impl StopInfo {
    fn host_safety() -> Self {
        StopInfo {
            cause: StopCause::HostSafety,
            value: 0.0,
            reference: 0.0,
        }
    }
}

pub(crate) struct ActiveForce {
    pub(crate) reference: Pose,
    velocity: Vector6<f64>,
    frame: Pose,
    pub(crate) state: ControlState,
    pub(crate) stop: Option<StopInfo>,
    commanded: Pose,
    last_update: Option<Duration>,
    elapsed: Duration,
}

/// A snapshot of an arm's force task for the primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSnapshot {
    pub active: bool,
    pub state: ControlState,
    pub stop: Option<StopInfo>,
    pub commanded: Pose,
}

impl Cell {
    /// Per-axis caps: the sensor's range, and the cell's force and torque limits.
    fn force_caps(&self, role: &str) -> [f64; 6] {
        let range = self
            .sensors
            .iter()
            .find(|(r, _)| r == role)
            .map(|(_, s)| s.range().to_vector6())
            .unwrap_or_else(|| Vector6::repeat(f64::INFINITY));
        let l = self.limits;
        std::array::from_fn(|i| range[i].min(if i < 3 { l.max_force } else { l.max_torque }))
    }

    /// Starts a force task from the arm's current tool pose. Setpoints beyond the sensor range
    /// or the cell's limits are refused; speed saturations are clamped down to the arm's declared
    /// Cartesian speed; the task's force limit is capped at the cell's force limit.
    pub fn force_start(&mut self, role: &str, request: ForceTaskRequest) -> SafetyResult<()> {
        self.check_overload(role)?;
        let device = arm_name(role);
        let caps = self.force_caps(role);
        let max_force = self.limits.max_force.min(caps[0].max(caps[1]).max(caps[2]));
        let slot = self.arm_slot(role)?;
        // One force task per arm: a second would silently take over the first leaf's.
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                device,
                "a force task is already running; release it first",
            ));
        }
        if slot.motion.running_trajectory() {
            return Err(SafetyError::refused(
                device,
                "a planned move is running; wait for it or stop the arm first",
            ));
        }
        let ForceTaskRequest {
            mut task,
            reference_velocity: vel,
        } = request;
        let f = &task.frame;
        if !f.translation.vector.iter().all(|v| v.is_finite())
            || !f.rotation.coords.iter().all(|v| v.is_finite())
        {
            return Err(SafetyError::bad(device, "task frame is not a finite pose"));
        }
        for (i, mode) in task.axes.iter().enumerate() {
            let setpoint = match mode {
                AxisMode::Position => continue,
                AxisMode::Force { setpoint } => *setpoint,
                AxisMode::Admittance(a) => a.setpoint,
            };
            if setpoint.is_nan() || setpoint.abs() > caps[i] {
                return Err(SafetyError::LimitExceeded {
                    device,
                    what: format!("setpoint on axis {}", force_control::AXIS_NAMES[i]),
                    value: setpoint,
                    limit: caps[i],
                    limit_name: "limit (sensor range and cell limit)",
                });
            }
        }
        let l = slot.limits;
        for i in 0..6 {
            let cap = if i < 3 {
                l.max_linear_speed
            } else {
                l.max_angular_speed
            };
            task.limits.max_speed[i] = task.limits.max_speed[i].min(cap);
            task.limits.approach_speed[i] = task.limits.approach_speed[i].min(cap);
        }
        task.stop.force_limit = Some(match task.stop.force_limit {
            Some(f) if f > 0.0 => f.min(max_force),
            _ => max_force,
        });
        check_twist(&l, &vel, &device)?;
        let reference = slot
            .arm
            .tool_pose()
            .map_err(|e| SafetyError::device(format!("{device} tool pose"), e))?;
        let frame = task.frame;
        slot.controller
            .configure(task)
            .map_err(|e| SafetyError::ForceConfig {
                device: device.clone(),
                reason: e.to_string(),
            })?;
        // Stop any position motion: the controller owns the arm now.
        slot.arm
            .stop()
            .map_err(|e| SafetyError::device(format!("{device} stop"), e))?;
        slot.last_stop = None;
        slot.host_stop_reason = None;
        self.commands += 1;
        let slot = self.arm_slot(role)?;
        slot.active = Some(ActiveForce {
            reference,
            velocity: vel,
            frame,
            state: ControlState::default(),
            stop: None,
            commanded: reference,
            last_update: None,
            elapsed: Duration::ZERO,
        });
        Ok(())
    }

    fn active(&mut self, role: &str) -> SafetyResult<(&mut ForceController, &mut ActiveForce)> {
        let slot = self.arm_slot(role)?;
        match slot.active.as_mut() {
            Some(a) => Ok((&mut slot.controller, a)),
            None => Err(SafetyError::ForceNotActive {
                device: arm_name(role),
            }),
        }
    }

    pub fn force_set_setpoint(&mut self, role: &str, axis: usize, value: f64) -> SafetyResult<()> {
        let caps = self.force_caps(role);
        let Some(&cap) = caps.get(axis) else {
            return Err(SafetyError::bad(
                arm_name(role),
                format!("axis {axis} is not in 0..6"),
            ));
        };
        if value.is_nan() || value.abs() > cap {
            return Err(SafetyError::LimitExceeded {
                device: arm_name(role),
                what: format!("setpoint on axis {}", force_control::AXIS_NAMES[axis]),
                value,
                limit: cap,
                limit_name: "limit (sensor range and cell limit)",
            });
        }
        let (c, _) = self.active(role)?;
        c.set_force_setpoint(Axis::ALL[axis], value)
            .map_err(|e| SafetyError::ForceConfig {
                device: arm_name(role),
                reason: e.to_string(),
            })
    }

    pub fn force_set_reference(&mut self, role: &str, pose: &Pose) -> SafetyResult<()> {
        let slot = self.arm_slot(role)?;
        slot.workspace.check(|| arm_name(role), pose)?;
        let (_, a) = self.active(role)?;
        a.reference = *pose;
        Ok(())
    }

    pub fn force_set_velocity(&mut self, role: &str, twist: &Vector6<f64>) -> SafetyResult<()> {
        let l = self.arm_ref(role)?.limits;
        check_twist(&l, twist, &arm_name(role))?;
        let (_, a) = self.active(role)?;
        a.velocity = *twist;
        Ok(())
    }

    pub fn force_state(&mut self, role: &str) -> SafetyResult<ForceSnapshot> {
        let slot = self.arm_slot(role)?;
        Ok(match &slot.active {
            Some(a) => ForceSnapshot {
                active: true,
                state: ControlState {
                    elapsed: a.elapsed,
                    ..a.state
                },
                stop: a.stop,
                commanded: a.commanded,
            },
            None => ForceSnapshot {
                active: false,
                state: ControlState::default(),
                stop: slot.last_stop,
                commanded: Pose::identity(),
            },
        })
    }

    /// Ends the arm's force task; the arm holds the last commanded pose.
    pub fn force_release(&mut self, role: &str) -> SafetyResult<()> {
        let slot = self.arm_slot(role)?;
        if let Some(a) = slot.active.take() {
            slot.last_stop = a.stop;
        }
        slot.controller.release();
        Ok(())
    }

    pub fn force_active(&self, role: &str) -> bool {
        self.arm_ref(role).is_ok_and(|s| s.active.is_some())
    }

    /// Makes an arm safe: releases its force task and stops it. Errors are ignored (best effort:
    /// this runs after a fault).
    pub fn make_safe(&mut self, role: &str) {
        let _ = self.force_release(role);
        let _ = self.arm_stop(role);
    }

    /// One control step at `now`: the watchdogs, then every active force controller whose
    /// period is due reads its F/T sensor, updates, and servoes its arm. A sensor or arm fault,
    /// a controller fault or a commanded pose outside the workspace stops the arm and latches a
    /// stop reason. Allocates nothing unless something fails.
    pub fn step(&mut self, now: Duration) {
        for k in 0..self.arms.len() {
            // Every period, task or not: the dynamic compensation needs the sensor's motion
            // as soon as a task starts, and the signals need it for the logs.
            let slot = &mut self.arms[k];
            if let Ok(tool) = slot.arm.tool_pose() {
                let sensor_pose = tool * slot.controller.config().tcp_in_sensor.inverse();
                slot.controller.observe_pose(now, &sensor_pose);
            }
            let reading = self.arms[k].sensor.map(|i| self.sensors[i].1.read());
            self.watch_arm(k, now, reading.as_ref());
            self.step_trajectory(k, now);
            self.control_arm(k, now, reading);
        }
        self.watch_collisions();
        self.watchdog.steps += 1;
    }

    fn control_arm(
        &mut self,
        k: usize,
        now: Duration,
        reading: Option<Result<WrenchReading, DeviceError>>,
    ) {
        let period = self.control_period;
        let due = match &self.arms[k].active {
            Some(a) if a.stop.is_none() => a
                .last_update
                .is_none_or(|t| now.saturating_sub(t) + Duration::from_micros(1) >= period),
            _ => false,
        };
        if !due {
            return;
        }
        if let Some(Ok(r)) = &reading {
            self.latency
                .ft_to_control
                .record(now.saturating_sub(r.stamp));
        }
        let slot = &mut self.arms[k];
        let result = (|| -> Result<(), String> {
            let role = &slot.role;
            let reading = match reading {
                Some(Ok(r)) => r,
                Some(Err(e)) => return Err(format!("F/T sensor `{role}`: {e}")),
                None => return Err(format!("arm `{role}` has no F/T sensor")),
            };
            // The arm reports its tool pose; the controller wants the sensor's.
            let sensor_pose = slot
                .arm
                .tool_pose()
                .map_err(|e| format!("arm `{role}` tool pose: {e}"))?
                * slot.controller.config().tcp_in_sensor.inverse();
            let Some(a) = slot.active.as_mut() else {
                return Ok(());
            };
            let dt = a
                .last_update
                .map_or(0.0, |t| now.saturating_sub(t).as_secs_f64());
            if dt > 0.0 {
                let lin = a.frame.rotation * a.velocity.fixed_rows::<3>(0).into_owned() * dt;
                let ang = a.frame.rotation * a.velocity.fixed_rows::<3>(3).into_owned() * dt;
                a.reference.translation.vector += lin;
                a.reference.rotation = UnitQuaternion::from_scaled_axis(ang) * a.reference.rotation;
                a.elapsed += now.saturating_sub(a.last_update.unwrap_or(now));
            }
            a.last_update = Some(now);
            let out = slot
                .controller
                .update(now, &reading.wrench, &sensor_pose, &a.reference);
            // The speed limit holds under force control too: a reference that jumps (a
            // primitive's `set_reference`) must not become a jump of the servo stream.
            let h = dt.max(period.as_secs_f64());
            let lin =
                (out.commanded_pose.translation.vector - a.commanded.translation.vector).norm() / h;
            let ang = out.commanded_pose.rotation.angle_to(&a.commanded.rotation) / h;
            let l = &slot.limits;
            // A margin for the controller's own rounding; real violations are jumps.
            if lin > 1.5 * l.max_linear_speed || ang > 1.5 * l.max_angular_speed {
                return Err(format!(
                    "the commanded pose would move at {lin:.3} m/s, {ang:.3} rad/s, beyond the declared {} m/s, {} rad/s",
                    l.max_linear_speed, l.max_angular_speed
                ));
            }
            a.state = out.state;
            a.commanded = out.commanded_pose;
            if let Some(reason) = out.stop {
                a.stop = Some(stop_info(&reason));
                if reason.is_fault() {
                    return Err(format!("force controller fault: {reason:?}"));
                }
            }
            if !slot
                .workspace
                .contains(&out.commanded_pose.translation.vector)
            {
                return Err(format!(
                    "commanded pose {:?} leaves the workspace box",
                    out.commanded_pose.translation.vector.as_slice()
                ));
            }
            slot.arm
                .servo_cartesian(&out.commanded_pose)
                .map_err(|e| format!("arm `{role}` servo: {e}"))
        })();
        if let Err(msg) = result {
            let _ = slot.arm.stop();
            if let Some(a) = slot.active.as_mut()
                && a.stop.is_none_or(|s| s.cause != StopCause::ControllerFault)
            {
                a.stop = Some(StopInfo::host_safety());
            }
            tracing::warn!(target: "bt_host::cell", arm = %slot.role, "force task stopped: {msg}");
            slot.host_stop_reason = Some(msg);
        }
    }

    /// Marks the arm's running force task as stopped by the host (a protective stop).
    pub(crate) fn stop_force_task(&mut self, k: usize) {
        if let Some(a) = self.arms[k].active.as_mut() {
            a.stop = Some(StopInfo::host_safety());
        }
    }
}

fn stop_info(r: &StopReason) -> StopInfo {
    let (cause, value, reference) = match *r {
        StopReason::ForceReached => (StopCause::ForceReached, 0.0, 0.0),
        StopReason::DisplacementReached { displacement } => {
            (StopCause::DisplacementReached, displacement, 0.0)
        }
        StopReason::ForceDrop { reference, force } => (StopCause::ForceDrop, force, reference),
        StopReason::ForceLimit { force } => (StopCause::ForceLimit, force, 0.0),
        StopReason::Timeout => (StopCause::Timeout, 0.0, 0.0),
        StopReason::Fault(_) => (StopCause::ControllerFault, 0.0, 0.0),
    };
    StopInfo {
        cause,
        value,
        reference,
    }
}
