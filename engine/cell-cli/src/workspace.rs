//! `bt-cell workspace CELL.yaml`: the paper's workspace optimisation (III-B, issue 13 §5) for
//! the cell's two arms (`workspace-analysis`).
//!
//! The arms as the cell file gives them: a `sim` arm from the `sim` section over the paper's
//! cell (its tool stack, base, `lab_wrist_limits`, table top), a `bcap` arm its
//! `flange_to_tcp` with the lab's limits, a `mock` arm the paper's lab arm; bases from
//! `devices.ROLE.base`, else the paper's.

use anyhow::{Context as _, bail};
use arm_kinematics::{ArmModel, Pose, ToolStack, Vs060Limits};
use cell_assembly::{ArmBackend, ArmDevices, CellFile};
use driver_sim::SimConfig;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;
use workspace_analysis::{ArmField, Orientations, TwoArms, svg};

/// The table-top slab's height above the table, m.
pub const SLAB_HEIGHT: f64 = 0.3;

#[derive(Debug)]
pub struct WorkspaceRequest<'a> {
    pub cell: &'a Path,
    pub grid: usize,
    pub region: Region,
    pub orientations: Orientations,
    /// The half-width of `J`'s smoothing in `d`, m.
    pub smoothing: f64,
    pub svg: Option<&'a Path>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Region {
    /// 0 < z < 0.3 m above the table top.
    Slab,
    /// Everything above the table top within the arms' reach.
    All,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OrientationChoice {
    /// The tool pointing down (4 spins about it).
    Down,
    /// 9 approach directions (down, 45° and 90° from down towards ±x, ±y), 4 spins each.
    Sampled,
}

struct Arm {
    model: ArmModel,
    base: Pose,
    source: String,
}

pub fn workspace_command(req: &WorkspaceRequest) -> anyhow::Result<ExitCode> {
    let cell = crate::load(req.cell)?;
    let paper = SimConfig::paper();
    let table_top = cell.sim.as_ref().unwrap_or(&paper).table.top_z;
    let left = arm(&cell, "left", &cell.devices.left)?;
    let right = arm(&cell, "right", &cell.devices.right)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // The region in world heights, the same layers for both arms (paired grids).
    let top = |a: &Arm| a.base.translation.z + a.model.shoulder().z + a.model.max_reach();
    for (role, a) in [("left", &left), ("right", &right)] {
        if top(a) <= table_top {
            bail!("arm `{role}`: its reach ends below the table top");
        }
    }
    let world_z = (
        table_top,
        match req.region {
            Region::Slab => table_top + SLAB_HEIGHT,
            Region::All => top(&left).max(top(&right)),
        },
    );
    let grids = TwoArms::grids(
        &left.model,
        &left.base,
        &right.model,
        &right.base,
        req.grid,
        (req.grid / 2).max(1),
        world_z,
    )
    .context("the arms' placement")?;
    let started = Instant::now();
    let mut fields = Vec::new();
    for ((role, a), grid) in [("left", &left), ("right", &right)].into_iter().zip(&grids) {
        out!("arm `{role}`: {}", a.source);
        let field = ArmField::compute(&a.model, grid, req.orientations, threads)
            .with_context(|| format!("arm `{role}`"))?;
        fields.push(field);
    }
    let fields_took = started.elapsed();
    let arms = TwoArms::new(&fields[0], &left.base, &fields[1], &right.base)
        .context("the arms' placement")?;
    let (lo, hi) = (0.0, arms.separation());
    let started = Instant::now();
    let opt = arms.optimise(lo, hi, req.smoothing)?;
    let opt_took = started.elapsed();
    let f = &fields[0];
    out!(
        "grid: {} × {} × {} per arm ({:.3} × {:.3} × {:.3} m cells), region {} ({}), orientations {} ({} per position); fields in {:.2} s on {} threads",
        f.dims[0],
        f.dims[1],
        f.dims[2],
        f.spacing.x,
        f.spacing.y,
        f.spacing.z,
        match req.region {
            Region::Slab => "slab",
            Region::All => "all",
        },
        match req.region {
            Region::Slab => format!("{SLAB_HEIGHT} m above the table top z = {table_top:.3} m"),
            Region::All => format!("above the table top z = {table_top:.3} m"),
        },
        req.orientations.name(),
        req.orientations.rotations().len(),
        fields_took.as_secs_f64(),
        threads
    );
    for (role, field) in [("left", &fields[0]), ("right", &fields[1])] {
        let reachable = field.values.iter().filter(|v| v.reachability > 0.0).count();
        let volume: f64 =
            field.values.iter().map(|v| v.reachability).sum::<f64>() * field.cell_volume();
        out!(
            "  {role}: {reachable} of {} positions reachable, reachability-weighted volume {volume:.3} m³, largest w/P {:.4e}",
            field.values.len(),
            field.max_quality()
        );
    }
    let at = &opt.at;
    let (l0, l1) = (opt.lattice_at(lo), opt.lattice_at(hi));
    out!(
        "objective J(d) = λ·Ŝ + (1 − λ)·Û, λ = {:.3} (docs/kinematics.md, \"Workspace optimisation\"); exact at d = m·{:.4} m (the grids' spacing), smoothed over ±{:.3} m; d searched over [{lo:.3}, {hi:.3}] m ({} lattice values, {} evaluations, {:.2} s)",
        arms.weight(),
        opt.step,
        opt.smoothing,
        opt.curve.len(),
        opt.evaluations,
        opt_took.as_secs_f64()
    );
    out!(
        "  at the optimum (smoothed): J = {:.4}, shared quality Ŝ = {:.3}, union Û = {:.3}, intersection volume {:.3} m³; J = {:.4} at d = {:.3} m and {:.4} at d = {:.3} m{}",
        at.objective,
        at.shared_normalised,
        at.union_normalised,
        at.intersection_reachability,
        l0.objective,
        l0.d,
        l1.objective,
        l1.d,
        if opt.interior {
            ""
        } else {
            " (the best scan point is at an end of the range)"
        }
    );
    if !opt.converged_grid() {
        out!(
            "  note: the grid's spacing {:.3} m is coarse against the smoothing ±{:.3} m (converged from spacing ≤ 0.6 × the half-width, docs/kinematics.md): refine --grid for a d stable to 1 cm",
            opt.step,
            opt.smoothing
        );
    }
    out!("d = {:.3} m", at.d);
    if let Some(path) = req.svg {
        let title = format!(
            "Normalised reachability at d = {:.3} m ({} region, {} orientations, {}×{}×{} grid)",
            at.d,
            match req.region {
                Region::Slab => "slab",
                Region::All => "whole",
            },
            req.orientations.name(),
            f.dims[0],
            f.dims[1],
            f.dims[2]
        );
        let text = svg::reachability_svg(&arms, at.d, ["left", "right"], &title);
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("error: writing {}: {e}", path.display());
            return Ok(ExitCode::from(1));
        }
        out!("figure: {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn arm(cell: &CellFile, role: &str, devices: &ArmDevices) -> anyhow::Result<Arm> {
    let paper = SimConfig::paper();
    let sim = cell.sim.as_ref().unwrap_or(&paper);
    let sim_arm = if role == "left" {
        &sim.left
    } else {
        &sim.right
    };
    let paper_arm = if role == "left" {
        &paper.left
    } else {
        &paper.right
    };
    let placed = |fallback: &driver_sim::ArmConfig| {
        devices
            .base
            .as_ref()
            .map_or_else(|| fallback.base.pose(), |b| b.pose())
    };
    let (model, base, source) = match &devices.arm {
        ArmBackend::Sim => {
            let limits = if sim_arm.lab_wrist_limits {
                Vs060Limits::Lab
            } else {
                Vs060Limits::Urdf
            };
            (
                ArmModel::vs060_with_limits(limits).with_tool_stack(&sim.tool),
                sim_arm.base.pose(),
                format!(
                    "simulated VS060, {limits:?} limits, tool stack {:.3} m (the cell's sim section over the paper's)",
                    sim.tool.transform().translation.vector.norm()
                ),
            )
        }
        ArmBackend::Bcap(s) => (
            ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool(*s.model().tool()),
            placed(paper_arm),
            "RC8 over b-CAP: its flange_to_tcp, the lab's limits".to_string(),
        ),
        ArmBackend::Mock => (
            ArmModel::vs060_with_limits(Vs060Limits::Lab)
                .with_tool_stack(&ToolStack::lab_default()),
            placed(paper_arm),
            "mock: the paper's lab arm (lab limits, lab tool stack)".to_string(),
        ),
    };
    let t = base.translation.vector;
    Ok(Arm {
        model,
        base,
        source: format!("{source}; base at ({:.3}, {:.3}, {:.3}) m", t.x, t.y, t.z),
    })
}
