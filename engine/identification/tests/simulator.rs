//! The estimate against the simulated cell (driver-sim): the regressor against the simulator's
//! own wrench, and a trajectory that does not excite a parameter.

use arm_kinematics::{ArmModel, JointVector, Pose};
use driver_api::{Arm, CommandStatus, ForceTorqueSensor, JointProfile};
use driver_sim::{Side, SimCell, SimConfig};
use force_control::{InertialParameters, SensorMotion, regressor};
use nalgebra::Vector3;
use payload_identification::{GRAVITY_IN_BASE, sensor_on_flange_axis};
use std::time::Duration;

const DT: f64 = 0.001;

fn quiet() -> SimConfig {
    let mut c = SimConfig::paper();
    c.ft.noise_force = [0.0; 3];
    c.ft.noise_torque = [0.0; 3];
    c.ft.offset_force_max = 0.0;
    c.ft.offset_torque_max = 0.0;
    c.workspace.min = [-1.5, -1.5, -0.02];
    c.workspace.max = [1.5, 1.5, 1.5];
    c
}

fn truth(c: &SimConfig) -> InertialParameters {
    let i = c.ft.end_effector_inertia;
    InertialParameters {
        mass: c.ft.end_effector_mass,
        com: Vector3::from(c.ft.end_effector_com),
        inertia_at_com: force_control::Payload::inertia_from_components(&i),
    }
}

/// A smooth joint trajectory, well inside the limits and the servo's reach.
fn q_of(q0: &JointVector, t: f64) -> JointVector {
    // A quintic smoothstep: velocity and acceleration continuous.
    let x = (t / 0.5).min(1.0);
    let ramp = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    JointVector::from_fn(|j, _| {
        let j = j as f64;
        q0[j as usize] + ramp * 0.35 * ((1.1 + 0.3 * j) * t + j).sin()
    })
}

fn move_to(sim: &SimCell, arm: &mut driver_sim::SimArm, q: &JointVector) {
    let id = arm.move_joints(q, &JointProfile::new(0.3, 0.3)).unwrap();
    while arm.status(id) != CommandStatus::Done {
        sim.step(Duration::from_millis(1));
    }
}

#[test]
fn the_regressor_matches_finite_differences_of_the_simulators_wrench() {
    let config = quiet();
    let sim = SimCell::new(config.clone(), 1).unwrap();
    let mut arm = sim.arm(Side::Left);
    let q0 = JointVector::new(0.0, 0.3, 1.4, 0.0, 1.0, 0.0);
    move_to(&sim, &mut arm, &q0);
    let base_rotation = sim.base_pose(Side::Left).rotation;
    let g_base = base_rotation.inverse() * GRAVITY_IN_BASE;
    let mut poses: Vec<Pose> = Vec::new();
    let mut wrenches = Vec::new();
    for k in 0..3000 {
        arm.servo_joints(&q_of(&q0, (k + 1) as f64 * DT)).unwrap();
        sim.step(Duration::from_millis(1));
        poses.push(sim.sensor_pose_in_base(Side::Left));
        wrenches.push(sim.true_wrench(Side::Left));
    }
    let phi = truth(&config).to_vector();
    let (mut worst_f, mut worst_t, mut peak_inertial) = (0.0f64, 0.0f64, 0.0f64);
    let (mut sum_f, mut sum_t, mut count) = (0.0, 0.0, 0.0);
    for n in 600..2990 {
        // The simulator differences the pose backwards (its acceleration at n is the centred
        // second difference at n − 1), so the motion is taken from poses n − 2 .. n.
        let (p0, p1, p2) = (&poses[n - 2], &poses[n - 1], &poses[n]);
        let r1 = p1.rotation;
        let acc_base = (p2.translation.vector - 2.0 * p1.translation.vector
            + p0.translation.vector)
            / (DT * DT);
        let w_a = (p0.rotation.inverse() * r1).scaled_axis() / DT;
        let w_b = (r1.inverse() * p2.rotation).scaled_axis() / DT;
        let motion = SensorMotion {
            linear_acceleration: r1.inverse() * acc_base,
            angular_velocity: w_b,
            angular_acceleration: (w_b - w_a) / DT,
        };
        // Gravity at the current pose, as the simulator takes it.
        let g = p2.rotation.inverse() * g_base;
        let predicted = regressor(&g, &motion) * phi;
        let at_rest = regressor(&g, &SensorMotion::REST) * phi;
        let w = wrenches[n].to_vector6();
        let (ef, et) = (
            (w - predicted).fixed_rows::<3>(0).norm(),
            (w - predicted).fixed_rows::<3>(3).norm(),
        );
        worst_f = worst_f.max(ef);
        worst_t = worst_t.max(et);
        (sum_f, sum_t, count) = (sum_f + ef * ef, sum_t + et * et, count + 1.0);
        peak_inertial = peak_inertial.max((predicted - at_rest).fixed_rows::<3>(0).norm());
    }
    // The motion is large enough that the inertial part matters, and A φ is the simulator's
    // wrench but for the tool body's spring (0.4 kg on 2e4 N/m at damping 0.7: its
    // acceleration lags the tool's by about 2ζ/ω_n = 6 ms, so m·ȧ·6 ms, a few mN, at a lever
    // of the tool point's 0.2 m) and the 1 ms frame mismatches. Measured: 3.2e-3 N and
    // 2.1e-4 N·m RMS, 0.010 N and 1.1e-3 N·m at worst; the bounds are the sensor's noise σ
    // (0.01 N, 3e-4 N·m) RMS and twice the measured worst.
    let (rms_f, rms_t) = ((sum_f / count).sqrt(), (sum_t / count).sqrt());
    eprintln!(
        "peak inertial {peak_inertial:.3} N; A φ off by RMS {rms_f:.2e} N, {rms_t:.2e} N·m, worst {worst_f:.2e} N, {worst_t:.2e} N·m"
    );
    assert!(peak_inertial > 0.3, "inertial load only {peak_inertial} N");
    assert!(
        rms_f < 0.01 && worst_f < 0.02,
        "force off by {rms_f} RMS, {worst_f} N worst"
    );
    assert!(
        rms_t < 3e-4 && worst_t < 2.2e-3,
        "torque off by {rms_t} RMS, {worst_t} N·m worst"
    );
}

#[test]
fn the_sensor_frame_is_the_models() {
    let config = quiet();
    let sim = SimCell::new(config.clone(), 1).unwrap();
    let arm = sim.arm(Side::Left);
    let model =
        ArmModel::vs060_with_limits(arm_kinematics::Vs060Limits::Lab).with_tool_stack(&config.tool);
    let q = arm.joint_state().unwrap().positions;
    let s = model.flange_pose(&q) * sensor_on_flange_axis(config.ft.sensor_offset);
    let truth = sim.sensor_pose_in_base(Side::Left);
    assert!((s.translation.vector - truth.translation.vector).norm() < 1e-9);
    assert!(s.rotation.angle_to(&truth.rotation) < 1e-9);
    let _ = sim.ft(Side::Left).read().unwrap();
}
