//! Tools for `bt-plan-problems-v1` files (`bench_problems`, `docs/benchmarks.md`):
//!
//! - `resolve IN [OUT]`: solves every tool pose (`start_pose`, `goal_pose`, `other_arm_pose`)
//!   by IK from the paper's home, as `plan_bench` does, and writes the file with the joints
//!   beside the poses (to OUT, or stdout), so that a benchmark's problems stay the same
//!   joints whatever later changes the IK.
//! - `show IN`: each problem's ends (joints and tool poses), whether they are free, and
//!   whether the straight joint-space line between them is.
//!
//! `cargo run --release -p motion-planning --example plan_problems -- resolve IN [OUT]`

mod bench_problems;

use std::path::Path;

use motion_planning::{Validity, edge_free};

fn show(path: &Path) -> Result<(), String> {
    for p in bench_problems::load(path)? {
        let scene = p.scene();
        let arm = &p.cell.arms()[p.arm];
        println!(
            "{} (arm {}, step {} rad, resolution {} rad)",
            p.name, p.arm, p.params.step, p.params.resolution
        );
        for (which, q) in [("start", &p.start), ("goal", &p.goal)] {
            let pose = arm.tool_pose_world(q);
            let (r, pi, y) = pose.rotation.euler_angles();
            let t = pose.translation.vector;
            println!(
                "  {which}: q {:?}\n    tool [{:.4}, {:.4}, {:.4}, {r:.4}, {pi:.4}, {y:.4}], {}",
                q.as_slice(),
                t.x,
                t.y,
                t.z,
                scene.explain(q)
            );
        }
        let mut n = 0;
        let free = edge_free(&scene, &p.start, &p.goal, p.params.resolution, &mut n);
        println!(
            "  straight line: {} ({n} state checks)",
            if free { "free" } else { "blocked" }
        );
    }
    Ok(())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: plan_problems resolve IN [OUT] | show IN";
    match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["resolve", input, ref rest @ ..] if rest.len() <= 1 => {
            let spec = bench_problems::read_spec(Path::new(input))?;
            let text = bench_problems::resolved_json(&spec)?;
            match rest.first() {
                Some(out) => std::fs::write(out, text).map_err(|e| format!("writing {out}: {e}")),
                None => {
                    print!("{text}");
                    Ok(())
                }
            }
        }
        ["show", input] => show(Path::new(input)),
        _ => Err(usage.into()),
    }
}
