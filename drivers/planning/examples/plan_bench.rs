//! Planning time over seeds: the wall problem of `tests/plan.rs` (one arm) and the crossing
//! problem of `tests/bimanual.rs` (prioritised, two arms), each planned with seeds 0..N.
//!
//! `cargo run --release -p motion-planning --example plan_bench -- [N]`

use std::time::Instant;

use arm_collision::{CellCollisionModel, FixedObject};
use arm_kinematics::{JointVector, Pose};
use motion_planning::{ArmScene, PlannerParams, plan, plan_prioritised};
use nalgebra::{Translation3, UnitQuaternion};

fn at(x: f64, y: f64, z: f64, roll: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
    )
}

fn solve(cell: &CellCollisionModel, arm: usize, target: Pose) -> Result<JointVector, String> {
    let home = cell.paper_home().map_err(|e| e.to_string())?;
    cell.inverse_kinematics(arm, &target, &home)
        .map_err(|e| e.to_string())
}

fn report(name: &str, mut ms: Vec<f64>, checks: &[usize]) {
    ms.sort_by(f64::total_cmp);
    let pick = |p: f64| ms[((ms.len() - 1) as f64 * p).round() as usize];
    let mean_checks = checks.iter().sum::<usize>() as f64 / checks.len() as f64;
    println!(
        "{name}: {} runs, median {:.1} ms, p95 {:.1} ms, max {:.1} ms, mean {:.0} state checks",
        ms.len(),
        pick(0.5),
        pick(0.95),
        ms[ms.len() - 1],
        mean_checks
    );
}

fn main() -> Result<(), String> {
    let runs: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("N: {e}"))?,
        None => 50,
    };
    let pi = std::f64::consts::PI;
    let half = std::f64::consts::FRAC_PI_2;
    let y = 0.521;

    let mut wall = CellCollisionModel::paper();
    let start = solve(&wall, 0, at(0.40, y + 0.20, 0.15, pi))?;
    let goal = solve(&wall, 0, at(0.40, y - 0.20, 0.15, pi))?;
    wall.add_obstacle(FixedObject::aabb(
        "wall",
        [0.25, y - 0.03, 0.0],
        [0.60, y + 0.03, 0.30],
    ))
    .map_err(|e| e.to_string())?;
    let scene = ArmScene::new(&wall, 0, Vec::new()).map_err(|e| e.to_string())?;
    let (mut ms, mut checks) = (Vec::new(), Vec::new());
    for seed in 0..runs {
        let params = PlannerParams {
            seed,
            ..PlannerParams::default()
        };
        let t = Instant::now();
        let p = plan(&scene, &start, &goal, &params).map_err(|e| e.to_string())?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        checks.push(p.stats.checks);
    }
    report("wall, one arm (RRT-Connect + 200 shortcuts)", ms, &checks);

    let cell = CellCollisionModel::paper();
    let l0 = solve(&cell, 0, at(0.30, 0.0, 0.15, half))?;
    let l1 = solve(&cell, 0, at(0.40, 0.0, 0.45, half))?;
    let r0 = solve(&cell, 1, at(0.30, 0.0, 0.45, -half))?;
    let r1 = solve(&cell, 1, at(0.40, 0.0, 0.15, -half))?;
    let (mut ms, mut checks) = (Vec::new(), Vec::new());
    for seed in 0..runs {
        let params = PlannerParams {
            seed,
            ..PlannerParams::default()
        };
        let t = Instant::now();
        let p = plan_prioritised(&cell, (0, l0, l1), (1, r0, r1), &params)
            .map_err(|e| e.to_string())?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        checks.push(p.first_stats.checks + p.second_stats.checks);
    }
    report("crossing, two arms (prioritised, space-time)", ms, &checks);
    Ok(())
}
