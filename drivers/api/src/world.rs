//! A simulated world that a runner steps: the simulator, or the mock cell.

use std::time::Duration;

/// Something that steps simulated devices (the simulator, the mock cell): its clock moves only
/// when it is advanced. A cell of real devices has no world; time then is the wall clock.
pub trait World: Send {
    /// The world's clock reading.
    fn now(&self) -> Duration;
    /// Advances the world (clock, devices, physics) by `dt`.
    fn advance(&mut self, dt: Duration);
}
