//! `bt-host`: plugin discovery and loading, the cell (devices by role, one force controller per
//! arm, the safety layer), and the deterministic runner.
//!
//! - [`PluginSearch`] / [`PluginSet`]: find and load plugin libraries (`--plugin-path`,
//!   `BT_PLUGIN_PATH`, the executable's directory; other paths only explicitly), check their
//!   manifests, and register them into a `bt_core::Registry` ([`PluginSet::register_into`]).
//! - [`Cell`]: the only code that touches devices. Every limit is enforced here.
//! - [`run`]: steps a [`World`] in control periods, steps the cell, ticks the tree, in lockstep
//!   on the simulated clock; [`run_realtime`]: the same tasks on threads, on the wall clock.
//!
//! Cells are assembled from cell files by `cell-assembly`, which also has the test host.
//!
//! See `docs/plugins.md`.

pub mod abi;
pub mod cell;
mod convert;
pub mod loader;
pub mod runtime;

pub use abi::{HostError, HostResult};
pub use cell::{
    ArmSignals, Cell, CellLatency, Checked, DeviceKind, ForceSnapshot, ForceTaskRequest,
    MotionGuard, MotionRequest, MotionTarget, OtherArm, PlanMode, PlannedMotion, Prepared,
    SafetyError, SafetyLimits, SafetyResult, SharedCell, Staleness, StopCause, StopInfo, Workspace,
    lock_cell,
};
pub use driver_api::World;
pub use loader::{
    LoadError, PluginSearch, PluginSet, PortInfo, PrimitiveInfo, crate_name_of, is_library,
    leaf_decl,
};
pub use runtime::{
    EndReason, LoopStats, NoHooks, RunConfig, RunHooks, RunOutcome, run, run_realtime,
    run_with_hooks,
};
