//! `bt-cell identify run|check` on a cell of real-protocol devices: the arm on an RC8 over
//! b-CAP (`bcap`) and its wrist sensor on a Net F/T (`netft`), real hardware or the emulated
//! cell on loopback (`bt-cell emulate --sim`, `engine/emulated-cell`), on the wall clock.
//!
//! 1. **Checked before moving**, against the arm's declared limits (`Rc8Arm::declared_limits`,
//!    what the driver declares, before connecting; again with `Arm::limits` once connected)
//!    and the cell's rules for a servo stream (the host's `Cell::arm_servo`): at 1 kHz over
//!    one period, every joint inside its position limits, its speed and acceleration limits,
//!    the tool point no faster than the declared linear speed and inside the role's workspace
//!    box (`devices.ROLE.workspace`, else the host's VS060 default).
//! 2. **Confirmed**: a cell whose arm or sensor is not on loopback is real hardware, and is
//!    run only with `--execute` (exit 2 otherwise, after the check is printed).
//! 3. **Executed**: only the role's arm and sensor are connected (with one wall clock for both
//!    drivers' stamps); the arm moves to `q(0)` (30 % of its joint limits) and holds, then
//!    `q(t)` is streamed with `Arm::servo_joints` at the driver's cycle (the RC8's 8 ms) on the
//!    wall clock, `t` read from the clock at each send (a late wake sends the current point,
//!    never a backlog), with 0.5 s at rest before and after. One loop polls every ~0.2 ms and
//!    keeps each F/T reading and each joint state the first time it sees its driver's stamp.
//! 4. **Resampled** on those stamps, not on when the loop woke
//!    (`payload_identification::resample`): a uniform 1 ms grid, the joints by a natural cubic
//!    spline through their 8 ms states, the wrench linear between readings; the stretches
//!    around lost readings, joint gaps and frozen readings are masked out of the least squares.
//!
//! What the host's wall-clock runtime adds is not here: its watchdogs and force loop (the
//! stream is one arm's and nothing else runs); a saturated or faulted sensor or a faulted arm
//! ends the recording (the arm is stopped).

use crate::emulate::{STOP, install_stop_handler};
use crate::identify::ArmSetup;
use arm_kinematics::{ArmModel, JointVector};
use bt_host::Workspace;
use cell_assembly::backends::{bcap::BcapSettings, netft::NetFtSettings};
use cell_assembly::{ArmBackend, ArmDevices, FtBackend};
use driver_api::{
    Arm, ArmLimits, Clock, CommandStatus, DeviceError, JointProfile, SensorStatus, SharedClock,
    WallClock,
};
use driver_bcap::Rc8Arm;
use nalgebra::Vector3;
use payload_identification::FourierTrajectory;
use payload_identification::resample::{
    ResampleSettings, Resampled, StampedJoints, StampedWrench, resample,
};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// At rest before and after the trajectory, recorded, s.
const PRE_ROLL: f64 = 0.5;
const POST_ROLL: f64 = 0.5;
/// How long the loop sleeps between polls.
const POLL: Duration = Duration::from_micros(200);

/// The role's real devices.
pub(crate) struct RealDevices<'a> {
    pub arm: &'a BcapSettings,
    pub ft: &'a NetFtSettings,
}

impl RealDevices<'_> {
    /// Both on loopback: an emulator (the emulated cell), not hardware.
    pub fn loopback(&self) -> bool {
        self.arm.address.is_loopback() && self.ft.address.is_loopback()
    }
}

/// The role's arm on b-CAP and sensor on Net F/T, or why `identify run` cannot use them.
pub(crate) fn real_devices<'a>(
    role: &str,
    devices: &'a ArmDevices,
) -> Result<RealDevices<'a>, String> {
    let name = |a: &ArmBackend| match a {
        ArmBackend::Sim => "sim",
        ArmBackend::Mock => "mock",
        ArmBackend::Bcap(_) => "bcap",
    };
    let ft_name = |f: &FtBackend| match f {
        FtBackend::Sim => "sim",
        FtBackend::Mock => "mock",
        FtBackend::Netft(_) => "netft",
    };
    match (&devices.arm, &devices.ft) {
        (ArmBackend::Bcap(arm), FtBackend::Netft(ft)) => Ok(RealDevices { arm, ft }),
        (a, f) => Err(format!(
            "devices.{role} has arm `{}` and ft `{}`: `identify run` executes only on a simulated cell (every device `sim`) or on an arm over b-CAP (`bcap`) with its wrist sensor over Net F/T (`netft`); mock devices do not measure the end-effector's dynamics",
            name(a),
            ft_name(f)
        )),
    }
}

/// The extremes of a trajectory against the limits it was checked with.
pub(crate) struct LimitCheck {
    /// Per joint: the largest speed and acceleration over their limits.
    pub speed: JointVector,
    pub acceleration: JointVector,
    pub max_tool_speed: f64,
    pub max_linear_speed: f64,
    /// The first rule broken, in words.
    pub violation: Option<String>,
}

/// Checks one period at 1 kHz (see the module's doc). `model` places the tool point.
pub(crate) fn check_trajectory(
    tr: &FourierTrajectory,
    limits: &ArmLimits,
    model: &ArmModel,
    workspace: &Workspace,
    role: &str,
) -> LimitCheck {
    let mut c = LimitCheck {
        speed: JointVector::zeros(),
        acceleration: JointVector::zeros(),
        max_tool_speed: 0.0,
        max_linear_speed: limits.max_linear_speed,
        violation: None,
    };
    let n = (tr.period() * 1000.0).ceil().max(1.0) as usize;
    for i in 0..=n {
        let t = i as f64 * tr.period() / n as f64;
        let s = tr.sample(t);
        for j in 0..6 {
            let l = &limits.joints[j];
            c.speed[j] = c.speed[j].max(s.qd[j].abs() / l.max_velocity);
            c.acceleration[j] = c.acceleration[j].max(s.qdd[j].abs() / l.max_acceleration);
            if c.violation.is_none() {
                if !(l.min..=l.max).contains(&s.q[j]) {
                    c.violation = Some(format!(
                        "at t = {t:.3} s joint {} is at {:.4} rad, outside its declared limits [{:.4}, {:.4}]",
                        j + 1,
                        s.q[j],
                        l.min,
                        l.max
                    ));
                } else if s.qd[j].abs() > l.max_velocity {
                    c.violation = Some(format!(
                        "at t = {t:.3} s joint {} moves at {:.4} rad/s, above its declared {:.4}",
                        j + 1,
                        s.qd[j].abs(),
                        l.max_velocity
                    ));
                } else if s.qdd[j].abs() > l.max_acceleration {
                    c.violation = Some(format!(
                        "at t = {t:.3} s joint {} accelerates at {:.4} rad/s², above its declared {:.4}",
                        j + 1,
                        s.qdd[j].abs(),
                        l.max_acceleration
                    ));
                }
            }
        }
        let frames = model.joint_frames(&s.q);
        let p = frames.tool.translation.vector;
        let jac = arm_kinematics::jacobian_from_frames(&frames, &p);
        let v = (jac * s.qd).fixed_rows::<3>(0).norm();
        c.max_tool_speed = c.max_tool_speed.max(v);
        if c.violation.is_none() {
            if v > limits.max_linear_speed {
                c.violation = Some(format!(
                    "at t = {t:.3} s the tool point moves at {v:.4} m/s, above the arm's declared linear speed {:.4} m/s (plan with --max-tool-speed {:.2})",
                    limits.max_linear_speed, limits.max_linear_speed
                ));
            } else if !workspace.contains(&p) {
                c.violation = Some(format!(
                    "at t = {t:.3} s the tool point is at [{:.3}, {:.3}, {:.3}] m, outside devices.{role}'s workspace box [{:?}, {:?}] (base frame)",
                    p.x,
                    p.y,
                    p.z,
                    workspace.min.as_slice(),
                    workspace.max.as_slice()
                ));
            }
        }
    }
    c
}

/// The role's workspace box: the file's, else the host's default.
pub(crate) fn workspace_of(devices: &ArmDevices) -> Workspace {
    devices
        .workspace
        .map_or_else(Workspace::vs060_default, |w| Workspace {
            min: Vector3::from(w.min),
            max: Vector3::from(w.max),
        })
}

pub(crate) fn print_check(c: &LimitCheck, what: &str) {
    let pct = |v: &JointVector| {
        v.iter()
            .map(|x| format!("{:.0}", 100.0 * x))
            .collect::<Vec<_>>()
            .join(", ")
    };
    out!(
        "checked against {what} at 1 kHz over one period: joint speeds [{}] % and accelerations [{}] % of their limits, the tool point at most {:.3} m/s of {:.3} m/s: {}",
        pct(&c.speed),
        pct(&c.acceleration),
        c.max_tool_speed,
        c.max_linear_speed,
        match &c.violation {
            None => "within every limit and the workspace box".to_string(),
            Some(v) => format!("REFUSED: {v}"),
        }
    );
}

/// A wall-clock recording and what happened while it was made.
pub(crate) struct WallRecording {
    pub resampled: Resampled,
    /// Setpoints sent, and sends later than a cycle.
    pub streamed: usize,
    pub late_sends: usize,
    /// Readings the sensor flagged stale, joint states the arm flagged stale.
    pub stale_readings: usize,
    pub stale_joints: usize,
    /// The largest joint tracking error (the commanded point at each joint state less it).
    pub max_tracking_error: JointVector,
    pub wall_seconds: f64,
}

/// What went wrong while executing; the arm has been told to stop.
type ExecResult<T> = Result<T, String>;

/// Connects the role's arm and sensor, moves to `q(0)`, streams and records (see the module's
/// doc).
pub(crate) fn record_on_devices(
    role: &str,
    devices: &RealDevices<'_>,
    arm_setup: &ArmSetup,
    workspace: &Workspace,
    tr: &FourierTrajectory,
    periods: u32,
    cutoff_hz: f64,
) -> ExecResult<WallRecording> {
    install_stop_handler();
    let wall = Arc::new(WallClock::new());
    let clock: SharedClock = wall.clone();
    let ft = devices
        .ft
        .connect(clock.clone())
        .map_err(|e| format!("devices.{role}.ft: {e}"))?;
    let mut arm = devices
        .arm
        .connect(clock.clone())
        .map_err(|e| format!("devices.{role}.arm: {e}"))?;
    // The limits the connected arm declares, this time from the driver itself.
    let check = check_trajectory(tr, &arm.limits(), &arm_setup.setup.model, workspace, role);
    if let Some(v) = check.violation {
        return Err(format!(
            "against the connected arm's declared limits: {v} (the arm did not move)"
        ));
    }
    let secs = |d: Duration| d.as_secs_f64();
    // The sensor's first reading.
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        match ft.read() {
            Ok(_) => break,
            Err(DeviceError::NotConnected) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(e) => return Err(format!("devices.{role}.ft: no reading: {e}")),
        }
    }
    let stop = |arm: &mut Box<dyn Arm>, why: String| -> String {
        match arm.stop() {
            Ok(()) => format!("{why} (the arm was stopped)"),
            Err(e) => format!("{why} (stopping the arm failed too: {e})"),
        }
    };
    // To q(0), and settled there.
    let start = tr.sample(0.0).q;
    let id = arm
        .move_joints(&start, &JointProfile::new(0.3, 0.3))
        .map_err(|e| format!("moving to the trajectory's start: {e}"))?;
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if STOP.load(Ordering::SeqCst) {
            return Err(stop(&mut arm, "interrupted".into()));
        }
        match arm.status(id) {
            CommandStatus::Done => break,
            CommandStatus::Pending | CommandStatus::Running if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(10))
            }
            other => {
                return Err(stop(
                    &mut arm,
                    format!("moving to the trajectory's start: {other:?}"),
                ));
            }
        }
    }

    let cycle = devices.arm.config().cycle.as_secs_f64();
    let moving = f64::from(periods) * tr.period();
    let t0 = secs(clock.now());
    let t_motion = t0 + PRE_ROLL;
    let t_end = t_motion + moving + POST_ROLL;
    let expected = ((t_end - t0) * 1100.0) as usize;
    let mut joints: Vec<StampedJoints> = Vec::with_capacity(expected / 8 + 16);
    let mut wrenches: Vec<StampedWrench> = Vec::with_capacity(expected);
    let (mut last_ft, mut last_joint) = (None, None);
    let mut rec = WallRecording {
        resampled: Resampled {
            samples: Vec::new(),
            used: Vec::new(),
            start: 0.0,
            stats: Default::default(),
        },
        streamed: 0,
        late_sends: 0,
        stale_readings: 0,
        stale_joints: 0,
        max_tracking_error: JointVector::zeros(),
        wall_seconds: 0.0,
    };
    let mut next_send = t0;
    let started = Instant::now();
    loop {
        if STOP.load(Ordering::SeqCst) {
            return Err(stop(&mut arm, "interrupted".into()));
        }
        let now = secs(clock.now());
        if now >= t_end {
            break;
        }
        match ft.read() {
            Ok(r) if last_ft != Some(r.stamp) => {
                last_ft = Some(r.stamp);
                match r.status {
                    SensorStatus::Ok => wrenches.push(StampedWrench {
                        t: secs(r.stamp) - t0,
                        wrench: r.wrench,
                    }),
                    SensorStatus::Stale => rec.stale_readings += 1,
                    SensorStatus::Saturated(axes) => {
                        return Err(stop(
                            &mut arm,
                            format!(
                                "devices.{role}.ft saturated ({axes:?}) at t = {:.3} s: the trajectory is too violent for this sensor, or the tool touched something",
                                now - t0
                            ),
                        ));
                    }
                }
            }
            Ok(_) => {}
            Err(e) => {
                return Err(stop(&mut arm, format!("devices.{role}.ft: {e}")));
            }
        }
        match arm.joint_state() {
            Ok(s) if last_joint != Some(s.stamp) => {
                last_joint = Some(s.stamp);
                let t = secs(s.stamp) - t0;
                let commanded = tr.sample((t - PRE_ROLL).clamp(0.0, moving)).q;
                rec.max_tracking_error =
                    rec.max_tracking_error.sup(&(commanded - s.positions).abs());
                joints.push(StampedJoints { t, q: s.positions });
            }
            Ok(_) => {}
            Err(DeviceError::StaleData { .. }) => rec.stale_joints += 1,
            Err(e) => return Err(stop(&mut arm, format!("devices.{role}.arm: {e}"))),
        }
        if now >= next_send {
            let tau = (now - t_motion).clamp(0.0, moving);
            if let Err(e) = arm.servo_joints(&tr.sample(tau).q) {
                return Err(stop(
                    &mut arm,
                    format!("streaming at t = {tau:.3} s of the trajectory: {e}"),
                ));
            }
            rec.streamed += 1;
            next_send += cycle;
            if next_send < now {
                rec.late_sends += 1;
                next_send = now + cycle;
            }
        }
        std::thread::sleep(POLL);
    }
    rec.wall_seconds = started.elapsed().as_secs_f64();
    // It holds q(T) = q(0); stop ends the stream.
    let _ = arm.stop();
    drop(arm);
    drop(ft);
    // The positions' low-pass spreads a joint gap's error over about 1 / cutoff.
    rec.resampled = resample(
        &joints,
        &wrenches,
        &ResampleSettings::new(cycle, 1.0 / cutoff_hz),
    )
    .map_err(|e| format!("resampling the recording: {e}"))?;
    Ok(rec)
}

/// The driver's declared limits, known before connecting.
pub(crate) fn declared_limits(devices: &RealDevices<'_>) -> ArmLimits {
    Rc8Arm::declared_limits(&devices.arm.model())
}
