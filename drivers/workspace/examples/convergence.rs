//! `d` against the grid (issue 13 §5: stable to ±1 cm when the grid is refined), for two
//! VS060s placed as in the paper's cell: for each grid, the smoothed optimum at several
//! half-widths `w`, the plain argmax of the lattice values, and the times.
//!
//! `cargo run --release -p workspace-analysis --example convergence -- [lab|urdf] [slab|all] [sampled|down|hemisphereK] N1,N2,...`

use arm_kinematics::{ArmModel, Pose, ToolStack, Vs060Limits};
use std::time::Instant;
use workspace_analysis::{ArmField, Orientations, TwoArms};

const WIDTHS: [f64; 4] = [0.05, 0.1, 0.15, 0.2];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let limits = if args.get(1).is_some_and(|s| s == "urdf") {
        Vs060Limits::Urdf
    } else {
        Vs060Limits::Lab
    };
    let region = args.get(2).map_or("slab", |s| s.as_str());
    let orientations = match args.get(3).map(|s| s.as_str()) {
        Some("down") => Orientations::Down,
        Some(s) if s.starts_with("hemisphere") => Orientations::Hemisphere(
            s.trim_start_matches("hemisphere")
                .parse()
                .expect("hemisphereK"),
        ),
        _ => Orientations::Sampled,
    };
    let grids: Vec<usize> = args
        .get(4)
        .map_or("20,24,30,36,45,60,90", |s| s.as_str())
        .split(',')
        .map(|s| s.parse().expect("a grid size"))
        .collect();
    let model = ArmModel::vs060_with_limits(limits).with_tool_stack(&ToolStack::lab_default());
    let z = if region == "all" {
        (0.0, model.shoulder().z + model.max_reach())
    } else {
        (0.0, 0.3)
    };
    let (a, b) = (
        Pose::translation(0.0, 0.521, 0.0),
        Pose::translation(0.0, -0.521, 0.0),
    );
    println!(
        "{limits:?} limits, lab tool stack, {region}, {} orientations ({})",
        orientations.name(),
        orientations.rotations().len()
    );
    let ws: Vec<String> = WIDTHS.iter().map(|w| format!("d, w = {w} m")).collect();
    println!(
        "| grid | h (m) | {} | lattice argmax | field s | optimise s |",
        ws.join(" | ")
    );
    println!("|---|---|{}---|---|---|", "---|".repeat(WIDTHS.len()));
    for n in grids {
        let [grid, _] = TwoArms::grids(&model, &a, &model, &b, n, n / 2, z).expect("grids");
        let t = Instant::now();
        let field = ArmField::compute(&model, &grid, orientations, 2).expect("field");
        let field_s = t.elapsed().as_secs_f64();
        let arms = TwoArms::new(&field, &a, &field, &b).expect("placement");
        let t = Instant::now();
        let mut ds = Vec::new();
        let mut argmax = 0.0;
        for (i, w) in WIDTHS.iter().enumerate() {
            let opt = arms.optimise(0.0, arms.separation(), *w).expect("optimum");
            if i == 0 {
                argmax = opt
                    .curve
                    .iter()
                    .max_by(|x, y| x.objective.total_cmp(&y.objective))
                    .map_or(0.0, |t| t.d);
            }
            ds.push(format!(
                "{:.4}{}",
                opt.at.d,
                if opt.converged_grid() { "" } else { "*" }
            ));
        }
        let opt_s = t.elapsed().as_secs_f64() / WIDTHS.len() as f64;
        println!(
            "| {n}×{n}×{} | {:.4} | {} | {argmax:.3} | {field_s:.2} | {opt_s:.3} |",
            n / 2,
            arms.step(),
            ds.join(" | ")
        );
    }
}
