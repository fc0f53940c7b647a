//! `bt-plugin-api`: the versioned C ABI between the host (`bt-host`) and primitive plugins, with a
//! safe wrapper for primitive authors and the [`export_primitives!`] macro.
//!
//! A primitive author writes safe Rust only:
//!
//! ```
//! use bt_plugin_api::prelude::*;
//!
//! struct Hello;
//!
//! impl Primitive for Hello {
//!     fn manifest() -> Manifest {
//!         Manifest::action("Hello")
//!             .doc("Logs a greeting and succeeds.")
//!             .port(PortDecl::input("who", PortType::String).default("world").doc("whom to greet"))
//!     }
//!     fn create(_config: &Config) -> Result<Self, String> {
//!         Ok(Hello)
//!     }
//!     fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
//!         match ctx.input_str("who") {
//!             Ok(who) => {
//!                 ctx.info(&format!("hello, {who}"));
//!                 Status::Success
//!             }
//!             Err(e) => {
//!                 ctx.error(&e.to_string());
//!                 Status::Failure
//!             }
//!         }
//!     }
//! }
//!
//! bt_plugin_api::export_primitives!(Hello);
//! # fn main() { assert_eq!(bt_plugin_table().primitives_len, 1); }
//! ```
//!
//! See `docs/plugins.md` for the ABI, the symbol and version rule, and the host's safety checks.

pub mod abi;
pub mod compliant;
pub mod export;
pub mod json;
mod layout;
pub mod math;
pub mod primitive;
pub mod stateful;

pub use math::{Pose, Quat, Vec3, Wrench};
pub use primitive::*;

/// Everything a primitive author needs.
pub mod prelude {
    pub use crate::abi::{BtCode, BtPhase, BtStopKind};
    pub use crate::math::{Pose, Quat, Vec3, Wrench};
    pub use crate::primitive::{
        ApiError, ApiResult, CartesianProfile, Category, CommandId, CommandStatus, Config,
        ControlMode, Direction, ForceState, ForceTask, GripperState, Level, Manifest,
        ObjectDetection, PlanMode, PortDecl, PortDefault, PortType, PortValue, Primitive,
        PrimitiveContext, SensorStatus, Status, TrackedPose, WrenchReading,
    };
}
