//! The adapter between bt-core's `Leaf`/`LeafFactory` and a plugin's `LeafVTable`.
//! In-process (rlib) and dlopen'd primitives both go through it, so they behave identically.

use super::callbacks::{HOST_VTABLE, HOST_VTABLE_V1, HostCtx, Used};
use crate::cell::{SharedCell, lock_cell};
use crate::convert::*;
use bt_core::{Leaf, LeafConfig, LeafContext, LeafFactory, Level, Status};
use bt_plugin_api::abi::*;
use std::ffi::c_void;

type CreateFn = unsafe extern "C" fn(BtStr, *mut *mut c_void, *mut BtStrBuf) -> BtCode;
type TickFn = unsafe extern "C" fn(*mut c_void, *const HostVTable, *mut BtHostCtx) -> BtStatus;
type HaltFn = unsafe extern "C" fn(*mut c_void, *const HostVTable, *mut BtHostCtx);
type DropFn = unsafe extern "C" fn(*mut c_void);

/// A primitive's entry points, checked non-null at load, so no call site can hit a null one.
#[derive(Clone, Copy)]
pub(crate) struct LeafFns {
    create: CreateFn,
    tick: TickFn,
    halt: HaltFn,
    drop: DropFn,
    /// The host table for the plugin's ABI version (v1 plugins get one labelled v1).
    host: &'static HostVTable,
}

impl LeafFns {
    /// The entry points of `vt` from a table of ABI `abi`, or the name of the first null one.
    pub(crate) fn from_vtable(vt: &LeafVTable, abi: u32) -> Result<Self, &'static str> {
        Ok(Self {
            create: vt.create.ok_or("create")?,
            tick: vt.tick.ok_or("tick")?,
            halt: vt.halt.ok_or("halt")?,
            drop: vt.drop.ok_or("drop")?,
            host: if abi == ABI_VERSION_V1 {
                &HOST_VTABLE_V1
            } else {
                &HOST_VTABLE
            },
        })
    }
}

/// Creates leaves of one plugin primitive.
pub struct PluginFactory {
    vt: LeafFns,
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
        vt: LeafFns,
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
    vt: LeafFns,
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
        f: impl FnOnce(&LeafFns, *mut c_void, *mut BtHostCtx) -> R,
    ) -> R {
        let mut h = HostCtx {
            cell: self.cell.as_ref(),
            leaf,
            used: &mut self.used,
            last_error: String::new(),
            scratch: String::new(),
            provider: &self.provider,
        };
        let ctx = (&mut h as *mut HostCtx<'_, '_>).cast::<BtHostCtx>();
        f(&self.vt, self.ptr, ctx)
    }

    /// Stops every arm and gripper this leaf used and releases the arms' force control;
    /// returns the arms.
    fn stop_devices_used(&mut self) -> Vec<String> {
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
        arms
    }

    /// Stops every arm this leaf used and releases their force control, saying why.
    fn make_safe(&mut self, leaf: &mut LeafContext<'_>, why: &str) {
        let arms = self.stop_devices_used();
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
    /// A primitive that fails while a role it used is in a protective stop fails *because* of
    /// it, whatever its own message says: name the watchdog's reason on the leaf.
    fn report_protective_stops(&self, leaf: &mut LeafContext<'_>) {
        let Some(cell) = &self.cell else {
            return;
        };
        let c = lock_cell(cell);
        for (role, why) in c.protective_stops() {
            if self.used.arms.contains(&role) || self.used.grippers.contains(&role) {
                leaf.error(&format!("protective stop on `{role}`: {why}"));
            }
        }
        for role in &self.used.force {
            if let Some(why) = c.host_force_stop(role) {
                leaf.error(&format!(
                    "the host stopped the force task on `{role}`: {why}"
                ));
            }
        }
    }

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
            self.used.clear();
            self.running = true;
        }
        // SAFETY: a plugin entry point; the shim catches panics and returns PANICKED.
        let st = self.call(leaf, |vt, p, ctx| unsafe { (vt.tick)(p, vt.host, ctx) });
        let status = match st {
            BtStatus::RUNNING => Status::Running,
            BtStatus::SUCCESS => Status::Success,
            BtStatus::SKIPPED => Status::Skipped,
            BtStatus::PANICKED => {
                self.make_safe(leaf, "the primitive panicked");
                Status::Failure
            }
            BtStatus::FAILURE => {
                self.report_protective_stops(leaf);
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
        self.call(leaf, |vt, p, ctx| unsafe { (vt.halt)(p, vt.host, ctx) });
        // Safety net: whatever the primitive did in its halt, force control it started ends, and
        // the arms and grippers it commanded stop.
        self.stop_devices_used();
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
