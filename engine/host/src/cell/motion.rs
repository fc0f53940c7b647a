//! Collision safety and planned motion.
//!
//! **Every position-mode motion an arm is commanded is checked against the cell's collision
//! model before it starts** (a [`MotionGuard`], when the cell has one): the straight line of a
//! Cartesian move (as the arm will run it, through the IK), a joint move's line, and a planned
//! trajectory. The other arms count where they stand and, while they move, every state of
//! their own checked path. A motion that would collide is refused with the shapes that touch.
//! The guard runs outside the cell's lock ([`Cell::prepare_motion`], then a [`Checked`]
//! verified under the lock), so a long check never holds up the force loop.
//!
//! A planned motion ([`PlanMode`]) is a joint trajectory the host runs itself: each control
//! period [`Cell::step`] streams its next joint setpoint (`Arm::servo_joints`), and
//! [`Cell::arm_status`] answers for it.

use super::{Cell, SafetyError, SafetyResult, arm_name};
use driver_api::{CommandId, CommandStatus, DeviceError, JointVector, Pose};
use std::sync::Arc;
use std::time::Duration;

/// Where an arm is asked to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionTarget {
    /// A tool pose in the arm's base frame, on a straight Cartesian line.
    Tool(Pose),
    /// A joint configuration, on a straight joint-space line.
    Joints(JointVector),
}

/// Another arm of the cell, as a motion check sees it.
#[derive(Clone, Debug)]
pub struct OtherArm {
    pub role: String,
    /// Where it stands now.
    pub q: JointVector,
    /// The states its running motion will still pass through (its checked path), if it moves.
    pub path: Option<Arc<[JointVector]>>,
    /// Its gripper holds an object (closed on contact).
    pub holding: bool,
}

/// A motion to check or plan.
#[derive(Clone, Debug)]
pub struct MotionRequest {
    pub role: String,
    /// The arm's joints now.
    pub from: JointVector,
    /// Its gripper holds an object (closed on contact).
    pub holding: bool,
    pub target: MotionTarget,
    /// The tool's speed limit for a planned motion (m/s).
    pub tool_speed: f64,
    pub others: Vec<OtherArm>,
}

/// A collision-free joint trajectory, sampled at a fixed period.
#[derive(Clone, Debug)]
pub struct PlannedMotion {
    /// Sampling period (s).
    pub dt: f64,
    /// Joint setpoints every `dt`, from the start configuration to the goal.
    pub samples: Vec<JointVector>,
    /// The path's states, coarse, for other arms' checks.
    pub path: Arc<[JointVector]>,
    /// What the planner did, for the log (waypoints, duration, planning time).
    pub report: String,
}

impl PlannedMotion {
    /// The trajectory's duration (s).
    pub fn duration(&self) -> f64 {
        self.samples.len().saturating_sub(1) as f64 * self.dt
    }

    /// The setpoint at `t` seconds from the start, linear between samples, held at the end.
    fn at(&self, t: f64) -> JointVector {
        let last = self.samples.len() - 1;
        let x = (t / self.dt).max(0.0);
        let k = (x.floor() as usize).min(last);
        if k >= last {
            return self.samples[last];
        }
        let f = x - k as f64;
        self.samples[k] * (1.0 - f) + self.samples[k + 1] * f
    }
}

/// The cell's collision model and planner, as the host uses them. Implemented by
/// `cell_assembly` over `arm-collision` and `motion-planning`.
pub trait MotionGuard: Send + Sync {
    /// Checks the straight motion of `request`; returns the states it passes through, or why
    /// not, as the end of "the straight motion to the target …": `collides: <which shapes
    /// touch> (<how far along>)`, `leaves the arm's reach …`.
    fn check(&self, request: &MotionRequest) -> Result<Arc<[JointVector]>, String>;
    /// A collision-free trajectory to `request`'s target, or why there is none.
    fn plan(&self, request: &MotionRequest) -> Result<PlannedMotion, String>;
    /// The arms where they are now (role, joints, holding an object): which shapes touch, if
    /// any do. The force loop asks this every few periods, so it must not allocate unless it
    /// finds a contact.
    fn watch(&self, arms: &[(&str, JointVector, bool)]) -> Option<String> {
        let _ = arms;
        None
    }
}

/// How a move chooses between the straight line and a planned path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanMode {
    /// The straight line when it is free, else a planned path.
    Auto,
    /// Always a planned path.
    Always,
    /// Only the straight line (refused when it collides).
    Never,
}

/// A motion check's input, taken under the cell's lock, to run outside it.
pub struct Prepared {
    guard: Arc<dyn MotionGuard>,
    pub request: MotionRequest,
    epoch: u64,
}

/// A check made outside the lock; valid while nothing moved since it was prepared.
pub struct Checked {
    epoch: u64,
    from: JointVector,
    outcome: Result<Arc<[JointVector]>, String>,
}

impl Prepared {
    /// Checks the straight motion (the slow part; no lock held).
    pub fn check(&self) -> Checked {
        Checked {
            epoch: self.epoch,
            from: self.request.from,
            outcome: self.guard.check(&self.request),
        }
    }

    /// Plans a trajectory (no lock held).
    pub fn plan(&self) -> Result<PlannedMotion, String> {
        self.guard.plan(&self.request)
    }
}

impl Checked {
    /// Whether the check found the straight motion free.
    pub fn is_free(&self) -> bool {
        self.outcome.is_ok()
    }

    /// Why the straight motion collides, if it does.
    pub fn collision(&self) -> Option<&str> {
        self.outcome.as_ref().err().map(String::as_str)
    }
}

/// How far (rad, any joint) an arm may have drifted since a check for the check to stand.
const STILL: f64 = 1e-3;
/// A trajectory has ended when the arm is this close (rad) to its last setpoint and slower
/// than this (rad/s).
const SETTLED: f64 = 1e-4;
/// How long a finished trajectory waits for the arm to settle on its last setpoint.
const SETTLE: Duration = Duration::from_millis(500);
/// The live collision check runs every this many control periods (10 ms at 1 kHz: 2.5 mm
/// of tool travel at the VS060's 0.25 m/s).
const WATCH_EVERY: u64 = 10;
/// Host-run trajectories' command ids carry this bit, so they never clash with a driver's.
const HOST_COMMAND: u64 = 1 << 62;

/// A planned trajectory the host is streaming.
pub(crate) struct HostTrajectory {
    id: CommandId,
    start: Duration,
    motion: PlannedMotion,
}

/// Per arm: its running motion's checked path and the host's trajectory.
#[derive(Default)]
pub(crate) struct ArmMotion {
    /// The command whose path this is, and the states it passes through.
    path: Option<(CommandId, Arc<[JointVector]>)>,
    trajectory: Option<HostTrajectory>,
    /// The last host trajectory's outcome, for its status after it ended.
    last: Option<(CommandId, CommandStatus)>,
}

impl ArmMotion {
    /// Whether a host trajectory is streaming.
    pub(crate) fn running_trajectory(&self) -> bool {
        self.trajectory.is_some()
    }
}

impl Cell {
    /// Installs the collision model that every motion is checked against.
    pub fn set_guard(&mut self, guard: Arc<dyn MotionGuard>) {
        self.guard = Some(guard);
    }

    /// Whether motions are checked against a collision model.
    pub fn has_guard(&self) -> bool {
        self.guard.is_some()
    }

    /// The collision model motions are checked against (to wrap it, e.g. to time it).
    pub fn guard(&self) -> Option<Arc<dyn MotionGuard>> {
        self.guard.clone()
    }

    /// The arm's joints; a read that fails on a fault or a broken link latches the role's
    /// protective stop at once (as a failed motion does in `arm_status`), since the move it
    /// was read for will not be made and the watchdog's next look may come after the run.
    fn joints(&mut self, role: &str) -> SafetyResult<JointVector> {
        match self.arm_joint_state(role) {
            Ok(s) => Ok(s.positions),
            Err(e) => {
                if let SafetyError::Device { source, .. } = &e
                    && SafetyError::breaks_the_arm(source)
                    && let Some(k) = self.arms.iter().position(|a| a.role == role)
                    && self.arms[k].overload.is_none()
                {
                    let why = format!("arm `{role}`: joint state failed: {source}");
                    self.latch(k, why);
                }
                Err(e)
            }
        }
    }

    /// Whether arm `k`'s gripper has closed on an object (no gripper, or a failed read: no).
    fn holding(&self, k: usize) -> bool {
        self.arms[k]
            .gripper
            .and_then(|g| self.grippers[g].1.state().ok())
            .is_some_and(|g| g.object == driver_api::ObjectDetection::ContactWhileClosing)
    }

    /// [`Self::holding`] by role.
    fn holding_role(&self, role: &str) -> bool {
        self.arms
            .iter()
            .position(|a| a.role == role)
            .is_some_and(|k| self.holding(k))
    }

    /// The input of a check of `role`'s motion to `target`, or `None` when the cell has no
    /// collision model. Run [`Prepared::check`] (or `plan`) without the lock, then pass the
    /// result to the move.
    pub fn prepare_motion(
        &mut self,
        role: &str,
        target: MotionTarget,
        tool_speed: f64,
    ) -> SafetyResult<Option<Prepared>> {
        let Some(guard) = self.guard.clone() else {
            return Ok(None);
        };
        self.check_overload(role)?;
        let from = self.joints(role)?;
        let roles: Vec<String> = self
            .arms
            .iter()
            .filter(|a| a.role != role)
            .map(|a| a.role.clone())
            .collect();
        let mut others = Vec::with_capacity(roles.len());
        for other in roles {
            let q = self.joints(&other)?;
            let path = self.running_path(&other);
            let holding = self.holding_role(&other);
            others.push(OtherArm {
                role: other,
                q,
                path,
                holding,
            });
        }
        Ok(Some(Prepared {
            guard,
            request: MotionRequest {
                role: role.into(),
                from,
                holding: self.holding_role(role),
                target,
                tool_speed,
                others,
            },
            epoch: self.motion_epoch,
        }))
    }

    /// The checked path of `role`'s motion while it runs (dropped once it has ended).
    fn running_path(&mut self, role: &str) -> Option<Arc<[JointVector]>> {
        let k = self.arms.iter().position(|a| a.role == role)?;
        let (id, path) = self.arms[k].motion.path.clone()?;
        let running = if id.0 & HOST_COMMAND != 0 {
            self.arms[k].motion.trajectory.is_some()
        } else {
            matches!(
                self.arms[k].arm.status(id),
                CommandStatus::Pending | CommandStatus::Running
            )
        };
        if running {
            Some(path)
        } else {
            self.arms[k].motion.path = None;
            self.motion_epoch += 1;
            None
        }
    }

    /// The straight motion's checked path: the outside-the-lock check when nothing moved since
    /// it was prepared, else a check made now. `Ok(None)`: the cell has no collision model.
    pub(crate) fn verify_straight(
        &mut self,
        role: &str,
        target: MotionTarget,
        tool_speed: f64,
        checked: Option<Checked>,
    ) -> SafetyResult<Option<Arc<[JointVector]>>> {
        if self.guard.is_none() {
            return Ok(None);
        }
        let from = self.joints(role)?;
        let checked = match checked {
            Some(c) if c.epoch == self.motion_epoch && (c.from - from).amax() <= STILL => c,
            _ => match self.prepare_motion(role, target, tool_speed)? {
                Some(p) => p.check(),
                None => return Ok(None),
            },
        };
        checked.outcome.map(Some).map_err(|why| {
            SafetyError::refused(
                arm_name(role),
                format!("the straight motion to the target {why}"),
            )
        })
    }

    /// Records the checked path of a motion that just started; a driver command replaces a
    /// running host trajectory (as a new command cancels the last on a driver).
    pub(crate) fn record_path(
        &mut self,
        role: &str,
        id: CommandId,
        path: Option<Arc<[JointVector]>>,
    ) {
        if id.0 & HOST_COMMAND == 0
            && let Some(k) = self.arms.iter().position(|a| a.role == role)
        {
            self.end_trajectory(k, CommandStatus::Cancelled);
        }
        if let Some(slot) = self.arms.iter_mut().find(|a| a.role == role) {
            slot.motion.path = path.map(|p| (id, p));
            self.motion_epoch += 1;
        }
    }

    /// Runs a planned trajectory on `role`'s arm: refused during a force task, in a protective
    /// stop, or when the arm is no longer where the plan starts.
    pub fn arm_run_trajectory(
        &mut self,
        role: &str,
        motion: PlannedMotion,
    ) -> SafetyResult<CommandId> {
        self.check_overload(role)?;
        let device = || arm_name(role);
        if motion.samples.is_empty() || !(motion.dt.is_finite() && motion.dt > 0.0) {
            return Err(SafetyError::bad(device(), "an empty planned trajectory"));
        }
        let from = self.joints(role)?;
        if (motion.samples[0] - from).amax() > STILL {
            return Err(SafetyError::refused(
                device(),
                "the arm moved while its path was planned; plan again",
            ));
        }
        let now = self.now();
        let slot = self.arm_slot(role)?;
        if slot.active.is_some() {
            return Err(SafetyError::refused(
                device(),
                "a force task is running; release it before a move",
            ));
        }
        for q in &motion.samples {
            slot.limits
                .check_joint_positions(q)
                .map_err(|e| SafetyError::device(device(), e))?;
        }
        self.commands += 1;
        self.next_host_command += 1;
        let id = CommandId(HOST_COMMAND | self.next_host_command);
        let path = motion.path.clone();
        let slot = self.arm_slot(role)?;
        slot.motion.trajectory = Some(HostTrajectory {
            id,
            start: now,
            motion,
        });
        slot.motion.last = None;
        self.record_path(role, id, Some(path));
        Ok(id)
    }

    /// The status of a host-run trajectory (`None`: `id` is the driver's).
    pub(crate) fn host_command_status(&self, k: usize, id: CommandId) -> Option<CommandStatus> {
        if id.0 & HOST_COMMAND == 0 {
            return None;
        }
        let m = &self.arms[k].motion;
        Some(match (&m.trajectory, &m.last) {
            (Some(t), _) if t.id == id => CommandStatus::Running,
            (_, Some((last, status))) if *last == id => status.clone(),
            _ => CommandStatus::Failed(DeviceError::UnknownCommand(id)),
        })
    }

    /// Ends `role`'s host trajectory, if one runs, with `status`.
    pub(crate) fn end_trajectory(&mut self, k: usize, status: CommandStatus) {
        let m = &mut self.arms[k].motion;
        if let Some(t) = m.trajectory.take() {
            m.last = Some((t.id, status));
            m.path = None;
            self.motion_epoch += 1;
        }
    }

    /// The live check, every [`WATCH_EVERY`] control periods: every arm where it is now
    /// (joints as its driver reports them) against the collision model, whatever moves it
    /// (a force task's servo stream included). A contact latches a protective stop on every
    /// arm, with the shapes that touch.
    pub(crate) fn watch_collisions(&mut self) {
        if self.guard.is_none() || !self.watchdog.steps.is_multiple_of(WATCH_EVERY) {
            return;
        }
        let mut buf = [("", JointVector::zeros(), false); 4];
        let n = self.arms.len().min(buf.len());
        for (k, (slot, entry)) in self.arms.iter().zip(buf.iter_mut()).enumerate() {
            let Ok(state) = slot.arm.joint_state() else {
                return; // the arm watchdog handles a failed read
            };
            *entry = (slot.role.as_str(), state.positions, self.holding(k));
        }
        let Some(guard) = self.guard.as_ref() else {
            return;
        };
        if let Some(why) = guard.watch(&buf[..n]) {
            self.latch_all(&format!("collision: {why}"));
        }
    }

    /// One control period of `arm k`'s host trajectory: the next setpoint, or at the end the
    /// last one until the arm has settled on it.
    pub(crate) fn step_trajectory(&mut self, k: usize, now: Duration) {
        let Some(t) = &self.arms[k].motion.trajectory else {
            return;
        };
        if let Some(why) = &self.arms[k].overload {
            let why = format!("protective stop: {why}");
            self.end_trajectory(k, CommandStatus::Failed(DeviceError::Fault(why)));
            return;
        }
        let elapsed = now.saturating_sub(t.start);
        let setpoint = t.motion.at(elapsed.as_secs_f64());
        let end = Duration::from_secs_f64(t.motion.duration());
        let slot = &mut self.arms[k];
        if let Err(e) = slot.arm.servo_joints(&setpoint) {
            let _ = slot.arm.stop();
            self.end_trajectory(k, CommandStatus::Failed(e));
            return;
        }
        if elapsed < end {
            return;
        }
        // At rest on the last setpoint: where it is commanded, and no longer moving.
        let settled = slot.arm.joint_state().is_ok_and(|s| {
            (s.positions - setpoint).amax() <= SETTLED && s.velocities.amax() <= SETTLED
        });
        if settled {
            self.end_trajectory(k, CommandStatus::Done);
        } else if elapsed > end + SETTLE {
            let _ = self.arms[k].arm.stop();
            self.end_trajectory(
                k,
                CommandStatus::Failed(DeviceError::Fault(format!(
                    "the arm did not settle on the trajectory's end within {} ms",
                    SETTLE.as_millis()
                ))),
            );
        }
    }
}
