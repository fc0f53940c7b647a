//! Device traits and value types shared by every driver (mock, sim, real).
//!
//! Units are SI throughout: metres, radians, newtons, newton-metres, seconds.
//! nalgebra is the math of every public type here.
//!
//! Conventions, so every driver behaves alike:
//! - commands take `&mut self`, return at once with a [`CommandId`], and are polled with `status`;
//! - queries take `&self` and return the latest state with its [`Timestamp`];
//! - every device error is a [`DeviceError`] value; drivers never panic on a device fault;
//! - drivers refuse out-of-limit commands with [`DeviceError::OutOfLimits`] instead of clamping;
//! - time comes from one injected [`Clock`]; only [`WallClock`] reads the wall clock.

mod arm;
mod clock;
mod command;
mod error;
mod ft;
mod gripper;
mod latency;
mod tracker;
mod values;
mod world;

pub use arm::*;
pub use clock::*;
pub use command::*;
pub use error::*;
pub use ft::*;
pub use gripper::*;
pub use latency::LatencyHistogram;
pub use tracker::*;
pub use values::*;
pub use world::World;

#[cfg(test)]
mod object_safety {
    use super::*;

    // Fails to compile if a trait stops being object-safe or `Send`.
    #[allow(dead_code)]
    fn assert_object_safe(
        _: Box<dyn Arm>,
        _: Box<dyn Gripper>,
        _: Box<dyn ForceTorqueSensor>,
        _: Box<dyn PoseTracker>,
        _: std::sync::Arc<dyn Clock>,
    ) {
    }

    fn is_send<T: Send + ?Sized>() {}

    #[test]
    fn traits_are_send() {
        is_send::<dyn Arm>();
        is_send::<dyn Gripper>();
        is_send::<dyn ForceTorqueSensor>();
        is_send::<dyn PoseTracker>();
    }
}
