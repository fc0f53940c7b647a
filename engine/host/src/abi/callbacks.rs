//! The host's vtable callbacks: each takes the cell's lock for the one call it makes, never
//! across a plugin's tick, so the force loop on its own thread is never held up by a leaf.

use super::error::{HostError, HostResult, device_code};
use super::force_task::force_task_from_bt;
use crate::cell::{Cell, MotionTarget, PlanMode, SharedCell, StopCause, lock_cell};
use crate::convert::*;
use bt_core::{LeafContext, Level};
use bt_plugin_api::PortValue;
use bt_plugin_api::abi::*;
use driver_api::{CartesianProfile, CommandId, CommandStatus};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::MutexGuard;

/// Devices a leaf instance used since it last started, for the host's cleanup.
#[derive(Debug, Default, Clone)]
pub(crate) struct Used {
    pub(crate) arms: Vec<String>,
    /// Arms on which this leaf started a force task.
    pub(crate) force: Vec<String>,
    /// Grippers this leaf commanded.
    pub(crate) grippers: Vec<String>,
    pub(crate) device_fault: Option<String>,
}

impl Used {
    /// Forgets the devices, keeping the lists' capacity (a restarted leaf does not allocate).
    pub(crate) fn clear(&mut self) {
        self.arms.clear();
        self.force.clear();
        self.grippers.clear();
        self.device_fault = None;
    }

    fn arm(&mut self, role: &str) {
        if !self.arms.iter().any(|r| r == role) {
            self.arms.push(role.to_string());
        }
    }

    fn gripper(&mut self, role: &str) {
        if !self.grippers.iter().any(|r| r == role) {
            self.grippers.push(role.to_string());
        }
    }

    fn force(&mut self, role: &str) {
        if !self.force.iter().any(|r| r == role) {
            self.force.push(role.to_string());
        }
    }
}

/// The host state behind a `*mut BtHostCtx` during one tick or halt.
pub(crate) struct HostCtx<'a, 'b> {
    pub(crate) cell: Option<&'a SharedCell>,
    pub(crate) leaf: &'a mut LeafContext<'b>,
    pub(crate) used: &'a mut Used,
    pub(crate) last_error: String,
    pub(crate) scratch: String,
    pub(crate) provider: &'a str,
}

/// The vtable a v1 plugin gets: the same table (v2 changed no host callback) labelled v1, since
/// a v1 plugin's SDK refuses a host table of another version.
pub static HOST_VTABLE_V1: HostVTable = HostVTable {
    abi_version: ABI_VERSION_V1,
    ..HOST_VTABLE
};

/// The vtable every (v2) plugin gets.
pub static HOST_VTABLE: HostVTable = HostVTable {
    abi_version: ABI_VERSION,
    size: std::mem::size_of::<HostVTable>(),
    now_ns: cb_now,
    log: cb_log,
    last_error: cb_last_error,
    get_input: cb_get_input,
    set_output: cb_set_output,
    is_set: cb_is_set,
    arm_move_cartesian: cb_arm_move_cartesian,
    arm_move_joints: cb_arm_move_joints,
    arm_servo: cb_arm_servo,
    arm_status: cb_arm_status,
    arm_stop: cb_arm_stop,
    arm_tool_pose: cb_arm_tool_pose,
    arm_joint_state: cb_arm_joint_state,
    arm_base_pose: cb_arm_base_pose,
    gripper_move_to: cb_gripper_move_to,
    gripper_stop: cb_gripper_stop,
    gripper_status: cb_gripper_status,
    gripper_state: cb_gripper_state,
    ft_read: cb_ft_read,
    ft_bias: cb_ft_bias,
    tracker_pose: cb_tracker_pose,
    force_start: cb_force_start,
    force_set_setpoint: cb_force_set_setpoint,
    force_set_reference: cb_force_set_reference,
    force_set_velocity: cb_force_set_velocity,
    force_state: cb_force_state,
    force_release: cb_force_release,
    arm_move_planned: cb_arm_move_planned,
};

/// # Safety
/// `ctx` must be the pointer the adapter passed for this call.
unsafe fn hctx<'x>(ctx: *mut BtHostCtx) -> &'x mut HostCtx<'x, 'x> {
    // SAFETY: the adapter passes a live `HostCtx` for the duration of the call, and calls are
    // sequential, so no other reference to it exists while a callback runs.
    unsafe { &mut *ctx.cast::<HostCtx<'x, 'x>>() }
}

/// Runs a callback body: catches panics, records the error message, returns the code.
fn run(ctx: *mut BtHostCtx, f: impl FnOnce(&mut HostCtx<'_, '_>) -> HostResult<()>) -> BtCode {
    if ctx.is_null() {
        return BtCode::BAD_ARGUMENT;
    }
    // SAFETY: see `hctx`.
    let h = unsafe { hctx(ctx) };
    let r = catch_unwind(AssertUnwindSafe(|| f(h)))
        .unwrap_or_else(|_| Err(HostError::new(BtCode::OTHER, "host callback panicked")));
    match r {
        Ok(()) => BtCode::OK,
        Err(e) => {
            if e.device_fault && h.used.device_fault.is_none() {
                h.used.device_fault = Some(e.message.clone());
            }
            h.last_error = e.message;
            e.code
        }
    }
}

/// A plugin's string, borrowed for the call: no allocation unless it is not UTF-8 (then the
/// lossy copy).
fn s(x: &BtStr) -> std::borrow::Cow<'_, str> {
    // SAFETY: the plugin passes strings valid for the call.
    unsafe { x.as_str() }
}

fn out<T>(p: *mut T, v: T) -> HostResult<()> {
    if p.is_null() {
        return Err(HostError::new(BtCode::BAD_ARGUMENT, "null output pointer"));
    }
    // SAFETY: non-null, and the plugin passes a valid, aligned out pointer.
    unsafe { *p = v };
    Ok(())
}

fn inp<'x, T>(p: *const T) -> HostResult<&'x T> {
    if p.is_null() {
        return Err(HostError::new(BtCode::BAD_ARGUMENT, "null input pointer"));
    }
    // SAFETY: non-null, and the plugin passes a valid pointer for the call.
    Ok(unsafe { &*p })
}

/// The cell, locked for one call.
fn cell<'x>(h: &HostCtx<'x, '_>) -> HostResult<MutexGuard<'x, Cell>> {
    h.cell.map(lock_cell).ok_or_else(|| {
        HostError::new(
            BtCode::NO_CELL,
            "this host has no cell (devices unavailable)",
        )
    })
}

fn pose_in(p: *const BtPose) -> HostResult<driver_api::Pose> {
    pose_from_bt(inp(p)?).ok_or_else(|| HostError::new(BtCode::BAD_ARGUMENT, "not a finite pose"))
}

fn status_out(cs: CommandStatus, h: &mut HostCtx<'_, '_>) -> BtCommandStatus {
    let (state, error) = match cs {
        CommandStatus::Pending => (BtCommandState::PENDING, BtCode::OK),
        CommandStatus::Running => (BtCommandState::RUNNING, BtCode::OK),
        CommandStatus::Done => (BtCommandState::DONE, BtCode::OK),
        CommandStatus::Cancelled => (BtCommandState::CANCELLED, BtCode::OK),
        CommandStatus::Failed(e) => {
            let code = device_code(&e);
            h.last_error = e.to_string();
            if matches!(
                code,
                BtCode::DEVICE_FAULT | BtCode::NOT_CONNECTED | BtCode::TIMEOUT | BtCode::PROTOCOL
            ) && h.used.device_fault.is_none()
            {
                h.used.device_fault = Some(e.to_string());
            }
            (BtCommandState::FAILED, code)
        }
    };
    BtCommandStatus { state, error }
}

fn ns(d: std::time::Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// Runs a callback that returns a value rather than a code: a panic must not unwind into the
/// plugin's frames (undefined behaviour across `extern "C"`), so it becomes `fallback`, with the
/// message recorded for `last_error`.
fn run_value<T>(ctx: *mut BtHostCtx, fallback: T, f: impl FnOnce(&mut HostCtx<'_, '_>) -> T) -> T {
    if ctx.is_null() {
        return fallback;
    }
    // SAFETY: see `hctx`.
    let h = unsafe { hctx(ctx) };
    match catch_unwind(AssertUnwindSafe(|| f(&mut *h))) {
        Ok(v) => v,
        Err(_) => {
            h.last_error = "host callback panicked".into();
            fallback
        }
    }
}

unsafe extern "C" fn cb_now(ctx: *mut BtHostCtx) -> u64 {
    run_value(ctx, 0, |h| ns(h.leaf.now()))
}

unsafe extern "C" fn cb_log(ctx: *mut BtHostCtx, level: BtLevel, msg: BtStr) {
    let _ = run(ctx, |h| {
        let m = s(&msg);
        let lvl = match level {
            BtLevel::DEBUG => Level::Debug,
            BtLevel::INFO => Level::Info,
            BtLevel::WARN => Level::Warn,
            _ => Level::Error,
        };
        let path = h.leaf.path();
        match lvl {
            Level::Debug => {
                tracing::debug!(target: "bt_plugin", node = %path, plugin = %h.provider, "{m}")
            }
            Level::Info => {
                tracing::info!(target: "bt_plugin", node = %path, plugin = %h.provider, "{m}")
            }
            Level::Warn => {
                tracing::warn!(target: "bt_plugin", node = %path, plugin = %h.provider, "{m}")
            }
            Level::Error => {
                tracing::error!(target: "bt_plugin", node = %path, plugin = %h.provider, "{m}")
            }
        }
        h.leaf.log(lvl, &m);
        Ok(())
    });
}

unsafe extern "C" fn cb_last_error(ctx: *mut BtHostCtx) -> BtStr {
    // The string lives in the context until the next call.
    run_value(ctx, BtStr::EMPTY, |h| BtStr::new(&h.last_error))
}

unsafe extern "C" fn cb_get_input(ctx: *mut BtHostCtx, port: BtStr, o: *mut BtValue) -> BtCode {
    run(ctx, |h| {
        let name = s(&port);
        let v = h.leaf.input(&name).map_err(|e| {
            let code = match e {
                bt_core::PortError::NoSuchPort(_) => BtCode::NO_SUCH_PORT,
                bt_core::PortError::Unset(_) => BtCode::PORT_UNSET,
                bt_core::PortError::WrongType { .. } => BtCode::PORT_WRONG_TYPE,
                bt_core::PortError::Constraint { .. } => BtCode::PORT_CONSTRAINT,
                _ => BtCode::PORT_UNSET,
            };
            HostError::new(code, e.to_string())
        })?;
        // A string is copied once, into the context's scratch buffer (reused: no allocation
        // once it is large enough), which outlives the call as the ABI requires.
        if let bt_core::Value::String(st) = v {
            h.scratch.clear();
            h.scratch.push_str(st);
            let bt = BtValue {
                tag: BtValueTag::STRING,
                s: BtStr::new(&h.scratch),
                ..BtValue::default()
            };
            return out(o, bt);
        }
        let pv = value_to_port(v).ok_or_else(|| {
            HostError::new(
                BtCode::PORT_WRONG_TYPE,
                format!("port `{name}`: lists do not cross the plugin ABI"),
            )
        })?;
        out(o, pv.to_bt())
    })
}

unsafe extern "C" fn cb_set_output(ctx: *mut BtHostCtx, port: BtStr, v: *const BtValue) -> BtCode {
    run(ctx, |h| {
        let name = s(&port);
        // SAFETY: the value's string is valid for the call.
        let pv = unsafe { PortValue::from_bt(inp(v)?) }
            .ok_or_else(|| HostError::new(BtCode::BAD_ARGUMENT, "unknown value tag"))?;
        let value = port_to_value(&pv)
            .ok_or_else(|| HostError::new(BtCode::BAD_ARGUMENT, "not a finite pose"))?;
        h.leaf.output(&name, value).map_err(|e| {
            let code = match e {
                bt_core::PortError::NoSuchPort(_) => BtCode::NO_SUCH_PORT,
                bt_core::PortError::NotWritable(_) => BtCode::PORT_NOT_WRITABLE,
                _ => BtCode::PORT_WRONG_TYPE,
            };
            HostError::new(code, e.to_string())
        })
    })
}

unsafe extern "C" fn cb_is_set(ctx: *mut BtHostCtx, port: BtStr) -> u8 {
    run_value(ctx, 0, |h| h.leaf.is_set(&s(&port)) as u8)
}

unsafe extern "C" fn cb_arm_move_cartesian(
    ctx: *mut BtHostCtx,
    role: BtStr,
    target: *const BtPose,
    profile: *const BtCartesianProfile,
    id: *mut u64,
) -> BtCode {
    planned_move(ctx, role, target, profile, BtPlanMode::NEVER, id)
}

/// The ABI's profile as the cell's: 0 (or less) means "the arm's declared limit", except for
/// the linear speed, which a primitive must choose.
fn cartesian_profile(c: &Cell, role: &str, p: &BtCartesianProfile) -> HostResult<CartesianProfile> {
    let l = c.arm_limits(role)?;
    if p.linear_speed.is_nan() || p.linear_speed <= 0.0 {
        return Err(HostError::new(
            BtCode::BAD_ARGUMENT,
            format!(
                "arm `{role}`: linear speed must be > 0, got {}",
                p.linear_speed
            ),
        ));
    }
    let or_max = |v: f64, max: f64| if v.is_finite() && v <= 0.0 { max } else { v };
    Ok(CartesianProfile {
        max_linear_speed: p.linear_speed,
        max_angular_speed: or_max(p.angular_speed, l.max_angular_speed),
        max_linear_acceleration: or_max(p.linear_acceleration, l.max_linear_acceleration),
        max_angular_acceleration: or_max(p.angular_acceleration, l.max_angular_acceleration),
    })
}

unsafe extern "C" fn cb_arm_move_planned(
    ctx: *mut BtHostCtx,
    role: BtStr,
    target: *const BtPose,
    profile: *const BtCartesianProfile,
    mode: BtPlanMode,
    id: *mut u64,
) -> BtCode {
    planned_move(ctx, role, target, profile, mode, id)
}

/// A Cartesian move, straight or planned. The collision check and the planning run without
/// the cell's lock (the force loop keeps its rate); the move is then issued under it, checked
/// again if anything moved meanwhile.
fn planned_move(
    ctx: *mut BtHostCtx,
    role: BtStr,
    target: *const BtPose,
    profile: *const BtCartesianProfile,
    mode: BtPlanMode,
    id: *mut u64,
) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        let t = pose_in(target)?;
        let p = *inp(profile)?;
        let mode = match mode {
            BtPlanMode::AUTO => PlanMode::Auto,
            BtPlanMode::ALWAYS => PlanMode::Always,
            BtPlanMode::NEVER => PlanMode::Never,
            other => {
                return Err(HostError::new(
                    BtCode::BAD_ARGUMENT,
                    format!("unknown plan mode {}", other.0),
                ));
            }
        };
        h.used.arm(&role);
        let (profile, prepared) = {
            let mut c = cell(h)?;
            let profile = cartesian_profile(&c, &role, &p)?;
            let prepared =
                c.prepare_motion(&role, MotionTarget::Tool(t), profile.max_linear_speed)?;
            (profile, prepared)
        };
        let Some(prepared) = prepared else {
            if mode == PlanMode::Always {
                return Err(HostError::new(
                    BtCode::UNSUPPORTED,
                    format!("arm `{role}`: the cell has no collision model to plan with"),
                ));
            }
            let id_ = cell(h)?.arm_move_cartesian(&role, &t, &profile)?;
            return out(id, id_.0);
        };
        if mode != PlanMode::Always {
            let checked = prepared.check();
            if checked.is_free() || mode == PlanMode::Never {
                let id_ =
                    cell(h)?.arm_move_cartesian_checked(&role, &t, &profile, Some(checked))?;
                return out(id, id_.0);
            }
            if let Some(why) = checked.collision() {
                h.leaf.log(
                    Level::Info,
                    &format!("arm `{role}`: the straight line {why}; planning"),
                );
            }
        }
        let planned = prepared.plan().map_err(|why| {
            HostError::new(
                BtCode::SAFETY_LIMIT,
                format!("arm `{role}`: no collision-free path to the target: {why}"),
            )
        })?;
        h.leaf
            .log(Level::Info, &format!("arm `{role}`: {}", planned.report));
        let id_ = cell(h)?.arm_run_trajectory(&role, planned)?;
        out(id, id_.0)
    })
}

unsafe extern "C" fn cb_arm_move_joints(
    ctx: *mut BtHostCtx,
    role: BtStr,
    q: *const [f64; 6],
    vs: f64,
    accel: f64,
    id: *mut u64,
) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        let q = *inp(q)?;
        h.used.arm(&role);
        let c = cell(h)?.arm_move_joints(&role, &q, vs, accel)?;
        out(id, c.0)
    })
}

unsafe extern "C" fn cb_arm_servo(ctx: *mut BtHostCtx, role: BtStr, p: *const BtPose) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        let p = pose_in(p)?;
        h.used.arm(&role);
        Ok(cell(h)?.arm_servo(&role, &p)?)
    })
}

unsafe extern "C" fn cb_arm_status(
    ctx: *mut BtHostCtx,
    role: BtStr,
    id: u64,
    o: *mut BtCommandStatus,
) -> BtCode {
    run(ctx, |h| {
        let st = cell(h)?.arm_status(&s(&role), CommandId(id))?;
        let bt = status_out(st, h);
        out(o, bt)
    })
}

unsafe extern "C" fn cb_arm_stop(ctx: *mut BtHostCtx, role: BtStr) -> BtCode {
    run(ctx, |h| Ok(cell(h)?.arm_stop(&s(&role))?))
}

unsafe extern "C" fn cb_arm_tool_pose(ctx: *mut BtHostCtx, role: BtStr, o: *mut BtPose) -> BtCode {
    run(ctx, |h| {
        let p = cell(h)?.arm_tool_pose(&s(&role))?;
        out(o, pose_to_bt(&p))
    })
}

unsafe extern "C" fn cb_arm_joint_state(
    ctx: *mut BtHostCtx,
    role: BtStr,
    o: *mut BtJointState,
) -> BtCode {
    run(ctx, |h| {
        let j = cell(h)?.arm_joint_state(&s(&role))?;
        out(
            o,
            BtJointState {
                positions: std::array::from_fn(|i| j.positions[i]),
                velocities: std::array::from_fn(|i| j.velocities[i]),
                stamp_ns: ns(j.stamp),
            },
        )
    })
}

unsafe extern "C" fn cb_arm_base_pose(ctx: *mut BtHostCtx, role: BtStr, o: *mut BtPose) -> BtCode {
    run(ctx, |h| {
        let p = cell(h)?.arm_base_pose(&s(&role))?;
        out(o, pose_to_bt(&p))
    })
}

unsafe extern "C" fn cb_gripper_move_to(
    ctx: *mut BtHostCtx,
    role: BtStr,
    w: f64,
    v: f64,
    f: f64,
    id: *mut u64,
) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        h.used.gripper(&role);
        let c = cell(h)?.gripper_move_to(&role, w, v, f)?;
        out(id, c.0)
    })
}

unsafe extern "C" fn cb_gripper_stop(ctx: *mut BtHostCtx, role: BtStr) -> BtCode {
    run(ctx, |h| Ok(cell(h)?.gripper_stop(&s(&role))?))
}

unsafe extern "C" fn cb_gripper_status(
    ctx: *mut BtHostCtx,
    role: BtStr,
    id: u64,
    o: *mut BtCommandStatus,
) -> BtCode {
    run(ctx, |h| {
        let st = cell(h)?.gripper_status(&s(&role), CommandId(id))?;
        let bt = status_out(st, h);
        out(o, bt)
    })
}

unsafe extern "C" fn cb_gripper_state(
    ctx: *mut BtHostCtx,
    role: BtStr,
    o: *mut BtGripperState,
) -> BtCode {
    run(ctx, |h| {
        let g = cell(h)?.gripper_state(&s(&role))?;
        use driver_api::ObjectDetection as O;
        out(
            o,
            BtGripperState {
                width: g.width,
                object: match g.object {
                    O::Moving => BtObjectDetection::MOVING,
                    O::ContactWhileOpening => BtObjectDetection::CONTACT_WHILE_OPENING,
                    O::ContactWhileClosing => BtObjectDetection::CONTACT_WHILE_CLOSING,
                    O::AtTargetNoObject => BtObjectDetection::AT_TARGET_NO_OBJECT,
                },
                at_target: g.at_target as u8,
                faulted: g.fault.is_some() as u8,
                stamp_ns: ns(g.stamp),
            },
        )
    })
}

unsafe extern "C" fn cb_ft_read(
    ctx: *mut BtHostCtx,
    role: BtStr,
    o: *mut BtWrenchReading,
) -> BtCode {
    run(ctx, |h| {
        let r = cell(h)?.ft_read(&s(&role))?;
        use driver_api::SensorStatus as S;
        let (status, axes) = match r.status {
            S::Ok => (BtSensorStatus::OK, 0),
            S::Saturated(m) => (BtSensorStatus::SATURATED, m.0),
            S::Stale => (BtSensorStatus::STALE, 0),
        };
        out(
            o,
            BtWrenchReading {
                wrench: wrench_to_bt(&r.wrench),
                stamp_ns: ns(r.stamp),
                status,
                saturated_axes: axes,
            },
        )
    })
}

unsafe extern "C" fn cb_ft_bias(ctx: *mut BtHostCtx, role: BtStr) -> BtCode {
    run(ctx, |h| Ok(cell(h)?.ft_bias(&s(&role))?))
}

unsafe extern "C" fn cb_tracker_pose(
    ctx: *mut BtHostCtx,
    body: BtStr,
    o: *mut BtTrackedPose,
) -> BtCode {
    run(ctx, |h| {
        let t = cell(h)?.tracker_pose(&s(&body))?;
        out(
            o,
            BtTrackedPose {
                pose: pose_to_bt(&t.pose),
                valid: t.valid as u8,
                stamp_ns: ns(t.stamp),
            },
        )
    })
}

unsafe extern "C" fn cb_force_start(
    ctx: *mut BtHostCtx,
    role: BtStr,
    t: *const BtForceTask,
) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        let t = *inp(t)?;
        h.used.arm(&role);
        let request = force_task_from_bt(&t)?;
        cell(h)?.force_start(&role, request)?;
        h.used.force(&role);
        Ok(())
    })
}

unsafe extern "C" fn cb_force_set_setpoint(
    ctx: *mut BtHostCtx,
    role: BtStr,
    axis: u32,
    v: f64,
) -> BtCode {
    run(ctx, |h| {
        Ok(cell(h)?.force_set_setpoint(&s(&role), axis as usize, v)?)
    })
}

unsafe extern "C" fn cb_force_set_reference(
    ctx: *mut BtHostCtx,
    role: BtStr,
    p: *const BtPose,
) -> BtCode {
    run(ctx, |h| {
        let p = pose_in(p)?;
        Ok(cell(h)?.force_set_reference(&s(&role), &p)?)
    })
}

unsafe extern "C" fn cb_force_set_velocity(
    ctx: *mut BtHostCtx,
    role: BtStr,
    v: *const [f64; 6],
) -> BtCode {
    run(ctx, |h| {
        let v = nalgebra::Vector6::from_column_slice(inp(v)?);
        Ok(cell(h)?.force_set_velocity(&s(&role), &v)?)
    })
}

unsafe extern "C" fn cb_force_state(
    ctx: *mut BtHostCtx,
    role: BtStr,
    o: *mut BtForceState,
) -> BtCode {
    run(ctx, |h| {
        let snap = cell(h)?.force_state(&s(&role))?;
        let st = snap.state;
        use force_control::Phase;
        let arr = |v: nalgebra::Vector6<f64>| -> [f64; 6] { std::array::from_fn(|i| v[i]) };
        let (stop_kind, stop_value, stop_reference) = match snap.stop {
            None => (BtStopKind::NONE, 0.0, 0.0),
            Some(st) => (
                match st.cause {
                    StopCause::ForceReached => BtStopKind::FORCE_REACHED,
                    StopCause::DisplacementReached => BtStopKind::DISPLACEMENT_REACHED,
                    StopCause::ForceDrop => BtStopKind::FORCE_DROP,
                    StopCause::ForceLimit => BtStopKind::FORCE_LIMIT,
                    StopCause::Timeout => BtStopKind::TIMEOUT,
                    StopCause::ControllerFault => BtStopKind::CONTROLLER_FAULT,
                    StopCause::HostSafety => BtStopKind::HOST_SAFETY,
                },
                st.value,
                st.reference,
            ),
        };
        out(
            o,
            BtForceState {
                active: snap.active as u8,
                phase: match st.phase {
                    Phase::Idle => BtPhase::IDLE,
                    Phase::FreeSpace => BtPhase::FREE_SPACE,
                    Phase::Contact => BtPhase::CONTACT,
                    Phase::Stopped => BtPhase::STOPPED,
                    Phase::Faulted => BtPhase::FAULTED,
                },
                in_contact: st.in_contact as u8,
                contact_force: st.contact_force,
                contact_wrench: arr(st.contact_wrench),
                force_error: arr(st.force_error),
                perturbation: arr(st.perturbation),
                displacement: arr(st.displacement),
                elapsed_s: st.elapsed.as_secs_f64(),
                stop: stop_kind,
                stop_value,
                stop_reference,
                commanded_pose: pose_to_bt(&snap.commanded),
            },
        )
    })
}

unsafe extern "C" fn cb_force_release(ctx: *mut BtHostCtx, role: BtStr) -> BtCode {
    run(ctx, |h| Ok(cell(h)?.force_release(&s(&role))?))
}
