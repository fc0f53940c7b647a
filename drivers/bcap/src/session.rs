//! `Rc8Arm`: the `driver_api::Arm` over an RC8 in b-CAP slave mode.
//!
//! Connect runs the call sequence of protocols.md §3 (Service_Start with the WDT,
//! Controller_Connect, GetRobot, TakeArm, Motor on, ExtSpeed, CurJnt, slvRecvFormat,
//! slvChangeMode). Then one thread owns the client and, every cycle (8 ms), computes the next
//! joint target and sends it with `slvMove`; in a 0x2xx (SYNC_WAIT) mode the call itself blocks
//! until the controller's tick, so the controller paces the loop. The reply's joints are the
//! arm's state, stamped on the injected clock.
//!
//! Commands only change what the thread aims at:
//! - `move_joints`: each joint towards its goal, velocity- and acceleration-limited
//!   ([`arm_kinematics::step_toward`]) with the profile's scaled limits;
//! - `move_cartesian`: a straight line of the tool point, time-scaled by a trapezoid within the
//!   profile, solved by IK at each cycle from the previous cycle's joints;
//! - `servo_cartesian` (the 1 kHz force loop): IK on the caller's thread, and the latest joint
//!   target is held until the next cycle takes it (sample and hold; see docs/drivers.md);
//! - every target, whatever its source, passes through `step_toward` at the arm's full joint
//!   limits, so no cycle asks the controller for a jump it would reject.

use crate::client::{BcapClient, BcapError, ClientConfig, Transport};
use crate::protocol::Variant;
use arm_kinematics::{ArmModel, IkParams, JointLimits, step_toward};
use driver_api::{
    Arm, ArmLimits, CartesianProfile, CommandId, CommandStatus, DeviceError, JointProfile,
    JointState, JointVector, LatencyHistogram, Pose, SharedClock, Timestamp,
};
use std::collections::BTreeMap;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The slave mode ROS uses: SYNC_WAIT (0x200) with joint poses (2).
pub const SLAVE_MODE_J_SYNC: i32 = 0x202;
/// slvRecvFormat J: the reply is an R8 array of the joints.
pub const RECV_FORMAT_J: i32 = 2;

/// Where the controller is and how to drive it.
#[derive(Debug, Clone, PartialEq)]
pub struct Rc8Config {
    pub address: IpAddr,
    /// b-CAP port (5007).
    pub port: u16,
    pub transport: Transport,
    pub connect_timeout: Duration,
    /// Bound on each setup and shutdown call.
    pub call_timeout: Duration,
    /// Bound on a call that keeps answering S_EXECUTING.
    pub executing_timeout: Duration,
    /// UDP only: attempts after the first.
    pub udp_retries: u32,
    /// The controller's watchdog (`WDT=` of Service_Start): it drops the link when no packet
    /// arrives for this long. `None` sends no WDT option.
    pub wdt: Option<Duration>,
    /// `InvokeTimeout=` of Service_Start; `None` sends none.
    pub invoke_timeout: Option<Duration>,
    /// `CaoProv.DENSO.VRC` (RC8, RC8A, COBOTTA); `CaoProv.DENSO.VRC9` for an RC9.
    pub provider: String,
    /// Controller_Connect's machine argument.
    pub machine: String,
    /// Controller_GetRobot's name.
    pub robot_name: String,
    /// ExtSpeed [speed, accel, decel], percent.
    pub ext_speed: [f64; 3],
    /// slvChangeMode's argument (0x202).
    pub slave_mode: i32,
    /// The slave cycle; the RC8 takes 8 ms only.
    pub cycle: Duration,
    /// Bound on each slvMove (16 ms in sync mode in denso_robot_core).
    pub slave_call_timeout: Duration,
    /// Joint state older than this (on the injected clock) is `StaleData`.
    pub stale_after: Duration,
    /// A move is done when its interpolation has ended *and* every measured joint is within
    /// this of the goal, rad (the controller's in-position band: the servo lags the stream).
    pub in_position: f64,
    /// A move whose measured joints are not in position this long after its interpolation
    /// ended fails (a blocked or drifting axis).
    pub settle_timeout: Duration,
}

impl Rc8Config {
    /// A controller at `address` on 5007, TCP, with the ROS defaults (WDT 400 ms, 0x202).
    pub fn new(address: IpAddr) -> Self {
        Self {
            address,
            port: crate::protocol::DEFAULT_PORT,
            transport: Transport::Tcp,
            connect_timeout: Duration::from_secs(2),
            call_timeout: Duration::from_secs(1),
            executing_timeout: Duration::from_secs(180),
            udp_retries: 3,
            wdt: Some(Duration::from_millis(400)),
            invoke_timeout: Some(Duration::from_secs(180)),
            provider: "CaoProv.DENSO.VRC".into(),
            machine: "localhost".into(),
            robot_name: "Arm".into(),
            ext_speed: [100.0, 100.0, 100.0],
            slave_mode: SLAVE_MODE_J_SYNC,
            cycle: Duration::from_millis(8),
            slave_call_timeout: Duration::from_millis(16),
            stale_after: Duration::from_millis(50),
            in_position: 0.001_f64.to_radians(),
            settle_timeout: Duration::from_secs(2),
        }
    }

    /// The emulator on 127.0.0.1:`port`.
    pub fn loopback(port: u16) -> Self {
        Self {
            port,
            ..Self::new(IpAddr::V4(Ipv4Addr::LOCALHOST))
        }
    }

    pub fn peer(&self) -> SocketAddr {
        SocketAddr::new(self.address, self.port)
    }

    /// Service_Start's option string, e.g. `",WDT=400,InvokeTimeout=180000"`.
    pub fn service_option(&self) -> String {
        let mut s = String::new();
        if let Some(w) = self.wdt {
            s += &format!(",WDT={}", w.as_millis());
        }
        if let Some(t) = self.invoke_timeout {
            s += &format!(",InvokeTimeout={}", t.as_millis());
        }
        s
    }

    fn client_config(&self) -> ClientConfig {
        ClientConfig {
            transport: self.transport,
            connect_timeout: self.connect_timeout,
            call_timeout: self.call_timeout,
            executing_timeout: self.executing_timeout,
            udp_retries: self.udp_retries,
        }
    }
}

/// What a probe learns from the controller. b-CAP's call table has no "version" call among the
/// ones verified here, so the identity is what the session itself negotiated.
#[derive(Debug, Clone, PartialEq)]
pub struct Rc8Info {
    pub peer: SocketAddr,
    pub transport: Transport,
    pub provider: String,
    /// Controller_GetRobotNames.
    pub robot_names: Vec<String>,
    /// The robot driven.
    pub robot_name: String,
    pub slave_mode: i32,
    /// CurJnt at connect, degrees (8 axes).
    pub joints_at_connect: Vec<f64>,
}

/// Counters of the slave loop.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SlaveStats {
    /// slvMove calls answered.
    pub cycles: u64,
    /// Cycles whose reply came after the next slot was due (async mode pacing, or a slow call).
    pub late_cycles: u64,
}

enum Motion {
    Hold(JointVector),
    Joints {
        id: u64,
        goal: JointVector,
        limits: [JointLimits; 6],
    },
    Cartesian {
        id: u64,
        start: Pose,
        goal: Pose,
        q_goal: JointVector,
        v: f64,
        a: f64,
        elapsed: f64,
    },
    Servo(JointVector),
    /// The interpolation has reached `goal`; the command is done once the measured joints are
    /// in position.
    Settling {
        id: u64,
        goal: JointVector,
        elapsed: f64,
    },
}

impl Motion {
    fn id(&self) -> Option<u64> {
        match self {
            Motion::Joints { id, .. }
            | Motion::Cartesian { id, .. }
            | Motion::Settling { id, .. } => Some(*id),
            _ => None,
        }
    }
}

struct Inner {
    motion: Motion,
    q_cmd: JointVector,
    v_cmd: JointVector,
    measured: Option<JointState>,
    fault: Option<DeviceError>,
    statuses: BTreeMap<u64, CommandStatus>,
    next_id: u64,
    stats: SlaveStats,
    /// When the newest servo setpoint arrived, until a slvMove carries it.
    servo_arrived: Option<Instant>,
    /// servo_cartesian → the slvMove that carries the setpoint.
    dispatch: LatencyHistogram,
}

impl Inner {
    fn finish_current(&mut self, status: CommandStatus) {
        if let Some(id) = self.motion.id() {
            self.statuses.insert(id, status);
        }
    }

    fn new_command(&mut self) -> u64 {
        self.finish_current(CommandStatus::Cancelled);
        self.next_id += 1;
        let id = self.next_id;
        self.statuses.insert(id, CommandStatus::Running);
        // Keep the table bounded: a long run issues thousands of commands.
        while self.statuses.len() > 256 {
            self.statuses.pop_first();
        }
        id
    }
}

struct Shared {
    inner: Mutex<Inner>,
    stop: AtomicBool,
    model: ArmModel,
    config: Rc8Config,
    clock: SharedClock,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A DENSO arm on an RC8, streamed in slave mode. Dropping it runs [`Rc8Arm::close`].
pub struct Rc8Arm {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<BcapClient>>,
    controller: u32,
    robot: u32,
    info: Rc8Info,
    config: Rc8Config,
    limits: ArmLimits,
    closed: bool,
}

impl std::fmt::Debug for Rc8Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rc8Arm").field("info", &self.info).finish()
    }
}

fn deg(q: f64) -> f64 {
    q.to_degrees()
}

/// The joints of a slvMove or CurJnt reply (degrees): an R8 array, or the last numeric array
/// of a VARIANT array (J is last in the PJ/TJ formats; a TIME element comes first).
fn joints_of(v: Option<&Variant>) -> Option<Vec<f64>> {
    let v = v?;
    let values = match v {
        Variant::Array(crate::protocol::Array::Variant(parts)) => parts
            .iter()
            .rev()
            .find_map(|p| p.as_f64_vec().filter(|x| x.len() >= 6))?,
        other => other.as_f64_vec()?,
    };
    (values.len() >= 6 && values.iter().all(|x| x.is_finite())).then_some(values)
}

fn to_joint_vector(d: &[f64]) -> JointVector {
    JointVector::from_fn(|i, _| d[i].to_radians())
}

/// The trapezoid time scaling of a unit path: s(t) in [0, 1] with |ṡ| ≤ v and |s̈| ≤ a.
fn unit_trapezoid(t: f64, v: f64, a: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let (ta, tc) = if v * v / a >= 1.0 {
        ((1.0 / a).sqrt(), 0.0)
    } else {
        (v / a, (1.0 - v * v / a) / v)
    };
    let vp = a * ta;
    let total = 2.0 * ta + tc;
    if t >= total {
        1.0
    } else if t < ta {
        0.5 * a * t * t
    } else if t < ta + tc {
        0.5 * vp * ta + vp * (t - ta)
    } else {
        let r = total - t;
        1.0 - 0.5 * a * r * r
    }
}

fn interpolate(a: &Pose, b: &Pose, s: f64) -> Pose {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a.rotation.slerp(&b.rotation, s);
    Pose::from_parts(t.into(), r)
}

fn fast_ik() -> IkParams {
    IkParams {
        restarts: 0,
        ..IkParams::default()
    }
}

impl Rc8Arm {
    /// The limits an `Rc8Arm` of this model declares ([`Arm::limits`]): the model's joint
    /// limits, the VS060's Cartesian ones. Known before connecting, so a caller can check a
    /// motion against them without taking the arm.
    pub fn declared_limits(model: &ArmModel) -> ArmLimits {
        let mut limits = ArmLimits::denso_vs060();
        for (l, m) in limits.joints.iter_mut().zip(model.limits()) {
            *l = driver_api::JointLimit::new(m.lower, m.upper, m.velocity, m.acceleration);
        }
        limits
    }

    /// Connects, takes the arm, turns the motor on and starts streaming in slave mode.
    pub fn connect(
        config: Rc8Config,
        model: ArmModel,
        clock: SharedClock,
    ) -> Result<Rc8Arm, BcapError> {
        let mut client = BcapClient::connect(config.peer(), config.client_config())?;
        client.service_start(&config.service_option())?;
        let mut controller = None;
        let mut robot = None;
        let setup = (|| -> Result<(Vec<String>, Vec<f64>), BcapError> {
            let c = client.controller_connect("", &config.provider, &config.machine, "")?;
            controller = Some(c);
            let names = client.controller_get_robot_names(c).unwrap_or_default();
            let r = client.controller_get_robot(c, &config.robot_name)?;
            robot = Some(r);
            client.robot_execute(r, "TakeArm", Variant::i4_array(vec![0, 0]))?;
            client.robot_execute(r, "Motor", Variant::i4_array(vec![1, 0]))?;
            client.robot_execute(
                r,
                "ExtSpeed",
                Variant::Array(crate::protocol::Array::R4(
                    config.ext_speed.iter().map(|&x| x as f32).collect(),
                )),
            )?;
            let cur = client.robot_execute(r, "CurJnt", Variant::Empty)?;
            let joints = joints_of(cur.as_ref()).ok_or_else(|| BcapError::BadReply {
                call: "Robot_Execute CurJnt".into(),
                detail: format!("expected an R8 array of >= 6 joints, got {cur:?}"),
            })?;
            client.robot_execute(r, "slvRecvFormat", Variant::I4(RECV_FORMAT_J))?;
            client.robot_execute(r, "slvChangeMode", Variant::I4(config.slave_mode))?;
            Ok((names, joints))
        })();
        let (robot_names, joints) = match setup {
            Ok(x) => x,
            Err(e) => {
                // Leave the controller as we found it; the first error is the one to report.
                if let Some(r) = robot {
                    let _ = client.robot_execute(r, "GiveArm", Variant::Empty);
                    let _ = client.robot_release(r);
                }
                if let Some(c) = controller {
                    let _ = client.controller_disconnect(c);
                }
                let _ = client.service_stop();
                return Err(e);
            }
        };
        let (controller, robot) = (controller.unwrap_or(0), robot.unwrap_or(0));
        let q0 = to_joint_vector(&joints);
        let extra: Vec<f64> = joints.iter().skip(6).take(2).copied().collect();
        let limits = Self::declared_limits(&model);
        let shared = Arc::new(Shared {
            inner: Mutex::new(Inner {
                motion: Motion::Hold(q0),
                q_cmd: q0,
                v_cmd: JointVector::zeros(),
                measured: Some(JointState {
                    positions: q0,
                    velocities: JointVector::zeros(),
                    stamp: clock.now(),
                }),
                fault: None,
                statuses: BTreeMap::new(),
                next_id: 0,
                stats: SlaveStats::default(),
                servo_arrived: None,
                dispatch: LatencyHistogram::new(),
            }),
            stop: AtomicBool::new(false),
            model,
            config: config.clone(),
            clock,
        });
        client.set_call_timeout(config.slave_call_timeout);
        let thread = {
            let shared = shared.clone();
            let cycle = config.cycle;
            let sync = config.slave_mode & 0x200 != 0;
            std::thread::Builder::new()
                .name("rc8-slave".into())
                .spawn(move || slave_loop(client, shared, robot, cycle, sync, extra))
                .map_err(|e| BcapError::io("spawn", &e))?
        };
        let info = Rc8Info {
            peer: config.peer(),
            transport: config.transport,
            provider: config.provider.clone(),
            robot_names,
            robot_name: config.robot_name.clone(),
            slave_mode: config.slave_mode,
            joints_at_connect: joints,
        };
        Ok(Rc8Arm {
            shared,
            thread: Some(thread),
            controller,
            robot,
            info,
            config,
            limits,
            closed: false,
        })
    }

    /// The controller's identity as negotiated at connect.
    pub fn info(&self) -> &Rc8Info {
        &self.info
    }

    pub fn config(&self) -> &Rc8Config {
        &self.config
    }

    pub fn stats(&self) -> SlaveStats {
        self.shared.lock().stats
    }

    /// The fault that ended slave mode, if any.
    pub fn fault(&self) -> Option<DeviceError> {
        self.shared.lock().fault.clone()
    }

    /// The joint target of the last cycle sent (rad).
    pub fn commanded(&self) -> JointVector {
        self.shared.lock().q_cmd
    }

    /// Ends slave mode and gives everything back, in order: slvChangeMode 0, GiveArm,
    /// Robot_Release, Controller_Disconnect, Service_Stop. Every step is tried even after one
    /// fails; the first error is returned. A second call does nothing.
    pub fn close(&mut self) -> Result<(), BcapError> {
        if self.closed {
            return Ok(());
        }
        self.closed = true;
        self.shared.stop.store(true, Ordering::SeqCst);
        let Some(mut client) = self.thread.take().and_then(|t| t.join().ok()) else {
            return Err(BcapError::Slave("the slave thread panicked".into()));
        };
        client.set_call_timeout(self.config.call_timeout);
        let r = self.robot;
        let steps: [Result<(), BcapError>; 5] = [
            client
                .robot_execute(r, "slvChangeMode", Variant::I4(0))
                .map(drop),
            client.robot_execute(r, "GiveArm", Variant::Empty).map(drop),
            client.robot_release(r),
            client.controller_disconnect(self.controller),
            client.service_stop(),
        ];
        let mut inner = self.shared.lock();
        inner.finish_current(CommandStatus::Cancelled);
        if inner.fault.is_none() {
            inner.fault = Some(DeviceError::NotConnected);
        }
        drop(inner);
        steps.into_iter().collect::<Result<Vec<()>, _>>().map(drop)
    }

    fn check(&self) -> Result<MutexGuard<'_, Inner>, DeviceError> {
        let inner = self.shared.lock();
        match &inner.fault {
            Some(f) => Err(f.clone()),
            None => Ok(inner),
        }
    }

    fn ik(&self, target: &Pose, seed: &JointVector) -> Result<JointVector, DeviceError> {
        self.shared
            .model
            .inverse_kinematics(target, seed, &fast_ik())
            .or_else(|_| {
                self.shared
                    .model
                    .inverse_kinematics(target, seed, &IkParams::default())
            })
            .map(|s| s.q)
            .map_err(|e| DeviceError::Unreachable(e.to_string()))
    }
}

impl Drop for Rc8Arm {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// How a settling move stands: in position, still settling, or out of time.
fn settle(
    measured: Option<&JointState>,
    goal: &JointVector,
    elapsed: f64,
    config: &Rc8Config,
) -> Option<Result<(), DeviceError>> {
    let off = measured.map_or(f64::INFINITY, |m| (m.positions - goal).amax());
    if off <= config.in_position {
        Some(Ok(()))
    } else if elapsed > config.settle_timeout.as_secs_f64() {
        Some(Err(DeviceError::Fault(format!(
            "not in position {:.0} ms after the move ended: a joint is {:.4} deg from its goal (band {:.4} deg)",
            elapsed * 1e3,
            off.to_degrees(),
            config.in_position.to_degrees()
        ))))
    } else {
        None
    }
}

/// One cycle of the interpolator: the next joint target from the motion.
fn tick(inner: &mut Inner, model: &ArmModel, config: &Rc8Config, dt: f64) {
    let full = *model.limits();
    let (q, v) = (inner.q_cmd, inner.v_cmd);
    // The interpolation reached its goal: the move settles before it is done.
    let mut reached: Option<(u64, JointVector)> = None;
    let mut done: Option<(u64, JointVector)> = None;
    let mut failed: Option<(u64, DeviceError)> = None;
    let measured = inner.measured;
    let (qn, vn) = match &mut inner.motion {
        Motion::Hold(goal) | Motion::Servo(goal) => step_toward(&q, &v, goal, dt, &full),
        Motion::Settling { id, goal, elapsed } => {
            *elapsed += dt;
            match settle(measured.as_ref(), goal, *elapsed, config) {
                Some(Ok(())) => done = Some((*id, *goal)),
                Some(Err(e)) => failed = Some((*id, e)),
                None => {}
            }
            step_toward(&q, &v, goal, dt, &full)
        }
        Motion::Joints { id, goal, limits } => {
            let (qn, vn) = step_toward(&q, &v, goal, dt, limits);
            if (qn - *goal).amax() < 1e-9 && vn.amax() < 1e-9 {
                reached = Some((*id, *goal));
            }
            (qn, vn)
        }
        Motion::Cartesian {
            id,
            start,
            goal,
            q_goal,
            v: sv,
            a: sa,
            elapsed,
        } => {
            *elapsed += dt;
            let s = unit_trapezoid(*elapsed, *sv, *sa);
            let target = if s >= 1.0 {
                Ok(*q_goal)
            } else {
                model
                    .inverse_kinematics(&interpolate(start, goal, s), &q, &fast_ik())
                    .map(|x| x.q)
            };
            match target {
                Ok(t) => {
                    let (qn, vn) = step_toward(&q, &v, &t, dt, &full);
                    if s >= 1.0 && (qn - *q_goal).amax() < 1e-9 && vn.amax() < 1e-9 {
                        reached = Some((*id, *q_goal));
                    }
                    (qn, vn)
                }
                Err(e) => {
                    failed = Some((*id, DeviceError::Unreachable(e.to_string())));
                    step_toward(&q, &v, &q, dt, &full)
                }
            }
        }
    };
    inner.q_cmd = qn;
    inner.v_cmd = vn;
    if let Some((id, goal)) = reached {
        inner.motion = Motion::Settling {
            id,
            goal,
            elapsed: 0.0,
        };
    }
    if let Some((id, goal)) = done {
        inner.statuses.insert(id, CommandStatus::Done);
        inner.motion = Motion::Hold(goal);
    }
    if let Some((id, e)) = failed {
        inner.statuses.insert(id, CommandStatus::Failed(e));
        inner.motion = Motion::Hold(qn);
    }
}

fn slave_loop(
    mut client: BcapClient,
    shared: Arc<Shared>,
    robot: u32,
    cycle: Duration,
    sync: bool,
    extra: Vec<f64>,
) -> BcapClient {
    let dt = cycle.as_secs_f64();
    let mut next = Instant::now() + cycle;
    let mut prev: Option<JointVector> = None;
    while !shared.stop.load(Ordering::SeqCst) {
        let (q, arrived) = {
            let mut inner = shared.lock();
            tick(&mut inner, &shared.model, &shared.config, dt);
            (inner.q_cmd, inner.servo_arrived.take())
        };
        let mut pose: Vec<f64> = q.iter().map(|&x| deg(x)).collect();
        pose.extend(extra.iter().copied());
        pose.resize(8, 0.0);
        if let Some(t) = arrived {
            shared.lock().dispatch.record(t.elapsed());
        }
        let reply = client.robot_execute(robot, "slvMove", Variant::r8_array(pose));
        let now = shared.clock.now();
        let result = reply.and_then(|r| {
            joints_of(r.as_ref()).ok_or_else(|| BcapError::BadReply {
                call: "Robot_Execute slvMove".into(),
                detail: format!("expected the joints, got {r:?}"),
            })
        });
        let mut inner = shared.lock();
        match result {
            Ok(j) => {
                let measured = to_joint_vector(&j);
                let velocities = prev.map_or(JointVector::zeros(), |p| (measured - p) / dt);
                prev = Some(measured);
                inner.measured = Some(JointState {
                    positions: measured,
                    velocities,
                    stamp: now,
                });
                inner.stats.cycles += 1;
            }
            Err(e) => {
                let fault = match DeviceError::from(e.clone()) {
                    DeviceError::Refused(m) | DeviceError::Fault(m) => {
                        DeviceError::Fault(format!("slave mode ended: {m}"))
                    }
                    other => other,
                };
                inner.finish_current(CommandStatus::Failed(fault.clone()));
                inner.motion = Motion::Hold(inner.q_cmd);
                inner.fault = Some(fault);
                return client;
            }
        }
        drop(inner);
        // In SYNC_WAIT the controller paces the loop (slvMove blocks to its tick); otherwise
        // keep an 8 ms grid ourselves.
        let now = Instant::now();
        if now > next + cycle {
            shared.lock().stats.late_cycles += 1;
            next = now;
        }
        if !sync && next > now {
            std::thread::sleep(next - now);
        }
        next += cycle;
    }
    client
}

fn age(now: Timestamp, stamp: Timestamp) -> Duration {
    now.saturating_sub(stamp)
}

impl Arm for Rc8Arm {
    fn limits(&self) -> ArmLimits {
        self.limits
    }

    fn move_cartesian(
        &mut self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> Result<CommandId, DeviceError> {
        self.limits.check_cartesian_profile(profile)?;
        let q_start = self.check()?.q_cmd;
        let start = self.shared.model.tool_pose(&q_start);
        // Check the straight line is reachable before moving: chained IK at a few points.
        let mut q = q_start;
        for k in 1..=8 {
            q = self.ik(&interpolate(&start, target, k as f64 / 8.0), &q)?;
        }
        self.limits.check_joint_positions(&q)?;
        let dist = (target.translation.vector - start.translation.vector).norm();
        let angle = (target.rotation * start.rotation.inverse()).angle();
        let v = (profile.max_linear_speed / dist.max(1e-12))
            .min(profile.max_angular_speed / angle.max(1e-12));
        let a = (profile.max_linear_acceleration / dist.max(1e-12))
            .min(profile.max_angular_acceleration / angle.max(1e-12));
        let mut inner = self.check()?;
        let id = inner.new_command();
        // The line starts from the current target, not the one planned from.
        let start = self.shared.model.tool_pose(&inner.q_cmd);
        inner.motion = Motion::Cartesian {
            id,
            start,
            goal: *target,
            q_goal: q,
            v,
            a,
            elapsed: 0.0,
        };
        Ok(CommandId(id))
    }

    fn move_joints(
        &mut self,
        target: &JointVector,
        profile: &JointProfile,
    ) -> Result<CommandId, DeviceError> {
        profile.check()?;
        self.limits.check_joint_positions(target)?;
        let mut limits = *self.shared.model.limits();
        for l in &mut limits {
            l.velocity *= profile.velocity_scaling;
            l.acceleration *= profile.acceleration_scaling;
        }
        let mut inner = self.check()?;
        let id = inner.new_command();
        inner.motion = Motion::Joints {
            id,
            goal: *target,
            limits,
        };
        Ok(CommandId(id))
    }

    fn servo_cartesian(&mut self, setpoint: &Pose) -> Result<(), DeviceError> {
        let seed = {
            let inner = self.check()?;
            match inner.motion {
                Motion::Servo(q) => q,
                _ => inner.q_cmd,
            }
        };
        let q = self.ik(setpoint, &seed)?;
        self.limits.check_joint_positions(&q)?;
        let mut inner = self.check()?;
        if !matches!(inner.motion, Motion::Servo(_)) {
            inner.finish_current(CommandStatus::Cancelled);
        }
        // Sample and hold: the next cycle sends the latest setpoint; earlier ones are dropped.
        inner.motion = Motion::Servo(q);
        // The latency is the dispatched setpoint's: the newest (the ones it replaced are
        // never sent).
        inner.servo_arrived = Some(Instant::now());
        Ok(())
    }

    /// Slave mode streams joint targets already (`slvMove` every cycle): the target is the
    /// setpoint, stepped toward at the arm's full limits like `servo_cartesian`'s, without
    /// the IK.
    fn servo_joints(&mut self, q: &JointVector) -> Result<(), DeviceError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(DeviceError::Refused("a joint target is not finite".into()));
        }
        self.limits.check_joint_positions(q)?;
        let mut inner = self.check()?;
        if !matches!(inner.motion, Motion::Servo(_)) {
            inner.finish_current(CommandStatus::Cancelled);
        }
        inner.motion = Motion::Servo(*q);
        inner.servo_arrived = Some(Instant::now());
        Ok(())
    }

    fn status(&self, id: CommandId) -> CommandStatus {
        self.shared
            .lock()
            .statuses
            .get(&id.0)
            .cloned()
            .unwrap_or(CommandStatus::Failed(DeviceError::UnknownCommand(id)))
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        let mut inner = self.check()?;
        inner.finish_current(CommandStatus::Cancelled);
        // Brake each joint to rest at its acceleration limit, then hold there.
        let mut goal = inner.q_cmd;
        for (i, l) in self.shared.model.limits().iter().enumerate() {
            let v = inner.v_cmd[i];
            goal[i] += v * v.abs() / (2.0 * l.acceleration);
        }
        inner.motion = Motion::Hold(goal);
        Ok(())
    }

    fn joint_state(&self) -> Result<JointState, DeviceError> {
        let inner = self.check()?;
        let state = inner.measured.ok_or(DeviceError::NotConnected)?;
        let age = age(self.shared.clock.now(), state.stamp);
        if age > self.config.stale_after {
            return Err(DeviceError::StaleData { age });
        }
        Ok(state)
    }

    fn tool_pose(&self) -> Result<Pose, DeviceError> {
        Ok(self.shared.model.tool_pose(&self.joint_state()?.positions))
    }

    fn stream_latency(&self) -> Option<LatencyHistogram> {
        Some(self.shared.lock().dispatch.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_is_monotonic_and_ends_at_one() {
        for (v, a) in [(0.5, 1.0), (5.0, 2.0), (1e9, 1e9)] {
            let mut last = 0.0;
            for k in 0..2000 {
                let s = unit_trapezoid(k as f64 * 0.008, v, a);
                assert!(s >= last - 1e-12 && s <= 1.0 + 1e-12, "v {v} a {a} k {k}");
                last = s;
            }
            assert!((last - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_move_is_done_only_once_the_measured_joints_are_in_position() {
        let config = Rc8Config::loopback(5007);
        let goal = JointVector::repeat(0.5);
        let at = |q: JointVector| JointState {
            positions: q,
            velocities: JointVector::zeros(),
            stamp: Duration::ZERO,
        };
        // The servo still lags by 1 mrad: settling, not done.
        let lagging = at(goal.add_scalar(1e-3));
        assert!(settle(Some(&lagging), &goal, 0.1, &config).is_none());
        // Inside the band: done.
        let arrived = at(goal.add_scalar(config.in_position * 0.5));
        assert!(matches!(
            settle(Some(&arrived), &goal, 0.1, &config),
            Some(Ok(()))
        ));
        // Still out of the band after the timeout: a fault naming the error.
        let late = config.settle_timeout.as_secs_f64() + 0.01;
        match settle(Some(&lagging), &goal, late, &config) {
            Some(Err(DeviceError::Fault(m))) => assert!(m.contains("not in position"), "{m}"),
            other => panic!("expected a fault, got {other:?}"),
        }
        // No reading yet: not in position.
        assert!(settle(None, &goal, 0.1, &config).is_none());
    }

    #[test]
    fn service_option_has_the_wdt() {
        let c = Rc8Config::loopback(5007);
        assert_eq!(c.service_option(), ",WDT=400,InvokeTimeout=180000");
    }
}
