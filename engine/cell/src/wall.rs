//! Pacing by the wall clock, for cells with real devices.

use driver_api::{Clock, SharedClock, WallClock, World};
use driver_mock::MockCell;
use std::sync::Arc;
use std::time::Duration;

/// The world of a cell with real devices: time is the wall clock, and `advance` sleeps until the
/// next period is due. Mock devices in the same cell are stepped to the wall-clock time.
pub struct WallWorld {
    clock: Arc<WallClock>,
    next: Duration,
    mock: Option<MockCell>,
}

impl WallWorld {
    pub fn new(clock: Arc<WallClock>, mock: Option<MockCell>) -> Self {
        Self {
            next: clock.now(),
            clock,
            mock,
        }
    }

    pub fn shared_clock(&self) -> SharedClock {
        self.clock.clone()
    }
}

impl World for WallWorld {
    fn now(&self) -> Duration {
        self.clock.now()
    }

    fn advance(&mut self, dt: Duration) {
        self.next += dt;
        let now = self.clock.now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        } else if now - self.next > Duration::from_millis(100) {
            // Far behind (a stall): start again from now instead of running periods back to back.
            self.next = now;
        }
        if let Some(m) = &self.mock {
            m.advance_to(self.clock.now());
        }
    }
}
