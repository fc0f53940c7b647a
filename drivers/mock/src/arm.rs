//! Mock arm: straight-line Cartesian and synchronous joint motions on the clock.

use crate::common::{Faults, Logged, Trapezoid, Trigger, lock};
use driver_api::{
    Arm, ArmLimits, CartesianProfile, CommandId, CommandStatus, DeviceError, JointProfile,
    JointState, JointVector, Pose, SharedClock,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A command as the mock arm received it.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmCommand {
    MoveCartesian {
        target: Pose,
        profile: CartesianProfile,
    },
    MoveJoints {
        target: JointVector,
        profile: JointProfile,
    },
    Servo {
        setpoint: Pose,
    },
    Stop,
}

/// Faults a test can inject into a mock arm.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmFault {
    /// Commands never finish: the running motion stalls (stays `Running`), new motions never
    /// move, and servo setpoints are ignored.
    Timeout,
    /// Motion and servo commands are refused with this error; `stop()` still works.
    Refuse(DeviceError),
    /// A protective stop: the running command fails with this error, the arm holds where it is,
    /// and motion commands are refused with it.
    Fault(DeviceError),
    /// Everything, queries included, fails with `NotConnected`.
    Disconnect,
}

/// How `servo_cartesian` setpoints take effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ServoLag {
    /// The tool is at the setpoint at once.
    #[default]
    Immediate,
    /// The tool reaches the setpoint once the clock has advanced past the call (one control period).
    OnePeriod,
}

type Fk = Arc<dyn Fn(&JointVector) -> Pose + Send + Sync>;

enum MotionKind {
    Cartesian {
        start: Pose,
        target: Pose,
    },
    Joint {
        start: JointVector,
        target: JointVector,
    },
}

struct Motion {
    id: CommandId,
    kind: MotionKind,
    t0: Duration,
    profile: Trapezoid,
    stalled: bool,
}

struct ArmInner {
    clock: SharedClock,
    limits: ArmLimits,
    pose: Pose,
    joints: JointVector,
    joint_velocities: JointVector,
    motion: Option<Motion>,
    statuses: Vec<CommandStatus>,
    log: Vec<Logged<ArmCommand>>,
    faults: Faults<ArmFault>,
    calls: u64,
    servo_lag: ServoLag,
    pending_servo: Option<(Pose, Duration)>,
    fk: Option<Fk>,
    workspace: Option<(Vector3<f64>, Vector3<f64>)>,
    last_sync: Duration,
}

/// A scriptable mock [`Arm`]. Cloning gives another handle to the same arm, so a test can keep
/// one while the host owns a `Box<dyn Arm>`.
///
/// Cartesian moves interpolate the tool pose on a straight line (slerp for the orientation) with a
/// trapezoidal profile within the command's speed and acceleration bounds; the joints do not move
/// (there is no IK). Joint moves interpolate all joints to arrive together; the tool pose follows
/// only if forward kinematics was set with [`MockArm::set_forward_kinematics`].
#[derive(Clone)]
pub struct MockArm {
    inner: Arc<Mutex<ArmInner>>,
}

impl fmt::Debug for MockArm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = lock(&self.inner);
        f.debug_struct("MockArm")
            .field("pose", &i.pose)
            .field("joints", &i.joints)
            .field("commands", &i.log.len())
            .finish()
    }
}

impl MockArm {
    /// An arm at the identity tool pose and zero joints.
    pub fn new(clock: SharedClock, limits: ArmLimits) -> Self {
        let now = clock.now();
        Self {
            inner: Arc::new(Mutex::new(ArmInner {
                clock,
                limits,
                pose: Pose::identity(),
                joints: JointVector::zeros(),
                joint_velocities: JointVector::zeros(),
                motion: None,
                statuses: Vec::new(),
                log: Vec::new(),
                faults: Faults::default(),
                calls: 0,
                servo_lag: ServoLag::default(),
                pending_servo: None,
                fk: None,
                workspace: None,
                last_sync: now,
            })),
        }
    }

    /// Places the tool (scripting; not logged).
    pub fn set_tool_pose(&self, pose: Pose) {
        lock(&self.inner).pose = pose;
    }

    /// Places the joints (scripting; not logged). Moves the tool too if FK is set.
    pub fn set_joint_positions(&self, q: JointVector) {
        let mut i = lock(&self.inner);
        i.joints = q;
        if let Some(fk) = i.fk.clone() {
            i.pose = fk(&q);
        }
    }

    /// Makes joint motions move the tool through `fk` (e.g. the arm-kinematics crate's FK).
    pub fn set_forward_kinematics(
        &self,
        fk: impl Fn(&JointVector) -> Pose + Send + Sync + 'static,
    ) {
        lock(&self.inner).fk = Some(Arc::new(fk));
    }

    pub fn set_servo_lag(&self, lag: ServoLag) {
        lock(&self.inner).servo_lag = lag;
    }

    /// Refuses Cartesian targets whose position lies outside this box with `Unreachable`.
    pub fn set_workspace(&self, min: Vector3<f64>, max: Vector3<f64>) {
        lock(&self.inner).workspace = Some((min, max));
    }

    /// Schedules a fault.
    pub fn inject(&self, trigger: Trigger, fault: ArmFault) {
        let mut i = lock(&self.inner);
        i.faults.push(trigger, fault);
        let now = i.clock.now();
        i.sync(now);
    }

    /// Removes every fault, scheduled or active. A stalled motion resumes from where it stalled
    /// (with its original duration, so never faster than its profile).
    pub fn clear_faults(&self) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.faults.clear();
        let (pose, joints) = (i.pose, i.joints);
        if let Some(m) = i.motion.as_mut().filter(|m| m.stalled) {
            m.stalled = false;
            m.t0 = now;
            match &mut m.kind {
                MotionKind::Cartesian { start, .. } => *start = pose,
                MotionKind::Joint { start, .. } => *start = joints,
            }
        }
    }

    /// Every command received, in order, with its time and outcome.
    pub fn commands(&self) -> Vec<Logged<ArmCommand>> {
        lock(&self.inner).log.clone()
    }

    pub fn command_count(&self) -> usize {
        lock(&self.inner).log.len()
    }

    pub fn last_command(&self) -> Option<Logged<ArmCommand>> {
        lock(&self.inner).log.last().cloned()
    }

    pub fn clear_commands(&self) {
        lock(&self.inner).log.clear();
    }

    /// The true tool pose now, whatever faults are active (for couplings and assertions).
    pub fn current_pose(&self) -> Pose {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.pose
    }

    /// The true joint positions now, whatever faults are active.
    pub fn current_joints(&self) -> JointVector {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.joints
    }

    /// Brings the mock up to the clock's time (the cell calls this on every advance).
    pub fn sync(&self) {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
    }
}

impl ArmInner {
    fn sync(&mut self, now: Duration) {
        let now = now.max(self.last_sync);
        for (t, fault) in self.faults.due_by_time(self.last_sync, now) {
            self.advance_motion(t);
            self.apply_fault(&fault);
        }
        self.advance_motion(now);
        if let Some((setpoint, at)) = self.pending_servo
            && now > at
        {
            self.pose = setpoint;
            self.pending_servo = None;
        }
        self.last_sync = now;
    }

    fn advance_motion(&mut self, t: Duration) {
        let Some(m) = self.motion.as_ref() else {
            return;
        };
        if m.stalled {
            self.joint_velocities = JointVector::zeros();
            return;
        }
        let tau = t.saturating_sub(m.t0).as_secs_f64();
        let s = m.profile.s(tau);
        let ds = m.profile.ds(tau);
        match &m.kind {
            MotionKind::Cartesian { start, target } => {
                self.pose = interpolate(start, target, s);
                self.joint_velocities = JointVector::zeros();
            }
            MotionKind::Joint { start, target } => {
                self.joints = start + (target - start) * s;
                self.joint_velocities = (target - start) * ds;
                if let Some(fk) = &self.fk {
                    self.pose = fk(&self.joints);
                }
            }
        }
        if tau >= m.profile.duration() {
            let id = m.id;
            self.motion = None;
            self.joint_velocities = JointVector::zeros();
            self.set_status(id, CommandStatus::Done);
        }
    }

    fn apply_fault(&mut self, fault: &ArmFault) {
        match fault {
            ArmFault::Timeout => {
                if let Some(m) = self.motion.as_mut() {
                    m.stalled = true;
                }
                self.pending_servo = None;
            }
            ArmFault::Fault(e) => self.fail_motion(e.clone()),
            ArmFault::Disconnect => self.fail_motion(DeviceError::NotConnected),
            ArmFault::Refuse(_) => {}
        }
    }

    fn fail_motion(&mut self, e: DeviceError) {
        if let Some(m) = self.motion.take() {
            self.set_status(m.id, CommandStatus::Failed(e));
        }
        self.pending_servo = None;
        self.joint_velocities = JointVector::zeros();
    }

    fn cancel_motion(&mut self) {
        if let Some(m) = self.motion.take() {
            self.set_status(m.id, CommandStatus::Cancelled);
        }
        self.joint_velocities = JointVector::zeros();
    }

    fn set_status(&mut self, id: CommandId, s: CommandStatus) {
        if let Some(slot) = self.statuses.get_mut(id.0 as usize - 1) {
            *slot = s;
        }
    }

    /// Counts the call, fires call-triggered faults, and returns the refusal of an active fault.
    fn begin_command(&mut self, is_stop: bool) -> (Duration, Result<(), DeviceError>) {
        let now = self.clock.now();
        self.sync(now);
        self.calls += 1;
        for fault in self.faults.due_by_call(self.calls) {
            self.apply_fault(&fault);
        }
        let mut refusal = Ok(());
        for f in self.faults.active() {
            let r = match f {
                ArmFault::Disconnect => Err(DeviceError::NotConnected),
                ArmFault::Fault(e) | ArmFault::Refuse(e) if !is_stop => Err(e.clone()),
                _ => Ok(()),
            };
            if r.is_err() {
                refusal = r;
                break;
            }
        }
        (now, refusal)
    }

    fn timed_out(&self) -> bool {
        self.faults.active().any(|f| *f == ArmFault::Timeout)
    }

    fn connected(&self) -> Result<(), DeviceError> {
        if self.faults.active().any(|f| *f == ArmFault::Disconnect) {
            Err(DeviceError::NotConnected)
        } else {
            Ok(())
        }
    }

    fn log(&mut self, at: Duration, command: ArmCommand, r: &Result<CommandId, DeviceError>) {
        self.log.push(Logged {
            at,
            command,
            id: r.as_ref().ok().copied(),
            refused: r.as_ref().err().cloned(),
        });
    }

    fn check_workspace(&self, p: &Pose) -> Result<(), DeviceError> {
        if let Some((min, max)) = self.workspace {
            let v = p.translation.vector;
            if (0..3).any(|k| v[k] < min[k] || v[k] > max[k]) {
                return Err(DeviceError::Unreachable(format!(
                    "position ({:.4}, {:.4}, {:.4}) m is outside the workspace box",
                    v.x, v.y, v.z
                )));
            }
        }
        Ok(())
    }

    fn start_motion(&mut self, now: Duration, kind: MotionKind, profile: Trapezoid) -> CommandId {
        self.cancel_motion();
        self.pending_servo = None;
        self.statuses.push(CommandStatus::Running);
        let id = CommandId(self.statuses.len() as u64);
        self.motion = Some(Motion {
            id,
            kind,
            t0: now,
            profile,
            stalled: self.timed_out(),
        });
        self.advance_motion(now);
        id
    }
}

/// Tool pose at path parameter `s` of a straight-line move.
fn interpolate(start: &Pose, target: &Pose, s: f64) -> Pose {
    let p = start.translation.vector.lerp(&target.translation.vector, s);
    let delta = start.rotation.inverse() * target.rotation;
    let r = start.rotation * delta.powf(s);
    Pose::from_parts(Translation3::from(p), r)
}

fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}

/// Bound on `1/d` where `d` may be zero (then unbounded).
fn per_distance(bound: f64, d: f64) -> f64 {
    if d > 0.0 { bound / d } else { f64::INFINITY }
}

impl Arm for MockArm {
    fn limits(&self) -> ArmLimits {
        lock(&self.inner).limits
    }

    fn move_cartesian(
        &mut self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> Result<CommandId, DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(false);
        let r = refusal
            .and_then(|_| i.limits.check_cartesian_profile(profile))
            .and_then(|_| i.check_workspace(target))
            .map(|_| {
                let start = i.pose;
                let d_lin = (target.translation.vector - start.translation.vector).norm();
                let d_ang = rotation_angle(&start.rotation, &target.rotation);
                let s_v = per_distance(profile.max_linear_speed, d_lin)
                    .min(per_distance(profile.max_angular_speed, d_ang));
                let s_a = per_distance(profile.max_linear_acceleration, d_lin)
                    .min(per_distance(profile.max_angular_acceleration, d_ang));
                let kind = MotionKind::Cartesian {
                    start,
                    target: *target,
                };
                i.start_motion(now, kind, Trapezoid::new(s_v, s_a))
            });
        i.log(
            now,
            ArmCommand::MoveCartesian {
                target: *target,
                profile: *profile,
            },
            &r,
        );
        r
    }

    fn move_joints(
        &mut self,
        target: &JointVector,
        profile: &JointProfile,
    ) -> Result<CommandId, DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(false);
        let r = refusal
            .and_then(|_| profile.check())
            .and_then(|_| i.limits.check_joint_positions(target))
            .map(|_| {
                let start = i.joints;
                let (mut s_v, mut s_a) = (f64::INFINITY, f64::INFINITY);
                for (k, lim) in i.limits.joints.iter().enumerate() {
                    let d = (target[k] - start[k]).abs();
                    s_v = s_v.min(per_distance(lim.max_velocity * profile.velocity_scaling, d));
                    s_a = s_a.min(per_distance(
                        lim.max_acceleration * profile.acceleration_scaling,
                        d,
                    ));
                }
                let kind = MotionKind::Joint {
                    start,
                    target: *target,
                };
                i.start_motion(now, kind, Trapezoid::new(s_v, s_a))
            });
        i.log(
            now,
            ArmCommand::MoveJoints {
                target: *target,
                profile: *profile,
            },
            &r,
        );
        r
    }

    fn servo_cartesian(&mut self, setpoint: &Pose) -> Result<(), DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(false);
        let r = refusal.and_then(|_| i.check_workspace(setpoint)).map(|_| {
            i.cancel_motion();
            if !i.timed_out() {
                match i.servo_lag {
                    ServoLag::Immediate => i.pose = *setpoint,
                    ServoLag::OnePeriod => i.pending_servo = Some((*setpoint, now)),
                }
            }
        });
        i.log.push(Logged {
            at: now,
            command: ArmCommand::Servo {
                setpoint: *setpoint,
            },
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

    fn stop(&mut self) -> Result<(), DeviceError> {
        let mut i = lock(&self.inner);
        let (now, refusal) = i.begin_command(true);
        let r = refusal.map(|_| {
            i.cancel_motion();
            i.pending_servo = None;
        });
        i.log.push(Logged {
            at: now,
            command: ArmCommand::Stop,
            id: None,
            refused: r.as_ref().err().cloned(),
        });
        r
    }

    fn joint_state(&self) -> Result<JointState, DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.connected()?;
        Ok(JointState {
            positions: i.joints,
            velocities: i.joint_velocities,
            stamp: now,
        })
    }

    fn tool_pose(&self) -> Result<Pose, DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.sync(now);
        i.connected()?;
        Ok(i.pose)
    }
}
