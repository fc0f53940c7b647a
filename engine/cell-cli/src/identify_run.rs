//! `bt-cell identify run|check`: execute an excitation trajectory on a simulated cell by joint
//! streaming, record the joints and the raw F/T readings, and estimate the end-effector's
//! inertial parameters and the sensor bias (`run`), or judge a payload file against a second
//! recording (`check`). Issue 14 §3; the estimation is `payload_identification::estimate`.
//!
//! Only simulated cells: a cell with real devices would need the host's wall-clock loop to
//! stream and record in step, which does not exist for this yet, so it is refused (exit 2).

use crate::identify::arm_setup;
use anyhow::bail;
use driver_api::{Arm, CommandStatus, ForceTorqueSensor, JointProfile};
use driver_sim::{Side, SimCell, SimConfig};
use payload_identification::{
    EstimationSetup, ExcitationFile, FourierTrajectory, RecordedSample, Refusal, estimate, validate,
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
}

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

/// The cell's simulator config, or a refusal for a cell with real devices.
fn sim_config(cell: &cell_assembly::CellFile) -> anyhow::Result<SimConfig> {
    if !cell.is_simulated() {
        bail!(
            "this cell has real or mock devices: `identify run` executes only on a simulated cell (every device `sim`) for now; streaming and recording on the host's wall-clock loop is not built"
        );
    }
    Ok(cell.sim.clone().unwrap_or_else(SimConfig::paper))
}

pub fn run_command(req: &RunRequest) -> anyhow::Result<ExitCode> {
    let cell = crate::load(req.cell)?;
    let (side, devices) = match req.arm {
        "left" => (Side::Left, &cell.devices.left),
        "right" => (Side::Right, &cell.devices.right),
        other => bail!("--arm: no arm `{other}` in a cell (the roles are `left` and `right`)"),
    };
    let config = sim_config(&cell)?;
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
    if file.sample_rate_hz != 1000.0 {
        eprintln!(
            "warning: the trajectory file asks for {} Hz; the simulated cell streams and records at its 1 kHz control rate",
            file.sample_rate_hz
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
            return Ok(ExitCode::from(1));
        }
    };
    out!(
        "recorded {} samples; joint tracking error (commanded less measured) at most {:?} rad",
        rec.samples.len(),
        rec.max_tracking_error
            .iter()
            .map(|e| (e * 1e4).round() / 1e4)
            .collect::<Vec<_>>()
    );
    if rec.contact_periods > 0 {
        eprintln!(
            "error: the tool touched something in {} periods: the recording is not free motion",
            rec.contact_periods
        );
        return Ok(ExitCode::from(1));
    }
    let setup = EstimationSetup::new(
        arm.setup.model.clone(),
        arm.setup.sensor_in_flange,
        arm.setup.gravity_in_base,
    );
    match check {
        Some((payload, bounds)) => check_payload(&rec.samples, &setup, &payload, &bounds),
        None => identify(req, &rec.samples, &setup),
    }
}

fn identify(
    req: &RunRequest,
    samples: &[RecordedSample],
    setup: &EstimationSetup,
) -> anyhow::Result<ExitCode> {
    let id = match estimate(samples, setup) {
        Ok(id) => id,
        Err(e) => {
            eprintln!("error: the estimate: {e}");
            return Ok(ExitCode::from(1));
        }
    };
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
    setup: &EstimationSetup,
    payload: &cell_assembly::PayloadConfig,
    bounds: &CheckBounds,
) -> anyhow::Result<ExitCode> {
    let v = match validate(samples, setup, &payload.inertial_parameters()) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: the check: {e}");
            return Ok(ExitCode::from(1));
        }
    };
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
