//! One simulated arm: command validation, trajectory generation, joint limits, servo lag.

use crate::config::{ArmConfig, SimConfig};
use arm_kinematics::{ArmModel, IkError, IkParams, JointLimits, Vs060Limits};
use driver_api::{
    ArmLimits, CartesianProfile, CommandId, CommandStatus, DeviceError, JointProfile, JointVector,
    Pose,
};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// Joint interpolation knots of a Cartesian move are solved every this many seconds (the RC8's
/// b-CAP slave period) and interpolated linearly in joint space in between.
const KNOT_PERIOD: f64 = 0.008;

#[derive(Debug, Clone)]
enum Motion {
    /// Holding `q_traj`.
    Hold,
    Joints {
        goal: JointVector,
        limits: [JointLimits; 6],
    },
    Cartesian {
        start: Pose,
        goal: Pose,
        q_goal: JointVector,
        profile: UnitTrapezoid,
        elapsed: f64,
        knot_a: (f64, JointVector),
        knot_b: (f64, JointVector),
    },
    Servo {
        q_target: JointVector,
    },
}

/// A trapezoidal profile of a unit distance.
#[derive(Debug, Clone, Copy)]
struct UnitTrapezoid {
    a: f64,
    t_acc: f64,
    v_peak: f64,
    duration: f64,
}

impl UnitTrapezoid {
    fn new(v: f64, a: f64) -> Self {
        if v * v / a >= 1.0 {
            let t_acc = (1.0 / a).sqrt();
            Self {
                a,
                t_acc,
                v_peak: a * t_acc,
                duration: 2.0 * t_acc,
            }
        } else {
            Self {
                a,
                t_acc: v / a,
                v_peak: v,
                duration: 1.0 / v + v / a,
            }
        }
    }

    fn s(&self, t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else if t >= self.duration {
            1.0
        } else if t < self.t_acc {
            0.5 * self.a * t * t
        } else if t < self.duration - self.t_acc {
            0.5 * self.a * self.t_acc * self.t_acc + self.v_peak * (t - self.t_acc)
        } else {
            let r = self.duration - t;
            1.0 - 0.5 * self.a * r * r
        }
    }
}

fn interpolate(start: &Pose, goal: &Pose, s: f64) -> Pose {
    let p = start.translation.vector.lerp(&goal.translation.vector, s);
    let r = start
        .rotation
        .try_slerp(&goal.rotation, s, 1e-12)
        .unwrap_or(goal.rotation);
    Pose::from_parts(p.into(), r)
}

#[derive(Debug, Clone)]
pub(crate) struct ArmSim {
    pub model: ArmModel,
    pub limits: ArmLimits,
    /// Base in the world.
    pub base: Pose,
    pub ik: IkParams,
    workspace_min: Vector3<f64>,
    workspace_max: Vector3<f64>,
    /// Actual (lagged) joint positions and velocities.
    pub q: JointVector,
    pub qd: JointVector,
    /// Trajectory output (before the servo lag).
    q_traj: JointVector,
    qd_traj: JointVector,
    lag_alpha: f64,
    motion: Motion,
    next_id: u64,
    current: Option<u64>,
    statuses: BTreeMap<u64, CommandStatus>,
    pub fault: Option<DeviceError>,
    /// True when the joints changed this period (FK must be recomputed).
    pub moved: bool,
    /// Flange and tool poses (base frame) of the actual joints, cached.
    pub flange: Pose,
    pub tool: Pose,
}

impl ArmSim {
    pub fn new(cfg: &SimConfig, arm: &ArmConfig) -> Result<Self, String> {
        let (model, limits) = if arm.lab_wrist_limits {
            (
                ArmModel::vs060_with_limits(Vs060Limits::Lab),
                ArmLimits::denso_vs060_lab(),
            )
        } else {
            (ArmModel::vs060(), ArmLimits::denso_vs060())
        };
        let model = model.with_tool_stack(&cfg.tool);
        let ik = IkParams {
            restarts: 2,
            ..IkParams::default()
        };
        // A seed with the tool pointing down in front of the arm.
        let seed = JointVector::new(0.0, 0.4, 1.5, 0.0, 1.2, 0.0);
        let home = arm.home_tool.pose();
        let q = model
            .inverse_kinematics(
                &home,
                &seed,
                &IkParams {
                    restarts: 32,
                    ..IkParams::default()
                },
            )
            .map_err(|e| e.to_string())?
            .q;
        Ok(Self {
            limits,
            base: arm.base.pose(),
            ik,
            workspace_min: Vector3::from(cfg.workspace.min),
            workspace_max: Vector3::from(cfg.workspace.max),
            q,
            qd: JointVector::zeros(),
            q_traj: q,
            qd_traj: JointVector::zeros(),
            lag_alpha: 1.0 - (-cfg.control_period / arm.servo_lag).exp(),
            motion: Motion::Hold,
            next_id: 0,
            current: None,
            statuses: BTreeMap::new(),
            fault: None,
            moved: true,
            flange: model.flange_pose(&q),
            tool: model.tool_pose(&q),
            model,
        })
    }

    /// Nominal tool pose in the base frame (FK of the actual joints).
    pub fn tool_pose(&self) -> Pose {
        self.tool
    }

    fn check_fault(&self) -> Result<(), DeviceError> {
        match &self.fault {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    fn check_workspace(&self, target: &Pose) -> Result<(), DeviceError> {
        let p = (self.base * target).translation.vector;
        // Static names: this runs on every servo setpoint, and must not allocate.
        for (i, quantity) in ["tool x (world)", "tool y (world)", "tool z (world)"]
            .iter()
            .enumerate()
        {
            DeviceError::check_range(quantity, p[i], self.workspace_min[i], self.workspace_max[i])?;
        }
        Ok(())
    }

    /// IK near `seed`: Newton steps on the Jacobian (the usual case: a setpoint close to the
    /// last one), then the full damped-least-squares solver with restarts.
    pub fn ik_near(&self, target: &Pose, seed: &JointVector) -> Result<JointVector, DeviceError> {
        ik_near_model(&self.model, &self.ik, target, seed)
    }

    fn new_command(&mut self) -> CommandId {
        if let Some(id) = self.current.take() {
            self.statuses.insert(id, CommandStatus::Cancelled);
        }
        self.next_id += 1;
        let id = self.next_id;
        self.statuses.insert(id, CommandStatus::Running);
        self.current = Some(id);
        CommandId(id)
    }

    fn finish(&mut self, status: CommandStatus) {
        if let Some(id) = self.current.take() {
            self.statuses.insert(id, status);
        }
    }

    pub fn status(&self, id: CommandId) -> CommandStatus {
        self.statuses
            .get(&id.0)
            .cloned()
            .unwrap_or(CommandStatus::Failed(DeviceError::UnknownCommand(id)))
    }

    pub fn move_joints(
        &mut self,
        target: &JointVector,
        profile: &JointProfile,
    ) -> Result<CommandId, DeviceError> {
        self.check_fault()?;
        profile.check()?;
        self.limits.check_joint_positions(target)?;
        self.check_workspace(&self.model.tool_pose(target))?;
        let mut limits = *self.model.limits();
        for l in &mut limits {
            l.velocity *= profile.velocity_scaling;
            l.acceleration *= profile.acceleration_scaling;
        }
        let id = self.new_command();
        self.motion = Motion::Joints {
            goal: *target,
            limits,
        };
        Ok(id)
    }

    pub fn move_cartesian(
        &mut self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> Result<CommandId, DeviceError> {
        self.check_fault()?;
        self.limits.check_cartesian_profile(profile)?;
        self.check_workspace(target)?;
        let start = self.model.tool_pose(&self.q_traj);
        // Validate the straight line: chained IK at a few points, then the goal.
        let mut q = self.q_traj;
        for k in 1..=8 {
            let p = interpolate(&start, target, k as f64 / 8.0);
            self.check_workspace(&p)?;
            q = self.ik_near(&p, &q)?;
        }
        let q_goal = q;
        let dist = (target.translation.vector - start.translation.vector).norm();
        let angle = (target.rotation * start.rotation.inverse()).angle();
        let v = (profile.max_linear_speed / dist.max(1e-12))
            .min(profile.max_angular_speed / angle.max(1e-12));
        let a = (profile.max_linear_acceleration / dist.max(1e-12))
            .min(profile.max_angular_acceleration / angle.max(1e-12));
        let id = self.new_command();
        self.motion = Motion::Cartesian {
            start,
            goal: *target,
            q_goal,
            profile: UnitTrapezoid::new(v, a),
            elapsed: 0.0,
            knot_a: (0.0, self.q_traj),
            knot_b: (0.0, self.q_traj),
        };
        Ok(id)
    }

    pub fn servo_cartesian(&mut self, setpoint: &Pose) -> Result<(), DeviceError> {
        self.check_fault()?;
        self.check_workspace(setpoint)?;
        let seed = match &self.motion {
            Motion::Servo { q_target } => *q_target,
            _ => self.q_traj,
        };
        let q_target = self.ik_near(setpoint, &seed)?;
        if !matches!(self.motion, Motion::Servo { .. }) {
            self.finish(CommandStatus::Cancelled);
        }
        self.motion = Motion::Servo { q_target };
        Ok(())
    }

    /// Joint-space servo: aim at `q_target` (rad) from this period on, through the same
    /// velocity- and acceleration-limited step and servo lag as [`Self::servo_cartesian`], with no
    /// IK. For a bridge that receives joint targets (an RC8's slvMove).
    pub fn servo_joints(&mut self, q_target: &JointVector) -> Result<(), DeviceError> {
        self.check_fault()?;
        self.limits.check_joint_positions(q_target)?;
        self.check_workspace(&self.model.tool_pose(q_target))?;
        if !matches!(self.motion, Motion::Servo { .. }) {
            self.finish(CommandStatus::Cancelled);
        }
        self.motion = Motion::Servo {
            q_target: *q_target,
        };
        Ok(())
    }

    pub fn stop(&mut self) {
        self.finish(CommandStatus::Cancelled);
        // Brake each joint to rest at its acceleration limit.
        let mut goal = self.q_traj;
        for i in 0..6 {
            let a = self.model.limits()[i].acceleration;
            let v = self.qd_traj[i];
            goal[i] += v * v.abs() / (2.0 * a);
        }
        self.motion = Motion::Joints {
            goal,
            limits: *self.model.limits(),
        };
        self.current = None;
    }

    /// Protective stop: the running command fails with `e`, the arm holds where it is.
    pub fn protective_stop(&mut self, e: DeviceError) {
        self.finish(CommandStatus::Failed(e.clone()));
        self.fault = Some(e);
        self.q_traj = self.q;
        self.qd_traj = JointVector::zeros();
        self.motion = Motion::Hold;
    }

    /// One control period.
    pub fn step(&mut self, dt: f64) {
        let q_prev = self.q;
        let full = *self.model.limits();
        let mut done = false;
        match &mut self.motion {
            Motion::Hold => {}
            Motion::Joints { goal, limits } => {
                let (q, qd) =
                    arm_kinematics::step_toward(&self.q_traj, &self.qd_traj, goal, dt, limits);
                self.q_traj = q;
                self.qd_traj = qd;
                done = (self.q_traj - *goal).amax() < 1e-12 && qd.amax() < 1e-12;
            }
            Motion::Servo { q_target } => {
                let (q, qd) =
                    arm_kinematics::step_toward(&self.q_traj, &self.qd_traj, q_target, dt, &full);
                self.q_traj = q;
                self.qd_traj = qd;
            }
            Motion::Cartesian {
                start,
                goal,
                q_goal,
                profile,
                elapsed,
                knot_a,
                knot_b,
            } => {
                *elapsed += dt;
                let t = *elapsed;
                let mut failed = None;
                while knot_b.0 < t && knot_b.0 < profile.duration {
                    *knot_a = *knot_b;
                    let tb = (knot_a.0 + KNOT_PERIOD).min(profile.duration);
                    let qb = if tb >= profile.duration {
                        Ok(*q_goal)
                    } else {
                        let p = interpolate(start, goal, profile.s(tb));
                        // self.ik_near needs &self; inline the model call.
                        ik_near_model(&self.model, &self.ik, &p, &knot_a.1)
                    };
                    match qb {
                        Ok(q) => *knot_b = (tb, q),
                        Err(e) => {
                            failed = Some(e);
                            break;
                        }
                    }
                }
                if let Some(e) = failed {
                    self.q_traj = self.q;
                    self.qd_traj = JointVector::zeros();
                    self.motion = Motion::Hold;
                    self.finish(CommandStatus::Failed(e));
                } else {
                    let q_cmd = if t >= profile.duration {
                        *q_goal
                    } else {
                        let span = (knot_b.0 - knot_a.0).max(1e-12);
                        let f = ((t - knot_a.0) / span).clamp(0.0, 1.0);
                        knot_a.1 + (knot_b.1 - knot_a.1) * f
                    };
                    let (q, qd) =
                        arm_kinematics::step_toward(&self.q_traj, &self.qd_traj, &q_cmd, dt, &full);
                    self.q_traj = q;
                    self.qd_traj = qd;
                    done = t >= profile.duration
                        && (self.q_traj - *q_goal).amax() < 1e-12
                        && qd.amax() < 1e-12;
                }
            }
        }
        // First-order servo lag.
        let dq = self.q_traj - self.q;
        if dq.amax() > 1e-13 {
            self.q += dq * self.lag_alpha;
        } else {
            self.q = self.q_traj;
        }
        self.qd = (self.q - q_prev) / dt;
        self.moved = self.q != q_prev;
        if self.moved {
            self.flange = self.model.flange_pose(&self.q);
            self.tool = self.flange * self.model.tool();
        }
        if done && (self.q - self.q_traj).amax() < 1e-6 {
            self.finish(CommandStatus::Done);
            self.motion = Motion::Hold;
        }
    }
}

fn ik_near_model(
    model: &ArmModel,
    ik: &IkParams,
    target: &Pose,
    seed: &JointVector,
) -> Result<JointVector, DeviceError> {
    if let Some(q) = model.newton_steps(target, seed, 4) {
        return Ok(q);
    }
    match model.inverse_kinematics(target, seed, ik) {
        Ok(s) => Ok(s.q),
        Err(IkError::WouldViolateLimits {
            index,
            value,
            lower,
            upper,
            ..
        }) => Err(DeviceError::out_of_limits(
            format!("joint {} position", index + 1),
            value,
            lower,
            upper,
        )),
        Err(e) => Err(DeviceError::Unreachable(e.to_string())),
    }
}
