use arm_kinematics::{ArmModel, JointLimits, JointVector};
use motion_planning::{CubicSpline, TimingError, toppra, toppra_with, trapezoidal_duration};
use rand::{Rng, SeedableRng};

fn limits() -> [JointLimits; 6] {
    *ArmModel::vs060().limits()
}

/// Seeded random polylines of 3 to 8 waypoints within the limits, consecutive waypoints up to
/// 1 rad apart per joint.
fn random_paths(count: usize, seed: u64) -> Vec<Vec<JointVector>> {
    let l = limits();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let n = rng.random_range(3..=8);
            let mut q =
                JointVector::from_fn(|i, _| rng.random_range(l[i].lower * 0.5..l[i].upper * 0.5));
            let mut path = vec![q];
            for _ in 1..n {
                q = JointVector::from_fn(|i, _| {
                    (q[i] + rng.random_range(-1.0..1.0)).clamp(l[i].lower, l[i].upper)
                });
                path.push(q);
            }
            path
        })
        .collect()
}

#[test]
fn the_spline_passes_through_the_waypoints_and_its_derivatives_are_consistent() {
    for path in random_paths(20, 1) {
        let spline = CubicSpline::natural(&path).unwrap();
        for (k, q) in spline.knots().iter().zip(&path) {
            assert!((spline.eval(*k).0 - q).amax() < 1e-12);
        }
        let h = 1e-6;
        for k in 1..50 {
            let s = spline.length() * k as f64 / 50.0;
            let (_, d, dd) = spline.eval(s);
            let fd = (spline.eval(s + h).0 - spline.eval(s - h).0) / (2.0 * h);
            let fdd = (spline.eval(s + h).1 - spline.eval(s - h).1) / (2.0 * h);
            assert!((d - fd).amax() < 1e-6, "{s}");
            assert!((dd - fdd).amax() < 1e-5 * (1.0 + dd.amax()), "{s}");
        }
        // Natural ends.
        assert!(spline.eval(0.0).2.amax() < 1e-12);
        assert!(spline.eval(spline.length()).2.amax() < 1e-9);
    }
}

/// The largest |q̇|/v and |q̈|/a over the trajectory sampled at 1 kHz.
fn worst_ratios(path: &[JointVector], stages: usize) -> (f64, f64, f64) {
    let l = limits();
    let spline = CubicSpline::natural(path).unwrap();
    let timing = toppra(&spline, &l, 1.0, stages).unwrap();
    let (mut v, mut a) = (0.0f64, 0.0f64);
    let steps = (timing.duration() / 1e-3).ceil() as usize;
    for k in 0..=steps {
        let s = timing.sample(&spline, k as f64 * 1e-3);
        for (j, lj) in l.iter().enumerate() {
            v = v.max(s.qd[j].abs() / lj.velocity);
            a = a.max(s.qdd[j].abs() / lj.acceleration);
        }
    }
    (v, a, timing.duration())
}

/// Sampled at 1 kHz, no joint exceeds its velocity limit by more than 0.5 % or its acceleration
/// limit by more than 2 % (the limits hold exactly at the grid points; between them ṡ² is
/// linear in s while the bounds curve, and s̈ jumps at the grid points).
#[test]
fn toppra_keeps_within_the_limits() {
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for path in random_paths(30, 2) {
        let (v, a, _) = worst_ratios(&path, 400);
        worst_v = worst_v.max(v);
        worst_a = worst_a.max(a);
    }
    println!(
        "worst |qd|/v = {worst_v:.5}, |qdd|/a = {worst_a:.5} over 30 paths, 400 stages, 1 kHz"
    );
    assert!(worst_v <= 1.005, "{worst_v}");
    assert!(worst_a <= 1.02, "{worst_a}");
    // And time-optimal in the sense that matters: some joint is at a limit most of the time.
    assert!(worst_v > 0.99 || worst_a > 0.99);
}

#[test]
fn toppra_beats_stopping_at_every_waypoint_and_matches_the_trapezoid_on_a_line() {
    let l = limits();
    let vmax = JointVector::from_fn(|j, _| l[j].velocity);
    let amax = JointVector::from_fn(|j, _| l[j].acceleration);
    let mut ratios = Vec::new();
    for path in random_paths(30, 3) {
        let spline = CubicSpline::natural(&path).unwrap();
        let t = toppra(&spline, &l, 1.0, 400).unwrap().duration();
        let trapezoid = trapezoidal_duration(&path, &vmax, &amax);
        assert!(t < trapezoid, "{t} vs {trapezoid}");
        ratios.push(t / trapezoid);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    println!(
        "TOPP-RA / per-segment trapezoid: mean {mean:.3}, max {:.3}",
        ratios.iter().cloned().fold(0.0, f64::max)
    );
    // A straight line: the synchronised trapezoid is the time optimum, and TOPP-RA finds it.
    let line = [
        JointVector::zeros(),
        JointVector::new(1.0, -0.5, 0.8, 0.0, 0.3, 2.0),
    ];
    let spline = CubicSpline::natural(&line).unwrap();
    let t = toppra(&spline, &l, 1.0, 1000).unwrap().duration();
    let trapezoid = trapezoidal_duration(&line, &vmax, &amax);
    println!("line: TOPP-RA {t:.5} s, trapezoid {trapezoid:.5} s");
    assert!((t / trapezoid - 1.0).abs() < 0.005, "{t} vs {trapezoid}");
}

#[test]
fn the_duration_converges_as_the_grid_is_refined() {
    let path = &random_paths(1, 4)[0];
    let spline = CubicSpline::natural(path).unwrap();
    let d: Vec<f64> = [100, 200, 400, 800, 1600]
        .iter()
        .map(|&n| toppra(&spline, &limits(), 1.0, n).unwrap().duration())
        .collect();
    println!("durations at 100..1600 stages: {d:?}");
    let change = |i: usize| (d[i] - d[i + 1]).abs() / d[i + 1];
    assert!(change(3) < 0.005, "{d:?}");
    assert!(change(3) <= change(0), "{d:?}");
}

#[test]
fn bad_limits_grids_and_paths_are_errors() {
    let path = &random_paths(1, 5)[0];
    let spline = CubicSpline::natural(path).unwrap();
    let mut l = limits();
    l[2].velocity = f64::NAN;
    assert!(matches!(
        toppra(&spline, &l, 1.0, 100),
        Err(TimingError::BadLimit {
            joint: 2,
            what: "velocity",
            ..
        })
    ));
    assert!(matches!(
        toppra(&spline, &limits(), 0.0, 100),
        Err(TimingError::BadLimit { .. })
    ));
    let mut a = JointVector::repeat(10.0);
    a[5] = -1.0;
    assert!(matches!(
        toppra_with(&spline, &JointVector::repeat(1.0), &a, 100),
        Err(TimingError::BadLimit {
            joint: 5,
            what: "acceleration",
            ..
        })
    ));
    assert!(matches!(
        toppra(&spline, &limits(), 1.0, 0),
        Err(TimingError::BadGrid { .. })
    ));
    assert!(CubicSpline::natural(&[JointVector::zeros()]).is_err());
    assert!(CubicSpline::natural(&[JointVector::zeros(), JointVector::zeros()]).is_err());
    assert!(CubicSpline::natural(&[JointVector::zeros(), JointVector::repeat(f64::NAN)]).is_err());
}

/// With the tool's speed limited, the tool point (the lab tool), sampled at 1 kHz, never moves
/// faster than the limit by more than 0.1 % (measured: 0.005 %), the joints stay within theirs, and the limit binds: the timing is
/// slower than the joints alone allow, and some sample runs the tool within 2 % of the limit.
#[test]
fn toppra_limits_the_tool_speed() {
    let l = limits();
    let model = ArmModel::vs060().with_tool_stack(&arm_kinematics::ToolStack::lab_default());
    let vmax = JointVector::from_fn(|j, _| l[j].velocity);
    let amax = JointVector::from_fn(|j, _| l[j].acceleration);
    let limit = 0.2;
    for path in random_paths(12, 3) {
        let spline = CubicSpline::natural(&path).unwrap();
        let free = toppra_with(&spline, &vmax, &amax, 400).unwrap();
        let timing =
            motion_planning::toppra_tool_speed(&spline, &vmax, &amax, 400, &model, limit).unwrap();
        assert!(timing.duration() > free.duration());
        let mut fastest = 0.0f64;
        let steps = (timing.duration() / 1e-3).ceil() as usize;
        for k in 0..=steps {
            let s = timing.sample(&spline, k as f64 * 1e-3);
            let v = (model.jacobian(&s.q).fixed_rows::<3>(0) * s.qd).norm();
            fastest = fastest.max(v);
            for (j, lj) in l.iter().enumerate() {
                assert!(s.qd[j].abs() <= lj.velocity * 1.005, "joint {j}");
            }
        }
        assert!(fastest <= limit * 1.001, "tool at {fastest} m/s");
        assert!(
            fastest >= limit * 0.98,
            "the limit never bound: {fastest} m/s"
        );
    }
    let spline = CubicSpline::natural(&random_paths(1, 4)[0]).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            motion_planning::toppra_tool_speed(&spline, &vmax, &amax, 100, &model, bad),
            Err(TimingError::BadToolSpeed(_))
        ));
    }
}
