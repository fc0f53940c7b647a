//! The bimanual mock cell: one clock, coupled mocks, scheduled script events.

use crate::arm::MockArm;
use crate::common::lock;
use crate::ft::MockForceTorque;
use crate::gripper::MockGripper;
use crate::tracker::MockTracker;
use driver_api::{
    Arm, ArmLimits, Clock, ForceTorqueSensor, ForceTorqueSpec, Gripper, GripperLimits, Pose,
    PoseTracker, SharedClock, SimClock, pose_from_xyz_rpy,
};
use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Which arm of the bimanual cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// Distance between the two arm bases (paper, Section III): 1.042 m.
pub const ARM_BASE_DISTANCE: f64 = 1.042;

type Event = Box<dyn FnOnce(&MockCell) + Send>;
type Watcher = Box<dyn FnMut(&MockCell) + Send>;

/// The paper's cell as mocks: two VS060 arms, two 2F-85 grippers, two Gamma SI-32-2.5 sensors
/// (each coupled to its arm), one tracker, all on one [`SimClock`].
///
/// Cloning gives another handle to the same cell. Every device handle can be boxed as a trait
/// object for a host while the test keeps its own clone to script and inspect.
#[derive(Clone)]
pub struct MockCell {
    clock: SimClock,
    arms: [MockArm; 2],
    grippers: [MockGripper; 2],
    sensors: [MockForceTorque; 2],
    tracker: MockTracker,
    events: Arc<Mutex<Vec<(Duration, u64, Event)>>>,
    next_event: Arc<Mutex<u64>>,
    watchers: Arc<Mutex<Vec<Watcher>>>,
}

impl fmt::Debug for MockCell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MockCell")
            .field("now", &self.clock.now())
            .field("arms", &self.arms)
            .field("grippers", &self.grippers)
            .finish()
    }
}

impl Default for MockCell {
    fn default() -> Self {
        Self::new()
    }
}

impl driver_api::World for MockCell {
    fn now(&self) -> Duration {
        MockCell::now(self)
    }

    fn advance(&mut self, dt: Duration) {
        MockCell::advance(self, dt);
    }
}

impl MockCell {
    /// The cell at t = 0, each tool at [`MockCell::home_pose`], grippers open, sensors reading zero.
    pub fn new() -> Self {
        let clock = SimClock::new();
        let shared: SharedClock = clock.shared();
        let arm = || {
            let a = MockArm::new(shared.clone(), ArmLimits::denso_vs060());
            a.set_tool_pose(Self::home_pose());
            a
        };
        let arms = [arm(), arm()];
        let gripper = || MockGripper::new(shared.clone(), GripperLimits::robotiq_2f85());
        let sensor = |a: &MockArm| {
            let s = MockForceTorque::new(shared.clone(), ForceTorqueSpec::ati_gamma_si_32_2_5());
            s.couple_to_arm(a.clone());
            s
        };
        Self {
            grippers: [gripper(), gripper()],
            sensors: [sensor(&arms[0]), sensor(&arms[1])],
            tracker: MockTracker::new(shared),
            arms,
            clock,
            events: Arc::default(),
            next_event: Arc::default(),
            watchers: Arc::default(),
        }
    }

    /// Initial tool pose in each arm's base frame: 0.35 m ahead, 0.35 m up, pointing down.
    pub fn home_pose() -> Pose {
        pose_from_xyz_rpy([0.35, 0.0, 0.35], [std::f64::consts::PI, 0.0, 0.0])
    }

    /// Pose of an arm's base in the world (tracker) frame: the bases sit on the y axis,
    /// [`ARM_BASE_DISTANCE`] apart, left at +y.
    pub fn base_pose(side: Side) -> Pose {
        let y = ARM_BASE_DISTANCE / 2.0;
        match side {
            Side::Left => pose_from_xyz_rpy([0.0, y, 0.0], [0.0; 3]),
            Side::Right => pose_from_xyz_rpy([0.0, -y, 0.0], [0.0; 3]),
        }
    }

    pub fn clock(&self) -> SimClock {
        self.clock.clone()
    }

    pub fn shared_clock(&self) -> SharedClock {
        self.clock.shared()
    }

    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    pub fn arm(&self, side: Side) -> MockArm {
        self.arms[side.index()].clone()
    }

    pub fn gripper(&self, side: Side) -> MockGripper {
        self.grippers[side.index()].clone()
    }

    pub fn ft(&self, side: Side) -> MockForceTorque {
        self.sensors[side.index()].clone()
    }

    pub fn tracker(&self) -> MockTracker {
        self.tracker.clone()
    }

    pub fn boxed_arm(&self, side: Side) -> Box<dyn Arm> {
        Box::new(self.arm(side))
    }

    pub fn boxed_gripper(&self, side: Side) -> Box<dyn Gripper> {
        Box::new(self.gripper(side))
    }

    pub fn boxed_ft(&self, side: Side) -> Box<dyn ForceTorqueSensor> {
        Box::new(self.ft(side))
    }

    pub fn boxed_tracker(&self) -> Box<dyn PoseTracker> {
        Box::new(self.tracker())
    }

    /// Runs `f` when the clock reaches `at` during an advance (at once on the next advance if `at`
    /// is past). Events at the same time run in the order they were scheduled.
    pub fn at(&self, at: Duration, f: impl FnOnce(&MockCell) + Send + 'static) {
        let seq = {
            let mut n = lock(&self.next_event);
            *n += 1;
            *n
        };
        lock(&self.events).push((at, seq, Box::new(f)));
    }

    /// Advances the clock by `dt`, stepping every mock and running due events.
    pub fn advance(&self, dt: Duration) -> Duration {
        self.advance_to(self.clock.now() + dt)
    }

    /// Advances the clock to `t` (never backwards), stepping every mock and running due events at
    /// their own times.
    pub fn advance_to(&self, t: Duration) -> Duration {
        loop {
            let next = {
                let mut events = lock(&self.events);
                let due = events
                    .iter()
                    .enumerate()
                    .filter(|(_, (at, _, _))| *at <= t)
                    .min_by_key(|(_, (at, seq, _))| (*at, *seq))
                    .map(|(k, _)| k);
                due.map(|k| events.remove(k))
            };
            let Some((at, _, event)) = next else {
                break;
            };
            self.clock.advance_to(at);
            self.sync_all();
            event(self);
        }
        let now = self.clock.advance_to(t);
        self.sync_all();
        // Taken out while they run, so a watcher may script the cell freely.
        let mut watchers = std::mem::take(&mut *lock(&self.watchers));
        for w in &mut watchers {
            w(self);
        }
        lock(&self.watchers).extend(watchers);
        now
    }

    /// Runs `f` after every advance of the clock: a scripted world that reacts to the devices
    /// (an object that is grasped when the fingers close around it, a tracked body that follows
    /// the gripper that holds it).
    pub fn every_step(&self, f: impl FnMut(&MockCell) + Send + 'static) {
        lock(&self.watchers).push(Box::new(f));
    }

    fn sync_all(&self) {
        for a in &self.arms {
            a.sync();
        }
        for g in &self.grippers {
            g.sync();
        }
    }
}

#[cfg(test)]
mod watcher_tests {
    use super::*;

    #[test]
    fn watchers_run_after_every_advance_and_may_script_the_cell() {
        let cell = MockCell::new();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let s = seen.clone();
        cell.every_step(move |c| {
            s.lock().unwrap().push(c.now());
            // Scripting from inside a watcher must not deadlock.
            c.gripper(Side::Left).set_object_width(Some(0.01));
        });
        cell.advance(Duration::from_millis(1));
        cell.advance(Duration::from_millis(2));
        assert_eq!(
            *seen.lock().unwrap(),
            vec![Duration::from_millis(1), Duration::from_millis(3)]
        );
    }
}
