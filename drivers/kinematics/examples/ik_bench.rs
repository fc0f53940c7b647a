//! IK benchmark: success rate and time per solve over random reachable poses.
//!
//! `cargo run --release -p arm-kinematics --example ik_bench -- [N] [SEED]`

use std::time::Instant;

use arm_kinematics::{ArmModel, IkParams, JointVector, ToolStack};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let model = ArmModel::vs060().with_tool_stack(&ToolStack::lab_default());

    // Reachable, non-singular targets: q uniform within the limits (0.05 rad margin),
    // |q5| > 0.15 rad and w > 1e-3.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut samples = Vec::with_capacity(n);
    while samples.len() < n {
        let q = JointVector::from_fn(|i, _| {
            let l = model.limits()[i];
            rng.random_range((l.lower + 0.05)..(l.upper - 0.05))
        });
        if q[4].abs() > 0.15 && model.manipulability(&q) > 1e-3 {
            let noise = JointVector::from_fn(|_, _| rng.random_range(-1.0..1.0));
            samples.push((q, model.tool_pose(&q), noise));
        }
    }

    println!("VS060 + lab tool stack, {n} random reachable poses, seed {seed}");
    let t0 = Instant::now();
    let mut acc = 0.0;
    for (q, _, _) in &samples {
        acc += model.tool_pose(q).translation.x;
    }
    let fk = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
    let t0 = Instant::now();
    for (q, _, _) in &samples {
        acc += model.jacobian(q)[(0, 0)];
    }
    let jac = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
    println!("tool_pose {fk:.0} ns, jacobian {jac:.0} ns per call (checksum {acc:.3})");
    println!(
        "{:<34} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "seed strategy", "success", "mean µs", "p99 µs", "iters", "attempts"
    );
    let strategies: [(&str, Option<f64>, u32); 6] = [
        ("perturbed ±0.1 rad, no restarts", Some(0.1), 0),
        ("perturbed ±0.3 rad, no restarts", Some(0.3), 0),
        ("perturbed ±0.3 rad, 8 restarts", Some(0.3), 8),
        ("perturbed ±1.0 rad, 8 restarts", Some(1.0), 8),
        ("mid-range seed, 8 restarts", None, 8),
        ("mid-range seed, 32 restarts", None, 32),
    ];
    for (name, perturb, restarts) in strategies {
        let params = IkParams {
            restarts,
            ..IkParams::default()
        };
        let mut ok = 0usize;
        let mut iters = 0u64;
        let mut attempts = 0u64;
        let mut times = Vec::with_capacity(n);
        for (q, target, noise) in &samples {
            let seed_q = match perturb {
                Some(s) => q + noise * s,
                None => model.mid_configuration(),
            };
            let t0 = Instant::now();
            let r = model.inverse_kinematics(target, &seed_q, &params);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            if let Ok(sol) = r {
                let p = model.tool_pose(&sol.q);
                assert!((p.translation.vector - target.translation.vector).norm() < 1e-6);
                ok += 1;
                iters += u64::from(sol.iterations);
                attempts += u64::from(sol.attempts);
            }
        }
        let mean = times.iter().sum::<f64>() / n as f64;
        times.sort_by(f64::total_cmp);
        let p99 = times[(n * 99 / 100).min(n - 1)];
        println!(
            "{:<34} {:>8.2}% {:>9.1} {:>9.1} {:>9.1} {:>9.2}",
            name,
            100.0 * ok as f64 / n as f64,
            mean,
            p99,
            iters as f64 / ok.max(1) as f64,
            attempts as f64 / ok.max(1) as f64
        );
    }
}
