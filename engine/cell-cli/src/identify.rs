//! `bt-cell identify plan CELL --arm ROLE`: the d-optimal excitation trajectory for identifying
//! the end-effector on one arm (issue 14 §2; `payload-identification`).
//!
//! The arm as the cell file gives it:
//! - `sim` arm: the `sim` section over the paper's cell (tool stack, sensor offset, base, table
//!   top, sensor noise); its `lab_wrist_limits` picks the VS060's limits when the file has a
//!   `sim` section, else the paper's (the lab's);
//! - `bcap` arm: its `flange_to_tcp`, the sensor from `devices.ROLE.tool.tcp_in_sensor`;
//! - otherwise, and for what the file does not say: the paper's lab arm (VS060 with the lab's
//!   limits, `ArmLimits::denso_vs060_lab()`, the sensor 24 mm along the flange z, the table top
//!   through the arm's base, the Gamma's noise).
//!
//! The collision model (`arm-collision`, [`collision_constraint`]): both arms (the VS060's
//! URDF links, or the file's `collision.arms.<role>` URDF when it has the VS060's kinematics;
//! the tool from the simulator's tool stack with a 2F-85's outline, fingers at the
//! simulator's initial opening), the table (the file's `collision.table`, else the `sim`
//! section's top and extent, 5 cm thick), the scene's parts as obstacles (the stick, and the
//! pin as its bounding box) and the file's `collision.obstacles`, and the other arm standing at
//! its rest (the simulator's home configuration). For a cell without a `sim` section (real
//! devices) the scene and the rest are the paper's, with the bases the file gives.

use anyhow::bail;
use arm_collision::{
    ArmCollisionModel, CellCollisionModel, FixedObject, GripperGeometry, ToolGeometry,
};
use arm_kinematics::{ArmModel, Pose, ToolStack};
use cell_assembly::{ArmBackend, ArmDevices, CellFile};
use driver_api::Arm;
use driver_api::ArmLimits;
use driver_sim::{Side, SimCell, SimConfig};
use payload_identification::design::{self, CollisionConstraint, DesignSetup, SensorNoise};
use payload_identification::{
    ArmDescription, ArmModelName, DesignSummary, ExcitationFile, JointLimitSet, PlannerSettings,
    PoseJson, nominal_payload, plan, sensor_on_flange_axis, svg,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// What `identify plan` was asked.
#[derive(Debug)]
pub struct PlanRequest<'a> {
    pub cell: &'a Path,
    pub arm: &'a str,
    pub seed: u64,
    pub output: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub max_tool_speed: Option<f64>,
    pub sample_rate_hz: f64,
    /// The collision clearance, m.
    pub collision_margin: f64,
    /// The series' base frequency, Hz.
    pub base_frequency_hz: f64,
}

/// The arm to plan for, from the cell file.
pub(crate) struct ArmSetup {
    pub setup: DesignSetup,
    limit_set: JointLimitSet,
    /// Where each figure came from, for the printout.
    source: String,
    table_top_z: f64,
}

pub fn plan_command(req: &PlanRequest) -> anyhow::Result<ExitCode> {
    let cell = crate::load(req.cell)?;
    let devices = match req.arm {
        "left" => &cell.devices.left,
        "right" => &cell.devices.right,
        other => bail!("--arm: no arm `{other}` in a cell (the roles are `left` and `right`)"),
    };
    let mut arm = arm_setup(&cell, req.arm, devices);
    arm.setup.max_tool_speed = req.max_tool_speed;
    let mut collision = match collision_constraint(&cell, req.arm) {
        Ok(c) => c,
        Err(e) => bail!("{}: the collision model: {e}", req.cell.display()),
    };
    collision.margin = req.collision_margin;
    let (stride, certify) = (collision.stride, collision.certify_samples);
    arm.setup.collision = Some(collision);
    let settings = PlannerSettings {
        base_frequency_hz: req.base_frequency_hz,
        ..PlannerSettings::paper(req.seed)
    };
    out!(
        "{}: arm `{}` ({}); the table top is z = {:.3} m in the world, {:.3} m along the vertical in the arm's base frame",
        req.cell.display(),
        req.arm,
        arm.source,
        arm.table_top_z,
        arm.setup.floor.height
    );
    out!(
        "planning: {} harmonics of {} Hz, {} samples per period, seed {}, {} restarts of at most {} evaluations",
        settings.harmonics,
        settings.base_frequency_hz,
        arm.setup.samples,
        settings.seed,
        settings.restarts,
        settings.evaluations_per_restart
    );
    out!(
        "collisions: the arm's links and tool against the table, the scene's parts, itself (non-adjacent links) and the other arm at rest, {} m apart; measured at 1 in {} of the samples while optimising, certified on the final trajectory at {} samples per period",
        req.collision_margin,
        stride,
        certify
    );
    let started = Instant::now();
    let outcome = match plan(&arm.setup, &settings) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: the planner: {e}");
            if matches!(e, payload_identification::PlannerError::NotCertified { .. }) {
                eprintln!("help: try another --seed, or a smaller --collision-margin");
            }
            return Ok(ExitCode::from(1));
        }
    };
    let took = started.elapsed();
    let setup = &arm.setup;
    let best = &outcome.best;
    let m = design::information(setup, best, setup.samples);
    let report = design::report(
        &m,
        setup.samples,
        best.period(),
        req.sample_rate_hz,
        &nominal_payload(),
    );
    // Checked at 4x the planner's sampling, against the constraints as stated.
    let fine = design::usage(setup, best, 4 * setup.samples);
    if let Some(v) = fine.first_violation(setup) {
        eprintln!("error: the plan breaks a constraint between the planner's samples: {v}");
        return Ok(ExitCode::from(1));
    }

    out!(
        "done in {:.2} s ({} evaluations): log det M = {:.3} (the first start: {:.3}; restarts: {})",
        took.as_secs_f64(),
        outcome.evaluations,
        outcome.best_evaluation.log_det,
        outcome.initial_evaluation.log_det,
        outcome
            .restart_bests
            .iter()
            .map(|e| format!("{:.3}", e.log_det))
            .collect::<Vec<_>>()
            .join(", ")
    );
    out!(
        "condition number of the stacked weighted regressor ({} x 16): {:.2} with unit-norm columns, {:.3e} in SI units",
        6 * setup.samples,
        report.condition_scaled,
        report.condition_raw
    );
    out!(
        "predicted standard errors, one period recorded at {} Hz ({} samples, white noise σ = {:?} N, {:?} N·m), nominal payload 0.9 kg, com (0, 0, 0.07) m, 85x75x140 mm box:",
        req.sample_rate_hz,
        report.recorded_samples,
        setup.noise.force.as_slice(),
        setup.noise.torque.as_slice()
    );
    let worst = report
        .errors
        .iter()
        .filter_map(|e| e.relative.map(|r| (r, e.name)))
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
    for e in &report.errors {
        let rel = match e.relative {
            Some(r) if e.of_nominal => format!("{:>9.3e} of |nominal|", r),
            Some(r) => format!(
                "{:>9.3e} of {}",
                r,
                if e.name.starts_with("m*") {
                    "m|c|"
                } else {
                    "mean diag I_o"
                }
            ),
            None => "(absolute)".into(),
        };
        out!(
            "  {:8} nominal {:>+11.4e}  std error {:>10.3e}  relative {}{}",
            e.name,
            e.nominal,
            e.std_error,
            rel,
            if e.name == worst.1 {
                "   <- weakest"
            } else {
                ""
            }
        );
    }
    out!(
        "joint usage over one period (checked at {} samples):",
        4 * setup.samples
    );
    for j in 0..6 {
        let l = &setup.limits[j];
        out!(
            "  joint {}: q in [{:+.3}, {:+.3}] of [{:+.3}, {:+.3}] rad; |q̇| {:.3} of {:.3} rad/s ({:.0} %); |q̈| {:.3} of {:.3} rad/s² ({:.0} %)",
            j + 1,
            fine.min_position[j],
            fine.max_position[j],
            l.lower,
            l.upper,
            fine.max_speed[j],
            l.velocity,
            100.0 * fine.max_speed[j] / l.velocity,
            fine.max_acceleration[j],
            l.acceleration,
            100.0 * fine.max_acceleration[j] / l.acceleration
        );
    }
    out!(
        "lowest flange {:.3} m and tool point {:.3} m above the table (clearance {:.3} m); fastest tool point {:.3} m/s, sensor {:.3} m/s{}",
        fine.min_flange_height,
        fine.min_tool_height,
        setup.clearance,
        fine.max_tool_speed,
        fine.max_sensor_speed,
        match setup.max_tool_speed {
            Some(v) => format!(" (bounded at {v} m/s)"),
            None => " (not bounded: --max-tool-speed)".into(),
        }
    );
    if let Some(c) = &outcome.clearance {
        out!(
            "collision clearance: at least {:.4} m at the {} samples per period (exact distances), at least {:.4} m certified in between ({} intervals bisected); margin {} m; the closest pair: {} at t = {:.3} s",
            c.min_sampled,
            c.samples,
            c.certified,
            c.bisected_samples,
            req.collision_margin,
            c.between_text,
            c.at
        );
    }
    for f in &outcome.failed_certificates {
        out!(
            "  (a better restart failed the certificate: {:.4} m sampled, {:.4} m certified, {} at t = {:.3} s)",
            f.min_sampled,
            f.certified,
            f.between_text,
            f.at
        );
    }

    let file = ExcitationFile {
        trajectory: best.clone(),
        sample_rate_hz: req.sample_rate_hz,
        arm: ArmDescription {
            role: req.arm.into(),
            model: ArmModelName::Vs060,
            joint_limits: arm.limit_set,
            flange_to_tool: PoseJson::from_pose(setup.model.tool()),
            sensor_in_flange: PoseJson::from_pose(&setup.sensor_in_flange),
        },
        design: Some(DesignSummary {
            seed: req.seed,
            samples: setup.samples,
            log_det: outcome.best_evaluation.log_det,
            condition_number: report.condition_scaled,
        }),
    };
    let output: PathBuf = req
        .output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("excitation_{}.json", req.arm)));
    if let Err(e) = std::fs::write(&output, file.to_json()) {
        eprintln!("error: writing {}: {e}", output.display());
        return Ok(ExitCode::from(1));
    }
    out!("trajectory: {}", output.display());
    if let Some(p) = req.plot {
        let title = format!(
            "Excitation trajectory, arm {} (seed {}, log det {:.1}, cond {:.2})",
            req.arm, req.seed, outcome.best_evaluation.log_det, report.condition_scaled
        );
        if let Err(e) = std::fs::write(p, svg::joint_trajectories_svg(best, &title)) {
            eprintln!("error: writing {}: {e}", p.display());
            return Ok(ExitCode::from(1));
        }
        out!("figure: {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn arm_setup(cell: &CellFile, role: &str, devices: &ArmDevices) -> ArmSetup {
    let paper = SimConfig::paper();
    let paper_arm = if role == "left" {
        &paper.left
    } else {
        &paper.right
    };
    let lab = JointLimitSet::Lab;
    let (model, limit_set, sensor, base, table_top_z, noise, source) = match &devices.arm {
        ArmBackend::Sim => {
            let sim = cell.sim.as_ref().unwrap_or(&paper);
            let arm = if role == "left" {
                &sim.left
            } else {
                &sim.right
            };
            let set = if cell.sim.is_some() && !arm.lab_wrist_limits {
                JointLimitSet::Urdf
            } else {
                lab
            };
            let noise = SensorNoise {
                force: sim.ft.noise_force.into(),
                torque: sim.ft.noise_torque.into(),
            };
            let model = ArmModel::vs060_with_limits(set.vs060()).with_tool_stack(&sim.tool);
            (
                model,
                set,
                sensor_on_flange_axis(sim.ft.sensor_offset),
                arm.base.pose(),
                sim.table.top_z,
                noise,
                "simulated: the cell's sim section over the paper's",
            )
        }
        ArmBackend::Bcap(s) => {
            let tool = *s.model().tool();
            let sensor = sensor_from_tool(&tool, devices);
            (
                ArmModel::vs060_with_limits(lab.vs060()).with_tool(tool),
                lab,
                sensor,
                base(devices, paper_arm),
                paper.table.top_z,
                SensorNoise::GAMMA,
                "RC8 over b-CAP: its flange_to_tcp, the lab's limits, the paper's table",
            )
        }
        ArmBackend::Mock => {
            let tool = ToolStack::lab_default().transform();
            let sensor = sensor_from_tool(&tool, devices);
            (
                ArmModel::vs060_with_limits(lab.vs060()).with_tool(tool),
                lab,
                sensor,
                base(devices, paper_arm),
                paper.table.top_z,
                SensorNoise::GAMMA,
                "mock: the paper's lab arm and table",
            )
        }
    };
    let arm_limits = match limit_set {
        JointLimitSet::Lab => ArmLimits::denso_vs060_lab(),
        JointLimitSet::Urdf => ArmLimits::denso_vs060(),
    };
    // The box the host (and a simulated arm) holds the tool point in, in the base frame.
    let workspace = match &devices.arm {
        ArmBackend::Sim => {
            let sim = cell.sim.as_ref().unwrap_or(&paper);
            driver_sim::box_in_frame(&base, sim.workspace.min, sim.workspace.max)
        }
        _ => {
            let w = crate::identify_wall::workspace_of(devices);
            (w.min, w.max)
        }
    };
    let setup = DesignSetup {
        noise,
        workspace: Some(workspace),
        ..DesignSetup::new(model, &arm_limits, sensor).placed(&base, table_top_z)
    };
    ArmSetup {
        setup,
        limit_set,
        source: format!(
            "{source}; VS060 {} limits",
            match limit_set {
                JointLimitSet::Lab => "lab",
                JointLimitSet::Urdf => "URDF",
            }
        ),
        table_top_z,
    }
}

fn base(devices: &ArmDevices, paper_arm: &driver_sim::ArmConfig) -> Pose {
    devices
        .base
        .as_ref()
        .map_or_else(|| paper_arm.base.pose(), |b| b.pose())
}

/// The sensor in the flange: the tool point less the tool's `tcp_in_sensor`, else the paper's
/// 24 mm along the flange z.
fn sensor_from_tool(flange_to_tool: &Pose, devices: &ArmDevices) -> Pose {
    match &devices.tool {
        Some(t) => flange_to_tool * t.tcp_in_sensor.pose().inverse(),
        None => sensor_on_flange_axis(0.024),
    }
}

/// The cell's collision model for planning `role`'s trajectory (see the module's doc).
pub(crate) fn collision_constraint(
    cell: &CellFile,
    role: &str,
) -> Result<CollisionConstraint, String> {
    let simulated = matches!(cell.devices.left.arm, ArmBackend::Sim);
    let sim = match (&cell.sim, simulated) {
        (Some(s), true) => s.clone(),
        _ => SimConfig::paper(),
    };
    let base_of = |devices: &ArmDevices, arm: &driver_sim::ArmConfig| {
        if simulated {
            arm.base.pose()
        } else {
            base(devices, arm)
        }
    };
    let bases = [
        base_of(&cell.devices.left, &sim.left),
        base_of(&cell.devices.right, &sim.right),
    ];
    let tool = ToolGeometry::from_stack(&sim.tool, GripperGeometry::robotiq_2f85())
        .map_err(|e| format!("the tool stack (sim.tool): {e}"))?;
    let section = cell.collision.clone().unwrap_or_default();
    let dir = cell
        .path
        .as_deref()
        .and_then(|p| Path::new(p).parent())
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let vs060 = ArmCollisionModel::vs060();
    let mut model = CellCollisionModel::new();
    for ((name, b), urdf) in [("left", bases[0]), ("right", bases[1])]
        .into_iter()
        .zip([&section.arms.left, &section.arms.right])
    {
        let links = match urdf {
            None => vs060.clone(),
            Some(file) => {
                let arm = cell_assembly::guard::arm_from_urdf(&dir, file)
                    .map_err(|e| format!("collision.arms.{name}: {e}"))?;
                // The trajectory's joints are the VS060's: another arm's links would be placed
                // by other joints.
                if !cell_assembly::guard::same_kinematics(arm.kinematics(), vs060.kinematics()) {
                    return Err(format!(
                        "collision.arms.{name}: {file} does not have the VS060's kinematics, which the excitation is planned for"
                    ));
                }
                arm
            }
        };
        model
            .add_arm(name, b, links, &sim.tool, tool.clone())
            .map_err(|e| format!("arm {name}: {e}"))?;
    }
    let opening = sim
        .gripper
        .initial_width
        .clamp(0.0, GripperGeometry::robotiq_2f85().max_opening);
    for i in 0..2 {
        model
            .set_finger_opening(i, opening)
            .map_err(|e| format!("the fingers: {e}"))?;
    }
    let [x0, x1, y0, y1] = sim.table.extent;
    let top = sim.table.top_z;
    let table = match &section.table {
        Some(t) => FixedObject::aabb(&t.name, t.min, t.max),
        None => FixedObject::aabb("table", [x0, y0, top - 0.05], [x1, y1, top]),
    };
    model
        .set_table(table)
        .map_err(|e| format!("the table (collision.table or sim.table): {e}"))?;
    for o in &section.obstacles {
        model
            .add_obstacle(FixedObject::aabb(&o.name, o.min, o.max))
            .map_err(|e| format!("collision.obstacles `{}`: {e}", o.name))?;
    }
    model
        .add_obstacle(FixedObject {
            name: "stick".into(),
            size: sim.stick.size,
            pose: sim.stick.pose.pose(),
        })
        .map_err(|e| format!("the stick (sim.stick): {e}"))?;
    // The pin's frame is at the centre of one end face, z along its axis into it.
    let pin = &sim.pin;
    model
        .add_obstacle(FixedObject {
            name: "pin".into(),
            size: [2.0 * pin.radius, 2.0 * pin.radius, pin.length],
            pose: pin.pose.pose() * Pose::translation(0.0, 0.0, 0.5 * pin.length),
        })
        .map_err(|e| format!("the pin (sim.pin): {e}"))?;
    // The other arm's rest: where the simulator starts it (its home tool pose, solved).
    let (arm, other, other_side) = match role {
        "left" => (0, 1, Side::Right),
        _ => (1, 0, Side::Left),
    };
    let rest = SimCell::new(sim, 0)
        .map_err(|e| format!("the rest configuration: {e}"))?
        .arm(other_side)
        .joint_state()
        .map_err(|e| format!("the rest configuration: {e}"))?
        .positions;
    CollisionConstraint::new(model, arm, vec![(other, rest)]).map_err(|e| e.to_string())
}
