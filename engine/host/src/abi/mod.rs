//! The plugin adapter: the only code that speaks the C ABI on the host side. It maps ABI values
//! to device and force-control types on the way in, and [`crate::SafetyError`] to ABI codes on
//! the way out.
//!
//! - `callbacks.rs`: the `HostVTable` every plugin gets.
//! - `leaf.rs`: `PluginFactory`/`PluginLeaf`, a plugin primitive as a bt-core leaf.
//! - `force_task.rs`: `BtForceTask` → `ForceTaskRequest`.
//! - `error.rs`: [`HostError`], an ABI code with a message.

mod callbacks;
mod error;
mod force_task;
mod leaf;

pub use callbacks::{HOST_VTABLE, HOST_VTABLE_V1};
pub use error::{HostError, HostResult, device_code};
pub(crate) use leaf::LeafFns;
pub use leaf::PluginFactory;
