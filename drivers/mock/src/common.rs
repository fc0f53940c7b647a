//! Pieces every mock shares: fault schedules, the command log, lock helper, motion profile.

use driver_api::{CommandId, DeviceError, Timestamp};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// When an injected fault becomes active. Once active, it stays active until `clear_faults()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// At once.
    Now,
    /// When the clock reaches this time.
    At(Duration),
    /// On the n-th call, counted from 1: every command of an arm or gripper (moves, servo, stop),
    /// every `read()` of a sensor, every `pose()` of a tracker.
    OnCall(u64),
}

/// One entry of a mock's command log.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged<C> {
    /// Clock time when the command was issued.
    pub at: Timestamp,
    pub command: C,
    /// The handle returned, for commands that return one and were accepted.
    pub id: Option<CommandId>,
    /// Why the device refused the command, if it did.
    pub refused: Option<DeviceError>,
}

#[derive(Debug)]
struct Slot<F> {
    trigger: Trigger,
    fault: F,
    active: bool,
}

/// A fault schedule: faults wait for their trigger, then stay active.
#[derive(Debug)]
pub(crate) struct Faults<F> {
    slots: Vec<Slot<F>>,
}

impl<F> Default for Faults<F> {
    fn default() -> Self {
        Self { slots: Vec::new() }
    }
}

impl<F: Clone> Faults<F> {
    pub(crate) fn push(&mut self, trigger: Trigger, fault: F) {
        self.slots.push(Slot {
            trigger,
            fault,
            active: false,
        });
    }

    /// Activates time-triggered faults due by `now`; returns them with their activation time,
    /// earliest first (`Now` and past times activate at `not_before`).
    pub(crate) fn due_by_time(
        &mut self,
        not_before: Duration,
        now: Duration,
    ) -> Vec<(Duration, F)> {
        let mut due = Vec::new();
        for s in self.slots.iter_mut().filter(|s| !s.active) {
            let at = match s.trigger {
                Trigger::Now => Some(not_before),
                Trigger::At(t) if t <= now => Some(t.max(not_before)),
                _ => None,
            };
            if let Some(at) = at {
                s.active = true;
                due.push((at, s.fault.clone()));
            }
        }
        due.sort_by_key(|(t, _)| *t);
        due
    }

    /// Activates faults triggered by call number `call`.
    pub(crate) fn due_by_call(&mut self, call: u64) -> Vec<F> {
        let mut due = Vec::new();
        for s in self.slots.iter_mut().filter(|s| !s.active) {
            if s.trigger == Trigger::OnCall(call) {
                s.active = true;
                due.push(s.fault.clone());
            }
        }
        due
    }

    pub(crate) fn active(&self) -> impl Iterator<Item = &F> {
        self.slots.iter().filter(|s| s.active).map(|s| &s.fault)
    }

    pub(crate) fn clear(&mut self) {
        self.slots.clear();
    }
}

/// Locks a mock's state. A panic in one test thread must not turn every later call into a panic.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Trapezoidal velocity profile of a path parameter s from 0 to 1.
///
/// `s_v` and `s_a` are the speed and acceleration bounds of s (1/s, 1/s²); the acceleration may be
/// infinite (constant speed). Sampling it at any time gives the same answer, whatever the step size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Trapezoid {
    v: f64,
    a: f64,
    t_a: f64,
    total: f64,
}

impl Trapezoid {
    pub(crate) fn new(s_v: f64, s_a: f64) -> Self {
        if !s_v.is_finite() {
            // Zero distance: done at once.
            return Self {
                v: 0.0,
                a: 0.0,
                t_a: 0.0,
                total: 0.0,
            };
        }
        let v = s_v.min(s_a.sqrt());
        let t_a = if s_a.is_finite() { v / s_a } else { 0.0 };
        Self {
            v,
            a: s_a,
            t_a,
            total: 1.0 / v + t_a,
        }
    }

    pub(crate) fn duration(&self) -> f64 {
        self.total
    }

    pub(crate) fn s(&self, t: f64) -> f64 {
        if t >= self.total {
            1.0
        } else if t <= 0.0 {
            0.0
        } else if self.t_a == 0.0 {
            self.v * t
        } else if t < self.t_a {
            0.5 * self.a * t * t
        } else if t < self.total - self.t_a {
            0.5 * self.a * self.t_a * self.t_a + self.v * (t - self.t_a)
        } else {
            let r = self.total - t;
            1.0 - 0.5 * self.a * r * r
        }
    }

    pub(crate) fn ds(&self, t: f64) -> f64 {
        if t >= self.total || t <= 0.0 {
            0.0
        } else if self.t_a == 0.0 || (t >= self.t_a && t < self.total - self.t_a) {
            self.v
        } else if t < self.t_a {
            self.a * t
        } else {
            self.a * (self.total - t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_one_continuously() {
        // v = 0.5/s, a = 1/s²: t_a = 0.5 s, total = 2.5 s.
        let p = Trapezoid::new(0.5, 1.0);
        assert!((p.duration() - 2.5).abs() < 1e-12);
        assert!((p.s(0.5) - 0.125).abs() < 1e-12);
        assert!((p.s(1.25) - 0.5).abs() < 1e-12);
        assert!((p.s(2.5) - 1.0).abs() < 1e-12);
        assert_eq!(p.ds(1.0), 0.5);
        let mut prev = 0.0;
        for i in 0..=300 {
            let s = p.s(i as f64 * 0.01);
            assert!(s >= prev - 1e-12 && s <= 1.0);
            prev = s;
        }
    }

    #[test]
    fn triangle_and_constant_speed_profiles() {
        // sqrt(a) < v: triangle, total = 2/sqrt(a) = 2 s.
        let tri = Trapezoid::new(10.0, 1.0);
        assert!((tri.duration() - 2.0).abs() < 1e-12);
        assert!((tri.s(1.0) - 0.5).abs() < 1e-12);
        let flat = Trapezoid::new(0.25, f64::INFINITY);
        assert_eq!(flat.duration(), 4.0);
        assert_eq!(flat.s(2.0), 0.5);
        assert_eq!(Trapezoid::new(f64::INFINITY, f64::INFINITY).duration(), 0.0);
    }

    #[test]
    fn faults_activate_on_their_trigger_and_stay() {
        let mut f = Faults::default();
        f.push(Trigger::At(Duration::from_secs(2)), 'a');
        f.push(Trigger::OnCall(3), 'b');
        f.push(Trigger::Now, 'c');
        let due = f.due_by_time(Duration::from_secs(1), Duration::from_secs(1));
        assert_eq!(due, vec![(Duration::from_secs(1), 'c')]);
        assert!(f.due_by_call(2).is_empty());
        assert_eq!(f.due_by_call(3), vec!['b']);
        let due = f.due_by_time(Duration::from_secs(1), Duration::from_secs(5));
        assert_eq!(due, vec![(Duration::from_secs(2), 'a')]);
        assert_eq!(f.active().count(), 3);
        f.clear();
        assert_eq!(f.active().count(), 0);
    }
}
