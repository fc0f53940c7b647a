//! Device behaviour of the simulated cell (fast; debug-mode friendly).

use driver_api::*;
use driver_sim::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Duration;

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn wait_done(cell: &SimCell, status: impl Fn() -> CommandStatus, max: Duration) -> CommandStatus {
    let end = cell.now() + max;
    while cell.now() < end {
        cell.advance(ms(10));
        let s = status();
        if s.is_finished() {
            return s;
        }
    }
    status()
}

#[test]
fn config_round_trips_through_serde_and_validates() {
    let c = SimConfig::paper();
    c.validate().unwrap();
    let json = serde_json::to_string(&c).unwrap();
    let back: SimConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, c);
    let mut bad = c.clone();
    bad.stick.hole_diameter = 0.0079;
    assert!(matches!(
        bad.validate(),
        Err(ConfigError::PinDoesNotFit { .. })
    ));
    let mut bad = c.clone();
    bad.stick.holes.push(HoleConfig { x: 0.2, y: 0.0 });
    assert_eq!(
        bad.validate(),
        Err(ConfigError::HoleOutsideStick { index: 3 })
    );
    let mut bad = c;
    bad.compliance.mass = -1.0;
    assert!(SimCell::new(bad, 0).is_err());
    assert!(
        serde_json::from_str::<SimConfig>(&json.replace("\"control_period\"", "\"typo\"")).is_err()
    );
}

#[test]
fn a_partial_document_is_read_over_the_paper_scene() {
    let c: SimConfig =
        serde_json::from_str(r#"{"pin": {"radius": 0.0041}, "table": {"top_z": 0.001}}"#).unwrap();
    let mut want = SimConfig::paper();
    want.pin.radius = 0.0041;
    want.table.top_z = 0.001;
    assert_eq!(c, want);
    let e = serde_json::from_str::<SimConfig>(r#"{"pin": {"raduis": 0.0041}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `radius`"), "{e}");
}

#[test]
fn the_varied_paper_scene_round_trips_and_a_misspelt_tolerance_is_named() {
    let v = SimConfig::paper_varied();
    v.validate().unwrap();
    let back: SimConfig = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
    assert_eq!(back, v);
    let e = serde_json::from_str::<SimConfig>(r#"{"tolerances": {"pin": {"grasp_tlit": 0.1}}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `grasp_tilt`"), "{e}");
}

#[test]
fn tolerances_whose_worst_case_is_not_a_scene_are_refused() {
    let field = |f: &dyn Fn(&mut SimConfig)| {
        let mut c = SimConfig::paper_varied();
        f(&mut c);
        c.validate().unwrap_err().field()
    };
    let is = |s: &str| Some(s.to_string());
    assert_eq!(
        field(&|c| c.tolerances.pin.grasp_tilt = -0.01),
        is("tolerances.pin.grasp_tilt")
    );
    assert_eq!(
        field(&|c| c.tolerances.stick.size = f64::NAN),
        is("tolerances.stick.size")
    );
    assert_eq!(
        field(&|c| c.tolerances.stick.size = 0.002),
        is("tolerances.stick.size")
    );
    assert_eq!(
        field(&|c| c.tolerances.pin.placement_yaw = 0.6),
        is("tolerances.pin.placement_yaw")
    );
    // A pin ⌀8.05 mm may meet a hole ⌀8.05 mm (zero clearance), not ⌀8.04 mm.
    assert_eq!(
        field(&|c| c.tolerances.holes.diameter = 0.00006),
        is("tolerances.holes.diameter")
    );
    assert_eq!(
        field(&|c| c.stick.hole_depth = 0.01996),
        is("tolerances.stick.size")
    );
    assert_eq!(
        field(&|c| c.pin.edge_radius = 0.00199),
        is("tolerances.pin.radius")
    );
    assert_eq!(
        field(&|c| c.stick.holes[1].x = -0.05 + 0.0086 + 0.0009),
        is("tolerances.holes.along"),
        "holes 0 and 1 could overlap"
    );
    assert_eq!(
        field(&|c| c.stick.holes[2].y = 0.0203),
        is("tolerances.holes.across")
    );
    // Every seed's scene of a valid configuration is valid.
    for seed in 0..50 {
        SimCell::new(SimConfig::paper_varied(), seed).unwrap();
    }
}

#[test]
fn arms_stand_1042_mm_apart_and_move_in_straight_lines() {
    let cell = SimCell::paper(1);
    let d = cell.base_pose(Side::Left).translation.vector
        - cell.base_pose(Side::Right).translation.vector;
    assert!((d.norm() - 1.042).abs() < 1e-12);
    let mut arm = cell.boxed_arm(Side::Left);
    let start = arm.tool_pose().unwrap();
    let mut target = start;
    target.translation.vector.x += 0.05;
    target.translation.vector.z -= 0.05;
    let id = arm
        .move_cartesian(&target, &CartesianProfile::with_speed(&arm.limits(), 0.1))
        .unwrap();
    let mut worst: f64 = 0.0;
    let dir = (target.translation.vector - start.translation.vector).normalize();
    for _ in 0..200 {
        cell.advance(ms(5));
        let p = arm.tool_pose().unwrap().translation.vector - start.translation.vector;
        worst = worst.max((p - dir * p.dot(&dir)).norm());
    }
    assert_eq!(arm.status(id), CommandStatus::Done);
    let end = arm.tool_pose().unwrap();
    assert!((end.translation.vector - target.translation.vector).norm() < 1e-5);
    assert!(
        worst < 1e-3,
        "path deviates {worst} m from the straight line"
    );
    let js = arm.joint_state().unwrap();
    assert_eq!(js.stamp, cell.now());
}

#[test]
fn arm_refuses_targets_outside_limits_or_workspace() {
    let cell = SimCell::paper(1);
    let mut arm = cell.boxed_arm(Side::Left);
    let prof = CartesianProfile::from_limits(&arm.limits());
    let mut below = arm.tool_pose().unwrap();
    below.translation.vector.z = -0.1;
    assert!(matches!(
        arm.move_cartesian(&below, &prof),
        Err(DeviceError::OutOfLimits { .. })
    ));
    let far = pose_from_xyz_rpy([0.95, 0.3, 0.2], [PI, 0.0, 0.0]);
    assert!(matches!(
        arm.move_cartesian(&far, &prof),
        Err(DeviceError::Unreachable(_))
    ));
    let mut q = arm.joint_state().unwrap().positions;
    q[2] = 3.0;
    assert!(matches!(
        arm.move_joints(&q, &JointProfile::default()),
        Err(DeviceError::OutOfLimits { .. })
    ));
    let too_fast = CartesianProfile::with_speed(&arm.limits(), 1.0);
    assert!(
        arm.move_cartesian(&arm.tool_pose().unwrap(), &too_fast)
            .is_err()
    );
}

#[test]
fn servo_lag_and_joint_limits_shape_the_motion() {
    let cell = SimCell::paper(1);
    let mut arm = cell.boxed_arm(Side::Right);
    let mut q = arm.joint_state().unwrap().positions;
    q[0] += 0.5;
    let id = arm.move_joints(&q, &JointProfile::new(1.0, 1.0)).unwrap();
    let mut vmax: f64 = 0.0;
    for _ in 0..1000 {
        cell.advance(ms(1));
        vmax = vmax.max(arm.joint_state().unwrap().velocities[0].abs());
    }
    assert_eq!(arm.status(id), CommandStatus::Done);
    assert!(vmax <= 3.927 + 1e-9 && vmax > 1.0, "peak J1 speed {vmax}");
    // A servo setpoint is followed with lag, not at once.
    let mut p = arm.tool_pose().unwrap();
    p.translation.vector.z -= 0.001;
    arm.servo_cartesian(&p).unwrap();
    cell.advance(ms(5));
    let z = arm.tool_pose().unwrap().translation.z;
    assert!(z > p.translation.z + 1e-4, "no lag");
    cell.advance(ms(300));
    assert!((arm.tool_pose().unwrap().translation.z - p.translation.z).abs() < 1e-6);
}

#[test]
fn gripper_strokes_and_reports_no_object() {
    let cell = SimCell::paper(1);
    let mut g = cell.boxed_gripper(Side::Right);
    let l = g.limits();
    assert!(g.move_to(0.09, 0.1, 40.0).is_err());
    assert!(g.move_to(0.0, 0.01, 40.0).is_err());
    let id = g.move_to(0.0, 0.15, 40.0).unwrap();
    cell.advance(ms(100));
    assert_eq!(g.state().unwrap().object, ObjectDetection::Moving);
    let s = wait_done(&cell, || g.status(id), Duration::from_secs(2));
    assert_eq!(s, CommandStatus::Done);
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::AtTargetNoObject);
    assert_eq!(st.width, 0.0);
    assert!(st.at_target && l.fingertip_advance == 0.0139);
}

#[test]
fn gripper_grasps_the_lying_pin_and_carries_it() {
    let cell = SimCell::paper(1);
    let mut arm = cell.boxed_arm(Side::Left);
    let mut g = cell.boxed_gripper(Side::Left);
    // Tool point at the pin's centre height, closing across the pin (tool x along world y).
    let pin = cell.object_pose(ObjectId::Pin);
    let base = cell.base_pose(Side::Left);
    let centre = pin * nalgebra::Point3::new(0.0, 0.0, 0.015);
    let above = base.inverse()
        * pose_from_xyz_rpy([centre.x, centre.y, centre.z + 0.05], [PI, 0.0, FRAC_PI_2]);
    let at =
        base.inverse() * pose_from_xyz_rpy([centre.x, centre.y, centre.z], [PI, 0.0, FRAC_PI_2]);
    let prof = CartesianProfile::with_speed(&arm.limits(), 0.25);
    let id = arm.move_cartesian(&above, &prof).unwrap();
    assert_eq!(
        wait_done(&cell, || arm.status(id), Duration::from_secs(5)),
        CommandStatus::Done
    );
    let id = arm
        .move_cartesian(&at, &CartesianProfile::with_speed(&arm.limits(), 0.05))
        .unwrap();
    assert_eq!(
        wait_done(&cell, || arm.status(id), Duration::from_secs(5)),
        CommandStatus::Done
    );
    let id = g.move_to(0.0, 0.15, 40.0).unwrap();
    assert_eq!(
        wait_done(&cell, || g.status(id), Duration::from_secs(2)),
        CommandStatus::Done
    );
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileClosing);
    assert!((st.width - 0.008).abs() < 1e-6, "width {}", st.width);
    assert_eq!(cell.holder(ObjectId::Pin), Some(Side::Left));
    let id = arm.move_cartesian(&above, &prof).unwrap();
    assert_eq!(
        wait_done(&cell, || arm.status(id), Duration::from_secs(5)),
        CommandStatus::Done
    );
    let lifted = cell.object_pose(ObjectId::Pin);
    assert!((lifted.translation.z - pin.translation.z - 0.05).abs() < 1e-3);
    // Opening lets go; the pin falls back onto the table.
    let id = g.move_to(0.085, 0.15, 40.0).unwrap();
    assert_eq!(
        wait_done(&cell, || g.status(id), Duration::from_secs(2)),
        CommandStatus::Done
    );
    assert_eq!(cell.holder(ObjectId::Pin), None);
    assert!((cell.object_pose(ObjectId::Pin).translation.z - 0.004).abs() < 1e-6);
}

#[test]
fn ft_sensor_sees_the_end_effector_weight_bias_and_saturation() {
    let cell = SimCell::paper(2);
    let mut ft = cell.boxed_ft(Side::Left);
    cell.advance(ms(10));
    // Tool pointing down: gravity is +z in the sensor frame.
    let w = cell.true_wrench(Side::Left);
    assert!(
        (w.force.z - 0.9 * 9.81).abs() < 1e-6 && w.force.xy().norm() < 1e-5,
        "{w:?}"
    );
    let r = ft.read().unwrap();
    assert!((r.wrench.force.z - 0.9 * 9.81).abs() < 0.6);
    assert_eq!(r.stamp, cell.now());
    assert_eq!(r.status, SensorStatus::Ok);
    ft.bias().unwrap();
    cell.advance(ms(1));
    let r = ft.read().unwrap();
    assert!(r.wrench.force.norm() < 0.15, "{:?}", r.wrench.force);
    // Resolution: every axis is a whole number of counts (before the software bias).
    ft.clear_bias().unwrap();
    let r = ft.read().unwrap();
    let counts = r.wrench.force.z * 80.0;
    assert!((counts - counts.round()).abs() < 1e-6);

    // Push the closed fingers 4 mm into the table under position control: 120 N > 100 N.
    let mut g = cell.boxed_gripper(Side::Left);
    let id = g.move_to(0.0, 0.15, 40.0).unwrap();
    wait_done(&cell, || g.status(id), Duration::from_secs(2));
    let mut arm = cell.boxed_arm(Side::Left);
    let mut p = arm.tool_pose().unwrap();
    p.translation.vector.z = 0.01;
    let id = arm
        .move_cartesian(&p, &CartesianProfile::from_limits(&arm.limits()))
        .unwrap();
    wait_done(&cell, || arm.status(id), Duration::from_secs(5));
    p.translation.vector.z = -0.004;
    let id = arm
        .move_cartesian(&p, &CartesianProfile::with_speed(&arm.limits(), 0.01))
        .unwrap();
    wait_done(&cell, || arm.status(id), Duration::from_secs(5));
    cell.advance(ms(100));
    let r = ft.read().unwrap();
    assert_eq!(r.status, SensorStatus::Saturated(AxisMask::FZ));
    assert!(r.checked(cell.now(), ms(5)).is_err());
    assert!((r.wrench.force.z.abs() - 100.0).abs() < 1e-9);
    // The tool body is held up by the table: the commanded and actual poses differ.
    let nominal = cell.nominal_tool_pose(Side::Left).translation.z;
    let actual = cell.actual_tool_pose(Side::Left).translation.z;
    assert!(
        actual - nominal > 0.003 && actual.abs() < 5e-5,
        "{nominal} {actual}"
    );
}

#[test]
fn tracker_samples_at_50_hz_with_bounded_seeded_error() {
    let cell = SimCell::paper(9);
    let tr = cell.boxed_tracker();
    assert_eq!(tr.bodies(), vec!["pin".to_string(), "stick".to_string()]);
    assert!(matches!(
        tr.pose("peg"),
        Err(DeviceError::UnknownBody { .. })
    ));
    cell.advance(ms(15));
    assert_eq!(tr.pose("pin").unwrap().stamp, Duration::ZERO);
    cell.advance(ms(10));
    assert_eq!(tr.pose("pin").unwrap().stamp, ms(20));
    for id in ObjectId::ALL {
        let m = tr.pose(id.name()).unwrap().pose;
        let t = cell.object_pose(id);
        let e = t.inverse() * m;
        assert!(e.translation.vector.amax() < 0.003 + 5e-4);
        assert!(e.rotation.angle() < 0.05 + 3e-3);
    }
}

fn scripted_run(seed: u64) -> Vec<u64> {
    let cell = SimCell::paper(seed);
    let mut arm = cell.boxed_arm(Side::Left);
    let mut g = cell.boxed_gripper(Side::Right);
    let ft = [cell.boxed_ft(Side::Left), cell.boxed_ft(Side::Right)];
    let tr = cell.boxed_tracker();
    let mut p = arm.tool_pose().unwrap();
    p.translation.vector.z -= 0.02;
    arm.move_cartesian(&p, &CartesianProfile::with_speed(&arm.limits(), 0.1))
        .unwrap();
    g.move_to(0.02, 0.1, 50.0).unwrap();
    let mut out = Vec::new();
    for k in 0..400 {
        cell.advance(ms(1));
        for f in &ft {
            let r = f.read().unwrap();
            out.extend(r.wrench.to_vector6().iter().map(|v| v.to_bits()));
        }
        if k % 10 == 0 {
            let m = tr.pose("stick").unwrap();
            out.extend(m.pose.to_homogeneous().iter().map(|v| v.to_bits()));
            out.extend(
                arm.joint_state()
                    .unwrap()
                    .positions
                    .iter()
                    .map(|v| v.to_bits()),
            );
            out.push(g.state().unwrap().width.to_bits());
        }
    }
    out
}

#[test]
fn same_seed_is_bit_identical_and_seeds_differ() {
    assert_eq!(scripted_run(11), scripted_run(11));
    assert_ne!(scripted_run(11), scripted_run(12));
    let a = SimCell::paper(11).tracker_error(ObjectId::Pin);
    let b = SimCell::paper(12).tracker_error(ObjectId::Pin);
    assert_ne!(a, b);
}

/// An off-centre pin is caught by the first pad that reaches it and pushed to the middle,
/// without the pad pressing into it first (free objects are static, so that would be a large
/// force on the hand).
#[test]
fn off_centre_grasp_catches_the_pin_at_the_first_pad_without_a_force_spike() {
    let cell = SimCell::paper(1);
    let mut arm = cell.boxed_arm(Side::Left);
    let mut g = cell.boxed_gripper(Side::Left);
    let pin = cell.object_pose(ObjectId::Pin);
    let base = cell.base_pose(Side::Left);
    // 2.5 mm off the pin's axis across the closing direction (tool x = world y).
    let centre = pin * nalgebra::Point3::new(0.0, 0.0, 0.015);
    let at = base.inverse()
        * pose_from_xyz_rpy(
            [centre.x, centre.y + 0.0025, centre.z],
            [PI, 0.0, FRAC_PI_2],
        );
    let id = arm
        .move_cartesian(&at, &CartesianProfile::with_speed(&arm.limits(), 0.25))
        .unwrap();
    assert_eq!(
        wait_done(&cell, || arm.status(id), Duration::from_secs(5)),
        CommandStatus::Done
    );
    let id = g.move_to(0.0, 0.05, 40.0).unwrap();
    let mut peak: f64 = 0.0;
    let end = cell.now() + Duration::from_secs(2);
    while cell.now() < end && !g.status(id).is_finished() {
        cell.advance(ms(1));
        peak = peak.max(cell.true_wrench(Side::Left).force.xy().norm());
    }
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileClosing);
    assert!((st.width - 0.008).abs() < 1e-6, "width {}", st.width);
    assert!(peak < 1.0, "lateral force while closing: {peak} N");
    // Centred between the pads.
    let held = cell.object_pose(ObjectId::Pin);
    assert!((held.translation.y - (centre.y + 0.0025)).abs() < 1e-6);
}
