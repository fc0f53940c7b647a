//! The sensor frame's motion, estimated from its pose every control period: what the dynamic
//! compensation needs (paper, Section III-D: velocities and accelerations from the arm's state,
//! filtered).
//!
//! The pose comes from the arm's joint state through the kinematics (every backend reports it).
//! Velocities are backward differences, low-passed by a 2nd-order Butterworth; accelerations
//! are the filtered velocities' smoothed derivatives ([`Differentiator`]). The angular velocity
//! is taken in the sensor frame (`log(R_prevᵀ R) / dt`), where its derivative is the angular
//! acceleration in the sensor frame too. Allocation-free.

use crate::dynamics::SensorMotion;
use crate::error::ConfigError;
use crate::filter::{Butterworth2, Differentiator};
use crate::pose_is_finite;
use driver_api::{Pose, Timestamp};
use nalgebra::Vector3;

/// Cutoff of the velocity filter, Hz: the arm's accelerations change over tens of ms (its
/// servo lag and acceleration limits), the joint encoders' steps and the pose's rounding
/// every period.
pub const MOTION_FILTER_HZ: f64 = 25.0;
/// Smoothing of the acceleration estimate, s.
pub const MOTION_DERIVATIVE_TAU: f64 = 0.004;

#[derive(Debug, Clone, Copy)]
pub struct MotionEstimator {
    period: f64,
    last: Option<(Timestamp, Pose)>,
    velocity: [Butterworth2; 6],
    acceleration: [Differentiator; 6],
    motion: SensorMotion,
}

impl MotionEstimator {
    /// For updates every `period_s` (the control period).
    pub fn new(period_s: f64) -> Result<Self, ConfigError> {
        let lp = Butterworth2::low_pass(MOTION_FILTER_HZ, period_s)?;
        let d = Differentiator::new(period_s, MOTION_DERIVATIVE_TAU)?;
        Ok(Self {
            period: period_s,
            last: None,
            velocity: [lp; 6],
            acceleration: [d; 6],
            motion: SensorMotion::REST,
        })
    }

    /// The latest estimate (at rest until two poses have been seen).
    pub fn motion(&self) -> SensorMotion {
        self.motion
    }

    /// Forgets the history: the next pose starts from rest (after a stop or a gap).
    pub fn reset(&mut self) {
        self.last = None;
        for f in &mut self.velocity {
            f.reset(0.0);
        }
        for d in &mut self.acceleration {
            d.reset();
        }
        self.motion = SensorMotion::REST;
    }

    /// The sensor pose (base frame) at `now`. A repeated or non-finite pose, or a time that
    /// does not advance, changes nothing; a gap of more than five periods restarts from rest.
    pub fn observe(&mut self, now: Timestamp, pose: &Pose) {
        if !pose_is_finite(pose) {
            return;
        }
        let Some((t0, p0)) = self.last else {
            self.last = Some((now, *pose));
            return;
        };
        if now <= t0 {
            return;
        }
        let dt = (now - t0).as_secs_f64();
        if dt > 5.0 * self.period {
            self.reset();
            self.last = Some((now, *pose));
            return;
        }
        let v = (pose.translation.vector - p0.translation.vector) / dt;
        let w = (p0.rotation.inverse() * pose.rotation).scaled_axis() / dt;
        let raw = [v.x, v.y, v.z, w.x, w.y, w.z];
        let mut out = [0.0; 6];
        let mut rate = [0.0; 6];
        for i in 0..6 {
            out[i] = self.velocity[i].step(raw[i]);
            rate[i] = self.acceleration[i].step(out[i]);
        }
        // The origin's acceleration is differentiated in the base frame and turned into the
        // sensor frame by the current, exact, orientation: only the derivative lags. The
        // angular velocity is the sensor frame's own, whose derivative is α in that frame.
        let a_base = Vector3::new(rate[0], rate[1], rate[2]);
        self.motion = SensorMotion {
            linear_acceleration: pose.rotation.inverse_transform_vector(&a_base),
            angular_velocity: Vector3::new(out[3], out[4], out[5]),
            angular_acceleration: Vector3::new(rate[3], rate[4], rate[5]),
        };
        self.last = Some((now, *pose));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion};
    use std::time::Duration;

    #[test]
    fn a_steady_turn_and_a_constant_acceleration_are_found() {
        let mut e = MotionEstimator::new(0.001).unwrap();
        let w = Vector3::new(0.0, 0.0, 0.5);
        let acc = Vector3::new(0.4, 0.0, 0.0);
        for k in 0..2000 {
            let t = k as f64 * 0.001;
            let pose = Pose::from_parts(
                Translation3::from(acc * (0.5 * t * t)),
                UnitQuaternion::from_scaled_axis(w * t),
            );
            e.observe(Duration::from_millis(k), &pose);
        }
        let m = e.motion();
        assert_relative_eq!(m.angular_velocity, w, epsilon = 1e-6);
        assert_relative_eq!(m.angular_acceleration, Vector3::zeros(), epsilon = 1e-4);
        // At t = 2 s the frame has turned 1 rad about z: the base-frame acceleration in it.
        let rot = UnitQuaternion::from_scaled_axis(w * 1.999);
        assert_relative_eq!(
            m.linear_acceleration,
            rot.inverse_transform_vector(&acc),
            epsilon = 1e-4
        );
    }

    #[test]
    fn rest_gaps_and_bad_poses_give_rest() {
        let mut e = MotionEstimator::new(0.001).unwrap();
        e.observe(Duration::from_millis(0), &Pose::identity());
        e.observe(Duration::from_millis(1), &Pose::identity());
        assert_eq!(e.motion(), SensorMotion::REST);
        let mut nan = Pose::identity();
        nan.translation.vector.x = f64::NAN;
        e.observe(Duration::from_millis(2), &nan);
        assert!(e.motion().is_finite());
        // A jump after a long gap is not an acceleration.
        let far = Pose::from_parts(Translation3::new(1.0, 0.0, 0.0), UnitQuaternion::identity());
        e.observe(Duration::from_millis(500), &far);
        assert_eq!(e.motion(), SensorMotion::REST);
    }
}
