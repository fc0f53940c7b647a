//! Plans the lab arm's excitation trajectory with the paper's settings and prints the figures:
//! `cargo run --release -p payload-identification --example plan_lab [SEED]`.

use arm_kinematics::{ArmModel, ToolStack, Vs060Limits};
use driver_api::ArmLimits;
use payload_identification::{
    DesignSetup, PlannerSettings, design, nominal_payload, plan, sensor_on_flange_axis,
};

fn main() {
    let seed = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let model =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let setup = DesignSetup::new(
        model,
        &ArmLimits::denso_vs060_lab(),
        sensor_on_flange_axis(0.024),
    );
    let start = std::time::Instant::now();
    let out = match plan(&setup, &PlannerSettings::paper(seed)) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let took = start.elapsed();
    let m = design::information(&setup, &out.best, setup.samples);
    let r = design::report(
        &m,
        setup.samples,
        out.best.period(),
        1000.0,
        &nominal_payload(),
    );
    println!(
        "seed {seed}: {} evaluations in {:.2} s; log det {:.3} (start {:.3}); cond {:.2} scaled, {:.3e} raw",
        out.evaluations,
        took.as_secs_f64(),
        out.best_evaluation.log_det,
        out.initial_evaluation.log_det,
        r.condition_scaled,
        r.condition_raw
    );
    println!(
        "restarts: {:?}",
        out.restart_bests
            .iter()
            .map(|e| e.log_det)
            .collect::<Vec<_>>()
    );
    for e in &r.errors {
        println!(
            "{:8} nominal {:+.4e} std {:.3e} rel {:?}",
            e.name, e.nominal, e.std_error, e.relative
        );
    }
    let u = design::usage(&setup, &out.best, 4 * setup.samples);
    println!(
        "speed {:.3?}\nacc {:.3?}\nheights {:.3} {:.3}, sensor speed {:.3}",
        u.max_speed.as_slice(),
        u.max_acceleration.as_slice(),
        u.min_flange_height,
        u.min_tool_height,
        u.max_sensor_speed
    );
}
