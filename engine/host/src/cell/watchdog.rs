//! The watchdogs: every control step, each arm's wrist sensor; every 10 steps, its gripper's
//! status and its own state. **A read error, a stale stream or a saturated sensor latches a
//! protective stop with a named reason**: the force task is stopped, the arm stopped, and every
//! device of the role refuses commands (and reports running commands failed) until an operator
//! clears it. Nothing a primitive does can turn a watchdog off.

use super::Cell;
use driver_api::{DeviceError, SensorStatus, WrenchReading};
use std::time::Duration;

/// How old each device's latest reading may be. A driver also flags staleness itself (its own
/// `stale_after`); whichever trips first latches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Staleness {
    /// The wrist F/T stream (RDT streams at 1 kHz or more).
    pub ft: Duration,
    /// The gripper's status (the 2F-85 is polled at about 100 Hz).
    pub gripper: Duration,
    /// The arm's joint state.
    pub arm: Duration,
    /// A tracked body's pose (checked on every read: a stale pose is an error, never fresh).
    pub tracker: Duration,
}

impl Default for Staleness {
    fn default() -> Self {
        Self {
            ft: Duration::from_millis(50),
            gripper: Duration::from_millis(500),
            arm: Duration::from_millis(100),
            tracker: Duration::from_millis(100),
        }
    }
}

/// The watchdogs' own bookkeeping.
#[derive(Debug, Default, Clone)]
pub(crate) struct State {
    pub(crate) steps: u64,
}

/// Slower devices are checked every this many control steps.
const SLOW_EVERY: u64 = 10;

impl Cell {
    /// Sets the staleness timeouts (a cell file setting).
    pub fn set_staleness(&mut self, s: Staleness) {
        self.staleness = s;
    }

    pub fn staleness(&self) -> Staleness {
        self.staleness
    }

    /// What is wrong with a wrist sensor's reading, if anything: a failed read, saturation, a
    /// stream the driver calls stale, or a reading older than the cell's `ft` staleness. One
    /// judgement for the watchdog and for a primitive's read ([`Cell::ft_read`]).
    pub(crate) fn ft_problem(
        &self,
        role: &str,
        now: Duration,
        reading: &Result<WrenchReading, DeviceError>,
    ) -> Option<String> {
        match reading {
            Err(e) => Some(format!("F/T sensor `{role}`: read failed: {e}")),
            Ok(r) => match r.status {
                SensorStatus::Saturated(axes) => Some(format!(
                    "F/T sensor `{role}` saturated on {axes}: overload or collision"
                )),
                SensorStatus::Stale => Some(format!(
                    "F/T sensor `{role}`: the stream is stale (the driver saw no data in time)"
                )),
                SensorStatus::Ok if now.saturating_sub(r.stamp) > self.staleness.ft => {
                    Some(format!(
                        "F/T sensor `{role}`: the latest reading is {} ms old (limit {} ms)",
                        now.saturating_sub(r.stamp).as_millis(),
                        self.staleness.ft.as_millis()
                    ))
                }
                SensorStatus::Ok => None,
            },
        }
    }

    /// Checks the devices of arm `k` with this step's F/T reading, and latches a protective
    /// stop on the first problem found.
    pub(crate) fn watch_arm(
        &mut self,
        k: usize,
        now: Duration,
        reading: Option<&Result<WrenchReading, DeviceError>>,
    ) {
        if self.arms[k].overload.is_some() {
            return;
        }
        let why = reading.and_then(|r| self.ft_problem(&self.arms[k].role, now, r));
        let why = why.or_else(|| {
            if !self.watchdog.steps.is_multiple_of(SLOW_EVERY) {
                return None;
            }
            self.slow_checks(k, now)
        });
        if let Some(why) = why {
            self.latch(k, why);
        }
    }

    /// The gripper's status and the arm's state: a link error or an old reading.
    fn slow_checks(&self, k: usize, now: Duration) -> Option<String> {
        let slot = &self.arms[k];
        let role = &slot.role;
        if let Some(g) = slot.gripper {
            match self.grippers[g].1.state() {
                Err(e) => return Some(format!("gripper `{role}`: status read failed: {e}")),
                Ok(s) if now.saturating_sub(s.stamp) > self.staleness.gripper => {
                    return Some(format!(
                        "gripper `{role}`: the latest status is {} ms old (limit {} ms)",
                        now.saturating_sub(s.stamp).as_millis(),
                        self.staleness.gripper.as_millis()
                    ));
                }
                Ok(_) => {}
            }
        }
        match slot.arm.joint_state() {
            Err(e) => Some(format!("arm `{role}`: state read failed: {e}")),
            Ok(j) if now.saturating_sub(j.stamp) > self.staleness.arm => Some(format!(
                "arm `{role}`: the latest joint state is {} ms old (limit {} ms)",
                now.saturating_sub(j.stamp).as_millis(),
                self.staleness.arm.as_millis()
            )),
            Ok(_) => None,
        }
    }

    /// Latches a protective stop on arm `k`: its force task stops, it stops, and the role's
    /// devices refuse commands until [`Cell::clear_overload`].
    pub(crate) fn latch(&mut self, k: usize, why: String) {
        let role = self.arms[k].role.clone();
        tracing::error!(target: "bt_host", "protective stop on `{role}`: {why}");
        self.stop_force_task(k);
        self.make_safe(&role);
        self.arms[k].overload = Some(why);
    }

    /// Latches a protective stop on every arm (a runtime fault, such as missed deadlines).
    pub fn latch_all(&mut self, why: &str) {
        for k in 0..self.arms.len() {
            if self.arms[k].overload.is_none() {
                self.latch(k, why.to_string());
            }
        }
    }
}
