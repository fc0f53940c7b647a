//! Writes a few joint-space paths, with our TOPP-RA durations, as JSON for
//! `tools/toppra_check.py` (the cross-check against the `toppra` Python package).
//!
//! `cargo run --release -p motion-planning --example toppra_export -- OUT.json [STAGES]`
//!
//! The paths: the planner's smoothed detour around a wall (the test problem of
//! `tests/plan.rs`), a straight line, and seeded random polylines within the VS060 limits.

use std::time::Instant;

use arm_collision::{CellCollisionModel, FixedObject};
use arm_kinematics::{ArmModel, JointVector, Pose};
use motion_planning::{ArmScene, CubicSpline, PlannerParams, plan, toppra};
use nalgebra::{Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};

fn down_at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    )
}

fn wall_path() -> Result<Vec<JointVector>, String> {
    let mut cell = CellCollisionModel::paper();
    let y = 0.521;
    let home = cell.paper_home().map_err(|e| e.to_string())?;
    let start = cell
        .inverse_kinematics(0, &down_at(0.40, y + 0.20, 0.15), &home)
        .map_err(|e| e.to_string())?;
    let goal = cell
        .inverse_kinematics(0, &down_at(0.40, y - 0.20, 0.15), &home)
        .map_err(|e| e.to_string())?;
    cell.add_obstacle(FixedObject::aabb(
        "wall",
        [0.25, y - 0.03, 0.0],
        [0.60, y + 0.03, 0.30],
    ))
    .map_err(|e| e.to_string())?;
    let scene = ArmScene::new(&cell, 0, Vec::new()).map_err(|e| e.to_string())?;
    Ok(plan(&scene, &start, &goal, &PlannerParams::default())
        .map_err(|e| e.to_string())?
        .path)
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .ok_or("usage: toppra_export OUT.json [STAGES]")?;
    let stages: usize = match args.next() {
        Some(s) => s.parse().map_err(|e| format!("STAGES: {e}"))?,
        None => 1000,
    };
    let limits = *ArmModel::vs060().limits();
    let mut paths: Vec<(String, Vec<JointVector>)> = vec![
        ("wall detour (planner, smoothed)".into(), wall_path()?),
        (
            "straight line".into(),
            vec![
                JointVector::zeros(),
                JointVector::new(1.0, -0.5, 0.8, 0.0, 0.3, 2.0),
            ],
        ),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    for k in 0..4 {
        let n = 3 + 2 * k;
        let mut q = JointVector::zeros();
        let mut p = vec![q];
        for _ in 1..n {
            q = JointVector::from_fn(|i, _| {
                (q[i] + rng.random_range(-1.0..1.0)).clamp(limits[i].lower, limits[i].upper)
            });
            p.push(q);
        }
        paths.push((format!("random polyline {n} waypoints"), p));
    }
    let mut records = Vec::new();
    for (name, path) in &paths {
        let spline = CubicSpline::natural(path).map_err(|e| e.to_string())?;
        let started = Instant::now();
        let timing = toppra(&spline, &limits, 1.0, stages).map_err(|e| e.to_string())?;
        let micros = started.elapsed().as_secs_f64() * 1e6;
        println!(
            "{name}: {} waypoints, length {:.4} rad, duration {:.6} s ({micros:.0} µs)",
            spline.waypoints().len(),
            spline.length(),
            timing.duration()
        );
        records.push(serde_json::json!({
            "name": name,
            "waypoints": spline.waypoints().iter().map(|q| q.as_slice().to_vec()).collect::<Vec<_>>(),
            "knots": spline.knots(),
            "velocity": limits.iter().map(|l| l.velocity).collect::<Vec<_>>(),
            "acceleration": limits.iter().map(|l| l.acceleration).collect::<Vec<_>>(),
            "stages": stages,
            "duration": timing.duration(),
            "micros": micros,
        }));
    }
    let text = serde_json::to_string_pretty(&records).map_err(|e| e.to_string())?;
    std::fs::write(&out, text).map_err(|e| format!("{out}: {e}"))?;
    println!("wrote {} paths to {out}", records.len());
    Ok(())
}
