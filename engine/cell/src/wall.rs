//! Pacing by the wall clock, for cells with real devices.

use driver_api::{Clock, SharedClock, WallClock, World};
use driver_mock::MockCell;
use std::sync::Arc;
use std::time::Duration;

/// The world of a cell with real devices: time is the wall clock, which nothing advances.
/// `advance` only steps the cell's mock devices (if any) to the wall-clock time; the pacing is
/// the wall-clock runtime's (`bt_host::run_realtime`).
pub struct WallWorld {
    clock: Arc<WallClock>,
    mock: Option<MockCell>,
}

impl WallWorld {
    pub fn new(clock: Arc<WallClock>, mock: Option<MockCell>) -> Self {
        Self { clock, mock }
    }

    pub fn shared_clock(&self) -> SharedClock {
        self.clock.clone()
    }
}

impl World for WallWorld {
    fn now(&self) -> Duration {
        self.clock.now()
    }

    fn advance(&mut self, _dt: Duration) {
        if let Some(m) = &self.mock {
            m.advance_to(self.clock.now());
        }
    }
}
