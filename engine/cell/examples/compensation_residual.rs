//! What is left of the wrist sensor's reading in free motion after compensation (issue 14):
//! the left arm of the simulated paper cell moves through free-space moves at the pin
//! insertion's speed (0.2 m/s, the arm's accelerations, tool turns of up to 0.6 rad), touching
//! nothing, so every newton that remains is an error of the compensation. Three compensations
//! side by side, each tared at rest at the start:
//!
//! - `none`: the raw reading minus the bias;
//! - `gravity`: minus the end-effector's weight at the current orientation (the paper's static
//!   part);
//! - `dynamic`: minus the whole Newton–Euler wrench, with the sensor's motion estimated from its
//!   pose every period (`force_control::MotionEstimator`), as the force loop does.
//!
//! The payload is the simulator's own (given) unless `--payload FILE` names one that
//! `bt-cell identify run` wrote. `--cell FILE` takes the simulated scene from a cell file's
//! `sim` section (another end-effector: `trees/cells/identification/*.yaml`). The simulated sensor keeps its noise (σ 0.01–0.02 N,
//! 2–3e-4 N·m), offset and quantisation, so the floor of any compensation is the noise.
//!
//! ```sh
//! cargo run --release -p cell-assembly --example compensation_residual -- [--seed S] [--payload FILE] [--cell FILE]
//! ```

use driver_api::{Arm, ArmLimits, CartesianProfile, CommandStatus, ForceTorqueSensor, Pose};
use driver_sim::{Side, SimCell, SimConfig};
use force_control::{CompensationModel, MotionEstimator, Payload, WrenchCompensator};
use nalgebra::{UnitQuaternion, Vector3};
use std::time::Duration;

#[derive(Default)]
struct Residual {
    n: usize,
    force_sq: f64,
    torque_sq: f64,
    force_max: f64,
    torque_max: f64,
}

impl Residual {
    fn add(&mut self, f: &Vector3<f64>, t: &Vector3<f64>) {
        self.n += 1;
        self.force_sq += f.norm_squared();
        self.torque_sq += t.norm_squared();
        self.force_max = self.force_max.max(f.norm());
        self.torque_max = self.torque_max.max(t.norm());
    }

    fn line(&self, name: &str) -> String {
        let n = self.n.max(1) as f64;
        format!(
            "{name:<9} force RMS {:.3} N, max {:.3} N   torque RMS {:.4} N·m, max {:.4} N·m",
            (self.force_sq / n).sqrt(),
            self.force_max,
            (self.torque_sq / n).sqrt(),
            self.torque_max
        )
    }
}

fn main() -> Result<(), String> {
    let mut seed = 1u64;
    let mut payload_file = None;
    let mut cell_file = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seed" => seed = args.next().and_then(|s| s.parse().ok()).ok_or("--seed N")?,
            "--payload" => payload_file = Some(args.next().ok_or("--payload FILE")?),
            "--cell" => cell_file = Some(args.next().ok_or("--cell FILE")?),
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    let config = match &cell_file {
        Some(f) => cell_assembly::CellFile::load(std::path::Path::new(f))
            .map_err(|e| e.to_string())?
            .sim
            .unwrap_or_else(SimConfig::paper),
        None => SimConfig::paper(),
    };
    let cell = SimCell::new(config.clone(), seed).map_err(|e| e.to_string())?;
    let ft = config.ft;
    let given = Payload {
        mass: ft.end_effector_mass,
        com_in_sensor: Vector3::from(ft.end_effector_com),
        inertia: {
            let i = ft.end_effector_inertia;
            Payload::inertia_from_components(&i)
        },
    };
    let payload = match &payload_file {
        // Located and checked like a cell file's `payload:` section.
        Some(p) => cell_assembly::load_payload_file(std::path::Path::new(p))
            .map_err(|e| e.to_string())?
            .payload(),
        None => given,
    };
    let mut arm = cell.arm(Side::Left);
    let sensor = cell.ft(Side::Left);
    let tcp_in_sensor = cell.tcp_in_sensor();
    let period = Duration::from_millis(1);
    let mut estimator = MotionEstimator::new(0.001).map_err(|e| e.to_string())?;
    let sensor_pose = |arm: &driver_sim::SimArm| -> Result<Pose, String> {
        Ok(arm.tool_pose().map_err(|e| e.to_string())? * tcp_in_sensor.inverse())
    };
    let mut gravity = WrenchCompensator::new(payload);
    gravity.model = CompensationModel::Gravity;
    let mut dynamic = WrenchCompensator::new(payload);
    // Tare all three at rest, where they agree.
    for _ in 0..200 {
        cell.step(period);
        estimator.observe(cell.now(), &sensor_pose(&arm)?);
    }
    let raw = sensor.read().map_err(|e| e.to_string())?.wrench;
    let pose = sensor_pose(&arm)?;
    gravity.tare(&raw, &pose).map_err(|e| e.to_string())?;
    dynamic.tare(&raw, &pose).map_err(|e| e.to_string())?;
    let bias_none = raw;

    let home = arm.tool_pose().map_err(|e| e.to_string())?;
    let turn =
        |roll: f64, pitch: f64, yaw: f64| UnitQuaternion::from_euler_angles(roll, pitch, yaw);
    let waypoints = [
        (Vector3::new(0.10, 0.15, -0.15), turn(0.0, 0.0, 0.6)),
        (Vector3::new(-0.05, -0.20, -0.05), turn(0.3, -0.2, -0.4)),
        (Vector3::new(0.08, 0.05, -0.18), turn(-0.25, 0.3, 0.2)),
        (Vector3::new(0.0, 0.0, 0.0), turn(0.0, 0.0, 0.0)),
    ];
    let profile = CartesianProfile::with_speed(&ArmLimits::denso_vs060_lab(), 0.2);
    let (mut none, mut grav, mut dyn_) = (
        Residual::default(),
        Residual::default(),
        Residual::default(),
    );
    let mut moving_time: f64 = 0.0;
    for (offset, rotation) in waypoints {
        let mut target = home;
        target.translation.vector += offset;
        target.rotation = rotation * home.rotation;
        let id = arm
            .move_cartesian(&target, &profile)
            .map_err(|e| e.to_string())?;
        let mut previous = sensor_pose(&arm)?;
        loop {
            cell.step(period);
            let pose = sensor_pose(&arm)?;
            estimator.observe(cell.now(), &pose);
            let raw = sensor.read().map_err(|e| e.to_string())?.wrench;
            // Only while it moves: at rest the three agree by construction.
            let moved = (pose.translation.vector - previous.translation.vector).norm() > 1e-7
                || pose.rotation.angle_to(&previous.rotation) > 1e-7;
            previous = pose;
            if moved {
                moving_time += 0.001;
                let n = raw - bias_none;
                none.add(&n.force, &n.torque);
                let g = gravity.compensate(&raw, &pose);
                grav.add(&g.force, &g.torque);
                let d = dynamic.compensate_moving(&raw, &pose, &estimator.motion());
                dyn_.add(&d.force, &d.torque);
            }
            match arm.status(id) {
                CommandStatus::Running | CommandStatus::Pending => {}
                CommandStatus::Done => break,
                other => return Err(format!("the move ended {other:?}")),
            }
        }
    }
    println!(
        "free motion of the left arm, seed {seed}, {moving_time:.1} s moving, payload {}",
        if payload_file.is_some() {
            "identified"
        } else {
            "given (the simulator's)"
        }
    );
    println!("{}", none.line("none"));
    println!("{}", grav.line("gravity"));
    println!("{}", dyn_.line("dynamic"));
    Ok(())
}
