//! Scriptable mocks of every `driver-api` trait, for tests of primitives, services and hosts.
//!
//! Each mock records every command it receives (with the clock time), moves deterministically on
//! the injected clock, plays back scripted readings, and injects faults scheduled by time or by
//! call count ([`Trigger`]). [`MockCell`] ties the paper's bimanual cell together on one
//! [`driver_api::SimClock`]. Nothing here reads the wall clock or uses randomness.
//!
//! Mocks are handles (`Clone`, state behind `Arc<Mutex<..>>`): box one clone for the host as a
//! trait object and keep another to script and inspect.

mod arm;
mod cell;
mod common;
mod ft;
mod gripper;
mod tracker;

pub use arm::{ArmCommand, ArmFault, MockArm, ServoLag};
pub use cell::{ARM_BASE_DISTANCE, MockCell, Side};
pub use common::{Logged, Trigger};
pub use ft::{
    FtCommand, MockForceTorque, SensorFault, Spring, WrenchFrame, WrenchInput, WrenchScript,
};
pub use gripper::{GripperCommand, GripperMockFault, MockGripper};
pub use tracker::{MockTracker, TrackerFault};

/// Runs the code examples of `docs/drivers.md` as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/drivers.md")]
pub struct DriversMdDoctests;
