//! Mock parallel gripper: fingers move at the commanded speed and stop on a scripted object.

use crate::common::{Faults, Logged, Trigger, lock};
use driver_api::{
    CommandId, CommandStatus, DeviceError, Gripper, GripperFault, GripperLimits, GripperState,
    ObjectDetection, SharedClock,
};
use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A command as the mock gripper received it.
#[derive(Debug, Clone, PartialEq)]
pub enum GripperCommand {
    MoveTo { width: f64, speed: f64, force: f64 },
    Stop,
}

/// Faults a test can inject into a mock gripper.
#[derive(Debug, Clone, PartialEq)]
pub enum GripperMockFault {
    /// The gripper reports this fault: the running command fails with
    /// `DeviceError::GripperFault`, the fingers halt, and new moves are refused.
    Fault(GripperFault),
    /// Commands never finish: the fingers stall and report `Moving`.
    Timeout,
    /// Moves are refused with this error; `stop()` still works.
    Refuse(DeviceError),
    /// Everything, state included, fails with `NotConnected`.
    Disconnect,
}

#[derive(Debug, Clone, Copy)]
struct Goal {
    width: f64,
    speed: f64,
}

struct GripperInner {
    clock: SharedClock,
    limits: GripperLimits,
    width: f64,
    goal: Option<Goal>,
    active: Option<CommandId>,
    object_width: Option<f64>,
    opening_obstacle: Option<f64>,
    detection: ObjectDetection,
    fault: Option<GripperFault>,
    stalled: bool,
    statuses: Vec<CommandStatus>,
    log: Vec<Logged<GripperCommand>>,
    faults: Faults<GripperMockFault>,
    calls: u64,
    last_sync: Duration,
}

/// A scriptable mock [`Gripper`]; clones share the same gripper.
///
/// Closing onto a scripted object width stops there with `ContactWhileClosing` and finishes the
/// command `Done`. If the object is then removed (`set_object_width(None)`), the fingers carry on to
/// the commanded width and report `AtTargetNoObject`: the object was lost.
#[derive(Clone)]
pub struct MockGripper {
    inner: Arc<Mutex<GripperInner>>,
}

impl fmt::Debug for MockGripper {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = lock(&self.inner);
        f.debug_struct("MockGripper")
            .field("width", &i.width)
            .field("object", &i.detection)
            .finish()
    }
}

impl MockGripper {
    /// A gripper fully open, at rest, with no object.
    pub fn new(clock: SharedClock, limits: GripperLimits) -> Self {
        let now = clock.now();
        Self {
            inner: Arc::new(Mutex::new(GripperInner {
                clock,
                width: limits.max_width,
                limits,
                goal: None,
                active: None,
                object_width: None,
                opening_obstacle: None,
                detection: ObjectDetection::AtTargetNoObject,
                fault: None,
                stalled: false,
                statuses: Vec::new(),
                log: Vec::new(),
                faults: Faults::default(),
                calls: 0,
                last_sync: now,
            })),
        }
    }

    /// An object between the fingers: closing stops at this width. `None` removes (loses) it.
    pub fn set_object_width(&self, width: Option<f64>) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.object_width = width;
        i.sync(now);
    }

    /// An obstacle outside the fingers: opening stops at this width (`ContactWhileOpening`).
    pub fn set_opening_obstacle(&self, width: Option<f64>) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.opening_obstacle = width;
        i.sync(now);
    }

    /// Places the fingers (scripting; not logged).
    pub fn set_width(&self, width: f64) {
        lock(&self.inner).width = width;
    }

    pub fn inject(&self, trigger: Trigger, fault: GripperMockFault) {
        let mut i = lock(&self.inner);
        i.faults.push(trigger, fault);
        let now = i.clock.now();
        i.sync(now);
    }

    /// Removes every fault and the reported gripper fault; stalled fingers move again.
    pub fn clear_faults(&self) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.faults.clear();
        i.fault = None;
        i.stalled = false;
    }

    pub fn commands(&self) -> Vec<Logged<GripperCommand>> {
        lock(&self.inner).log.clone()
    }

    pub fn last_command(&self) -> Option<Logged<GripperCommand>> {
        lock(&self.inner).log.last().cloned()
    }

    /// The true finger width now, whatever faults are active.
    pub fn current_width(&self) -> f64 {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.width
    }

    /// Brings the mock up to the clock's time.
    pub fn sync(&self) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
    }
}

impl GripperInner {
    fn sync(&mut self, now: Duration) {
        let now = now.max(self.last_sync);
        for (t, fault) in self.faults.due_by_time(self.last_sync, now) {
            self.advance(t);
            self.apply_fault(&fault);
        }
        self.advance(now);
    }

    fn advance(&mut self, t: Duration) {
        let dt = t.saturating_sub(self.last_sync).as_secs_f64();
        self.last_sync = self.last_sync.max(t);
        let Some(goal) = self.goal else {
            return;
        };
        if self.stalled || self.fault.is_some() {
            return;
        }
        let step = goal.speed * dt;
        if self.width > goal.width {
            let contact = self
                .object_width
                .filter(|&o| o >= goal.width && o <= self.width);
            let floor = contact.unwrap_or(goal.width);
            self.width = (self.width - step).max(floor);
            self.detection = match contact {
                Some(o) if self.width <= o => ObjectDetection::ContactWhileClosing,
                _ if self.width <= goal.width => ObjectDetection::AtTargetNoObject,
                _ => ObjectDetection::Moving,
            };
        } else if self.width < goal.width {
            let contact = self
                .opening_obstacle
                .filter(|&o| o <= goal.width && o >= self.width);
            let ceil = contact.unwrap_or(goal.width);
            self.width = (self.width + step).min(ceil);
            self.detection = match contact {
                Some(o) if self.width >= o => ObjectDetection::ContactWhileOpening,
                _ if self.width >= goal.width => ObjectDetection::AtTargetNoObject,
                _ => ObjectDetection::Moving,
            };
        } else if self.object_width == Some(goal.width) {
            self.detection = ObjectDetection::ContactWhileClosing;
        } else {
            self.detection = ObjectDetection::AtTargetNoObject;
        }
        if self.detection != ObjectDetection::Moving {
            self.finish(CommandStatus::Done);
        }
    }

    fn finish(&mut self, s: CommandStatus) {
        if let Some(id) = self.active.take() {
            self.statuses[id.0 as usize - 1] = s;
        }
    }

    fn apply_fault(&mut self, fault: &GripperMockFault) {
        match fault {
            GripperMockFault::Fault(g) => {
                self.fault = Some(*g);
                self.goal = None;
                self.finish(CommandStatus::Failed(DeviceError::GripperFault(*g)));
            }
            GripperMockFault::Timeout => self.stalled = true,
            GripperMockFault::Disconnect => {
                self.goal = None;
                self.finish(CommandStatus::Failed(DeviceError::NotConnected));
            }
            GripperMockFault::Refuse(_) => {}
        }
    }

    fn begin_command(&mut self, is_stop: bool) -> (Duration, Result<(), DeviceError>) {
        let now = self.clock.now();
        self.sync(now);
        self.calls += 1;
        for fault in self.faults.due_by_call(self.calls) {
            self.apply_fault(&fault);
        }
        if self
            .faults
            .active()
            .any(|f| *f == GripperMockFault::Disconnect)
        {
            return (now, Err(DeviceError::NotConnected));
        }
        if is_stop {
            return (now, Ok(()));
        }
        if let Some(g) = self.fault {
            return (now, Err(DeviceError::GripperFault(g)));
        }
        let refused = self.faults.active().find_map(|f| match f {
            GripperMockFault::Refuse(e) => Some(e.clone()),
            _ => None,
        });
        (now, refused.map_or(Ok(()), Err))
    }
}

impl Gripper for MockGripper {
    fn limits(&self) -> GripperLimits {
        lock(&self.inner).limits
    }

    fn move_to(
        &mut self,
        width_m: f64,
        speed_m_s: f64,
        force_n: f64,
    ) -> Result<CommandId, DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(false);
        let r = refusal
            .and_then(|_| i.limits.check(width_m, speed_m_s, force_n))
            .map(|_| {
                i.finish(CommandStatus::Cancelled);
                i.statuses.push(CommandStatus::Running);
                let id = CommandId(i.statuses.len() as u64);
                i.active = Some(id);
                i.goal = Some(Goal {
                    width: width_m,
                    speed: speed_m_s,
                });
                i.detection = ObjectDetection::Moving;
                i.advance(now);
                id
            });
        i.log.push(Logged {
            at: now,
            command: GripperCommand::MoveTo {
                width: width_m,
                speed: speed_m_s,
                force: force_n,
            },
            id: r.as_ref().ok().copied(),
            refused: r.as_ref().err().cloned(),
        });
        r
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(true);
        let r = refusal.map(|_| {
            i.finish(CommandStatus::Cancelled);
            i.goal = None;
            if i.detection == ObjectDetection::Moving {
                i.detection = ObjectDetection::AtTargetNoObject;
            }
        });
        i.log.push(Logged {
            at: now,
            command: GripperCommand::Stop,
            id: None,
            refused: r.as_ref().err().cloned(),
        });
        r
    }

    fn status(&self, id: CommandId) -> CommandStatus {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        match (id.0 as usize)
            .checked_sub(1)
            .and_then(|k| i.statuses.get(k))
        {
            Some(s) => s.clone(),
            None => CommandStatus::Failed(DeviceError::UnknownCommand(id)),
        }
    }

    fn state(&self) -> Result<GripperState, DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        if i.faults
            .active()
            .any(|f| *f == GripperMockFault::Disconnect)
        {
            return Err(DeviceError::NotConnected);
        }
        let at_target = i
            .goal
            .is_none_or(|g| (i.width - g.width).abs() <= i.limits.width_resolution);
        Ok(GripperState {
            width: i.width,
            object: i.detection,
            at_target,
            fault: i.fault,
            stamp: now,
        })
    }
}
