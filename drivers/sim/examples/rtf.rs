//! Real-time factor and step cost: `cargo run --release -p driver-sim --example rtf`.
//!
//! Runs a trial-shaped script on one thread: both arms move in free space (approach moves),
//! then the left arm holds the pin in force-controlled contact with the stick and slides it
//! (the exploration), and measures wall time per simulated time.

use driver_api::CartesianProfile;
use driver_sim::scenario::*;
use driver_sim::*;
use nalgebra::Vector3;
use std::time::{Duration, Instant};

fn main() {
    // 1. Idle cell: cost of one 1 ms period with nothing moving.
    let cell = SimCell::paper(1);
    let t = Instant::now();
    cell.advance(Duration::from_secs(20));
    let idle = t.elapsed().as_secs_f64() / 20_000.0;

    // 2. Free-space motion of both arms.
    let cell = SimCell::paper(1);
    let mut arms = [cell.boxed_arm(Side::Left), cell.boxed_arm(Side::Right)];
    let t = Instant::now();
    let mut sim = 0.0;
    for k in 0..10 {
        for arm in arms.iter_mut() {
            let mut p = arm.tool_pose().unwrap();
            p.translation.vector += Vector3::new(
                0.0,
                if k % 2 == 0 { 0.15 } else { -0.15 },
                0.05 * (1.0 - 2.0 * (k % 2) as f64),
            );
            arm.move_cartesian(&p, &CartesianProfile::with_speed(&arm.limits(), 0.25))
                .unwrap();
        }
        cell.advance(Duration::from_secs(2));
        sim += 2.0;
    }
    let free = t.elapsed().as_secs_f64() / (sim * 1000.0);

    // 3. Contact: force-controlled sliding of the pin on the stick (both rings near the top).
    let cell = insertion_cell(1);
    let hole = cell.hole_position(1).unwrap();
    let start = tool_for_tip(&cell, hole + Vector3::new(-0.03, 0.0, 0.003));
    let mut s = ForceSlide::new(cell.clone(), start);
    s.move_to_start();
    for _ in 0..1000 {
        s.tick(3.0, Vector3::zeros());
    }
    let sub0 = cell.substeps();
    let t = Instant::now();
    let n = 4000;
    for _ in 0..n {
        s.tick(3.0, Vector3::new(0.006e-3, 0.0, 0.0));
    }
    let contact = t.elapsed().as_secs_f64() / n as f64;
    let subs = (cell.substeps() - sub0) as f64 / n as f64;

    // A trial shaped like the paper's Table II: ~40 s of arm motion, ~40 s of contact, 3 s idle.
    let trial = 40.0 * free + 40.0 * contact + 3.0 * idle;
    println!("cost of one 1 ms period (release, one thread):");
    println!("  idle cell                        {:8.2} µs", idle * 1e6);
    println!("  both arms moving (free space)    {:8.2} µs", free * 1e6);
    println!(
        "  pin sliding on the stick (3 N)   {:8.2} µs  ({subs:.1} substeps/period, incl. the scenario's IK servo)",
        contact * 1e6
    );
    println!("real-time factor:");
    println!(
        "  free motion {:8.0}x   contact {:8.0}x   trial-shaped (40 s motion + 40 s contact + 3 s idle) {:8.0}x",
        1e-3 / free,
        1e-3 / contact,
        83.0 / (trial * 1000.0)
    );
    let _ = arms[0].limits();
}
