//! Planning time over seeds: the wall problem of `tests/plan.rs` (one arm) and the crossing
//! problem of `tests/bimanual.rs` (prioritised, two arms), each planned with seeds 0..N; or,
//! with `--problems FILE`, every problem of a `bt-plan-problems-v1` file (`bench_problems`,
//! the file `bench/ompl_compare.py` reads), each with its own parameters.
//!
//! `cargo run --release -p motion-planning --example plan_bench -- [N] [--problems FILE]`

use std::time::Instant;

mod bench_problems;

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

/// Every problem of a problems file, seeds 0..runs.
fn from_file(path: &std::path::Path, runs: u64) -> Result<(), String> {
    for p in bench_problems::load(path)? {
        let scene = p.scene();
        let (mut ms, mut checks) = (Vec::new(), Vec::new());
        for seed in 0..runs {
            let params = PlannerParams {
                seed,
                ..p.params.clone()
            };
            let t = Instant::now();
            let found =
                plan(&scene, &p.start, &p.goal, &params).map_err(|e| format!("{}: {e}", p.name))?;
            ms.push(t.elapsed().as_secs_f64() * 1e3);
            checks.push(found.stats.checks);
        }
        report(
            &format!(
                "{} (RRT-Connect + {} shortcuts)",
                p.name, p.params.shortcut_attempts
            ),
            ms,
            &checks,
        );
    }
    Ok(())
}

fn main() -> Result<(), String> {
    let mut runs: u64 = 50;
    let mut problems = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--problems" {
            problems = Some(args.next().ok_or("--problems needs a FILE")?);
        } else {
            runs = a.parse().map_err(|e| format!("N: {e}"))?;
        }
    }
    if let Some(file) = problems {
        return from_file(std::path::Path::new(&file), runs);
    }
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
