//! Mock motion-capture tracker: scripted body poses, a fixed perception error, lost tracks.

use crate::arm::MockArm;
use crate::common::{Faults, Trigger, lock};
use driver_api::{DeviceError, Pose, PoseTracker, SharedClock, TrackedPose};
use nalgebra::Translation3;
use std::collections::BTreeMap;
use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Faults a test can inject into a mock tracker. `body: None` means every body.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackerFault {
    /// The body is out of view: `valid = false`, the pose repeats the last good one.
    LostTrack { body: Option<String> },
    /// The body is out of view and `pose()` fails with `DeviceError::LostTrack`.
    LostTrackError { body: Option<String> },
    /// The body's stream stops: the last good pose repeats with its old stamp.
    Stale { body: Option<String> },
    /// `pose()` fails with this error for every body.
    Error(DeviceError),
}

enum Source {
    Fixed(Pose),
    /// Follows an arm's tool: `world = base * tool * offset`.
    Tool {
        arm: MockArm,
        base: Pose,
        offset: Pose,
    },
}

struct Body {
    source: Source,
    error: Pose,
    last_good: Option<TrackedPose>,
}

struct TrackerInner {
    clock: SharedClock,
    bodies: BTreeMap<String, Body>,
    faults: Faults<TrackerFault>,
    reads: u64,
    last_sync: Duration,
}

/// A scriptable mock [`PoseTracker`]; clones share the same tracker.
///
/// A perception error `e` is applied as position `p + e.t` and orientation `e.R · R`, so a pure
/// translation error shifts the body in the world frame whatever its orientation.
#[derive(Clone)]
pub struct MockTracker {
    inner: Arc<Mutex<TrackerInner>>,
}

impl fmt::Debug for MockTracker {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = lock(&self.inner);
        f.debug_struct("MockTracker")
            .field("bodies", &i.bodies.keys().collect::<Vec<_>>())
            .finish()
    }
}

fn matches(body: &Option<String>, name: &str) -> bool {
    body.as_deref().is_none_or(|b| b == name)
}

impl MockTracker {
    pub fn new(clock: SharedClock) -> Self {
        let now = clock.now();
        Self {
            inner: Arc::new(Mutex::new(TrackerInner {
                clock,
                bodies: BTreeMap::new(),
                faults: Faults::default(),
                reads: 0,
                last_sync: now,
            })),
        }
    }

    /// Adds or moves a body to a fixed world pose (its error is kept).
    pub fn set_body(&self, name: &str, pose: Pose) {
        self.set_source(name, Source::Fixed(pose));
    }

    /// Makes a body follow an arm's tool (a gripped object): `world = base · tool · offset`.
    pub fn attach_to_tool(&self, name: &str, arm: MockArm, base: Pose, offset: Pose) {
        self.set_source(name, Source::Tool { arm, base, offset });
    }

    fn set_source(&self, name: &str, source: Source) {
        let mut i = lock(&self.inner);
        match i.bodies.get_mut(name) {
            Some(b) => b.source = source,
            None => {
                i.bodies.insert(
                    name.to_owned(),
                    Body {
                        source,
                        error: Pose::identity(),
                        last_good: None,
                    },
                );
            }
        }
    }

    pub fn remove_body(&self, name: &str) {
        lock(&self.inner).bodies.remove(name);
    }

    /// A fixed perception error on one body (see the type docs for how it is applied).
    pub fn set_perception_error(&self, name: &str, error: Pose) {
        if let Some(b) = lock(&self.inner).bodies.get_mut(name) {
            b.error = error;
        }
    }

    /// The body's true world pose, without error or faults.
    pub fn true_pose(&self, name: &str) -> Option<Pose> {
        lock(&self.inner)
            .bodies
            .get(name)
            .map(|b| true_pose(&b.source))
    }

    pub fn inject(&self, trigger: Trigger, fault: TrackerFault) {
        let mut i = lock(&self.inner);
        i.faults.push(trigger, fault);
        let (last, now) = (i.last_sync, i.clock.now().max(i.last_sync));
        let _ = i.faults.due_by_time(last, now);
        i.last_sync = now;
    }

    pub fn clear_faults(&self) {
        lock(&self.inner).faults.clear();
    }

    /// Number of `pose()` calls so far.
    pub fn read_count(&self) -> u64 {
        lock(&self.inner).reads
    }
}

fn true_pose(source: &Source) -> Pose {
    match source {
        Source::Fixed(p) => *p,
        Source::Tool { arm, base, offset } => base * arm.current_pose() * offset,
    }
}

fn with_error(p: &Pose, e: &Pose) -> Pose {
    Pose::from_parts(
        Translation3::from(p.translation.vector + e.translation.vector),
        e.rotation * p.rotation,
    )
}

impl PoseTracker for MockTracker {
    fn bodies(&self) -> Vec<String> {
        lock(&self.inner).bodies.keys().cloned().collect()
    }

    fn pose(&self, body: &str) -> Result<TrackedPose, DeviceError> {
        let mut guard = lock(&self.inner);
        let i = &mut *guard;
        let now = i.clock.now().max(i.last_sync);
        let _ = i.faults.due_by_time(i.last_sync, now);
        i.last_sync = now;
        i.reads += 1;
        let _ = i.faults.due_by_call(i.reads);
        if let Some(e) = i.faults.active().find_map(|f| match f {
            TrackerFault::Error(e) => Some(e.clone()),
            _ => None,
        }) {
            return Err(e);
        }
        let known = i.bodies.keys().cloned().collect::<Vec<_>>().join(", ");
        let Some(b) = i.bodies.get_mut(body) else {
            return Err(DeviceError::UnknownBody {
                body: body.to_owned(),
                known,
            });
        };
        let fresh = TrackedPose {
            pose: with_error(&true_pose(&b.source), &b.error),
            valid: true,
            stamp: now,
        };
        for f in i.faults.active() {
            match f {
                TrackerFault::LostTrackError { body: m } if matches(m, body) => {
                    return Err(DeviceError::LostTrack {
                        body: body.to_owned(),
                    });
                }
                TrackerFault::LostTrack { body: m } if matches(m, body) => {
                    return Ok(TrackedPose {
                        pose: b.last_good.map_or(fresh.pose, |g| g.pose),
                        valid: false,
                        stamp: now,
                    });
                }
                TrackerFault::Stale { body: m } if matches(m, body) => {
                    return Ok(*b.last_good.get_or_insert(fresh));
                }
                _ => {}
            }
        }
        b.last_good = Some(fresh);
        Ok(fresh)
    }
}
