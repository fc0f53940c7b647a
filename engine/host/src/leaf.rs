//! The adapter between bt-core's `Leaf`/`LeafFactory` and a plugin's `LeafVTable`, and the
//! host's vtable callbacks. In-process (rlib) and dlopen'd primitives both go through it, so
//! they behave identically.

use crate::cell::{HostError, HostResult, SharedCell, lock_cell};
use crate::convert::*;
use bt_core::{Leaf, LeafConfig, LeafContext, LeafFactory, Level, Status};
use bt_plugin_api::PortValue;
use bt_plugin_api::abi::*;
use driver_api::{CommandId, CommandStatus};
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Devices a leaf instance used since it last started, for the host's cleanup.
#[derive(Debug, Default, Clone)]
struct Used {
    arms: Vec<String>,
    /// Arms on which this leaf started a force task.
    force: Vec<String>,
    /// Grippers this leaf commanded.
    grippers: Vec<String>,
    device_fault: Option<String>,
}

impl Used {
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
struct HostCtx<'a, 'b> {
    cell: Option<&'a mut crate::cell::Cell>,
    leaf: &'a mut LeafContext<'b>,
    used: &'a mut Used,
    last_error: String,
    scratch: String,
    provider: &'a str,
}

/// The vtable every plugin gets.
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
            if e.is_device_fault() && h.used.device_fault.is_none() {
                h.used.device_fault = Some(e.message.clone());
            }
            h.last_error = e.message;
            e.code
        }
    }
}

fn s(x: &BtStr) -> String {
    // SAFETY: the plugin passes strings valid for the call.
    unsafe { x.as_str() }.into_owned()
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

fn cell<'x>(h: &'x mut HostCtx<'_, '_>) -> HostResult<&'x mut crate::cell::Cell> {
    h.cell.as_deref_mut().ok_or_else(|| {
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
            let code = crate::cell::device_code(&e);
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

unsafe extern "C" fn cb_now(ctx: *mut BtHostCtx) -> u64 {
    if ctx.is_null() {
        return 0;
    }
    // SAFETY: see `hctx`.
    ns(unsafe { hctx(ctx) }.leaf.now())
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
        let path = h.leaf.path().to_string();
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
    if ctx.is_null() {
        return BtStr::EMPTY;
    }
    // SAFETY: see `hctx`; the string lives in the context until the next call.
    let h = unsafe { hctx(ctx) };
    BtStr::new(&h.last_error)
}

unsafe extern "C" fn cb_get_input(ctx: *mut BtHostCtx, port: BtStr, o: *mut BtValue) -> BtCode {
    run(ctx, |h| {
        let name = s(&port);
        let v = h.leaf.input(&name).map_err(|e| {
            let code = match e {
                bt_core::PortError::NoSuchPort(_) => BtCode::NO_SUCH_PORT,
                bt_core::PortError::Unset(_) => BtCode::PORT_UNSET,
                bt_core::PortError::WrongType { .. } => BtCode::PORT_WRONG_TYPE,
                _ => BtCode::PORT_UNSET,
            };
            HostError::new(code, e.to_string())
        })?;
        let pv = value_to_port(v).ok_or_else(|| {
            HostError::new(
                BtCode::PORT_WRONG_TYPE,
                format!("port `{name}`: lists do not cross the plugin ABI"),
            )
        })?;
        let mut bt = pv.to_bt();
        if let PortValue::String(st) = &pv {
            h.scratch.clear();
            h.scratch.push_str(st);
            bt.s = BtStr::new(&h.scratch);
        }
        out(o, bt)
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
    if ctx.is_null() {
        return 0;
    }
    // SAFETY: see `hctx`.
    unsafe { hctx(ctx) }.leaf.is_set(&s(&port)) as u8
}

unsafe extern "C" fn cb_arm_move_cartesian(
    ctx: *mut BtHostCtx,
    role: BtStr,
    target: *const BtPose,
    profile: *const BtCartesianProfile,
    id: *mut u64,
) -> BtCode {
    run(ctx, |h| {
        let role = s(&role);
        let t = pose_in(target)?;
        let p = *inp(profile)?;
        h.used.arm(&role);
        let c = cell(h)?.arm_move_cartesian(&role, &t, &p)?;
        out(id, c.0)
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
        cell(h)?.arm_servo(&role, &p)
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
    run(ctx, |h| cell(h)?.arm_stop(&s(&role)))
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
    run(ctx, |h| cell(h)?.gripper_stop(&s(&role)))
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
    run(ctx, |h| cell(h)?.ft_bias(&s(&role)))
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
        cell(h)?.force_start(&role, &t)?;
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
        cell(h)?.force_set_setpoint(&s(&role), axis as usize, v)
    })
}

unsafe extern "C" fn cb_force_set_reference(
    ctx: *mut BtHostCtx,
    role: BtStr,
    p: *const BtPose,
) -> BtCode {
    run(ctx, |h| {
        let p = pose_in(p)?;
        cell(h)?.force_set_reference(&s(&role), &p)
    })
}

unsafe extern "C" fn cb_force_set_velocity(
    ctx: *mut BtHostCtx,
    role: BtStr,
    v: *const [f64; 6],
) -> BtCode {
    run(ctx, |h| {
        let v = *inp(v)?;
        cell(h)?.force_set_velocity(&s(&role), &v)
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
        let stop = snap.stop.unwrap_or(crate::cell::StopInfo {
            kind: BtStopKind::NONE,
            value: 0.0,
            reference: 0.0,
        });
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
                stop: stop.kind,
                stop_value: stop.value,
                stop_reference: stop.reference,
                commanded_pose: pose_to_bt(&snap.commanded),
            },
        )
    })
}

unsafe extern "C" fn cb_force_release(ctx: *mut BtHostCtx, role: BtStr) -> BtCode {
    run(ctx, |h| cell(h)?.force_release(&s(&role)))
}

/// Creates leaves of one plugin primitive.
pub struct PluginFactory {
    vt: LeafVTable,
    cell: Option<SharedCell>,
    provider: String,
    ports: Vec<(String, bt_plugin_api::PortType)>,
}

// SAFETY: the vtable holds function pointers and pointers into a never-unloaded library's
// immutable statics.
unsafe impl Send for PluginFactory {}
// SAFETY: as above.
unsafe impl Sync for PluginFactory {}

impl PluginFactory {
    pub(crate) fn new(
        vt: LeafVTable,
        cell: Option<SharedCell>,
        provider: String,
        ports: Vec<(String, bt_plugin_api::PortType)>,
    ) -> Self {
        Self {
            vt,
            cell,
            provider,
            ports,
        }
    }
}

impl LeafFactory for PluginFactory {
    fn create(&self, config: &LeafConfig<'_>) -> Result<Box<dyn Leaf>, String> {
        let mut ports = serde_json::Map::new();
        for (name, _) in &self.ports {
            if let Some(v) = config.literal(name)
                && let Some(pv) = value_to_port(v)
            {
                ports.insert(name.clone(), bt_plugin_api::json::value_to_json(&pv));
            }
        }
        let json = serde_json::json!({ "path": config.path, "ports": ports }).to_string();
        let mut buf = vec![0u8; 1024];
        let mut err = BtStrBuf {
            ptr: buf.as_mut_ptr(),
            cap: buf.len(),
            len: 0,
        };
        let mut ptr: *mut c_void = std::ptr::null_mut();
        // SAFETY: a plugin entry point with valid arguments; the plugin catches its panics.
        let code = unsafe { (self.vt.create)(BtStr::new(&json), &mut ptr, &mut err) };
        if code != BtCode::OK || ptr.is_null() {
            let msg = String::from_utf8_lossy(&buf[..err.len.min(buf.len())]).into_owned();
            return Err(if msg.is_empty() {
                format!("the primitive refused its configuration ({})", code.name())
            } else {
                msg
            });
        }
        Ok(Box::new(PluginLeaf {
            vt: self.vt,
            ptr,
            cell: self.cell.clone(),
            provider: self.provider.clone(),
            used: Used::default(),
            running: false,
        }))
    }
}

/// One node's plugin instance.
struct PluginLeaf {
    vt: LeafVTable,
    ptr: *mut c_void,
    cell: Option<SharedCell>,
    provider: String,
    used: Used,
    running: bool,
}

// SAFETY: the instance is a `Primitive: Send` behind an opaque pointer, used by one thread at a time.
unsafe impl Send for PluginLeaf {}

impl PluginLeaf {
    fn call<R>(
        &mut self,
        leaf: &mut LeafContext<'_>,
        f: impl FnOnce(&LeafVTable, *mut c_void, *mut BtHostCtx) -> R,
    ) -> R {
        let mut guard = self.cell.as_ref().map(lock_cell);
        let mut h = HostCtx {
            cell: guard.as_deref_mut(),
            leaf,
            used: &mut self.used,
            last_error: String::new(),
            scratch: String::new(),
            provider: &self.provider,
        };
        let ctx = (&mut h as *mut HostCtx<'_, '_>).cast::<BtHostCtx>();
        f(&self.vt, self.ptr, ctx)
    }

    /// Stops every arm this leaf used and releases their force control.
    fn make_safe(&mut self, leaf: &mut LeafContext<'_>, why: &str) {
        let arms = std::mem::take(&mut self.used.arms);
        let grippers = std::mem::take(&mut self.used.grippers);
        if let Some(cell) = &self.cell {
            let mut c = lock_cell(cell);
            for r in &arms {
                c.make_safe(r);
            }
            for g in &grippers {
                let _ = c.gripper_stop(g);
            }
        }
        let list = if arms.is_empty() {
            "no arm was in use".to_string()
        } else {
            format!(
                "stopped arm(s) {} and released their force control",
                arms.join(", ")
            )
        };
        leaf.error(&format!("{why}; cell made safe: {list}"));
    }
}

impl PluginLeaf {
    /// The host never trusts a plugin to clean up: a force task this leaf started and left
    /// active when it finished is released here, and its arm stopped.
    fn release_leftover_force(&mut self, leaf: &mut LeafContext<'_>) {
        let arms = std::mem::take(&mut self.used.force);
        let Some(cell) = &self.cell else {
            return;
        };
        let mut left = Vec::new();
        {
            let mut c = lock_cell(cell);
            for r in &arms {
                if c.force_active(r) {
                    c.make_safe(r);
                    left.push(r.clone());
                }
            }
        }
        if !left.is_empty() {
            leaf.log(
                Level::Warn,
                &format!(
                    "the primitive finished with its force task still active on arm(s) {}; the host released it and stopped the arm",
                    left.join(", ")
                ),
            );
        }
    }
}

impl Leaf for PluginLeaf {
    fn tick(&mut self, leaf: &mut LeafContext<'_>) -> Status {
        if !self.running {
            self.used = Used::default();
            self.running = true;
        }
        // SAFETY: a plugin entry point; the shim catches panics and returns PANICKED.
        let st = self.call(leaf, |vt, p, ctx| unsafe {
            (vt.tick)(p, &HOST_VTABLE, ctx)
        });
        let status = match st {
            BtStatus::RUNNING => Status::Running,
            BtStatus::SUCCESS => Status::Success,
            BtStatus::SKIPPED => Status::Skipped,
            BtStatus::PANICKED => {
                self.make_safe(leaf, "the primitive panicked");
                Status::Failure
            }
            BtStatus::FAILURE => {
                if let Some(f) = self.used.device_fault.take() {
                    self.make_safe(leaf, &format!("device fault: {f}"));
                }
                Status::Failure
            }
            other => {
                self.make_safe(
                    leaf,
                    &format!("the primitive returned an invalid status code {}", other.0),
                );
                Status::Failure
            }
        };
        if status != Status::Running {
            self.running = false;
            self.release_leftover_force(leaf);
        }
        status
    }

    fn halt(&mut self, leaf: &mut LeafContext<'_>) {
        // SAFETY: a plugin entry point; the shim catches panics.
        self.call(leaf, |vt, p, ctx| unsafe {
            (vt.halt)(p, &HOST_VTABLE, ctx)
        });
        // Safety net: whatever the primitive did in its halt, force control it started ends, and
        // the arms and grippers it commanded stop.
        let arms = std::mem::take(&mut self.used.arms);
        let grippers = std::mem::take(&mut self.used.grippers);
        if let Some(cell) = &self.cell {
            let mut c = lock_cell(cell);
            for r in &arms {
                c.make_safe(r);
            }
            for g in &grippers {
                let _ = c.gripper_stop(g);
            }
        }
        self.running = false;
    }

    fn reset(&mut self) {
        self.running = false;
    }
}

impl Drop for PluginLeaf {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from this vtable's `create`, dropped once.
        unsafe { (self.vt.drop)(self.ptr) };
    }
}
