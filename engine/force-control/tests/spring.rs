//! The controller against springs of unknown stiffness, 1e3..1e6 N/m: contact from free space,
//! reach 5 N, never beyond the sensor's range, settle within a stated time.

mod common;
use common::*;

const STIFFNESSES: [f64; 5] = [1e3, 1e4, 1e5, 3e5, 1e6];
const HEIGHT: f64 = 0.002; // start 2 mm above the wall
const DURATION: f64 = 3.0;
/// Stated settling budget after the first touch (s): 0.4 s for k >= 1e4 N/m; 1.0 s for
/// 1e3 N/m, where the 5 mm of compression needed for 5 N is covered at the 2 mm/s approach speed
/// until contact (1 N) is detected, then at the 10 mm/s speed limit.
fn settle_budget(k: f64) -> f64 {
    if k < 1e4 { 1.0 } else { 0.4 }
}
/// Stated overshoot budget: peak force (N). The Fz range is 100 N.
const PEAK_BUDGET: f64 = 60.0;

fn check(fig: &RunFigures) {
    assert!(!fig.faulted, "{fig:?}");
    assert!(
        fig.peak_raw < 100.0,
        "raw Fz beyond the sensor range: {fig:?}"
    );
    assert!(fig.peak < PEAK_BUDGET, "peak {} N: {fig:?}", fig.peak);
    let settle = fig.settled - fig.touch;
    assert!(
        settle < settle_budget(fig.stiffness),
        "settled {settle} s after touch: {fig:?}"
    );
    assert!(fig.settled < DURATION - 0.2, "not held for 200 ms: {fig:?}");
    assert!(
        fig.steady_error.abs() < 0.1,
        "steady error {}: {fig:?}",
        fig.steady_error
    );
}

#[test]
fn reaches_5n_on_every_stiffness_10ms_lag() {
    for k in STIFFNESSES {
        check(&run_contact(k, 0.010, HEIGHT, DURATION, 1));
    }
}

#[test]
fn reaches_5n_on_every_stiffness_8ms_and_20ms_lag() {
    for lag in [0.008, 0.020] {
        for k in STIFFNESSES {
            check(&run_contact(k, lag, HEIGHT, DURATION, 2));
        }
    }
}

#[test]
fn deterministic() {
    let a = run_contact(1e5, 0.01, HEIGHT, 1.5, 9);
    let b = run_contact(1e5, 0.01, HEIGHT, 1.5, 9);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// Prints the table of docs/force-control.md:
/// `cargo test -p force-control --release --test spring -- --nocapture spring_table`
#[test]
fn spring_table() {
    println!();
    println!(
        "| k (N/m) | servo lag (ms) | touch (s) | contact detected (s) | settled ±0.5 N (s after touch) | peak force (N) | overshoot (N) | steady error (N) | steady std (N) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for lag in [0.010, 0.020] {
        for k in [1e3, 1e4, 1e5, 1e6] {
            let f = run_contact(k, lag, HEIGHT, DURATION, 1);
            println!(
                "| {:.0e} | {:.0} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2} | {:+.3} | {:.3} |",
                k,
                lag * 1e3,
                f.touch,
                f.contact_detected,
                f.settled - f.touch,
                f.peak,
                f.peak - SETPOINT,
                f.steady_error,
                f.steady_std
            );
        }
    }
    // The impact trade-off: a slower approach on the stiffest wall.
    for v in [0.0005, 0.001] {
        let f = run_contact_with(1e6, 0.010, HEIGHT, 6.0, 1, |t| {
            let mut l = t.limits;
            l.approach_speed[2] = v;
            t.with_limits(l)
        });
        println!(
            "approach {:.1} mm/s, k=1e6, lag 10 ms: touch {:.3} s, settled {:.3} s after touch, peak {:.2} N",
            v * 1e3,
            f.touch,
            f.settled - f.touch,
            f.peak
        );
    }
}
