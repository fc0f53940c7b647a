mod common;

use approx::assert_relative_eq;
use arm_kinematics::{ArmModel, JointVector, ToolStack, Vs060Limits, dh};
use nalgebra::{Translation3, Vector3};
use std::f64::consts::FRAC_PI_2;

#[test]
fn check_point_zero() {
    let m = ArmModel::vs060();
    let p = m.flange_pose(&JointVector::zeros());
    assert_relative_eq!(
        p.translation.vector,
        Vector3::new(-0.010, 0.0, 1.020),
        epsilon = 1e-12
    );
    assert_relative_eq!(p.rotation.angle(), 0.0, epsilon = 1e-12);
}

#[test]
fn check_point_q3_half_pi() {
    let m = ArmModel::vs060();
    let q = JointVector::new(0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0);
    let p = m.flange_pose(&q);
    assert_relative_eq!(
        p.translation.vector,
        Vector3::new(0.370, 0.0, 0.660),
        epsilon = 1e-12
    );
}

#[test]
fn joint_frames_agree_with_flange_and_tool() {
    let stack = ToolStack::lab_default();
    let m = ArmModel::vs060().with_tool_stack(&stack);
    let mut rng = common::rng(1);
    for _ in 0..200 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let f = m.joint_frames(&q);
        assert_relative_eq!(*f.flange(), m.flange_pose(&q), epsilon = 1e-12);
        assert_relative_eq!(f.tool, m.tool_pose(&q), epsilon = 1e-12);
        // The tool point is 0.183 m along the flange z axis.
        let z = f.flange().rotation * Vector3::z();
        assert_relative_eq!(
            f.tool.translation.vector,
            f.flange().translation.vector + 0.183 * z,
            epsilon = 1e-12
        );
        for a in &f.axes {
            assert_relative_eq!(a.norm(), 1.0, epsilon = 1e-12);
        }
    }
    assert_relative_eq!(
        stack.transform(),
        Translation3::new(0.0, 0.0, 0.183).into(),
        epsilon = 1e-15
    );
}

#[test]
fn urdf_chain_agrees_with_dh_table() {
    let m = ArmModel::vs060();
    let mut rng = common::rng(2);
    for _ in 0..2000 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let urdf = m.flange_pose(&q);
        let dh = dh::vs060_dh_flange(&q);
        assert_relative_eq!(
            urdf.translation.vector,
            dh.translation.vector,
            epsilon = 1e-12
        );
        assert!(urdf.rotation.angle_to(&dh.rotation) < 1e-12, "q = {q:?}");
    }
}

#[test]
fn lab_limits_are_narrower_on_the_wrist_only() {
    let urdf = ArmModel::vs060();
    let lab = ArmModel::vs060_with_limits(Vs060Limits::Lab);
    for i in 0..4 {
        assert_eq!(urdf.limits()[i], lab.limits()[i]);
    }
    assert_eq!(lab.limits()[4].upper, 1.6581);
    assert_eq!(lab.limits()[5].lower, -3.2288);
}

#[test]
fn reach_bound_holds() {
    let m = ArmModel::vs060().with_tool_stack(&ToolStack::lab_default());
    assert_relative_eq!(m.shoulder(), Vector3::new(0.0, 0.0, 0.345), epsilon = 1e-15);
    let mut rng = common::rng(3);
    for _ in 0..2000 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let d = (m.tool_pose(&q).translation.vector - m.shoulder()).norm();
        assert!(d <= m.max_reach());
    }
}
