mod common;

use approx::assert_relative_eq;
use arm_kinematics::{
    ArmModel, Jacobian, JointLimits, JointVector, ToolStack, dubey_penalty, exponential_penalty,
    manipulability,
};
use std::f64::consts::FRAC_PI_2;

fn fd_jacobian(m: &ArmModel, q: &JointVector) -> Jacobian {
    let h = 1e-6;
    let mut j = Jacobian::zeros();
    for i in 0..6 {
        let mut qp = *q;
        let mut qm = *q;
        qp[i] += h;
        qm[i] -= h;
        let (tp, tm) = (m.tool_pose(&qp), m.tool_pose(&qm));
        let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let ang = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
    }
    j
}

#[test]
fn jacobian_matches_finite_differences() {
    let m = ArmModel::vs060().with_tool_stack(&ToolStack::lab_default());
    let mut rng = common::rng(10);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let j = m.jacobian(&q);
        let err = (j - fd_jacobian(&m, &q)).amax();
        worst = worst.max(err);
    }
    assert!(worst < 1e-8, "worst |J − J_fd| = {worst:e}");
}

#[test]
fn flange_jacobian_is_tool_jacobian_without_tool() {
    let bare = ArmModel::vs060();
    let mut rng = common::rng(11);
    for _ in 0..100 {
        let q = common::random_q(&bare, &mut rng, 0.0);
        assert_relative_eq!(bare.jacobian(&q), bare.flange_jacobian(&q), epsilon = 1e-14);
        assert!((bare.jacobian(&q) - fd_jacobian(&bare, &q)).amax() < 1e-8);
    }
}

#[test]
fn manipulability_is_zero_at_wrist_singularity() {
    let m = ArmModel::vs060().with_tool_stack(&ToolStack::lab_default());
    let mut rng = common::rng(12);
    for _ in 0..200 {
        let mut q = common::random_q(&m, &mut rng, 0.0);
        q[4] = 0.0; // J4 and J6 collinear
        assert!(m.manipulability(&q) < 1e-12, "w = {}", m.manipulability(&q));
    }
    // Stretched straight up (q = 0) is also singular (elbow and wrist).
    assert!(m.manipulability(&JointVector::zeros()) < 1e-12);
    // A regular configuration is not.
    let q = JointVector::new(0.0, 0.3, FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0);
    assert!(m.manipulability(&q) > 1e-3);
    // Point independence: same w with and without the tool.
    assert_relative_eq!(
        m.manipulability(&q),
        ArmModel::vs060().manipulability(&q),
        max_relative = 1e-9
    );
    // w = sqrt(det(J Jᵀ)) (computed as |det J|).
    let j = m.jacobian(&q);
    assert_relative_eq!(
        manipulability(&j),
        (j * j.transpose()).determinant().sqrt(),
        max_relative = 1e-9
    );
}

#[test]
fn manipulability_falls_towards_the_wrist_singularity() {
    let m = ArmModel::vs060();
    let mut q = JointVector::new(0.2, 0.3, 1.2, 0.4, 0.0, 0.1);
    let mut last = 0.0;
    for k in 1..=10 {
        q[4] = 0.1 * k as f64;
        let w = m.manipulability(&q);
        assert!(w > last);
        last = w;
    }
}

#[test]
fn dubey_penalty_behaves_at_the_limits() {
    let m = ArmModel::vs060();
    let limits = *m.limits();
    // Minimum n = 6 at the middle of every range.
    let mid = m.mid_configuration();
    assert_relative_eq!(dubey_penalty(&mid, &limits), 6.0, epsilon = 1e-12);
    assert_relative_eq!(m.joint_limit_penalty(&mid), 6.0, epsilon = 1e-12);
    // One term at a quarter of its range: (r²)/(4·(3r/4)(r/4)) = 4/3.
    let mut q = mid;
    let l = limits[2];
    q[2] = l.lower + 0.25 * (l.upper - l.lower);
    assert_relative_eq!(dubey_penalty(&q, &limits), 5.0 + 4.0 / 3.0, epsilon = 1e-12);
    // Grows without bound towards a limit, infinite at and beyond it.
    let mut last = 0.0;
    for k in 1..=8 {
        q[2] = l.upper - 10f64.powi(-k);
        let p = dubey_penalty(&q, &limits);
        assert!(p > last && p.is_finite());
        last = p;
    }
    assert!(last > 1e7);
    q[2] = l.upper;
    assert_eq!(dubey_penalty(&q, &limits), f64::INFINITY);
    assert_eq!(m.modified_manipulability(&q), 0.0);
    q[2] = l.upper + 0.1;
    assert_eq!(dubey_penalty(&q, &limits), f64::INFINITY);
    q[2] = f64::NAN;
    assert_eq!(dubey_penalty(&q, &limits), f64::INFINITY);
    // Symmetric about the middle.
    let mut a = mid;
    let mut b = mid;
    a[0] = 1.0;
    b[0] = -1.0;
    assert_relative_eq!(
        dubey_penalty(&a, &limits),
        dubey_penalty(&b, &limits),
        epsilon = 1e-12
    );
}

#[test]
fn modified_manipulability_is_w_over_p() {
    let m = ArmModel::vs060();
    let mut rng = common::rng(13);
    for _ in 0..100 {
        let q = common::random_q(&m, &mut rng, 1e-3);
        let w = m.manipulability(&q);
        let p = m.joint_limit_penalty(&q);
        assert_relative_eq!(m.modified_manipulability(&q), w / p, max_relative = 1e-12);
        assert!(p >= 6.0);
    }
}

#[test]
fn exponential_penalty_is_in_unit_interval() {
    let limits = [JointLimits::symmetric(1.0, 1.0, 1.0); 6];
    let mid = JointVector::zeros();
    let p = exponential_penalty(&mid, &limits, 1e4);
    // Π (1·1/4) = 4^-6; 1 − exp(−1e4 / 4096)
    assert_relative_eq!(p, 1.0 - (-1e4 / 4096.0f64).exp(), epsilon = 1e-12);
    let mut q = mid;
    q[3] = 1.0;
    assert_eq!(exponential_penalty(&q, &limits, 1e4), 0.0);
}
