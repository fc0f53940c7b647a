//! The wrist sensor's motion from the arm's joint motion: what the regressor
//! [`force_control::regressor`] needs (the sensor origin's acceleration, the frame's angular
//! velocity and acceleration, all in the sensor frame) and the gravity it sees.
//!
//! Computed by one forward pass of the Newton–Euler velocity recursion in the base frame, so
//! `J̇ q̇` is exact rather than a finite difference:
//!
//! ```text
//! ω_i = ω_{i−1} + z_i q̇_i                    α_i = α_{i−1} + z_i q̈_i + ω_{i−1} × z_i q̇_i
//! a(o_{i+1}) = a(o_i) + α_i × r_i + ω_i × (ω_i × r_i),   r_i = o_{i+1} − o_i
//! ```
//!
//! (`z_i` the axis of joint `i`, fixed in link `i−1`, so `ż_i = ω_{i−1} × z_i`; `o_i` its
//! origin, on the axis, fixed in both links.) The last step goes from the last joint's origin to
//! the sensor origin, so the acceleration is the sensor's, not the tool point's.

use arm_kinematics::{ArmModel, DOF, JointVector, Pose};
use force_control::{STANDARD_GRAVITY, SensorMotion};
use nalgebra::{UnitQuaternion, Vector3};

/// Gravity in the arm's base frame (z up), m/s².
pub const GRAVITY_IN_BASE: Vector3<f64> = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY);

/// The sensor's motion in the sensor frame, and the sensor's orientation in the base frame.
///
/// `sensor_in_flange` is the sensor frame in the flange frame (the simulated cell's sensor sits
/// `FtConfig::sensor_offset` along the flange z axis).
pub fn sensor_motion(
    model: &ArmModel,
    q: &JointVector,
    qd: &JointVector,
    qdd: &JointVector,
    sensor_in_flange: &Pose,
) -> (SensorMotion, UnitQuaternion<f64>) {
    let frames = model.joint_frames(q);
    let mut omega = Vector3::zeros();
    let mut alpha = Vector3::zeros();
    // The first joint's origin is fixed in the base frame.
    let mut acc = Vector3::zeros();
    for i in 0..DOF {
        let z = frames.axes[i];
        let omega_parent = omega;
        omega += z * qd[i];
        alpha += z * qdd[i] + omega_parent.cross(&z) * qd[i];
        let from = frames.origin(i);
        let to = if i + 1 < DOF {
            frames.origin(i + 1)
        } else {
            (frames.flange() * sensor_in_flange).translation.vector
        };
        let r = to - from;
        acc += alpha.cross(&r) + omega.cross(&omega.cross(&r));
    }
    let sensor = frames.flange() * sensor_in_flange;
    let to_sensor = sensor.rotation.inverse();
    (
        SensorMotion {
            linear_acceleration: to_sensor * acc,
            angular_velocity: to_sensor * omega,
            angular_acceleration: to_sensor * alpha,
        },
        sensor.rotation,
    )
}

/// The sensor origin's linear velocity in the base frame (`J_s q̇`, the Jacobian of the sensor
/// origin), for reports and tests.
pub fn sensor_velocity(
    model: &ArmModel,
    q: &JointVector,
    qd: &JointVector,
    sensor_in_flange: &Pose,
) -> Vector3<f64> {
    let frames = model.joint_frames(q);
    let p = (frames.flange() * sensor_in_flange).translation.vector;
    let j = arm_kinematics::jacobian_from_frames(&frames, &p);
    (j * qd).fixed_rows::<3>(0).into_owned()
}

/// Gravity (`g = (0, 0, −9.80665)` in the base frame) in the sensor frame.
pub fn gravity_in_sensor(base_to_sensor: &UnitQuaternion<f64>) -> Vector3<f64> {
    base_to_sensor.inverse() * GRAVITY_IN_BASE
}

/// The simulated cell's sensor frame: `offset` along the flange z axis, axes the flange's.
pub fn sensor_on_flange_axis(offset: f64) -> Pose {
    Pose::translation(0.0, 0.0, offset)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use arm_kinematics::{ToolStack, Vs060Limits};

    fn arm() -> ArmModel {
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default())
    }

    /// A smooth joint trajectory with every joint moving at its own frequencies.
    fn q_of(t: f64) -> JointVector {
        JointVector::from_fn(|j, _| {
            let j = j as f64;
            0.3 + 0.1 * j + 0.6 * (1.3 * t + j).sin() + 0.25 * (2.9 * t - 0.5 * j).cos()
        })
    }

    fn qd_of(t: f64) -> JointVector {
        JointVector::from_fn(|j, _| {
            let j = j as f64;
            0.6 * 1.3 * (1.3 * t + j).cos() - 0.25 * 2.9 * (2.9 * t - 0.5 * j).sin()
        })
    }

    fn qdd_of(t: f64) -> JointVector {
        JointVector::from_fn(|j, _| {
            let j = j as f64;
            -0.6 * 1.69 * (1.3 * t + j).sin() - 0.25 * 8.41 * (2.9 * t - 0.5 * j).cos()
        })
    }

    /// Five-point central difference of `f` at `t`.
    fn d5<T, F>(f: F, t: f64, h: f64) -> T
    where
        F: Fn(f64) -> T,
        T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
    {
        (f(t - 2.0 * h) - f(t + 2.0 * h) + (f(t + h) - f(t - h)) * 8.0) * (1.0 / (12.0 * h))
    }

    fn close(got: &Vector3<f64>, want: &Vector3<f64>, what: &str, t: f64) {
        let err = (got - want).norm() / want.norm().max(1.0);
        assert!(
            err < 1e-6,
            "{what} at t = {t}: {got:?} vs {want:?} ({err:e})"
        );
    }

    #[test]
    fn sensor_motion_matches_finite_differences_of_the_forward_kinematics() {
        let model = arm();
        let s_in_f = Pose::from_parts(
            nalgebra::Translation3::new(0.003, -0.002, 0.024),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        );
        let pose = |t: f64| model.flange_pose(&q_of(t)) * s_in_f;
        let position = |t: f64| pose(t).translation.vector;
        // ω in the sensor frame: vee(Rᵀ Ṙ), by differencing the rotation's log about R(t).
        let omega_fd = |t: f64| {
            let r0 = pose(t).rotation;
            d5(|s| (r0.inverse() * pose(s).rotation).scaled_axis(), t, 1e-3)
        };
        let h = 1e-3;
        for i in 0..40 {
            let t = 0.37 * i as f64;
            let (m, r) = sensor_motion(&model, &q_of(t), &qd_of(t), &qdd_of(t), &s_in_f);
            assert_relative_eq!(r, pose(t).rotation, epsilon = 1e-12);
            let v_fd = d5(position, t, h);
            let v = sensor_velocity(&model, &q_of(t), &qd_of(t), &s_in_f);
            close(&v, &v_fd, "velocity", t);
            let a_fd = r.inverse() * d5(|s| d5(position, s, h), t, h);
            close(&m.linear_acceleration, &a_fd, "linear acceleration", t);
            close(&m.angular_velocity, &omega_fd(t), "angular velocity", t);
            // α in the sensor frame is the derivative of ω's sensor-frame components
            // (d/dt Rᵀω_b = −ω_s × ω_s + α_s).
            let alpha_fd = d5(
                |s| {
                    let r_s = pose(s).rotation;
                    d5(|u| (r_s.inverse() * pose(u).rotation).scaled_axis(), s, h)
                },
                t,
                h,
            );
            close(
                &m.angular_acceleration,
                &alpha_fd,
                "angular acceleration",
                t,
            );
        }
    }

    #[test]
    fn at_rest_there_is_no_motion_and_gravity_is_the_base_frames_turned() {
        let model = arm();
        let q = JointVector::new(0.2, 0.5, 1.2, -0.3, 1.0, 0.4);
        let z = JointVector::zeros();
        let (m, r) = sensor_motion(&model, &q, &z, &z, &sensor_on_flange_axis(0.024));
        assert_eq!(m, SensorMotion::REST);
        let g = gravity_in_sensor(&r);
        assert_relative_eq!(r * g, GRAVITY_IN_BASE, epsilon = 1e-12);
        // Tool pointing down (flange z along −z of the base): gravity is +z in the sensor.
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        assert_relative_eq!(
            gravity_in_sensor(&down),
            Vector3::new(0.0, 0.0, STANDARD_GRAVITY),
            epsilon = 1e-12
        );
    }

    #[test]
    fn the_acceleration_is_the_sensors_not_the_tool_points() {
        // Spinning the last joint alone: the sensor on the axis has no centripetal acceleration.
        let model = arm();
        let q = JointVector::new(0.0, 0.3, 1.2, 0.0, 0.8, 0.0);
        let mut qd = JointVector::zeros();
        qd[5] = 3.0;
        let on_axis = sensor_on_flange_axis(0.024);
        let (m, _) = sensor_motion(&model, &q, &qd, &JointVector::zeros(), &on_axis);
        assert!(m.linear_acceleration.norm() < 1e-12);
        assert_relative_eq!(
            m.angular_velocity,
            Vector3::new(0.0, 0.0, 3.0),
            epsilon = 1e-12
        );
        // 5 cm off the axis: ω² r towards the axis.
        let off = Pose::translation(0.05, 0.0, 0.024);
        let (m, _) = sensor_motion(&model, &q, &qd, &JointVector::zeros(), &off);
        assert_relative_eq!(
            m.linear_acceleration,
            Vector3::new(-9.0 * 0.05, 0.0, 0.0),
            epsilon = 1e-12
        );
    }
}
