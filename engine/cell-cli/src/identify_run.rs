//! `bt-cell identify run|check`: execute an excitation trajectory by joint streaming, record
//! the joints and the raw F/T readings, and estimate the end-effector's inertial parameters
//! and the sensor bias (`run`), or judge a payload file against a second recording (`check`).
//! Issue 14 §3; the estimation is `payload_identification::estimate`.
//!
//! Two executors: on a simulated cell (every device `sim`) the simulator is stepped in
//! lockstep, 1 ms at a time ([`record_on_sim`]); on a cell of real-protocol devices (an RC8
//! over b-CAP and a Net F/T, hardware or the emulated cell on loopback) the arm is streamed
//! and both are recorded on the wall clock (`identify_wall.rs`), a real cell only with
//! `--execute`.

use crate::identify::arm_setup;
use anyhow::bail;
use driver_api::{Arm, CommandStatus, ForceTorqueSensor, JointProfile};
use driver_sim::{Side, SimCell, SimConfig};
use payload_identification::{
    EstimationSetup, ExcitationFile, FourierTrajectory, RecordedSample, Refusal, estimate_masked,
    validate_masked,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// The streaming and recording period: the simulator's control period.
const PERIOD: Duration = Duration::from_millis(1);
/// At rest before the trajectory and after it (the servo's lag settles), recorded, s.
const PRE_ROLL: f64 = 0.2;
const POST_ROLL: f64 = 0.3;

/// What `identify run` and `identify check` were asked.
#[derive(Debug)]
pub struct RunRequest<'a> {
    pub cell: &'a Path,
    pub arm: &'a str,
    pub trajectory: &'a Path,
    pub seed: u64,
    pub periods: u32,
    /// `run`: where to write the payload.
    pub output: Option<&'a Path>,
    /// `check`: the payload file to judge, and the bounds on its residual.
    pub check: Option<CheckBounds<'a>>,
    /// Move a real (not loopback) cell's arm: the operator's confirmation.
    pub execute: bool,
    /// The joint positions' low-pass before differentiation, Hz (`None`: the executor's
    /// default, [`SIM_CUTOFF_HZ`] or [`WALL_CUTOFF_HZ`]).
    pub cutoff_hz: Option<f64>,
    /// Where to write the recording as CSV.
    pub save_recording: Option<&'a Path>,
}

/// The low-pass of the positions on a simulated cell (1 kHz lockstep recording).
pub const SIM_CUTOFF_HZ: f64 = 20.0;
/// On the wall clock: the joint states come at the controller's 125 Hz with their stamps'
/// jitter, which a second derivative turns into noise in the regressor and so shrinks the
/// inertia (errors in the variables); 5 Hz leaves the excitation's 0.5 Hz top harmonic whole
/// (gain 1 − 4·10⁻⁴ squared) and took the inertia's error from 21–24 % at 20 Hz to a few % on
/// the emulated cell (docs/force-control.md, "Identification on the wall clock").
pub const WALL_CUTOFF_HZ: f64 = 5.0;
/// On the wall clock the residual is not white (the servo's ripple at its cycle, the stamps'
/// jitter), so the standard errors are Newey–West's over residual correlations up to this far
/// apart, s (`payload_identification::estimate`).
pub const WALL_CORRELATION_WINDOW: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
pub struct CheckBounds<'a> {
    pub payload: &'a Path,
    pub max_force_rms: f64,
    pub max_torque_rms: f64,
}

/// A recording and what happened while it was made.
pub struct Recorded {
    pub samples: Vec<RecordedSample>,
    /// Periods in which the tool body touched something (the reading is not free motion).
    pub contact_periods: usize,
    /// Largest joint tracking error (commanded less measured) per joint, rad.
    pub max_tracking_error: arm_kinematics::JointVector,
}

/// Moves `side` to `q(0)`, then streams `q(t)` every period over `periods` periods, recording
/// the measured joints and the raw wrench at every period (with rests before and after).
pub fn record_on_sim(
    sim: &SimCell,
    side: Side,
    trajectory: &FourierTrajectory,
    periods: u32,
) -> Result<Recorded, String> {
    let mut arm = sim.arm(side);
    let ft = sim.ft(side);
    let start = trajectory.sample(0.0).q;
    let id = arm
        .move_joints(&start, &JointProfile::new(0.3, 0.3))
        .map_err(|e| format!("moving to the trajectory's start: {e}"))?;
    let deadline = sim.now() + Duration::from_secs(60);
    loop {
        sim.step(PERIOD);
        match arm.status(id) {
            CommandStatus::Done => break,
            CommandStatus::Pending | CommandStatus::Running if sim.now() < deadline => {}
            other => return Err(format!("moving to the trajectory's start: {other:?}")),
        }
    }
    let dt = PERIOD.as_secs_f64();
    let pre = (PRE_ROLL / dt).round() as usize;
    let moving = (f64::from(periods) * trajectory.period() / dt).round() as usize;
    let post = (POST_ROLL / dt).round() as usize;
    let mut out = Recorded {
        samples: Vec::with_capacity(pre + moving + post),
        contact_periods: 0,
        max_tracking_error: arm_kinematics::JointVector::zeros(),
    };
    for k in 0..pre + moving + post {
        // The target for the period about to run; held at the end (rest to rest).
        let t = ((k + 1).saturating_sub(pre) as f64 * dt).min(moving as f64 * dt);
        let q_cmd = trajectory.sample(t).q;
        if k >= pre {
            arm.servo_joints(&q_cmd)
                .map_err(|e| format!("streaming at t = {t:.3} s: {e}"))?;
        }
        sim.step(PERIOD);
        let state = arm.joint_state().map_err(|e| e.to_string())?;
        let reading = ft.read().map_err(|e| format!("the F/T sensor: {e}"))?;
        if sim.contact_force(side).norm() > 0.0 {
            out.contact_periods += 1;
        }
        if k >= pre {
            out.max_tracking_error = out.max_tracking_error.sup(&(q_cmd - state.positions).abs());
        }
        out.samples.push(RecordedSample {
            t: reading.stamp.as_secs_f64(),
            q: state.positions,
            wrench: reading.wrench,
        });
    }
    Ok(out)
}

pub fn run_command(req: &RunRequest) -> anyhow::Result<ExitCode> {
    let cell = crate::load(req.cell)?;
    let (side, devices) = match req.arm {
        "left" => (Side::Left, &cell.devices.left),
        "right" => (Side::Right, &cell.devices.right),
        other => bail!("--arm: no arm `{other}` in a cell (the roles are `left` and `right`)"),
    };
    let real = if cell.is_simulated() {
        None
    } else {
        Some(crate::identify_wall::real_devices(req.arm, devices).map_err(anyhow::Error::msg)?)
    };
    let file = ExcitationFile::load(req.trajectory).map_err(anyhow::Error::new)?;
    let check = match &req.check {
        Some(c) => Some((
            cell_assembly::load_payload_file(c.payload).map_err(anyhow::Error::new)?,
            *c,
        )),
        None => None,
    };
    let arm = arm_setup(&cell, req.arm, devices);
    if file.arm.role != req.arm {
        eprintln!(
            "warning: {} was planned for arm `{}`, run on `{}`",
            req.trajectory.display(),
            file.arm.role,
            req.arm
        );
    }
    let planned_sensor = file.arm.sensor_in_flange.pose();
    if (planned_sensor.translation.vector - arm.setup.sensor_in_flange.translation.vector).norm()
        > 1e-6
    {
        eprintln!(
            "warning: the trajectory was planned with another sensor mounting; the estimate uses the cell's"
        );
    }
    let mut setup = EstimationSetup::new(
        arm.setup.model.clone(),
        arm.setup.sensor_in_flange,
        arm.setup.gravity_in_base,
    );
    let (samples, used) = match real {
        None => {
            setup.cutoff_hz = req.cutoff_hz.unwrap_or(SIM_CUTOFF_HZ);
            match record_sim(req, &cell, side, &file)? {
                Ok(s) => (s, None),
                Err(code) => return Ok(code),
            }
        }
        Some(real) => {
            setup.cutoff_hz = req.cutoff_hz.unwrap_or(WALL_CUTOFF_HZ);
            setup.correlation_window = Some(WALL_CORRELATION_WINDOW);
            setup.residual_cutoff_hz = Some(setup.cutoff_hz);
            match record_wall(req, devices, &real, &arm, &file)? {
                Ok((s, u)) => (s, Some(u)),
                Err(code) => return Ok(code),
            }
        }
    };
    if let Some(path) = req.save_recording {
        if let Err(e) = std::fs::write(path, recording_csv(&samples, used.as_deref())) {
            eprintln!("error: writing {}: {e}", path.display());
            return Ok(ExitCode::from(1));
        }
        out!("recording: {}", path.display());
    }
    match check {
        Some((payload, bounds)) => {
            check_payload(&samples, used.as_deref(), &setup, &payload, &bounds)
        }
        None => identify(req, &samples, used.as_deref(), &setup),
    }
}

/// The recording on the simulated cell, or the exit code of a failure already reported.
fn record_sim(
    req: &RunRequest,
    cell: &cell_assembly::CellFile,
    side: Side,
    file: &ExcitationFile,
) -> anyhow::Result<Result<Vec<RecordedSample>, ExitCode>> {
    let config = cell.sim.clone().unwrap_or_else(SimConfig::paper);
    if file.sample_rate_hz != 1000.0 {
        eprintln!(
            "warning: the trajectory file asks for {} Hz; the simulated cell streams and records at its 1 kHz control rate",
            file.sample_rate_hz
        );
    }
    let sim = SimCell::new(config, req.seed).map_err(|e| anyhow::anyhow!("sim: {e}"))?;
    if let Some(id) = sim.gripper(side).held() {
        eprintln!(
            "warning: the {} gripper holds {id:?}: it is part of the identified payload",
            req.arm
        );
    }
    out!(
        "{}: arm `{}` on the simulated cell (seed {}), {} ({} period(s) of {} s at 1 kHz)",
        req.cell.display(),
        req.arm,
        req.seed,
        req.trajectory.display(),
        req.periods,
        file.trajectory.period()
    );
    let rec = match record_on_sim(&sim, side, &file.trajectory, req.periods) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: executing the trajectory: {e}");
            return Ok(Err(ExitCode::from(1)));
        }
    };
    out!(
        "recorded {} samples; joint tracking error (commanded less measured) at most {:?} rad",
        rec.samples.len(),
        rounded(&rec.max_tracking_error)
    );
    if rec.contact_periods > 0 {
        eprintln!(
            "error: the tool touched something in {} periods: the recording is not free motion",
            rec.contact_periods
        );
        return Ok(Err(ExitCode::from(1)));
    }
    Ok(Ok(rec.samples))
}

/// The recording as CSV, one line per sample of the uniform grid.
fn recording_csv(samples: &[RecordedSample], used: Option<&[bool]>) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(160 * samples.len() + 100);
    out.push_str("t,used,q1,q2,q3,q4,q5,q6,fx,fy,fz,tx,ty,tz\n");
    for (i, s) in samples.iter().enumerate() {
        let u = used.is_none_or(|u| u.get(i).copied().unwrap_or(false));
        let _ = write!(out, "{:.6},{}", s.t, u8::from(u));
        for v in s.q.iter().chain(s.wrench.to_vector6().iter()) {
            let _ = write!(out, ",{v:.9e}");
        }
        out.push('\n');
    }
    out
}

fn rounded(v: &arm_kinematics::JointVector) -> Vec<f64> {
    v.iter().map(|e| (e * 1e4).round() / 1e4).collect()
}

/// The samples of a wall-clock recording and which of them are used.
type WallSamples = (Vec<RecordedSample>, Vec<bool>);

/// The recording on the wall clock over the role's real-protocol devices (checked first; a
/// real cell only with `--execute`), resampled.
fn record_wall(
    req: &RunRequest,
    devices: &cell_assembly::ArmDevices,
    real: &crate::identify_wall::RealDevices<'_>,
    arm: &crate::identify::ArmSetup,
    file: &ExcitationFile,
) -> anyhow::Result<Result<WallSamples, ExitCode>> {
    use crate::identify_wall as wall;
    let tr = &file.trajectory;
    let workspace = wall::workspace_of(devices);
    let place = format!(
        "RC8 at {}:{}, Net F/T at {}",
        real.arm.address, real.arm.port, real.ft.address
    );
    out!(
        "{}: arm `{}` over real protocols ({place}{}), {} ({} period(s) of {} s, streamed every {:.0} ms on the wall clock)",
        req.cell.display(),
        req.arm,
        if real.loopback() {
            ": loopback, an emulator"
        } else {
            ": a real cell"
        },
        req.trajectory.display(),
        req.periods,
        tr.period(),
        real.arm.config().cycle.as_secs_f64() * 1e3
    );
    let c = wall::check_trajectory(
        tr,
        &wall::declared_limits(real),
        &arm.setup.model,
        &workspace,
        req.arm,
    );
    wall::print_check(&c, "the arm's declared limits and the cell's servo rules");
    if let Some(v) = &c.violation {
        eprintln!("error: the trajectory breaks a limit, not executed: {v}");
        return Ok(Err(ExitCode::from(1)));
    }
    if !real.loopback() && !req.execute {
        bail!(
            "refused: {place} are not on loopback: this is a real cell, and `identify {}` would move devices.{}.arm through the whole trajectory ({:.1} s, the tool point up to {:.3} m/s; checked above). Keep the cell clear and add --execute to run it",
            if req.check.is_some() { "check" } else { "run" },
            req.arm,
            f64::from(req.periods) * tr.period(),
            c.max_tool_speed
        );
    }
    let cutoff = req.cutoff_hz.unwrap_or(WALL_CUTOFF_HZ);
    let rec = match wall::record_on_devices(req.arm, real, arm, &workspace, tr, req.periods, cutoff)
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: executing the trajectory: {e}");
            return Ok(Err(ExitCode::from(1)));
        }
    };
    let st = &rec.resampled.stats;
    out!(
        "recorded {:.2} s: {} F/T readings (largest spacing {:.1} ms, {} stale), {} joint states (largest spacing {:.1} ms, {} stale), {} setpoints streamed ({} late); joint tracking error at most {:?} rad",
        rec.wall_seconds,
        st.wrenches,
        st.max_wrench_spacing * 1e3,
        rec.stale_readings,
        st.joint_states,
        st.max_joint_spacing * 1e3,
        rec.stale_joints,
        rec.streamed,
        rec.late_sends,
        rounded(&rec.max_tracking_error)
    );
    let n = rec.resampled.samples.len();
    out!(
        "resampled on the drivers' stamps to {} samples at 1 kHz (joints: natural cubic spline; wrench: linear); masked {} ({:.1} %) around {} F/T gaps, {} joint gaps, {} frozen F/T runs and {} stalled joint runs",
        n,
        st.masked,
        100.0 * st.masked as f64 / n.max(1) as f64,
        st.wrench_gaps,
        st.joint_gaps,
        st.frozen_runs,
        st.frozen_joint_runs
    );
    Ok(Ok((rec.resampled.samples, rec.resampled.used)))
}

fn identify(
    req: &RunRequest,
    samples: &[RecordedSample],
    used: Option<&[bool]>,
    setup: &EstimationSetup,
) -> anyhow::Result<ExitCode> {
    let id = match estimate_masked(samples, used, setup) {
        Ok(id) => id,
        Err(e) => {
            eprintln!("error: the estimate: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    if let Some(w) = id.correlation_window {
        out!(
            "standard errors: Newey–West over {w} s (the residual is not white on the wall clock)"
        );
    }
    out!(
        "weighted least squares over {} samples: residual σ [{:.4}, {:.4}, {:.4}] N, [{:.2e}, {:.2e}, {:.2e}] N·m, s² = {:.3}; singular values (scaled) {:.3e} .. {:.3e}",
        id.samples,
        id.sigma[0],
        id.sigma[1],
        id.sigma[2],
        id.sigma[3],
        id.sigma[4],
        id.sigma[5],
        id.weighted_variance,
        id.singular_values[0],
        id.singular_values[payload_identification::UNKNOWNS - 1]
    );
    let rel = id.relative_errors();
    for (k, name) in payload_identification::UNKNOWN_NAMES.iter().enumerate() {
        let value = if k < 10 {
            id.phi[k]
        } else {
            id.bias.to_vector6()[k - 10]
        };
        out!(
            "  {name:8} {value:>+12.5e} ± {:.2e}{}",
            id.std_errors[k],
            if k < 10 {
                format!("  ({:.2} % of its scale)", 100.0 * rel[k])
            } else {
                String::new()
            }
        );
    }
    let p = match id.check() {
        Ok(p) => p,
        Err(refusals) => {
            for r in &refusals {
                eprintln!("error: refused: {r}");
            }
            if refusals
                .iter()
                .any(|r| !matches!(r, Refusal::Impossible(_)))
            {
                eprintln!(
                    "help: plan a trajectory that moves every joint (`bt-cell identify plan`), or record more periods (--periods)"
                );
            }
            return Ok(ExitCode::from(1));
        }
    };
    let i = &p.inertia_at_com;
    out!(
        "payload: mass {:.4} kg, com [{:.5}, {:.5}, {:.5}] m, inertia at the com [{:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}, {:.4e}] kg·m² (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)",
        p.mass,
        p.com.x,
        p.com.y,
        p.com.z,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 2)]
    );
    let output: PathBuf = req
        .output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("payload_{}.yaml", req.arm)));
    let header = [
        format!(
            "Identified by `bt-cell identify run {} --arm {} {} --seed {} --periods {}`.",
            req.cell.display(),
            req.arm,
            req.trajectory.display(),
            req.seed,
            req.periods
        ),
        format!(
            "Put the payload section under devices.{}: in a cell file.",
            req.arm
        ),
    ];
    if let Err(e) = std::fs::write(&output, id.to_yaml(&p, &header)) {
        eprintln!("error: writing {}: {e}", output.display());
        return Ok(ExitCode::from(1));
    }
    out!("payload file: {}", output.display());
    Ok(ExitCode::SUCCESS)
}

fn check_payload(
    samples: &[RecordedSample],
    used: Option<&[bool]>,
    setup: &EstimationSetup,
    payload: &cell_assembly::PayloadConfig,
    bounds: &CheckBounds,
) -> anyhow::Result<ExitCode> {
    let v = match validate_masked(samples, used, setup, &payload.inertial_parameters()) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: the check: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    if let Some(fc) = setup.residual_cutoff_hz {
        out!(
            "the residual low-passed at {fc} Hz first (on the wall clock the servo's ripple at its cycle is in it whatever the payload)"
        );
    }
    out!(
        "{}: measured less predicted wrench after the best constant bias, over {} samples: force RMS {:.4} N (max {:.4}), torque RMS {:.5} N·m (max {:.5}); bounds {} N, {} N·m",
        bounds.payload.display(),
        v.samples,
        v.force_rms,
        v.force_max,
        v.torque_rms,
        v.torque_max,
        bounds.max_force_rms,
        bounds.max_torque_rms
    );
    if v.force_rms > bounds.max_force_rms || v.torque_rms > bounds.max_torque_rms {
        eprintln!(
            "error: the payload does not explain the recording (residual above the bounds): it is wrong, or the tool changed"
        );
        return Ok(ExitCode::from(1));
    }
    out!("the payload explains the recording");
    Ok(ExitCode::SUCCESS)
}
