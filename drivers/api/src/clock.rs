//! The one injected clock. Devices, controllers and timers read time only from it.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A monotonic time source, as a duration since the run started.
pub trait Clock: Send + Sync {
    fn now(&self) -> Duration;
}

impl<C: Clock + ?Sized> Clock for Arc<C> {
    fn now(&self) -> Duration {
        (**self).now()
    }
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now(&self) -> Duration {
        (**self).now()
    }
}

/// A shared clock, as hosts and devices hold it.
pub type SharedClock = Arc<dyn Clock>;

/// Simulated time: starts at zero, moves only when advanced, shared by every clone.
///
/// Deterministic and as fast as the CPU: nothing here reads the wall clock.
#[derive(Debug, Clone, Default)]
pub struct SimClock {
    nanos: Arc<AtomicU64>,
}

impl SimClock {
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves time forward by `dt`; returns the new time.
    pub fn advance(&self, dt: Duration) -> Duration {
        let dt = duration_to_nanos(dt);
        let prev = self.nanos.fetch_add(dt, Ordering::SeqCst);
        Duration::from_nanos(prev.saturating_add(dt))
    }

    /// Moves time forward to `t`. Time never runs backwards: an earlier `t` leaves it unchanged.
    /// Returns the new time.
    pub fn advance_to(&self, t: Duration) -> Duration {
        let t = duration_to_nanos(t);
        let prev = self.nanos.fetch_max(t, Ordering::SeqCst);
        Duration::from_nanos(prev.max(t))
    }

    /// This clock as a [`SharedClock`].
    pub fn shared(&self) -> SharedClock {
        Arc::new(self.clone())
    }
}

impl Clock for SimClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
}

fn duration_to_nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// Real time since construction. The only place in the workspace that reads the wall clock.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_clock_is_shared_and_monotonic() {
        let a = SimClock::new();
        let b = a.clone();
        assert_eq!(a.now(), Duration::ZERO);
        assert_eq!(
            a.advance(Duration::from_millis(5)),
            Duration::from_millis(5)
        );
        assert_eq!(b.now(), Duration::from_millis(5));
        assert_eq!(
            b.advance_to(Duration::from_millis(2)),
            Duration::from_millis(5)
        );
        assert_eq!(b.advance_to(Duration::from_secs(1)), Duration::from_secs(1));
        let shared: SharedClock = a.shared();
        assert_eq!(shared.now(), Duration::from_secs(1));
    }

    #[test]
    fn wall_clock_does_not_run_backwards() {
        let c = WallClock::new();
        let t0 = c.now();
        assert!(c.now() >= t0);
    }
}
