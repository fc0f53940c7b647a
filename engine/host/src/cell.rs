//! The cell: devices by role, one force controller per arm, and the safety layer.
//!
//! **Only the host touches devices.** Primitives reach them through the plugin vtable, whose
//! callbacks call the methods here; every limit is checked here, in one place.

use crate::convert::pose_from_bt;
use bt_plugin_api::abi::{BtCode, BtForceTask, BtStopKind};
use driver_api::{
    Arm, ArmLimits, CartesianProfile, CommandId, DeviceError, ForceTorqueSensor, Gripper,
    JointProfile, JointVector, Pose, PoseTracker, SharedClock,
};
use force_control::{
    AdaptiveGains, Admittance, Axis, AxisMode, ControlState, ControllerConfig, DisplacementReached,
    DropAmount, DropReference, ForceController, ForceDrop, ForceGains, ForceReached, ForceTask,
    SensorRange, StopReason,
};
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// A refusal or failure to report to the primitive: an ABI code and a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostError {
    pub code: BtCode,
    pub message: String,
}

impl HostError {
    pub fn new(code: BtCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }

    pub fn safety(message: impl Into<String>) -> Self {
        Self::new(BtCode::SAFETY_LIMIT, message)
    }

    /// True for errors that mean the device itself is in trouble (the host then makes it safe).
    pub fn is_device_fault(&self) -> bool {
        matches!(
            self.code,
            BtCode::DEVICE_FAULT | BtCode::NOT_CONNECTED | BtCode::TIMEOUT | BtCode::PROTOCOL
        )
    }
}

impl std::fmt::Display for HostError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The ABI code of a device error.
pub fn device_code(e: &DeviceError) -> BtCode {
    match e {
        DeviceError::Timeout { .. } => BtCode::TIMEOUT,
        DeviceError::StaleData { .. } => BtCode::STALE_DATA,
        DeviceError::Saturated { .. } => BtCode::SATURATED,
        DeviceError::LostTrack { .. } => BtCode::LOST_TRACK,
        DeviceError::UnknownBody { .. } => BtCode::UNKNOWN_BODY,
        DeviceError::GripperFault(_) => BtCode::GRIPPER_FAULT,
        DeviceError::OutOfLimits { .. } => BtCode::OUT_OF_LIMITS,
        DeviceError::Unreachable(_) => BtCode::UNREACHABLE,
        DeviceError::Refused(_) => BtCode::REFUSED,
        DeviceError::Fault(_) => BtCode::DEVICE_FAULT,
        DeviceError::NotConnected => BtCode::NOT_CONNECTED,
        DeviceError::Protocol(_) => BtCode::PROTOCOL,
        DeviceError::UnknownCommand(_) => BtCode::UNKNOWN_COMMAND,
        DeviceError::Unsupported(_) => BtCode::UNSUPPORTED,
        _ => BtCode::OTHER,
    }
}

impl HostError {
    pub fn device(what: &str, e: &DeviceError) -> Self {
        Self::new(device_code(e), format!("{what}: {e}"))
    }
}

pub type HostResult<T> = Result<T, HostError>;

/// An axis-aligned box in an arm's base frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Workspace {
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }

    /// The default box of a VS060 in its base frame: a generous reach, above the table.
    pub fn vs060_default() -> Self {
        Workspace {
            min: Vector3::new(-0.8, -0.8, 0.0),
            max: Vector3::new(0.8, 0.8, 0.9),
        }
    }
}

/// Cell-wide safety limits, on top of each device's declared limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// Largest force magnitude a force task may command or reach (N). The effective limit on an
    /// axis is the smaller of this and the sensor's declared range.
    pub max_force: f64,
    /// Largest torque a force task may command (N·m), likewise capped by the sensor range.
    pub max_torque: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            max_force: 30.0,
            max_torque: 2.0,
        }
    }
}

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
    /// A latched protective stop (the wrist sensor saturated): why, and the arm refuses to move.
    overload: Option<String>,
}

/// Why a force task stopped, as the primitive reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopInfo {
    pub kind: BtStopKind,
    pub value: f64,
    pub reference: f64,
}

struct ActiveForce {
    reference: Pose,
    velocity: Vector6<f64>,
    frame: Pose,
    state: ControlState,
    stop: Option<StopInfo>,
    commanded: Pose,
    last_update: Option<Duration>,
    elapsed: Duration,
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

/// A snapshot of an arm's force task for the primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSnapshot {
    pub active: bool,
    pub state: ControlState,
    pub stop: Option<StopInfo>,
    pub commanded: Pose,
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
            overload: None,
        });
    }

    /// Changes an arm's force-controller configuration (tool point in the sensor frame, the
    /// end-effector's inertial parameters, filter cut-off). Not while a force task runs.
    pub fn configure_force(
        &mut self,
        role: &str,
        f: impl FnOnce(&mut ControllerConfig),
    ) -> HostResult<()> {
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(HostError::safety(format!(
                "arm `{role}`: cannot reconfigure force control while a force task runs"
            )));
        }
        let mut config = *slot.controller.config();
        f(&mut config);
        slot.controller = ForceController::new(config)
            .map_err(|e| HostError::safety(format!("arm `{role}`: force control: {e}")))?;
        Ok(())
    }

    pub fn add_gripper(&mut self, role: &str, g: Box<dyn Gripper>) {
        self.grippers.push((role.into(), g));
    }

    pub fn add_ft(&mut self, role: &str, ft: Box<dyn ForceTorqueSensor>) {
        self.sensors.push((role.into(), ft));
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
    pub fn set_workspace(&mut self, role: &str, ws: Workspace) -> HostResult<()> {
        self.arm_slot(role)?.workspace = ws;
        Ok(())
    }

    pub fn control_period(&self) -> Duration {
        self.control_period
    }

    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    pub fn roles(&self) -> Vec<String> {
        self.arms.iter().map(|a| a.role.clone()).collect()
    }

    fn arm_slot(&mut self, role: &str) -> HostResult<&mut ArmSlot> {
        self.arms
            .iter_mut()
            .find(|a| a.role == role)
            .ok_or_else(|| {
                HostError::new(
                    BtCode::NO_SUCH_DEVICE,
                    format!("the cell has no arm `{role}`"),
                )
            })
    }

    fn arm_ref(&self, role: &str) -> HostResult<&ArmSlot> {
        self.arms.iter().find(|a| a.role == role).ok_or_else(|| {
            HostError::new(
                BtCode::NO_SUCH_DEVICE,
                format!("the cell has no arm `{role}`"),
            )
        })
    }

    fn gripper(&mut self, role: &str) -> HostResult<&mut Box<dyn Gripper>> {
        self.grippers
            .iter_mut()
            .find(|(r, _)| r == role)
            .map(|(_, g)| g)
            .ok_or_else(|| {
                HostError::new(
                    BtCode::NO_SUCH_DEVICE,
                    format!("the cell has no gripper `{role}`"),
                )
            })
    }

    fn ft(&mut self, role: &str) -> HostResult<&mut Box<dyn ForceTorqueSensor>> {
        self.sensors
            .iter_mut()
            .find(|(r, _)| r == role)
            .map(|(_, g)| g)
            .ok_or_else(|| {
                HostError::new(
                    BtCode::NO_SUCH_DEVICE,
                    format!("the cell has no force/torque sensor `{role}`"),
                )
            })
    }

    // ---- arms ----

    /// Moves the tool to `target` (base frame). Refused, never clamped: a speed or acceleration
    /// above the arm's declared limits, a target outside the workspace box, or a force task
    /// running on the arm.
    pub fn arm_move_cartesian(
        &mut self,
        role: &str,
        target: &Pose,
        profile: &bt_plugin_api::abi::BtCartesianProfile,
    ) -> HostResult<CommandId> {
        self.check_overload(role)?;
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(HostError::new(
                BtCode::REFUSED,
                format!("arm `{role}`: a force task is running; release it before a move"),
            ));
        }
        let l = slot.limits;
        let pick = |v: f64, max: f64, what: &str| -> HostResult<f64> {
            if !v.is_finite() {
                return Err(HostError::new(
                    BtCode::BAD_ARGUMENT,
                    format!("{what} is not finite"),
                ));
            }
            if v <= 0.0 {
                return Ok(max);
            }
            if v > max {
                return Err(HostError::safety(format!(
                    "arm `{role}`: {what} {v} exceeds the arm's declared limit {max}"
                )));
            }
            Ok(v)
        };
        if profile.linear_speed.is_nan() || profile.linear_speed <= 0.0 {
            return Err(HostError::new(
                BtCode::BAD_ARGUMENT,
                format!(
                    "arm `{role}`: linear speed must be > 0, got {}",
                    profile.linear_speed
                ),
            ));
        }
        let p = CartesianProfile {
            max_linear_speed: pick(
                profile.linear_speed,
                l.max_linear_speed,
                "linear speed (m/s)",
            )?,
            max_angular_speed: pick(
                profile.angular_speed,
                l.max_angular_speed,
                "angular speed (rad/s)",
            )?,
            max_linear_acceleration: pick(
                profile.linear_acceleration,
                l.max_linear_acceleration,
                "linear acceleration (m/s²)",
            )?,
            max_angular_acceleration: pick(
                profile.angular_acceleration,
                l.max_angular_acceleration,
                "angular acceleration (rad/s²)",
            )?,
        };
        check_workspace(slot, target)?;
        slot.arm
            .move_cartesian(target, &p)
            .map_err(|e| HostError::device(&format!("arm `{role}` move"), &e))
    }

    /// Moves the joints. Refused outside the declared joint limits or with scalings outside (0, 1].
    pub fn arm_move_joints(
        &mut self,
        role: &str,
        target: &[f64; 6],
        velocity_scaling: f64,
        acceleration_scaling: f64,
    ) -> HostResult<CommandId> {
        self.check_overload(role)?;
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(HostError::new(
                BtCode::REFUSED,
                format!("arm `{role}`: a force task is running; release it before a move"),
            ));
        }
        let q = JointVector::from_column_slice(target);
        slot.limits
            .check_joint_positions(&q)
            .map_err(|e| HostError::safety(format!("arm `{role}`: {e}")))?;
        let prof = JointProfile::new(velocity_scaling, acceleration_scaling);
        prof.check()
            .map_err(|e| HostError::safety(format!("arm `{role}`: {e}")))?;
        slot.arm
            .move_joints(&q, &prof)
            .map_err(|e| HostError::device(&format!("arm `{role}` joint move"), &e))
    }

    /// One servo setpoint. Refused during a force task (the host servoes then), outside the
    /// workspace, or if reaching it within one control period would exceed the speed limit.
    pub fn arm_servo(&mut self, role: &str, setpoint: &Pose) -> HostResult<()> {
        self.check_overload(role)?;
        let period = self.control_period.as_secs_f64();
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(HostError::new(
                BtCode::REFUSED,
                format!("arm `{role}`: the force controller owns the servo stream"),
            ));
        }
        check_workspace(slot, setpoint)?;
        let current = slot
            .arm
            .tool_pose()
            .map_err(|e| HostError::device(&format!("arm `{role}` tool pose"), &e))?;
        let v = (setpoint.translation.vector - current.translation.vector).norm() / period;
        if v > slot.limits.max_linear_speed {
            return Err(HostError::safety(format!(
                "arm `{role}`: servo step implies {v:.3} m/s, above the declared {} m/s",
                slot.limits.max_linear_speed
            )));
        }
        slot.arm
            .servo_cartesian(setpoint)
            .map_err(|e| HostError::device(&format!("arm `{role}` servo"), &e))
    }

    pub fn arm_status(
        &mut self,
        role: &str,
        id: CommandId,
    ) -> HostResult<driver_api::CommandStatus> {
        let slot = self.arm_slot(role)?;
        if let Some(why) = &slot.overload {
            return Ok(driver_api::CommandStatus::Failed(DeviceError::Fault(
                why.clone(),
            )));
        }
        Ok(slot.arm.status(id))
    }

    /// Why the arm of `role` is in a protective stop, if it is.
    pub fn overload(&self, role: &str) -> Option<String> {
        self.arm_ref(role).ok().and_then(|s| s.overload.clone())
    }

    /// Leaves a protective stop (an operator's decision, after the cause is removed).
    pub fn clear_overload(&mut self, role: &str) -> HostResult<()> {
        self.arm_slot(role)?.overload = None;
        Ok(())
    }

    /// Refuses motion while the arm is in a protective stop.
    fn check_overload(&mut self, role: &str) -> HostResult<()> {
        match &self.arm_slot(role)?.overload {
            Some(why) => Err(HostError::safety(format!(
                "arm `{role}` is in a protective stop: {why}"
            ))),
            None => Ok(()),
        }
    }

    pub fn arm_stop(&mut self, role: &str) -> HostResult<()> {
        self.arm_slot(role)?
            .arm
            .stop()
            .map_err(|e| HostError::device(&format!("arm `{role}` stop"), &e))
    }

    pub fn arm_tool_pose(&mut self, role: &str) -> HostResult<Pose> {
        self.arm_slot(role)?
            .arm
            .tool_pose()
            .map_err(|e| HostError::device(&format!("arm `{role}` tool pose"), &e))
    }

    pub fn arm_joint_state(&mut self, role: &str) -> HostResult<driver_api::JointState> {
        self.arm_slot(role)?
            .arm
            .joint_state()
            .map_err(|e| HostError::device(&format!("arm `{role}` joint state"), &e))
    }

    pub fn arm_base_pose(&self, role: &str) -> HostResult<Pose> {
        Ok(self.arm_ref(role)?.base)
    }

    // ---- grippers ----

    /// Refused outside the gripper's declared width, speed and force limits.
    pub fn gripper_move_to(&mut self, role: &str, w: f64, v: f64, f: f64) -> HostResult<CommandId> {
        let g = self.gripper(role)?;
        g.limits()
            .check(w, v, f)
            .map_err(|e| HostError::safety(format!("gripper `{role}`: {e}")))?;
        g.move_to(w, v, f)
            .map_err(|e| HostError::device(&format!("gripper `{role}` move"), &e))
    }

    pub fn gripper_stop(&mut self, role: &str) -> HostResult<()> {
        self.gripper(role)?
            .stop()
            .map_err(|e| HostError::device(&format!("gripper `{role}` stop"), &e))
    }

    pub fn gripper_status(
        &mut self,
        role: &str,
        id: CommandId,
    ) -> HostResult<driver_api::CommandStatus> {
        Ok(self.gripper(role)?.status(id))
    }

    pub fn gripper_state(&mut self, role: &str) -> HostResult<driver_api::GripperState> {
        self.gripper(role)?
            .state()
            .map_err(|e| HostError::device(&format!("gripper `{role}` state"), &e))
    }

    // ---- sensors, tracker ----

    pub fn ft_read(&mut self, role: &str) -> HostResult<driver_api::WrenchReading> {
        self.ft(role)?
            .read()
            .map_err(|e| HostError::device(&format!("F/T sensor `{role}`"), &e))
    }

    /// Tares the wrist sensor of `role` (the tool must be in free space).
    ///
    /// With an arm on the role, this tares the arm's force-control compensation at the current
    /// pose (bias = raw − the modelled end-effector gravity), not the device: biasing the device
    /// as well would remove the end-effector's weight twice, once by the tare and once by the
    /// gravity model, and the controller would feel a phantom force of m·g. A sensor without an
    /// arm gets the device's own software bias.
    pub fn ft_bias(&mut self, role: &str) -> HostResult<()> {
        if !self.arms.iter().any(|a| a.role == role) {
            return self
                .ft(role)?
                .bias()
                .map_err(|e| HostError::device(&format!("F/T sensor `{role}` bias"), &e));
        }
        if self.force_active(role) {
            // Re-taring under a running task would step the measured force.
            return Err(HostError::new(
                BtCode::REFUSED,
                format!("F/T sensor `{role}`: cannot tare while a force task runs"),
            ));
        }
        let reading = self
            .ft(role)?
            .read()
            .map_err(|e| HostError::device(&format!("F/T sensor `{role}` bias"), &e))?;
        let slot = self.arm_slot(role)?;
        let sensor_pose = slot
            .arm
            .tool_pose()
            .map_err(|e| HostError::device(&format!("arm `{role}` tool pose"), &e))?
            * slot.controller.config().tcp_in_sensor.inverse();
        slot.controller
            .tare(&reading.wrench, &sensor_pose)
            .map_err(|e| HostError::safety(format!("F/T sensor `{role}` bias: {e}")))
    }

    /// What the arm of `role` feels and where it is, for logs and traces: the compensated
    /// external force (base frame, N: bias and end-effector gravity removed, unfiltered), the
    /// tool position (base frame, m), and whether a force task runs.
    pub fn signals(&mut self, role: &str) -> HostResult<ArmSignals> {
        let reading = self
            .ft(role)?
            .read()
            .map_err(|e| HostError::device(&format!("F/T sensor `{role}`"), &e))?;
        let slot = self.arm_slot(role)?;
        let tool = slot
            .arm
            .tool_pose()
            .map_err(|e| HostError::device(&format!("arm `{role}` tool pose"), &e))?;
        let sensor_pose = tool * slot.controller.config().tcp_in_sensor.inverse();
        let external = slot.controller.compensate(&reading.wrench, &sensor_pose);
        Ok(ArmSignals {
            force: sensor_pose.rotation * external.force,
            position: tool.translation.vector,
            force_control: slot.active.is_some(),
            in_contact: slot.active.as_ref().is_some_and(|a| a.state.in_contact),
        })
    }

    pub fn tracker_pose(&mut self, body: &str) -> HostResult<driver_api::TrackedPose> {
        let t = self
            .tracker
            .as_ref()
            .ok_or_else(|| HostError::new(BtCode::NO_SUCH_DEVICE, "the cell has no tracker"))?;
        t.pose(body)
            .map_err(|e| HostError::device(&format!("tracker body `{body}`"), &e))
    }

    // ---- force control ----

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
    pub fn force_start(&mut self, role: &str, t: &BtForceTask) -> HostResult<()> {
        self.check_overload(role)?;
        let caps = self.force_caps(role);
        let max_force = self.limits.max_force.min(caps[0].max(caps[1]).max(caps[2]));
        let slot = self.arm_slot(role)?;
        // One force task per arm: a second would silently take over the first leaf's.
        if slot.active.is_some() {
            return Err(HostError::new(
                BtCode::REFUSED,
                format!("arm `{role}`: a force task is already running; release it first"),
            ));
        }
        let frame = pose_from_bt(&t.frame).ok_or_else(|| {
            HostError::new(BtCode::BAD_ARGUMENT, "task frame is not a finite pose")
        })?;
        let mut task = ForceTask::default().with_frame(frame);
        for (i, a) in t.axes.iter().enumerate() {
            let axis = Axis::ALL[i];
            let mode = match a.kind {
                bt_plugin_api::abi::BtAxisModeKind::POSITION => AxisMode::Position,
                bt_plugin_api::abi::BtAxisModeKind::FORCE => AxisMode::Force {
                    setpoint: a.setpoint,
                },
                bt_plugin_api::abi::BtAxisModeKind::ADMITTANCE => {
                    AxisMode::Admittance(Admittance {
                        mass: a.mass,
                        damping: a.damping,
                        stiffness: a.stiffness,
                        setpoint: a.setpoint,
                    })
                }
                other => {
                    return Err(HostError::new(
                        BtCode::BAD_ARGUMENT,
                        format!("axis {i}: unknown mode code {}", other.0),
                    ));
                }
            };
            if !matches!(mode, AxisMode::Position)
                && (a.setpoint.is_nan() || a.setpoint.abs() > caps[i])
            {
                return Err(HostError::safety(format!(
                    "arm `{role}`: setpoint {} on axis {} exceeds the limit {} (sensor range and cell limit)",
                    a.setpoint,
                    force_control::AXIS_NAMES[i],
                    caps[i]
                )));
            }
            task = task.with_axis(axis, mode);
        }
        task.gains = match t.gains.kind {
            bt_plugin_api::abi::BtGainsKind::FIXED => ForceGains::Fixed {
                kp: Vector6::from_column_slice(&t.gains.kp),
                kv: Vector6::from_column_slice(&t.gains.kv),
            },
            bt_plugin_api::abi::BtGainsKind::ADAPTIVE => ForceGains::Adaptive(AdaptiveGains {
                bandwidth: t.gains.bandwidth,
                derivative_time: t.gains.derivative_time,
                ..AdaptiveGains::default()
            }),
            _ => ForceGains::default(),
        };
        if t.limits.use_default == 0 {
            task.limits.max_speed = Vector6::from_column_slice(&t.limits.max_speed);
            task.limits.approach_speed = Vector6::from_column_slice(&t.limits.approach_speed);
            task.limits.max_translation = t.limits.max_translation;
            task.limits.max_rotation = t.limits.max_rotation;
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
        let s = &t.stop;
        if s.contact_threshold_on > 0.0 {
            task.contact.threshold_on = s.contact_threshold_on;
        }
        if s.contact_threshold_off > 0.0 {
            task.contact.threshold_off = s.contact_threshold_off;
        }
        // Durations from a plugin are untrusted: NaN, infinite or huge ones are a bad argument.
        let secs = |x: f64, what: &str| {
            Duration::try_from_secs_f64(x.max(0.0)).map_err(|_| {
                HostError::new(
                    BtCode::BAD_ARGUMENT,
                    format!("force task: `{what}` = {x} s is not a duration"),
                )
            })
        };
        if s.contact_dwell_s > 0.0 {
            task.contact.dwell = secs(s.contact_dwell_s, "contact_dwell_s")?;
        }
        task.stop.force_reached = (s.force_reached != 0).then_some(ForceReached {
            tolerance: s.force_reached_tolerance,
            hold: secs(s.force_reached_hold_s, "force_reached_hold_s")?,
        });
        task.stop.displacement = (s.displacement != 0).then_some(DisplacementReached {
            direction: crate::convert::vec3_from_bt(&s.displacement_direction),
            distance: s.displacement_distance,
        });
        task.stop.force_drop = (s.force_drop != 0).then_some(ForceDrop {
            amount: if s.force_drop_relative != 0 {
                DropAmount::Relative(s.force_drop_amount)
            } else {
                DropAmount::Absolute(s.force_drop_amount)
            },
            reference: if s.force_drop_from_peak != 0 {
                DropReference::Peak
            } else {
                DropReference::Setpoint
            },
        });
        task.stop.force_limit = Some(if s.force_limit > 0.0 {
            s.force_limit.min(max_force)
        } else {
            max_force
        });
        task.stop.timeout = if s.timeout_s > 0.0 {
            Some(secs(s.timeout_s, "timeout_s")?)
        } else {
            None
        };
        let vel = Vector6::from_column_slice(&t.reference_velocity);
        if !vel.iter().all(|v| v.is_finite()) {
            return Err(HostError::new(
                BtCode::BAD_ARGUMENT,
                "reference velocity is not finite",
            ));
        }
        check_twist(&l, &vel, role)?;
        let reference = slot
            .arm
            .tool_pose()
            .map_err(|e| HostError::device(&format!("arm `{role}` tool pose"), &e))?;
        slot.controller
            .configure(task)
            .map_err(|e| HostError::new(BtCode::FORCE_CONFIG, format!("arm `{role}`: {e}")))?;
        // Stop any position motion: the controller owns the arm now.
        slot.arm
            .stop()
            .map_err(|e| HostError::device(&format!("arm `{role}` stop"), &e))?;
        slot.last_stop = None;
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

    fn active(&mut self, role: &str) -> HostResult<(&mut ForceController, &mut ActiveForce)> {
        let slot = self.arm_slot(role)?;
        match slot.active.as_mut() {
            Some(a) => Ok((&mut slot.controller, a)),
            None => Err(HostError::new(
                BtCode::FORCE_NOT_ACTIVE,
                format!("arm `{role}`: no force task is running"),
            )),
        }
    }

    pub fn force_set_setpoint(&mut self, role: &str, axis: usize, value: f64) -> HostResult<()> {
        let caps = self.force_caps(role);
        let Some(&cap) = caps.get(axis) else {
            return Err(HostError::new(
                BtCode::BAD_ARGUMENT,
                format!("axis {axis} is not in 0..6"),
            ));
        };
        if value.is_nan() || value.abs() > cap {
            return Err(HostError::safety(format!(
                "arm `{role}`: setpoint {value} on axis {} exceeds the limit {cap}",
                force_control::AXIS_NAMES[axis]
            )));
        }
        let (c, _) = self.active(role)?;
        c.set_force_setpoint(Axis::ALL[axis], value)
            .map_err(|e| HostError::new(BtCode::FORCE_CONFIG, e.to_string()))
    }

    pub fn force_set_reference(&mut self, role: &str, pose: &Pose) -> HostResult<()> {
        let slot = self.arm_slot(role)?;
        check_workspace(slot, pose)?;
        let (_, a) = self.active(role)?;
        a.reference = *pose;
        Ok(())
    }

    pub fn force_set_velocity(&mut self, role: &str, twist: &[f64; 6]) -> HostResult<()> {
        let v = Vector6::from_column_slice(twist);
        if !v.iter().all(|x| x.is_finite()) {
            return Err(HostError::new(
                BtCode::BAD_ARGUMENT,
                "velocity is not finite",
            ));
        }
        let l = self.arm_ref(role)?.limits;
        check_twist(&l, &v, role)?;
        let (_, a) = self.active(role)?;
        a.velocity = v;
        Ok(())
    }

    pub fn force_state(&mut self, role: &str) -> HostResult<ForceSnapshot> {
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
    pub fn force_release(&mut self, role: &str) -> HostResult<()> {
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

    /// The sensor watchdog, every control step and in every mode: a saturated wrist sensor
    /// means a collision or an overload beyond what the sensor can measure, so the arm is stopped,
    /// its force control released, and a protective stop latched. The running primitive sees its
    /// command fail with the reason; the task fails.
    fn watch_sensors(&mut self) {
        for k in 0..self.arms.len() {
            if self.arms[k].overload.is_some() {
                continue;
            }
            let role = self.arms[k].role.clone();
            let Some(status) = self
                .sensors
                .iter()
                .find(|(r, _)| *r == role)
                .and_then(|(_, s)| s.read().ok())
                .map(|r| r.status)
            else {
                continue;
            };
            if let driver_api::SensorStatus::Saturated(axes) = status {
                let why =
                    format!("F/T sensor `{role}` saturated ({axes:?}): overload or collision");
                tracing::error!(target: "bt_host", "{why}; stopping arm `{role}`");
                self.make_safe(&role);
                self.arms[k].overload = Some(why);
            }
        }
    }

    /// Makes an arm safe: releases its force task and stops it. Errors are ignored (best effort:
    /// this runs after a fault).
    pub fn make_safe(&mut self, role: &str) {
        let _ = self.force_release(role);
        let _ = self.arm_stop(role);
    }

    /// One control step at `now`: every active force controller whose period is due reads its
    /// F/T sensor, updates, and servoes its arm. A sensor or arm fault, a controller fault or a
    /// commanded pose outside the workspace stops the arm and latches a stop reason.
    pub fn step(&mut self, now: Duration) {
        self.watch_sensors();
        let period = self.control_period;
        for k in 0..self.arms.len() {
            let role = self.arms[k].role.clone();
            let due = match &self.arms[k].active {
                Some(a) if a.stop.is_none() => a
                    .last_update
                    .is_none_or(|t| now.saturating_sub(t) + Duration::from_micros(1) >= period),
                _ => false,
            };
            if !due {
                continue;
            }
            let reading = self
                .sensors
                .iter()
                .find(|(r, _)| *r == role)
                .map(|(_, s)| s.read());
            let slot = &mut self.arms[k];
            let result = (|| -> Result<(), String> {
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
                let a = slot.active.as_mut().expect("checked above");
                let dt = a
                    .last_update
                    .map_or(0.0, |t| now.saturating_sub(t).as_secs_f64());
                if dt > 0.0 {
                    let lin = a.frame.rotation * a.velocity.fixed_rows::<3>(0).into_owned() * dt;
                    let ang = a.frame.rotation * a.velocity.fixed_rows::<3>(3).into_owned() * dt;
                    a.reference.translation.vector += lin;
                    a.reference.rotation =
                        UnitQuaternion::from_scaled_axis(ang) * a.reference.rotation;
                    a.elapsed += now.saturating_sub(a.last_update.unwrap_or(now));
                }
                a.last_update = Some(now);
                let out = slot
                    .controller
                    .update(now, &reading.wrench, &sensor_pose, &a.reference);
                // The speed limit holds under force control too: a reference that jumps (a
                // primitive's `set_reference`) must not become a jump of the servo stream.
                let h = dt.max(period.as_secs_f64());
                let lin = (out.commanded_pose.translation.vector - a.commanded.translation.vector)
                    .norm()
                    / h;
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
                let slot = &mut self.arms[k];
                let _ = slot.arm.stop();
                if let Some(a) = slot.active.as_mut()
                    && a.stop
                        .is_none_or(|s| s.kind != BtStopKind::CONTROLLER_FAULT)
                {
                    a.stop = Some(StopInfo {
                        kind: BtStopKind::HOST_SAFETY,
                        value: 0.0,
                        reference: 0.0,
                    });
                }
                tracing::warn!(target: "bt_host::cell", arm = %role, "force task stopped: {msg}");
            }
        }
    }
}

fn check_workspace(slot: &ArmSlot, p: &Pose) -> HostResult<()> {
    let v = p.translation.vector;
    if !v.iter().all(|x| x.is_finite()) {
        return Err(HostError::new(
            BtCode::BAD_ARGUMENT,
            "target is not a finite pose",
        ));
    }
    if slot.workspace.contains(&v) {
        Ok(())
    } else {
        Err(HostError::safety(format!(
            "arm `{}`: target ({:.4}, {:.4}, {:.4}) m is outside the workspace box [{:?} .. {:?}]",
            slot.role,
            v.x,
            v.y,
            v.z,
            slot.workspace.min.as_slice(),
            slot.workspace.max.as_slice()
        )))
    }
}

fn check_twist(l: &ArmLimits, v: &Vector6<f64>, role: &str) -> HostResult<()> {
    let lin = v.fixed_rows::<3>(0).norm();
    let ang = v.fixed_rows::<3>(3).norm();
    if lin > l.max_linear_speed || ang > l.max_angular_speed {
        return Err(HostError::safety(format!(
            "arm `{role}`: reference velocity ({lin} m/s, {ang} rad/s) exceeds the declared limits ({} m/s, {} rad/s)",
            l.max_linear_speed, l.max_angular_speed
        )));
    }
    Ok(())
}

fn stop_info(r: &StopReason) -> StopInfo {
    let (kind, value, reference) = match *r {
        StopReason::ForceReached => (BtStopKind::FORCE_REACHED, 0.0, 0.0),
        StopReason::DisplacementReached { displacement } => {
            (BtStopKind::DISPLACEMENT_REACHED, displacement, 0.0)
        }
        StopReason::ForceDrop { reference, force } => (BtStopKind::FORCE_DROP, force, reference),
        StopReason::ForceLimit { force } => (BtStopKind::FORCE_LIMIT, force, 0.0),
        StopReason::Timeout => (BtStopKind::TIMEOUT, 0.0, 0.0),
        StopReason::Fault(_) => (BtStopKind::CONTROLLER_FAULT, 0.0, 0.0),
    };
    StopInfo {
        kind,
        value,
        reference,
    }
}
