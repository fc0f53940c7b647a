//! Behaviour of the controller other than the spring figures: configuration errors, faults,
//! hybrid selection, contact hysteresis, stop conditions, admittance, saturation.

mod common;

use driver_api::{Pose, Wrench, pose_from_xyz_rpy};
use force_control::*;
use nalgebra::{Vector3, Vector6};
use std::time::Duration;

fn ms(k: u64) -> Duration {
    Duration::from_millis(k)
}

fn controller() -> ForceController {
    ForceController::new(ControllerConfig::default()).unwrap()
}

/// A wrench whose compensated "tool applies" force along base z is `fz_applied` (sensor = base frame).
fn pushing(fz_applied: f64) -> Wrench {
    Wrench::new(Vector3::new(0.0, 0.0, -fz_applied), Vector3::zeros())
}

#[test]
fn bad_configuration_is_an_error_value() {
    let bad_period = ControllerConfig {
        period: Duration::ZERO,
        ..Default::default()
    };
    assert!(matches!(
        ForceController::new(bad_period),
        Err(ConfigError::BadPeriod(_))
    ));
    let bad_cutoff = ControllerConfig {
        filter_cutoff_hz: 600.0,
        ..Default::default()
    };
    assert!(matches!(
        ForceController::new(bad_cutoff),
        Err(ConfigError::BadCutoff { .. })
    ));
    let nan_mass = ControllerConfig {
        compensator: WrenchCompensator::new(Payload::point(f64::NAN, Vector3::zeros())),
        ..Default::default()
    };
    assert!(ForceController::new(nan_mass).is_err());

    let mut c = controller();
    let base = ForceTask::force_along_z(Pose::identity(), -5.0);
    let neg_gain = base.with_gains(ForceGains::Fixed {
        kp: Vector6::repeat(-1e-4),
        kv: Vector6::zeros(),
    });
    assert!(matches!(
        c.configure(neg_gain),
        Err(ConfigError::Negative {
            field: "gains.kp",
            ..
        })
    ));
    let nan_sp = ForceTask::force_along_z(Pose::identity(), f64::NAN);
    assert!(c.configure(nan_sp).is_err());
    let hyst = base.with_contact(ContactDetection {
        threshold_on: 0.5,
        threshold_off: 1.0,
        dwell: ms(1),
    });
    assert!(matches!(
        c.configure(hyst),
        Err(ConfigError::BadHysteresis { .. })
    ));
    let mut limits = Limits::default();
    limits.approach_speed[2] = 1.0;
    assert!(matches!(
        c.configure(base.with_limits(limits)),
        Err(ConfigError::ApproachFasterThanLimit { axis: 2, .. })
    ));
    let stiff_adm = ForceTask::default().with_axis(
        Axis::Z,
        AxisMode::Admittance(Admittance {
            mass: 0.1,
            damping: 10.0,
            stiffness: 1e6,
            setpoint: 0.0,
        }),
    );
    assert!(matches!(
        c.configure(stiff_adm),
        Err(ConfigError::UnstableAdmittance { axis: 2, .. })
    ));
    let no_force_axis = ForceTask::default().with_stop(StopConditions {
        force_reached: Some(ForceReached {
            tolerance: 0.5,
            hold: ms(100),
        }),
        ..Default::default()
    });
    assert_eq!(c.configure(no_force_axis), Err(ConfigError::NoForceAxis));
    // A rejected task leaves the controller idle.
    assert!(c.task().is_none());
    assert_eq!(
        c.set_force_setpoint(Axis::Z, -3.0),
        Err(ConfigError::NotConfigured)
    );
    c.configure(base).unwrap();
    assert_eq!(
        c.set_force_setpoint(Axis::X, -3.0),
        Err(ConfigError::NotForceAxis(Axis::X))
    );
    c.set_force_setpoint(Axis::Z, -3.0).unwrap();
    // Errors print what would be valid.
    let msg = ConfigError::BadCutoff {
        got_hz: 600.0,
        max_hz: 450.0,
    }
    .to_string();
    assert!(msg.contains("(0, 450) Hz"), "{msg}");
}

#[test]
fn idle_is_pure_position_control() {
    let mut c = controller();
    let r = pose_from_xyz_rpy([0.1, 0.2, 0.3], [0.1, 0.2, 0.3]);
    let out = c.update(ms(1), &pushing(50.0), &r, &r);
    assert_eq!(out.commanded_pose, r);
    assert_eq!(out.state.phase, Phase::Idle);
    assert!(out.stop.is_none());
}

#[test]
fn nan_measurement_is_a_fault_that_holds_the_last_safe_pose() {
    let mut c = controller();
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0))
        .unwrap();
    let r = pose_from_xyz_rpy([0.0, 0.0, 0.1], [0.0; 3]);
    let mut last = r;
    for k in 1..50 {
        last = c.update(ms(k), &Wrench::ZERO, &r, &r).commanded_pose;
    }
    let nan = Wrench::new(Vector3::new(0.0, f64::NAN, 0.0), Vector3::zeros());
    let out = c.update(ms(50), &nan, &r, &r);
    assert_eq!(out.stop, Some(StopReason::Fault(Fault::NonFiniteWrench)));
    assert_eq!(out.commanded_pose, last);
    assert_eq!(out.state.phase, Phase::Faulted);
    // Latched: even good input and a moved reference do not resume.
    let moved = pose_from_xyz_rpy([0.5, 0.0, 0.1], [0.0; 3]);
    let out = c.update(ms(51), &Wrench::ZERO, &r, &moved);
    assert_eq!(out.commanded_pose, last);
    assert!(out.stop.unwrap().is_fault());
    // NaN pose on a fresh task.
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0))
        .unwrap();
    let mut bad = r;
    bad.translation.vector.x = f64::INFINITY;
    let out = c.update(ms(60), &Wrench::ZERO, &bad, &r);
    assert_eq!(out.stop, Some(StopReason::Fault(Fault::NonFinitePose)));
    assert!(pose_is_finite(&out.commanded_pose));
}

#[test]
fn over_range_and_clock_faults() {
    let mut c = controller();
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0))
        .unwrap();
    let r = Pose::identity();
    c.update(ms(1), &Wrench::ZERO, &r, &r);
    let big = Wrench::new(Vector3::new(33.0, 0.0, 0.0), Vector3::zeros());
    let out = c.update(ms(2), &big, &r, &r);
    assert_eq!(
        out.stop,
        Some(StopReason::Fault(Fault::SensorOverRange {
            axis: 0,
            value: 33.0,
            limit: 32.0
        }))
    );
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0))
        .unwrap();
    c.update(ms(10), &Wrench::ZERO, &r, &r);
    let out = c.update(ms(10), &Wrench::ZERO, &r, &r);
    assert!(matches!(
        out.stop,
        Some(StopReason::Fault(Fault::ClockNotMonotonic { .. }))
    ));
    // Missed periods are counted, not faults.
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0))
        .unwrap();
    c.update(ms(20), &Wrench::ZERO, &r, &r);
    let out = c.update(ms(25), &Wrench::ZERO, &r, &r);
    assert_eq!(out.state.missed_periods, 4);
    assert!(out.stop.is_none());
}

#[test]
fn hybrid_selection_in_a_tilted_task_frame() {
    // Task frame tilted 30° about x; force on its z, position elsewhere.
    let frame = pose_from_xyz_rpy([0.0; 3], [std::f64::consts::FRAC_PI_6, 0.0, 0.0]);
    let mut c = controller();
    c.configure(ForceTask::force_along_z(frame, -5.0)).unwrap();
    let r = pose_from_xyz_rpy([0.3, 0.1, 0.2], [3.0, 0.1, 0.0]);
    let mut out = None;
    for k in 1..200 {
        out = Some(c.update(ms(k), &Wrench::ZERO, &r, &r));
    }
    let out = out.unwrap();
    let d = frame
        .rotation
        .inverse_transform_vector(&(out.commanded_pose.translation.vector - r.translation.vector));
    assert!(d.x.abs() < 1e-15 && d.y.abs() < 1e-15, "{d:?}");
    assert!(d.z < -1e-4, "moves along task −z in free space: {d:?}");
    assert_eq!(out.commanded_pose.rotation, r.rotation);
    // Free space: the approach speed, 2 mm/s.
    assert!((out.state.perturbation_rate[2] + 0.002).abs() < 1e-12);
    assert_eq!(out.state.phase, Phase::FreeSpace);
}

#[test]
fn contact_hysteresis_and_dwell() {
    // A near-transparent filter, so that the test sees the detector, not the low-pass.
    let mut c = ForceController::new(ControllerConfig {
        filter_cutoff_hz: 400.0,
        ..Default::default()
    })
    .unwrap();
    c.configure(
        ForceTask::force_along_z(Pose::identity(), -5.0).with_contact(ContactDetection {
            threshold_on: 2.0,
            threshold_off: 1.0,
            dwell: ms(5),
        }),
    )
    .unwrap();
    let r = Pose::identity();
    let mut t = 0;
    let mut run = |c: &mut ForceController, f: f64, n: u64| {
        let mut o = None;
        for _ in 0..n {
            t += 1;
            o = Some(c.update(ms(t), &pushing(f), &r, &r));
        }
        o.unwrap().state
    };
    assert!(!run(&mut c, 0.0, 20).in_contact);
    assert!(
        !run(&mut c, 1.5, 100).in_contact,
        "between thresholds: stays out"
    );
    // A 2 ms spike above threshold_on is shorter than the dwell.
    assert!(!run(&mut c, 10.0, 2).in_contact);
    assert!(!run(&mut c, 1.5, 50).in_contact);
    assert!(run(&mut c, 3.0, 60).in_contact);
    assert!(
        run(&mut c, 1.5, 100).in_contact,
        "between thresholds: stays in"
    );
    assert!(
        run(&mut c, 0.0, 2).in_contact,
        "dwell before losing contact"
    );
    assert!(!run(&mut c, 0.0, 100).in_contact);
}

fn run_until_stop(
    c: &mut ForceController,
    f: impl Fn(u64) -> f64,
    sensor: impl Fn(u64) -> Pose,
    n: u64,
) -> (u64, ControlOutput) {
    let r = Pose::identity();
    let mut last = None;
    for k in 1..=n {
        let out = c.update(ms(k), &pushing(f(k)), &sensor(k), &r);
        if out.stop.is_some() {
            return (k, out);
        }
        last = Some(out);
    }
    (n + 1, last.unwrap())
}

#[test]
fn force_reached_needs_the_hold_time() {
    let mut c = controller();
    c.configure(
        ForceTask::force_along_z(Pose::identity(), 5.0).with_stop(StopConditions {
            force_reached: Some(ForceReached {
                tolerance: 0.3,
                hold: ms(200),
            }),
            ..Default::default()
        }),
    )
    .unwrap();
    // 5 N from t=100 ms; a 1 ms glitch at 200 ms restarts the hold.
    let (k, out) = run_until_stop(
        &mut c,
        |k| if k < 100 || k == 200 { 0.0 } else { 5.0 },
        |_| Pose::identity(),
        2000,
    );
    assert_eq!(out.stop, Some(StopReason::ForceReached));
    assert!((400..460).contains(&k), "fired at {k} ms");
    // Latched, and the perturbation is frozen.
    let r = Pose::identity();
    let o2 = c.update(ms(k + 1), &pushing(0.0), &r, &r);
    assert_eq!(o2.stop, Some(StopReason::ForceReached));
    assert_eq!(o2.state.phase, Phase::Stopped);
    assert_eq!(o2.commanded_pose, out.commanded_pose);
}

#[test]
fn displacement_and_timeout_and_force_limit() {
    let mut c = controller();
    let task = ForceTask::force_along_z(Pose::identity(), -5.0).with_stop(StopConditions {
        displacement: Some(DisplacementReached {
            direction: Vector3::new(0.0, 0.0, -2.0),
            distance: 0.003,
        }),
        timeout: Some(ms(1000)),
        ..Default::default()
    });
    c.configure(task).unwrap();
    // The measured tool moves down 10 µm per ms: 3 mm at 300 ms.
    let (k, out) = run_until_stop(
        &mut c,
        |_| 0.0,
        |k| pose_from_xyz_rpy([0.0, 0.0, -1e-5 * k as f64], [0.0; 3]),
        2000,
    );
    assert!(matches!(
        out.stop,
        Some(StopReason::DisplacementReached { .. })
    ));
    assert!((300..=302).contains(&k), "{k}");

    c.configure(task).unwrap();
    let (k, out) = run_until_stop(&mut c, |_| 0.0, |_| Pose::identity(), 2000);
    assert_eq!(out.stop, Some(StopReason::Timeout));
    assert_eq!(k, 1001);

    c.configure(task.with_stop(StopConditions {
        force_limit: Some(20.0),
        ..Default::default()
    }))
    .unwrap();
    let (k, out) = run_until_stop(
        &mut c,
        |k| if k > 50 { 25.0 } else { 0.0 },
        |_| Pose::identity(),
        200,
    );
    assert!(matches!(out.stop, Some(StopReason::ForceLimit { .. })));
    assert_eq!(k, 51, "the force limit reads the unfiltered force");
}

#[test]
fn force_drop_relative_to_setpoint_and_to_peak() {
    let mut c = controller();
    let task = ForceTask::force_along_z(Pose::identity(), -5.0).with_stop(StopConditions {
        force_drop: Some(ForceDrop {
            amount: DropAmount::Relative(0.5),
            reference: DropReference::Setpoint,
        }),
        ..Default::default()
    });
    c.configure(task).unwrap();
    // Rising to 5 N does not fire (not armed); falling to 1 N after it does.
    let (k, out) = run_until_stop(
        &mut c,
        |k| {
            if k < 300 {
                -5.0 * (k as f64 / 200.0).min(1.0)
            } else {
                -1.0
            }
        },
        |_| Pose::identity(),
        1000,
    );
    assert!(
        matches!(out.stop, Some(StopReason::ForceDrop { .. })),
        "{out:?}"
    );
    assert!((300..320).contains(&k), "{k}");

    // Pull: admittance on z, force drops 3 N below its 12 N peak.
    let pull = ForceTask::default()
        .with_axis(
            Axis::Z,
            AxisMode::Admittance(Admittance {
                mass: 2.0,
                damping: 400.0,
                stiffness: 2000.0,
                setpoint: 0.0,
            }),
        )
        .with_stop(StopConditions {
            force_drop: Some(ForceDrop {
                amount: DropAmount::Absolute(3.0),
                reference: DropReference::Peak,
            }),
            ..Default::default()
        });
    c.configure(pull).unwrap();
    let profile = |k: u64| {
        let k = k as f64;
        if k < 400.0 {
            -12.0 * k / 400.0
        } else {
            -12.0 + 0.05 * (k - 400.0)
        }
    };
    let (k, out) = run_until_stop(&mut c, profile, |_| Pose::identity(), 2000);
    match out.stop {
        Some(StopReason::ForceDrop { reference, .. }) => {
            assert!((reference - 12.0).abs() < 0.3, "{reference}")
        }
        other => panic!("{other:?}"),
    }
    assert!((450..520).contains(&k), "{k}");
}

#[test]
fn admittance_settles_to_f_over_k() {
    let mut c = controller();
    let (m, d, k) = (2.0, 200.0, 5000.0);
    c.configure(ForceTask::default().with_axis(
        Axis::X,
        AxisMode::Admittance(Admittance {
            mass: m,
            damping: d,
            stiffness: k,
            setpoint: 0.0,
        }),
    ))
    .unwrap();
    // The environment pushes the tool along +x with 10 N: the tool applies −10 N, so f_e = +10 N.
    let push = Wrench::new(Vector3::new(10.0, 0.0, 0.0), Vector3::zeros());
    let r = Pose::identity();
    let mut out = None;
    for t in 1..3000 {
        out = Some(c.update(ms(t), &push, &r, &r));
    }
    let out = out.unwrap();
    assert!(
        (out.state.perturbation[0] - 10.0 / k).abs() < 1e-6,
        "{:?}",
        out.state.perturbation
    );
    assert!((out.commanded_pose.translation.vector.x - 10.0 / k).abs() < 1e-6);
    assert_eq!(out.commanded_pose.translation.vector.y, 0.0);
}

#[test]
fn perturbation_limit_holds_and_flags() {
    let mut c = controller();
    let limits = Limits {
        max_translation: 0.001,
        ..Default::default()
    };
    c.configure(ForceTask::force_along_z(Pose::identity(), -5.0).with_limits(limits))
        .unwrap();
    let r = Pose::identity();
    let mut out = None;
    for t in 1..2000 {
        out = Some(c.update(ms(t), &Wrench::ZERO, &r, &r));
    }
    let out = out.unwrap();
    assert!(out.state.perturbation.fixed_rows::<3>(0).norm() <= 0.001);
    assert!(out.state.perturbation[2] < -0.00099);
    assert!(out.state.perturbation_limited);
}

#[test]
fn gravity_compensated_when_the_tool_tilts() {
    // A 1 kg tool, tared pointing down, then tilted: no spurious contact.
    let payload = Payload::point(1.0, Vector3::new(0.0, 0.0, 0.08));
    let mut c = ForceController::new(ControllerConfig {
        compensator: WrenchCompensator::new(payload),
        ..Default::default()
    })
    .unwrap();
    let bias = Wrench::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, 0.0, 0.0));
    let raw_at = |p: &Pose| bias + WrenchCompensator::new(payload).gravity_wrench(p);
    let down = pose_from_xyz_rpy([0.3, 0.0, 0.3], [std::f64::consts::PI, 0.0, 0.0]);
    c.tare(&raw_at(&down), &down).unwrap();
    c.configure(ForceTask::force_along_z(Pose::identity(), 0.0))
        .unwrap();
    for t in 1..500u64 {
        let tilt = pose_from_xyz_rpy(
            [0.3, 0.0, 0.3],
            [std::f64::consts::PI - 0.001 * t as f64, 0.3, 0.0],
        );
        let out = c.update(ms(t), &raw_at(&tilt), &tilt, &tilt);
        assert!(
            out.state.contact_force < 1e-9,
            "t={t}: {}",
            out.state.contact_force
        );
        assert!(!out.state.in_contact);
    }
}

#[test]
fn fixed_gains_follow_the_paper_law() {
    // In contact with a constant force error, ẋ_f = kp·f_e exactly (kv·ḟ_e = 0).
    let kp = 2e-4;
    let mut c = controller();
    c.configure(
        ForceTask::force_along_z(Pose::identity(), -5.0).with_gains(ForceGains::Fixed {
            kp: Vector6::repeat(kp),
            kv: Vector6::repeat(1e-5),
        }),
    )
    .unwrap();
    let r = Pose::identity();
    let mut out = None;
    for t in 1..300 {
        out = Some(c.update(ms(t), &pushing(-3.0), &r, &r));
    }
    let out = out.unwrap();
    assert!(out.state.in_contact);
    assert!((out.state.force_error[2] + 2.0).abs() < 1e-9);
    assert!((out.state.perturbation_rate[2] - kp * -2.0).abs() < 1e-9);
}

/// A peg's centre of compliance at its tip: a force through the tip is no torque about it (the
/// TCP would read one), and the tool turns about the tip, which stays put.
#[test]
fn the_compliance_centre_moves_the_torque_point_and_the_turn() {
    let tip = Vector3::new(0.0, 0.0, -0.03);
    let task = |centre: Vector3<f64>| {
        ForceTask::default()
            .with_axis(Axis::Rx, AxisMode::Force { setpoint: 0.0 })
            .with_axis(Axis::Ry, AxisMode::Force { setpoint: 0.0 })
            .with_gains(ForceGains::Fixed {
                kp: Vector6::repeat(1.0),
                kv: Vector6::zeros(),
            })
            .with_compliance_centre(centre)
    };
    let r = Pose::identity();
    // 2 N along x at the tip, as the sensor (= TCP = base frame) reads it.
    let f = Vector3::new(2.0, 0.0, 0.0);
    let through_tip = Wrench::new(f, tip.cross(&f));
    let turn = |centre: Vector3<f64>, w: &Wrench| {
        let mut c = controller();
        c.configure(task(centre)).unwrap();
        let mut out = r;
        for k in 1..=200 {
            out = c.update(ms(k), w, &r, &r).commanded_pose;
        }
        out
    };
    let about_tip = turn(tip, &through_tip);
    assert!(
        about_tip.rotation.angle() < 1e-9,
        "{:?}",
        about_tip.rotation
    );
    let about_tcp = turn(Vector3::zeros(), &through_tip);
    assert!(
        about_tcp.rotation.angle() > 1e-3,
        "{:?}",
        about_tcp.rotation
    );

    // A pure couple turns the tool about the tip: the tip's commanded point stays put, the TCP
    // swings.
    let couple = Wrench::new(Vector3::zeros(), Vector3::new(0.0, 0.05, 0.0));
    let out = turn(tip, &couple);
    assert!(out.rotation.angle() > 1e-3, "{:?}", out.rotation);
    let tip_now = out.translation.vector + out.rotation * tip;
    assert!((tip_now - tip).norm() < 1e-12, "tip moved to {tip_now:?}");
    assert!(
        out.translation.vector.norm() > 1e-5,
        "the TCP did not swing"
    );

    // Beyond 0.5 m from the TCP it is refused with its field.
    let mut c = controller();
    assert!(matches!(
        c.configure(task(Vector3::new(0.0, 0.0, 0.6))),
        Err(ConfigError::OutOfRange {
            field: "task.compliance_centre",
            ..
        })
    ));
}
