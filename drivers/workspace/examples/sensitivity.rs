//! The sensitivity of the optimal `d` to the tool, the joint limits, the region and the grid,
//! for two VS060s placed as in the paper's cell (bases on the table top, facing +x, along y):
//! `cargo run --release -p workspace-analysis --example sensitivity -- [N] [down|sampled] [LO] [first]`.

use arm_kinematics::{ArmModel, Pose, ToolStack, Vs060Limits};
use std::time::Instant;
use workspace_analysis::{ArmField, GridSpec, Orientations, TwoArms};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(30);
    let orientations = if args.get(2).is_some_and(|s| s == "down") {
        Orientations::Down
    } else {
        Orientations::Sampled
    };
    let lo: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // `first`: only the paper's lab cell (lab stack, lab limits, slab).
    let only_first = args.get(4).is_some_and(|s| s == "first");
    println!(
        "| tool | limits | region | grid | λ | d (m) | J | Ŝ | Û | local maxima of the scan (d: J) | field s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for tool in ["lab stack", "none"] {
        for limits in [Vs060Limits::Lab, Vs060Limits::Urdf] {
            for region in ["slab", "all"] {
                for grid_n in [n, n * 3 / 2] {
                    if only_first
                        && (tool != "lab stack" || limits != Vs060Limits::Lab || region != "slab")
                    {
                        continue;
                    }
                    let mut model = ArmModel::vs060_with_limits(limits);
                    if tool != "none" {
                        model = model.with_tool_stack(&ToolStack::lab_default());
                    }
                    let z = if region == "slab" {
                        (0.0, 0.3)
                    } else {
                        (0.0, model.shoulder().z + model.max_reach())
                    };
                    let grid = GridSpec {
                        n: grid_n,
                        nz: grid_n / 2,
                        z_range: z,
                    };
                    let t = Instant::now();
                    let field = ArmField::compute(&model, &grid, orientations, 2).expect("field");
                    let took = t.elapsed().as_secs_f64();
                    let a = Pose::translation(0.0, 0.521, 0.0);
                    let b = Pose::translation(0.0, -0.521, 0.0);
                    let arms = TwoArms::new(&field, &a, &field, &b).expect("placement");
                    let opt = arms
                        .optimise(lo, arms.separation(), 121, 1e-4)
                        .expect("optimum");
                    let c = &opt.curve;
                    let maxima: Vec<String> = (1..c.len() - 1)
                        .filter(|&i| {
                            c[i].objective > c[i - 1].objective
                                && c[i].objective >= c[i + 1].objective
                        })
                        .map(|i| format!("{:.2}: {:.4}", c[i].d, c[i].objective))
                        .collect();
                    println!(
                        "| {tool} | {:?} | {region} | {grid_n}×{grid_n}×{} | {:.3} | {:.3} | {:.4} | {:.3} | {:.3} | {} | {took:.1} |",
                        limits,
                        grid_n / 2,
                        arms.weight(),
                        opt.at.d,
                        opt.at.objective,
                        opt.at.shared_normalised,
                        opt.at.union_normalised,
                        maxima.join(", ")
                    );
                }
            }
        }
    }
}
