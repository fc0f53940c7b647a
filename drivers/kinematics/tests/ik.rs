mod common;

use arm_kinematics::{ArmModel, IkError, IkParams, JointVector, Pose, ToolStack, Vs060Limits};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::Rng;

fn lab_arm() -> ArmModel {
    ArmModel::vs060().with_tool_stack(&ToolStack::lab_default())
}

/// q within the limits (0.05 rad margin), away from singularities.
fn reachable_q(m: &ArmModel, rng: &mut rand_chacha::ChaCha8Rng) -> JointVector {
    loop {
        let q = common::random_q(m, rng, 0.05);
        if q[4].abs() > 0.15 && m.manipulability(&q) > 1e-3 {
            return q;
        }
    }
}

fn pose_gap(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

#[test]
fn round_trips_over_random_reachable_poses() {
    let m = lab_arm();
    let params = IkParams::default();
    let mut rng = common::rng(30);
    let n = 3000;
    let mut ok = 0;
    let mut failures = Vec::new();
    for _ in 0..n {
        let q = reachable_q(&m, &mut rng);
        let target = m.tool_pose(&q);
        let seed = q + JointVector::from_fn(|_, _| rng.random_range(-0.3..0.3));
        match m.inverse_kinematics(&target, &seed, &params) {
            Ok(sol) => {
                let (dp, dr) = pose_gap(&m.tool_pose(&sol.q), &target);
                assert!(dp < 1e-6 && dr < 1e-6, "{dp:e} m, {dr:e} rad");
                assert!(m.check_position(&sol.q).is_ok());
                assert!(sol.position_residual < 1e-6 && sol.orientation_residual < 1e-6);
                ok += 1;
            }
            Err(e) => failures.push((q, e)),
        }
    }
    let rate = ok as f64 / n as f64;
    println!("IK round trip success: {ok}/{n} = {:.2}%", 100.0 * rate);
    assert!(
        rate >= 0.995,
        "success {rate}, first failures: {:?}",
        &failures[..failures.len().min(5)]
    );
}

#[test]
fn round_trips_with_lab_limits_and_bare_flange() {
    for m in [
        ArmModel::vs060_with_limits(Vs060Limits::Lab),
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default()),
    ] {
        let mut rng = common::rng(31);
        let n = 500;
        let mut ok = 0;
        for _ in 0..n {
            let q = reachable_q(&m, &mut rng);
            let seed = q + JointVector::from_fn(|_, _| rng.random_range(-0.3..0.3));
            if m.inverse_kinematics(&m.tool_pose(&q), &seed, &IkParams::default())
                .is_ok()
            {
                ok += 1;
            }
        }
        assert!(ok as f64 / n as f64 >= 0.995, "{ok}/{n}");
    }
}

#[test]
fn converges_from_the_exact_solution_immediately() {
    let m = lab_arm();
    let q = JointVector::new(0.3, 0.4, 1.2, -0.5, -0.9, 0.7);
    let sol = m
        .inverse_kinematics(&m.tool_pose(&q), &q, &IkParams::default())
        .unwrap();
    assert_eq!(sol.iterations, 0);
    assert_eq!(sol.attempts, 1);
    assert_eq!(sol.q, q);
}

#[test]
fn far_seed_converges_with_restarts() {
    let m = lab_arm();
    let mut rng = common::rng(32);
    let mut ok = 0;
    let n = 200;
    let params = IkParams {
        restarts: 32,
        ..IkParams::default()
    };
    for _ in 0..n {
        let q = reachable_q(&m, &mut rng);
        if m.inverse_kinematics(&m.tool_pose(&q), &m.mid_configuration(), &params)
            .is_ok()
        {
            ok += 1;
        }
    }
    assert!(ok as f64 / n as f64 >= 0.98, "{ok}/{n}");
}

#[test]
fn out_of_reach_is_an_error() {
    let m = lab_arm();
    let target = Pose::from_parts(Translation3::new(1.2, 0.0, 0.4), UnitQuaternion::identity());
    let err = m
        .inverse_kinematics(&target, &JointVector::zeros(), &IkParams::default())
        .unwrap_err();
    match err {
        IkError::OutOfReach {
            distance,
            max_reach,
        } => {
            assert!(distance > max_reach);
            assert!((max_reach - 0.8583).abs() < 1e-3, "{max_reach}");
        }
        e => panic!("{e:?}"),
    }
    assert!(err_string(&m, &target).contains("out of reach"));
}

fn err_string(m: &ArmModel, target: &Pose) -> String {
    m.inverse_kinematics(target, &JointVector::zeros(), &IkParams::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn within_the_bound_but_unreachable_does_not_converge() {
    // Inside the reach bound of the tool point but with an orientation that puts the wrist
    // centre out of reach: the tool points back at the shoulder from 0.80 m away.
    let m = lab_arm();
    let p = Vector3::new(0.80, 0.0, 0.345);
    let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    let target = Pose::from_parts(Translation3::from(p), rot);
    let err = m
        .inverse_kinematics(&target, &JointVector::zeros(), &IkParams::default())
        .unwrap_err();
    match &err {
        IkError::NotConverged {
            position_residual,
            attempts,
            best,
            ..
        } => {
            assert!(*position_residual > 1e-3, "{err}");
            assert_eq!(*attempts, 9);
            assert!(m.check_position(best).is_ok());
        }
        e => panic!("{e:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("did not converge") && msg.contains(" m, "),
        "{msg}"
    );
}

#[test]
fn a_pose_only_reachable_outside_the_limits_says_which_joint() {
    // J5 = 1.9 rad is within the URDF limit (±2.094) but beyond the lab's (±1.658).
    let urdf = lab_arm();
    let lab =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let q = JointVector::new(0.0, 0.2, 1.0, 0.0, 1.9, 0.0);
    let target = urdf.tool_pose(&q);
    let seed = q + JointVector::repeat(0.05);
    let params = IkParams {
        restarts: 0,
        ..IkParams::default()
    };
    assert!(urdf.inverse_kinematics(&target, &seed, &params).is_ok());
    match lab.inverse_kinematics(&target, &seed, &params) {
        Err(IkError::WouldViolateLimits {
            index,
            name,
            value,
            upper,
            ..
        }) => {
            assert_eq!(index, 4);
            assert_eq!(name, "joint_5");
            assert!(value > upper);
        }
        Ok(sol) => {
            assert!(lab.check_position(&sol.q).is_ok());
            panic!("unexpectedly reachable within the lab limits: {:?}", sol.q);
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn free_joint_solution_is_wrapped_into_the_limits() {
    // A J6 solution near +π reached from a seed near −π: wrapping by 2π keeps it in the limits.
    let m = lab_arm();
    let q = JointVector::new(0.1, 0.3, 1.1, 0.2, -0.8, 3.0);
    let seed = JointVector::new(0.1, 0.3, 1.1, 0.2, -0.8, -3.2);
    let sol = m
        .inverse_kinematics(&m.tool_pose(&q), &seed, &IkParams::default())
        .unwrap();
    let (dp, dr) = pose_gap(&m.tool_pose(&sol.q), &m.tool_pose(&q));
    assert!(dp < 1e-6 && dr < 1e-6);
}

#[test]
fn non_finite_input_is_an_error() {
    let m = lab_arm();
    let mut t = m.tool_pose(&JointVector::zeros());
    t.translation.x = f64::NAN;
    assert_eq!(
        m.inverse_kinematics(&t, &JointVector::zeros(), &IkParams::default()),
        Err(IkError::NonFiniteTarget)
    );
}

/// Issue 13 §6: this pose, an FK pose inside the limits, was refused from the mid configuration
/// as "reachable only outside the joint limits" (J4 = −3.30 lies beyond the ±π of the restarts,
/// and the one free solve landed on another shoulder branch).
#[test]
fn the_issue_13_pose_inside_the_limits_is_solved_from_the_mid_configuration() {
    let q = JointVector::new(0.6188, 0.6152, 2.2721, -3.2967, -0.5387, -2.7065);
    for m in [
        lab_arm(),
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default()),
    ] {
        assert!(m.check_position(&q).is_ok());
        let target = m.tool_pose(&q);
        let sol = m
            .inverse_kinematics(&target, &m.mid_configuration(), &IkParams::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(m.check_position(&sol.q).is_ok(), "{:?}", sol.q);
        let (dp, dr) = pose_gap(&m.tool_pose(&sol.q), &target);
        assert!(dp < 1e-6 && dr < 1e-6, "{dp:e} m, {dr:e} rad");
    }
}

#[test]
fn the_vs060_has_closed_form_branches_and_every_branch_is_a_solution() {
    let m = lab_arm();
    assert!(m.has_closed_form_branches());
    // Free solves (no limits) from far seeds still land on a branch of the pose.
    let params = IkParams {
        respect_limits: false,
        ..IkParams::default()
    };
    let mut rng = common::rng(33);
    for _ in 0..200 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let target = m.tool_pose(&q);
        let seed = common::random_q(&m, &mut rng, 0.0);
        let sol = m.inverse_kinematics(&target, &seed, &params).unwrap();
        let (dp, dr) = pose_gap(&m.tool_pose(&sol.q), &target);
        assert!(dp < 1e-6 && dr < 1e-6, "{dp:e} m, {dr:e} rad");
    }
}

/// Property: every configuration inside the limits is found again, within the limits, from the
/// mid configuration. No singular configurations are filtered out.
#[test]
fn every_in_limit_pose_is_solved_within_the_limits_from_the_mid_configuration() {
    for (m, seed) in [
        (lab_arm(), 34),
        (
            ArmModel::vs060_with_limits(Vs060Limits::Lab)
                .with_tool_stack(&ToolStack::lab_default()),
            35,
        ),
        (ArmModel::vs060(), 36),
    ] {
        let mut rng = common::rng(seed);
        let n = 2000;
        let mut failures = Vec::new();
        let mut attempts = 0;
        for _ in 0..n {
            let q = common::random_q(&m, &mut rng, 0.0);
            let target = m.tool_pose(&q);
            match m.inverse_kinematics(&target, &m.mid_configuration(), &IkParams::default()) {
                Ok(sol) => {
                    let (dp, dr) = pose_gap(&m.tool_pose(&sol.q), &target);
                    assert!(dp < 1e-6 && dr < 1e-6, "{q:?}: {dp:e} m, {dr:e} rad");
                    assert!(m.check_position(&sol.q).is_ok(), "{q:?} → {:?}", sol.q);
                    attempts += sol.attempts;
                }
                Err(e) => failures.push((q, e)),
            }
        }
        println!(
            "seed {seed}: {}/{n} solved, mean attempts {:.2}",
            n - failures.len(),
            attempts as f64 / (n - failures.len()).max(1) as f64
        );
        assert!(
            failures.is_empty(),
            "{} failed: {:?}",
            failures.len(),
            &failures[..failures.len().min(3)]
        );
    }
}

/// Beyond the lab's J5 limit on every branch: the wrist flip and the other shoulder and elbow
/// branches all put |J5| past 1.6581 rad, so the error is exhaustive, from any seed.
#[test]
fn a_pose_outside_the_limits_on_every_branch_is_refused_exhaustively() {
    let lab =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let target = lab_arm().tool_pose(&JointVector::new(0.0, 0.2, 1.0, 0.0, 1.9, 0.0));
    for seed in [
        lab.mid_configuration(),
        JointVector::new(0.5, -0.3, 0.8, 2.0, -1.0, 1.0),
    ] {
        match lab.inverse_kinematics(&target, &seed, &IkParams::default()) {
            Err(e @ IkError::WouldViolateLimits { .. }) => {
                let IkError::WouldViolateLimits {
                    exhaustive,
                    value,
                    lower,
                    upper,
                    ..
                } = &e
                else {
                    unreachable!()
                };
                assert!(*exhaustive);
                assert!(*value < *lower || *value > *upper, "{e}");
                assert!(e.to_string().contains("every IK branch checked"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }
}

/// An arm with no closed form (J6 offset sideways, so the wrist is not spherical) still reports
/// a pose beyond its J5 limit, but says the search was not exhaustive.
#[test]
fn without_a_closed_form_the_limit_error_says_it_is_not_exhaustive() {
    let offset = |limits| {
        let mut joints = arm_kinematics::vs060_joints(limits);
        joints[5].origin.xyz = [0.02, 0.0, 0.07];
        ArmModel::from_joints(joints, ToolStack::lab_default().transform()).unwrap()
    };
    let (wide, lab) = (offset(Vs060Limits::Urdf), offset(Vs060Limits::Lab));
    assert!(!lab.has_closed_form_branches());
    let target = wide.tool_pose(&JointVector::new(0.0, 0.2, 1.0, 0.0, 1.9, 0.0));
    let seed = JointVector::new(0.0, 0.2, 1.0, 0.0, 1.6, 0.0);
    match lab.inverse_kinematics(&target, &seed, &IkParams::default()) {
        Err(
            e @ IkError::WouldViolateLimits {
                exhaustive: false, ..
            },
        ) => {
            assert!(
                e.to_string()
                    .contains("no solution within the joint limits found"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// The closed-form enumeration returns only exact solutions, and among them the configuration
/// the pose came from (up to 2π per joint).
#[test]
fn closed_form_solutions_are_exact_and_include_the_source_configuration() {
    let arm =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let q = JointVector::new(0.4, 0.3, 1.2, -0.7, 0.9, 0.5);
    let target = arm.tool_pose(&q);
    let sols = arm
        .closed_form_solutions(&target)
        .expect("the VS060 has a closed form");
    assert!(sols.as_slice().len() >= 2, "{}", sols.as_slice().len());
    let tau = std::f64::consts::TAU;
    let mut found = false;
    for s in sols.as_slice() {
        let e = arm_kinematics::pose_error(&target, &arm.tool_pose(s));
        assert!(e.norm() < 2e-6, "{e}");
        let d = (s - q).map(|x| x - tau * (x / tau).round());
        found |= d.amax() < 1e-6;
    }
    assert!(found, "the source configuration is one of the branches");
    // Out of reach: no solution.
    let far = Pose::translation(3.0, 0.0, 0.3);
    assert!(
        arm.closed_form_solutions(&far)
            .unwrap()
            .as_slice()
            .is_empty()
    );
}
