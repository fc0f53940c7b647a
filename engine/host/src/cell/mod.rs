//! The cell: devices by role, one force controller per arm, and the safety layer.
//!
//! **Only the host touches devices.** Primitives reach them through the plugin vtable, whose
//! callbacks call the methods here; every limit is checked here, in one place, on device and
//! force-control types, and every refusal is a [`SafetyError`] naming the device and the limit.
//!
//! - `mod.rs`: the devices by role, motion and gripper commands, readings.
//! - `force.rs`: force tasks and the 1 kHz control step.
//! - `watchdog.rs`: the watchdogs that latch protective stops.
//! - `safety.rs`: limits, the workspace box, [`SafetyError`].
//! - `motion.rs`: the collision check of every motion, and planned trajectories.

mod force;
mod motion;
mod safety;
mod watchdog;

pub use force::{ForceSnapshot, ForceTaskRequest, StopCause, StopInfo};
pub use motion::{
    Checked, MotionGuard, MotionRequest, MotionTarget, OtherArm, PlanMode, PlannedMotion, Prepared,
};
pub use safety::{DeviceKind, SafetyError, SafetyLimits, SafetyResult, Workspace};
pub use watchdog::Staleness;

use driver_api::{
    Arm, ArmLimits, CartesianProfile, CommandId, ForceTorqueSensor, Gripper, JointProfile,
    JointVector, LatencyHistogram, Pose, PoseTracker, SharedClock,
};
use force::ActiveForce;
use force_control::{ControllerConfig, ForceController, SensorRange};
use nalgebra::Vector3;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// One arm of the cell and what goes with it.
pub struct ArmSlot {
    pub role: String,
    arm: Box<dyn Arm>,
    /// The arm's base in the world (tracker) frame.
    pub base: Pose,
    pub limits: ArmLimits,
    pub workspace: Workspace,
    controller: ForceController,
    active: Option<ActiveForce>,
    last_stop: Option<StopInfo>,
    /// Why the host stopped the role's last force task (a device fault, a limit), until the
    /// next one starts: the primitive sees only `HostSafety`, the run reports this.
    host_stop_reason: Option<String>,
    /// Indices of the role's F/T sensor and gripper in the cell's lists.
    sensor: Option<usize>,
    gripper: Option<usize>,
    /// A latched protective stop (a saturated or silent sensor, a stale device, missed
    /// deadlines): why. Every device of the role refuses commands until it is cleared.
    overload: Option<String>,
    /// The running motion's checked path and the host-run trajectory (`motion.rs`).
    motion: motion::ArmMotion,
}

/// What an arm feels and where it is (see [`Cell::signals`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmSignals {
    /// External force on the tool, base frame, N.
    pub force: Vector3<f64>,
    /// Tool position, base frame, m.
    pub position: Vector3<f64>,
    pub force_control: bool,
    pub in_contact: bool,
}

/// The devices of a cell by role, one force controller per arm, and the safety layer.
pub struct Cell {
    clock: SharedClock,
    arms: Vec<ArmSlot>,
    grippers: Vec<(String, Box<dyn Gripper>)>,
    sensors: Vec<(String, Box<dyn ForceTorqueSensor>)>,
    tracker: Option<Box<dyn PoseTracker>>,
    limits: SafetyLimits,
    control_period: Duration,
    staleness: Staleness,
    watchdog: watchdog::State,
    /// Wall clock: the force loop's missed deadlines so far (the runtime counts them here, so
    /// a trace can sample them between ticks).
    deadline_misses: u64,
    latency: CellLatency,
    /// Motion, gripper and force-task commands accepted so far.
    commands: u64,
    /// The collision model every motion is checked against, if the cell has one.
    guard: Option<Arc<dyn MotionGuard>>,
    /// Bumped whenever an arm's running motion changes, so a check made outside the lock
    /// knows whether it still stands.
    motion_epoch: u64,
    next_host_command: u64,
}

/// How old the data is when the cell uses it, on the cell's clock (zero on a simulated cell,
/// whose devices are stamped at the step that reads them).
#[derive(Debug, Clone, Default)]
pub struct CellLatency {
    /// An F/T reading's age when a force controller uses it: from the driver's receipt of the
    /// datagram (its stamp) to the control update.
    pub ft_to_control: LatencyHistogram,
    /// A tracked pose's age when a leaf reads it: from the driver's receipt of the frame to
    /// the tree.
    pub tracker_to_tree: LatencyHistogram,
}

/// The cell as leaves share it.
pub type SharedCell = Arc<Mutex<Cell>>;

/// Locks a shared cell, recovering from a poisoned lock (the cell's state is kept consistent by
/// every method, so a panic elsewhere does not invalidate it).
pub fn lock_cell(cell: &SharedCell) -> MutexGuard<'_, Cell> {
    cell.lock().unwrap_or_else(|p| p.into_inner())
}

impl std::fmt::Debug for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cell")
            .field(
                "arms",
                &self.arms.iter().map(|a| &a.role).collect::<Vec<_>>(),
            )
            .field("limits", &self.limits)
            .finish()
    }
}

fn sensor_range(ft: &dyn ForceTorqueSensor) -> SensorRange {
    let r = ft.range();
    SensorRange {
        force: r.force,
        torque: r.torque,
    }
}

impl Cell {
    /// An empty cell on `clock`, with a 1 kHz control period.
    pub fn new(clock: SharedClock) -> Self {
        Self {
            clock,
            arms: Vec::new(),
            grippers: Vec::new(),
            sensors: Vec::new(),
            tracker: None,
            limits: SafetyLimits::default(),
            control_period: Duration::from_millis(1),
            staleness: Staleness::default(),
            watchdog: watchdog::State::default(),
            deadline_misses: 0,
            latency: CellLatency::default(),
            commands: 0,
            guard: None,
            motion_epoch: 0,
            next_host_command: 0,
        }
    }

    /// Adds an arm. Add its F/T sensor (same role) first, so the controller gets its range.
    pub fn add_arm(&mut self, role: &str, arm: Box<dyn Arm>, base: Pose, workspace: Workspace) {
        let mut config = ControllerConfig {
            period: self.control_period,
            ..ControllerConfig::default()
        };
        if let Some((_, ft)) = self.sensors.iter().find(|(r, _)| r == role) {
            config.sensor_range = sensor_range(ft.as_ref());
        }
        let controller =
            ForceController::new(config).expect("the default controller config is valid");
        let limits = arm.limits();
        self.arms.push(ArmSlot {
            role: role.into(),
            arm,
            base,
            limits,
            workspace,
            controller,
            active: None,
            last_stop: None,
            host_stop_reason: None,
            sensor: self.sensors.iter().position(|(r, _)| r == role),
            gripper: self.grippers.iter().position(|(r, _)| r == role),
            overload: None,
            motion: motion::ArmMotion::default(),
        });
    }

    /// Changes an arm's force-controller configuration (tool point in the sensor frame, the
    /// end-effector's inertial parameters, filter cut-off). Not while a force task runs.
    pub fn configure_force(
        &mut self,
        role: &str,
        f: impl FnOnce(&mut ControllerConfig),
    ) -> SafetyResult<()> {
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                arm_name(role),
                "cannot reconfigure force control while a force task runs",
            ));
        }
        let mut config = *slot.controller.config();
        f(&mut config);
        slot.controller = ForceController::new(config).map_err(|e| SafetyError::ForceConfig {
            device: arm_name(role),
            reason: e.to_string(),
        })?;
        Ok(())
    }

    pub fn add_gripper(&mut self, role: &str, g: Box<dyn Gripper>) {
        let index = self.grippers.len();
        self.grippers.push((role.into(), g));
        if let Some(a) = self.arms.iter_mut().find(|a| a.role == role) {
            a.gripper = Some(index);
        }
    }

    /// Adds a wrist sensor. Add it before the arm of the same role, so the arm's force
    /// controller gets its range.
    pub fn add_ft(&mut self, role: &str, ft: Box<dyn ForceTorqueSensor>) {
        let index = self.sensors.len();
        self.sensors.push((role.into(), ft));
        if let Some(a) = self.arms.iter_mut().find(|a| a.role == role) {
            a.sensor = Some(index);
        }
    }

    pub fn set_tracker(&mut self, t: Box<dyn PoseTracker>) {
        self.tracker = Some(t);
    }

    pub fn set_limits(&mut self, limits: SafetyLimits) {
        self.limits = limits;
    }

    pub fn limits(&self) -> SafetyLimits {
        self.limits
    }

    /// Narrows an arm's workspace box.
    pub fn set_workspace(&mut self, role: &str, ws: Workspace) -> SafetyResult<()> {
        self.arm_slot(role)?.workspace = ws;
        Ok(())
    }

    pub fn control_period(&self) -> Duration {
        self.control_period
    }

    /// Changes the force loop's period (a cell file's `runtime.control_rate_hz`); every arm's
    /// controller is reconfigured for it. Not while a force task runs.
    pub fn set_control_period(&mut self, period: Duration) -> SafetyResult<()> {
        self.control_period = period;
        let roles = self.roles();
        for role in roles {
            self.configure_force(&role, |c| c.period = period)?;
        }
        Ok(())
    }

    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    /// The force loop's missed deadlines so far (wall clock; 0 on the sim clock).
    pub fn deadline_misses(&self) -> u64 {
        self.deadline_misses
    }

    pub(crate) fn count_deadline_misses(&mut self, n: u64) {
        self.deadline_misses += n;
    }

    /// The cell's clock, to read time without taking the cell's lock.
    pub fn clock(&self) -> SharedClock {
        self.clock.clone()
    }

    pub fn roles(&self) -> Vec<String> {
        self.arms.iter().map(|a| a.role.clone()).collect()
    }

    fn arm_slot(&mut self, role: &str) -> SafetyResult<&mut ArmSlot> {
        self.arms
            .iter_mut()
            .find(|a| a.role == role)
            .ok_or_else(|| no_such(DeviceKind::Arm, role))
    }

    fn arm_ref(&self, role: &str) -> SafetyResult<&ArmSlot> {
        self.arms
            .iter()
            .find(|a| a.role == role)
            .ok_or_else(|| no_such(DeviceKind::Arm, role))
    }

    fn gripper(&mut self, role: &str) -> SafetyResult<&mut Box<dyn Gripper>> {
        self.grippers
            .iter_mut()
            .find(|(r, _)| r == role)
            .map(|(_, g)| g)
            .ok_or_else(|| no_such(DeviceKind::Gripper, role))
    }

    fn ft(&mut self, role: &str) -> SafetyResult<&mut Box<dyn ForceTorqueSensor>> {
        self.sensors
            .iter_mut()
            .find(|(r, _)| r == role)
            .map(|(_, g)| g)
            .ok_or_else(|| no_such(DeviceKind::ForceTorqueSensor, role))
    }

    /// The declared limits of the arm of `role`.
    pub fn arm_limits(&self, role: &str) -> SafetyResult<ArmLimits> {
        Ok(self.arm_ref(role)?.limits)
    }

    // ---- arms ----

    /// Moves the tool to `target` (base frame). Refused, never clamped: a speed or acceleration
    /// above the arm's declared limits (or not positive), a target outside the workspace box, or
    /// a force task running on the arm.
    pub fn arm_move_cartesian(
        &mut self,
        role: &str,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> SafetyResult<CommandId> {
        self.arm_move_cartesian_checked(role, target, profile, None)
    }

    /// [`Self::arm_move_cartesian`] with the collision check made outside the lock
    /// ([`Self::prepare_motion`]); it is made again here if anything moved since.
    pub fn arm_move_cartesian_checked(
        &mut self,
        role: &str,
        target: &Pose,
        profile: &CartesianProfile,
        checked: Option<Checked>,
    ) -> SafetyResult<CommandId> {
        self.check_overload(role)?;
        // Named only on an error: no allocation on the way through.
        let device = || arm_name(role);
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                device(),
                "a force task is running; release it before a move",
            ));
        }
        let l = slot.limits;
        for (v, max, what) in [
            (
                profile.max_linear_speed,
                l.max_linear_speed,
                "linear speed (m/s)",
            ),
            (
                profile.max_angular_speed,
                l.max_angular_speed,
                "angular speed (rad/s)",
            ),
            (
                profile.max_linear_acceleration,
                l.max_linear_acceleration,
                "linear acceleration (m/s²)",
            ),
            (
                profile.max_angular_acceleration,
                l.max_angular_acceleration,
                "angular acceleration (rad/s²)",
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SafetyError::bad(
                    device(),
                    format!("{what} must be > 0 and finite, got {v}"),
                ));
            }
            if v > max {
                return Err(SafetyError::LimitExceeded {
                    device: device(),
                    what: what.into(),
                    value: v,
                    limit: max,
                    limit_name: "arm's declared limit",
                });
            }
        }
        slot.workspace.check(device, target)?;
        let path = self.verify_straight(
            role,
            MotionTarget::Tool(*target),
            profile.max_linear_speed,
            checked,
        )?;
        self.commands += 1;
        let slot = self.arm_slot(role)?;
        let id = slot
            .arm
            .move_cartesian(target, profile)
            .map_err(|e| SafetyError::device(format!("{} move", device()), e))?;
        self.record_path(role, id, path);
        Ok(id)
    }

    /// Moves the joints. Refused outside the declared joint limits or with scalings outside (0, 1].
    pub fn arm_move_joints(
        &mut self,
        role: &str,
        target: &[f64; 6],
        velocity_scaling: f64,
        acceleration_scaling: f64,
    ) -> SafetyResult<CommandId> {
        self.arm_move_joints_checked(role, target, velocity_scaling, acceleration_scaling, None)
    }

    /// [`Self::arm_move_joints`] with the collision check made outside the lock.
    pub fn arm_move_joints_checked(
        &mut self,
        role: &str,
        target: &[f64; 6],
        velocity_scaling: f64,
        acceleration_scaling: f64,
        checked: Option<Checked>,
    ) -> SafetyResult<CommandId> {
        self.check_overload(role)?;
        // Named only on an error: no allocation on the way through.
        let device = || arm_name(role);
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                device(),
                "a force task is running; release it before a move",
            ));
        }
        let q = JointVector::from_column_slice(target);
        slot.limits
            .check_joint_positions(&q)
            .map_err(|e| SafetyError::device(device(), e))?;
        let prof = JointProfile::new(velocity_scaling, acceleration_scaling);
        prof.check().map_err(|e| SafetyError::device(device(), e))?;
        let speed = self.arm_slot(role)?.limits.max_linear_speed;
        let path = self.verify_straight(role, MotionTarget::Joints(q), speed, checked)?;
        self.commands += 1;
        let slot = self.arm_slot(role)?;
        let id = slot
            .arm
            .move_joints(&q, &prof)
            .map_err(|e| SafetyError::device(format!("{} joint move", device()), e))?;
        self.record_path(role, id, path);
        Ok(id)
    }

    /// One servo setpoint. Refused during a force task (the host servoes then), outside the
    /// workspace, or if reaching it within one control period would exceed the speed limit.
    pub fn arm_servo(&mut self, role: &str, setpoint: &Pose) -> SafetyResult<()> {
        self.check_overload(role)?;
        let period = self.control_period.as_secs_f64();
        // Named only on an error: no allocation on the way through.
        let device = || arm_name(role);
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                device(),
                "the force controller owns the servo stream",
            ));
        }
        slot.workspace.check(device, setpoint)?;
        let current = slot
            .arm
            .tool_pose()
            .map_err(|e| SafetyError::device(format!("{} tool pose", device()), e))?;
        let v = (setpoint.translation.vector - current.translation.vector).norm() / period;
        if v > slot.limits.max_linear_speed {
            return Err(SafetyError::LimitExceeded {
                device: device(),
                what: "the servo step's speed (m/s)".into(),
                value: v,
                limit: slot.limits.max_linear_speed,
                limit_name: "arm's declared limit",
            });
        }
        slot.arm
            .servo_cartesian(setpoint)
            .map_err(|e| SafetyError::device(format!("{} servo", device()), e))
    }

    pub fn arm_status(
        &mut self,
        role: &str,
        id: CommandId,
    ) -> SafetyResult<driver_api::CommandStatus> {
        let slot = self.arm_slot(role)?;
        if let Some(why) = &slot.overload {
            return Ok(driver_api::CommandStatus::Failed(
                driver_api::DeviceError::Fault(format!("protective stop: {why}")),
            ));
        }
        if let Some(k) = self.arms.iter().position(|a| a.role == role)
            && let Some(status) = self.host_command_status(k, id)
        {
            return Ok(status);
        }
        let slot = self.arm_slot(role)?;
        let status = slot.arm.status(id);
        // An arm whose motion failed on a fault or a broken link (slave mode ended, no reply)
        // cannot be trusted to hold still: the role's protective stop latches now, as the
        // watchdog would at its next look (which a run that ends on the failure may not get).
        // A refusal (limits) is the command's failure only.
        if let driver_api::CommandStatus::Failed(e) = &status
            && SafetyError::breaks_the_arm(e)
            && let Some(k) = self.arms.iter().position(|a| a.role == role)
        {
            self.latch(k, format!("arm `{role}`: motion failed: {e}"));
        }
        Ok(status)
    }

    /// Why the arm of `role` is in a protective stop, if it is.
    pub fn overload(&self, role: &str) -> Option<String> {
        self.arm_ref(role).ok().and_then(|s| s.overload.clone())
    }

    /// Why the host stopped the last force task of `role`, if it did (cleared when the next
    /// force task starts).
    pub fn host_force_stop(&self, role: &str) -> Option<String> {
        self.arm_ref(role)
            .ok()
            .and_then(|s| s.host_stop_reason.clone())
    }

    /// Motion, gripper and force-task commands the cell has accepted so far (a new command is
    /// an event, not steady state: a driver may allocate its bookkeeping for it).
    pub fn commands_issued(&self) -> u64 {
        self.commands
    }

    /// How old the F/T readings and tracked poses were when used, so far.
    pub fn latency(&self) -> &CellLatency {
        &self.latency
    }

    /// Per arm that streams to a controller: the setpoint-to-wire latency of its driver.
    pub fn stream_latencies(&self) -> Vec<(String, LatencyHistogram)> {
        self.arms
            .iter()
            .filter_map(|a| a.arm.stream_latency().map(|h| (a.role.clone(), h)))
            .collect()
    }

    /// Every latched protective stop: (role, why).
    pub fn protective_stops(&self) -> Vec<(String, String)> {
        self.arms
            .iter()
            .filter_map(|a| a.overload.clone().map(|w| (a.role.clone(), w)))
            .collect()
    }

    /// Leaves a protective stop (an operator's decision, after the cause is removed).
    pub fn clear_overload(&mut self, role: &str) -> SafetyResult<()> {
        self.arm_slot(role)?.overload = None;
        Ok(())
    }

    /// Refuses commands while the role is in a protective stop. A role without an arm (a lone
    /// sensor) has no stop to check.
    fn check_overload(&self, role: &str) -> SafetyResult<()> {
        match self
            .arms
            .iter()
            .find(|a| a.role == role)
            .and_then(|a| a.overload.as_ref())
        {
            Some(why) => Err(SafetyError::ProtectiveStop {
                device: format!("role `{role}`"),
                reason: why.clone(),
            }),
            None => Ok(()),
        }
    }

    pub fn arm_stop(&mut self, role: &str) -> SafetyResult<()> {
        if let Some(k) = self.arms.iter().position(|a| a.role == role) {
            self.end_trajectory(k, driver_api::CommandStatus::Cancelled);
        }
        self.arm_slot(role)?
            .arm
            .stop()
            .map_err(|e| SafetyError::device(format!("arm `{role}` stop"), e))
    }

    pub fn arm_tool_pose(&mut self, role: &str) -> SafetyResult<Pose> {
        self.arm_slot(role)?
            .arm
            .tool_pose()
            .map_err(|e| SafetyError::device(format!("arm `{role}` tool pose"), e))
    }

    pub fn arm_joint_state(&mut self, role: &str) -> SafetyResult<driver_api::JointState> {
        self.arm_slot(role)?
            .arm
            .joint_state()
            .map_err(|e| SafetyError::device(format!("arm `{role}` joint state"), e))
    }

    pub fn arm_base_pose(&self, role: &str) -> SafetyResult<Pose> {
        Ok(self.arm_ref(role)?.base)
    }

    // ---- grippers ----

    /// Refused outside the gripper's declared width, speed and force limits.
    pub fn gripper_move_to(
        &mut self,
        role: &str,
        w: f64,
        v: f64,
        f: f64,
    ) -> SafetyResult<CommandId> {
        self.check_overload(role)?;
        let device = format!("gripper `{role}`");
        let g = self.gripper(role)?;
        g.limits()
            .check(w, v, f)
            .map_err(|e| SafetyError::device(device.clone(), e))?;
        let result = g.move_to(w, v, f);
        self.commands += 1;
        result.map_err(|e| self.gripper_link_fault(role, format!("{device} move"), e))
    }

    pub fn gripper_stop(&mut self, role: &str) -> SafetyResult<()> {
        let result = self.gripper(role)?.stop();
        result.map_err(|e| self.gripper_link_fault(role, format!("gripper `{role}` stop"), e))
    }

    /// A gripper whose link failed (no reply, a garbled one after the driver's retries, a
    /// dropped connection) cannot be trusted to hold or let go: the role's protective stop
    /// latches, as the watchdog would once the status goes stale. A refusal (limits, a
    /// gripper fault it reports) is the command's failure only.
    fn gripper_link_fault(
        &mut self,
        role: &str,
        device: String,
        e: driver_api::DeviceError,
    ) -> SafetyError {
        use driver_api::DeviceError as D;
        if matches!(e, D::Protocol(_) | D::NotConnected | D::Timeout { .. })
            && let Some(k) = self.arms.iter().position(|a| a.role == role)
            && self.arms[k].overload.is_none()
        {
            self.latch(k, format!("{device}: {e}"));
        }
        SafetyError::device(device, e)
    }

    /// A command's status; under a protective stop of the role, the command has failed.
    pub fn gripper_status(
        &mut self,
        role: &str,
        id: CommandId,
    ) -> SafetyResult<driver_api::CommandStatus> {
        if let Err(e) = self.check_overload(role) {
            return Ok(driver_api::CommandStatus::Failed(
                driver_api::DeviceError::Fault(e.to_string()),
            ));
        }
        Ok(self.gripper(role)?.status(id))
    }

    pub fn gripper_state(&mut self, role: &str) -> SafetyResult<driver_api::GripperState> {
        self.gripper(role)?
            .state()
            .map_err(|e| SafetyError::device(format!("gripper `{role}` state"), e))
    }

    // ---- sensors, tracker ----

    /// A wrist sensor's reading for a primitive. On an arm's role the watchdog's judgement
    /// applies here too, with the cell's staleness bound (`runtime.ft_stale_ms`): a stale,
    /// saturated or failed reading latches the role's protective stop at once and is an error,
    /// so a primitive never acts on it and never needs a bound of its own.
    pub fn ft_read(&mut self, role: &str) -> SafetyResult<driver_api::WrenchReading> {
        let reading = self.ft(role)?.read();
        if let Some(k) = self.arms.iter().position(|a| a.role == role)
            && let Some(why) = self.ft_problem(role, self.clock.now(), &reading)
        {
            let age = reading
                .as_ref()
                .map(|r| self.clock.now().saturating_sub(r.stamp))
                .unwrap_or_default();
            if self.arms[k].overload.is_none() {
                self.latch(k, why.clone());
            }
            return Err(SafetyError::device(
                format!("F/T sensor `{role}`"),
                match reading {
                    Err(e) => e,
                    Ok(r) => match r.status {
                        driver_api::SensorStatus::Saturated(axes) => {
                            driver_api::DeviceError::Saturated { axes }
                        }
                        _ => driver_api::DeviceError::StaleData { age },
                    },
                },
            ));
        }
        reading.map_err(|e| SafetyError::device(format!("F/T sensor `{role}`"), e))
    }

    /// Tares the wrist sensor of `role` (the tool must be in free space).
    ///
    /// With an arm on the role, this tares the arm's force-control compensation at the current
    /// pose (bias = raw − the modelled end-effector gravity), not the device: biasing the device
    /// as well would remove the end-effector's weight twice, once by the tare and once by the
    /// gravity model, and the controller would feel a phantom force of m·g. A sensor without an
    /// arm gets the device's own software bias.
    pub fn ft_bias(&mut self, role: &str) -> SafetyResult<()> {
        let device = format!("F/T sensor `{role}`");
        if !self.arms.iter().any(|a| a.role == role) {
            return self
                .ft(role)?
                .bias()
                .map_err(|e| SafetyError::device(format!("{device} bias"), e));
        }
        self.check_overload(role)?;
        if self.force_active(role) {
            // Re-taring under a running task would step the measured force.
            return Err(SafetyError::refused(
                device,
                "cannot tare while a force task runs",
            ));
        }
        let reading = self
            .ft(role)?
            .read()
            .map_err(|e| SafetyError::device(format!("{device} bias"), e))?;
        let slot = self.arm_slot(role)?;
        let sensor_pose = slot
            .arm
            .tool_pose()
            .map_err(|e| SafetyError::device(format!("arm `{role}` tool pose"), e))?
            * slot.controller.config().tcp_in_sensor.inverse();
        slot.controller
            .tare(&reading.wrench, &sensor_pose)
            .map_err(|e| SafetyError::ForceConfig {
                device: format!("{device} bias"),
                reason: e.to_string(),
            })
    }

    /// What the arm of `role` feels and where it is, for logs and traces: the compensated
    /// external force (base frame, N: bias and end-effector gravity removed, unfiltered), the
    /// tool position (base frame, m), and whether a force task runs.
    pub fn signals(&mut self, role: &str) -> SafetyResult<ArmSignals> {
        let reading = self
            .ft(role)?
            .read()
            .map_err(|e| SafetyError::device(format!("F/T sensor `{role}`"), e))?;
        let slot = self.arm_slot(role)?;
        let tool = slot
            .arm
            .tool_pose()
            .map_err(|e| SafetyError::device(format!("arm `{role}` tool pose"), e))?;
        let sensor_pose = tool * slot.controller.config().tcp_in_sensor.inverse();
        let external = slot.controller.compensate(&reading.wrench, &sensor_pose);
        Ok(ArmSignals {
            force: sensor_pose.rotation * external.force,
            position: tool.translation.vector,
            force_control: slot.active.is_some(),
            in_contact: slot.active.as_ref().is_some_and(|a| a.state.in_contact),
        })
    }

    pub fn tracker_pose(&mut self, body: &str) -> SafetyResult<driver_api::TrackedPose> {
        let t = self
            .tracker
            .as_ref()
            .ok_or_else(|| no_such(DeviceKind::Tracker, "tracker"))?;
        let p = t
            .pose(body)
            .map_err(|e| SafetyError::device(format!("tracker body `{body}`"), e))?;
        // The tracker is read per body, so its watchdog is here: a pose older than the limit is
        // an error, never a fresh reading.
        let age = self.clock.now().saturating_sub(p.stamp);
        if p.valid {
            self.latency.tracker_to_tree.record(age);
        }
        if p.valid && age > self.staleness.tracker {
            return Err(SafetyError::device(
                format!("tracker body `{body}`"),
                driver_api::DeviceError::StaleData { age },
            ));
        }
        Ok(p)
    }
}

fn no_such(kind: DeviceKind, role: &str) -> SafetyError {
    SafetyError::NoSuchDevice {
        kind,
        role: role.to_string(),
    }
}

/// How errors name an arm.
pub(crate) fn arm_name(role: &str) -> String {
    format!("arm `{role}`")
}
