//! The sensitivity of the optimal `d` to the tool, the joint limits and the region, for two
//! VS060s placed as in the paper's cell (bases on the table top, facing +x, along y), at one
//! grid: `cargo run --release -p workspace-analysis --example sensitivity -- [N] [down|sampled] [W]`.
//! The grid convergence is the `convergence` example.

use arm_kinematics::{ArmModel, Pose, ToolStack, Vs060Limits};
use std::time::Instant;
use workspace_analysis::{ArmField, DEFAULT_SMOOTHING, Orientations, TwoArms};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let orientations = if args.get(2).is_some_and(|s| s == "down") {
        Orientations::Down
    } else {
        Orientations::Sampled
    };
    let w: f64 = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SMOOTHING);
    println!("| tool | limits | region | grid | λ | d (m) | J | Ŝ | Û | field s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for tool in ["lab stack", "none"] {
        for limits in [Vs060Limits::Lab, Vs060Limits::Urdf] {
            for region in ["slab", "all"] {
                let mut model = ArmModel::vs060_with_limits(limits);
                if tool != "none" {
                    model = model.with_tool_stack(&ToolStack::lab_default());
                }
                let z = if region == "slab" {
                    (0.0, 0.3)
                } else {
                    (0.0, model.shoulder().z + model.max_reach())
                };
                let (a, b) = (
                    Pose::translation(0.0, 0.521, 0.0),
                    Pose::translation(0.0, -0.521, 0.0),
                );
                let [grid, _] = TwoArms::grids(&model, &a, &model, &b, n, n / 2, z).expect("grids");
                let t = Instant::now();
                let field = ArmField::compute(&model, &grid, orientations, 2).expect("field");
                let took = t.elapsed().as_secs_f64();
                // Identical arms at the same height: B's paired grid is A's.
                let arms = TwoArms::new(&field, &a, &field, &b).expect("placement");
                let opt = arms.optimise(0.0, arms.separation(), w).expect("optimum");
                println!(
                    "| {tool} | {limits:?} | {region} | {n}×{n}×{} | {:.3} | {:.3} | {:.4} | {:.3} | {:.3} | {took:.1} |",
                    n / 2,
                    arms.weight(),
                    opt.at.d,
                    opt.at.objective,
                    opt.at.shared_normalised,
                    opt.at.union_normalised,
                );
            }
        }
    }
}
