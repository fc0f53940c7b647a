mod common;

use arm_kinematics::{ArmModel, JointLimits, JointVector, LimitError, step_joint};
use rand::Rng;

#[test]
fn position_check_names_the_joint() {
    let m = ArmModel::vs060();
    assert!(m.check_position(&JointVector::zeros()).is_ok());
    let mut q = JointVector::zeros();
    q[4] = 2.2;
    let err = m.check_position(&q).unwrap_err();
    match &err {
        LimitError::Position {
            index,
            name,
            value,
            upper,
            ..
        } => {
            assert_eq!(*index, 4);
            assert_eq!(name, "joint_5");
            assert_eq!(*value, 2.2);
            assert_eq!(*upper, 2.094395);
        }
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("joint_5"), "{err}");
    q[4] = f64::NAN;
    assert!(matches!(
        m.check_position(&q),
        Err(LimitError::NonFinite { index: 4, .. })
    ));
    let mut v = JointVector::zeros();
    v[5] = -7.0;
    assert!(matches!(
        m.check_velocity(&v),
        Err(LimitError::Velocity { index: 5, .. })
    ));
    assert_eq!(m.clamp_to_limits(&JointVector::repeat(100.0))[0], 2.96706);
}

/// Runs one joint from rest to the target; returns the number of steps.
fn run_to(q0: f64, target: f64, dt: f64, l: &JointLimits) -> usize {
    let (mut q, mut v) = (q0, 0.0);
    let dir = (target - q0).signum();
    for n in 0..1_000_000 {
        let (qn, vn) = step_joint(q, v, target, dt, l);
        assert!(
            (vn - v).abs() <= l.acceleration * dt * (1.0 + 1e-9),
            "accel at {n}"
        );
        assert!(vn.abs() <= l.velocity * (1.0 + 1e-12), "speed at {n}");
        assert!(
            (target - qn) * dir >= -1e-12,
            "overshoot at {n}: {qn} vs {target}"
        );
        (q, v) = (qn, vn);
        if q == target && v == 0.0 {
            // and it stays there
            let (q2, v2) = step_joint(q, v, target, dt, l);
            assert_eq!((q2, v2), (target, 0.0));
            return n + 1;
        }
    }
    panic!("did not arrive");
}

#[test]
fn step_toward_is_limited_and_lands_exactly() {
    let l = JointLimits::symmetric(3.0, 2.0, 10.0);
    let mut rng = common::rng(20);
    for _ in 0..300 {
        let q0 = rng.random_range(-3.0..3.0);
        let t = rng.random_range(-3.0..3.0);
        let dt = [0.001, 0.008, 0.01][rng.random_range(0..3)];
        let n = run_to(q0, t, dt, &l);
        // Close to the continuous trapezoid's time (plus a few periods of discretisation).
        let d: f64 = (t - q0).abs();
        let t_min = if d > l.velocity * l.velocity / l.acceleration {
            d / l.velocity + l.velocity / l.acceleration
        } else {
            2.0 * (d / l.acceleration).sqrt()
        };
        let t_run = n as f64 * dt;
        assert!(
            t_run >= t_min - 2.0 * dt && t_run <= t_min + 4.0 * dt,
            "{t_run} vs {t_min}"
        );
    }
}

#[test]
fn step_toward_clamps_the_target_and_recovers_from_overspeed() {
    let l = JointLimits::symmetric(1.0, 1.0, 5.0);
    // Target beyond the limit: stops at the limit.
    let (mut q, mut v) = (0.0, 0.0);
    for _ in 0..1000 {
        (q, v) = step_joint(q, v, 5.0, 0.01, &l);
    }
    assert_eq!((q, v), (1.0, 0.0));
    // Moving fast away from the target: decelerates at the limit, comes back, arrives.
    let (mut q, mut v) = (0.0, 3.0);
    let mut arrived = false;
    for _ in 0..2000 {
        let (qn, vn) = step_joint(q, v, -0.5, 0.01, &l);
        assert!((vn - v).abs() <= 5.0 * 0.01 + 1e-12);
        (q, v) = (qn, vn);
        if q == -0.5 && v == 0.0 {
            arrived = true;
            break;
        }
    }
    assert!(arrived);
    // dt = 0 is a no-op.
    assert_eq!(step_joint(0.3, 0.2, 1.0, 0.0, &l), (0.3, 0.2));
}

#[test]
fn step_toward_moves_all_joints() {
    let m = ArmModel::vs060();
    let target = JointVector::new(1.0, -0.5, 0.7, 2.0, -1.0, 3.0);
    let (mut q, mut v) = (JointVector::zeros(), JointVector::zeros());
    for _ in 0..5000 {
        (q, v) = m.step_toward(&q, &v, &target, 0.001);
        assert!(m.check_velocity(&v).is_ok());
    }
    assert_eq!(q, target);
    assert_eq!(v, JointVector::zeros());
}
