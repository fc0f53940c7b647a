//! Invariants of the controller under arbitrary (finite) inputs: the perturbation never exceeds
//! its limit, the perturbation rate never exceeds the speed limit, position axes track the
//! reference exactly, and nothing panics on arbitrary (even non-finite) input.

use driver_api::{Pose, Wrench, pose_from_xyz_rpy};
use force_control::*;
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use std::time::Duration;

fn wrench() -> impl Strategy<Value = Wrench> {
    (
        prop::array::uniform3(-30.0..30.0f64),
        prop::array::uniform3(-2.0..2.0f64),
    )
        .prop_map(|(f, t)| Wrench::new(Vector3::from(f), Vector3::from(t)))
}

fn pose() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-0.5..0.5f64),
        prop::array::uniform3(-3.1..3.1f64),
    )
        .prop_map(|(p, r)| pose_from_xyz_rpy(p, r))
}

fn mode() -> impl Strategy<Value = AxisMode> {
    prop_oneof![
        Just(AxisMode::Position),
        (-20.0..20.0f64).prop_map(|setpoint| AxisMode::Force { setpoint }),
        (0.5..5.0f64, 0.0..100.0f64, 0.0..1000.0f64).prop_map(|(mass, damping, stiffness)| {
            AxisMode::Admittance(Admittance {
                mass,
                damping,
                stiffness,
                setpoint: 0.0,
            })
        }),
    ]
}

fn gains() -> impl Strategy<Value = ForceGains> {
    prop_oneof![
        Just(ForceGains::default()),
        (0.0..0.1f64, 0.0..0.01f64).prop_map(|(kp, kv)| ForceGains::Fixed {
            kp: Vector6::repeat(kp),
            kv: Vector6::repeat(kv)
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invariants_hold(
        frame in pose(),
        modes in prop::array::uniform6(mode()),
        gains in gains(),
        max_speed in 1e-4..0.05f64,
        max_translation in 1e-4..0.01f64,
        max_rotation in 1e-3..0.1f64,
        reference in pose(),
        drift in prop::array::uniform3(-1e-3..1e-3f64),
        wrenches in prop::collection::vec(wrench(), 50..200),
    ) {
        let mut limits = Limits {
            max_speed: Vector6::repeat(max_speed),
            approach_speed: Vector6::repeat(max_speed / 2.0),
            max_translation,
            max_rotation,
        };
        limits.max_speed[5] = max_speed * 3.0;
        let mut task = ForceTask::default().with_frame(frame).with_gains(gains).with_limits(limits);
        task.axes = modes;
        let mut c = ForceController::new(ControllerConfig::default()).unwrap();
        if c.configure(task).is_err() {
            // Only unstable admittance can be refused here.
            return Ok(());
        }
        let dt = c.period();
        let mut prev: Vector6<f64> = Vector6::zeros();
        let mut reference = reference;
        for (k, w) in wrenches.iter().enumerate() {
            reference.translation.vector += Vector3::from(drift);
            let out = c.update(Duration::from_millis(k as u64 + 1), w, &reference, &reference);
            prop_assert!(out.stop.is_none(), "{:?}", out.stop);
            let x = out.state.perturbation;
            prop_assert!(x.fixed_rows::<3>(0).norm() <= max_translation * (1.0 + 1e-9));
            prop_assert!(x.fixed_rows::<3>(3).norm() <= max_rotation * (1.0 + 1e-9));
            for i in 0..6 {
                let step = (x[i] - prev[i]).abs();
                prop_assert!(step <= limits.max_speed[i] * dt * (1.0 + 1e-9) + 1e-18, "axis {i}: {step}");
                prop_assert!(out.state.perturbation_rate[i].abs() <= limits.max_speed[i] * (1.0 + 1e-12));
            }
            prev = x;
            // Position axes: the commanded pose equals the reference along/about them.
            let d = frame.rotation.inverse_transform_vector(&(out.commanded_pose.translation.vector - reference.translation.vector));
            let dr = frame.rotation.inverse_transform_vector(&(out.commanded_pose.rotation * reference.rotation.inverse()).scaled_axis());
            for i in 0..3 {
                if matches!(modes[i], AxisMode::Position) {
                    prop_assert!(d[i].abs() < 1e-12, "axis {i} drifted {}", d[i]);
                }
            }
            let all_rot_position = (3..6).all(|i| matches!(modes[i], AxisMode::Position));
            if all_rot_position {
                prop_assert_eq!(out.commanded_pose.rotation, reference.rotation);
            } else {
                for i in 3..6 {
                    if matches!(modes[i], AxisMode::Position) {
                        prop_assert!(dr[i - 3].abs() < 1e-9, "rot axis {i} drifted {}", dr[i - 3]);
                    }
                }
            }
        }
    }

    #[test]
    fn never_panics_on_arbitrary_input(
        values in prop::collection::vec(prop::array::uniform6(prop_oneof![
            4 => -200.0..200.0f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
        ]), 1..60),
        times in prop::collection::vec(0u64..5, 1..60),
    ) {
        let mut c = ForceController::new(ControllerConfig::default()).unwrap();
        c.configure(ForceTask::force_along_z(Pose::identity(), -5.0)).unwrap();
        let mut t = 0;
        for (v, dt) in values.iter().zip(times.iter().cycle()) {
            t += dt;
            let w = Wrench::from_vector6(&Vector6::from_row_slice(v));
            let mut p = Pose::identity();
            p.translation.vector.x = v[0] * 1e-3;
            let out = c.update(Duration::from_millis(t), &w, &p, &Pose::identity());
            prop_assert!(pose_is_finite(&out.commanded_pose));
        }
    }
}
