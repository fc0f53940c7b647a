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

/// A pose unchanged for this long means the arm is at rest, s. Arms report their state more
/// slowly than the force loop runs (the RC8 every 8 ms): between two reports the pose repeats,
/// and the velocity of the last change is held instead of reading as a stop.
pub const MOTION_REST_AFTER: f64 = 0.05;

#[derive(Debug, Clone, Copy)]
pub struct MotionEstimator {
    /// The last pose that differed from the one before it, and when it came.
    last: Option<(Timestamp, Pose)>,
    /// The velocities of the last change (linear base frame, angular sensor frame), held.
    raw: [f64; 6],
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
            last: None,
            raw: [0.0; 6],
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
        self.raw = [0.0; 6];
        for f in &mut self.velocity {
            f.reset(0.0);
        }
        for d in &mut self.acceleration {
            d.reset();
        }
        self.motion = SensorMotion::REST;
    }

    /// The sensor pose (base frame) at `now`, once per control period. A non-finite pose, or a
    /// time that does not advance, changes nothing. A pose equal to the last one holds the last
    /// change's velocity (the arm has not reported since), until [`MOTION_REST_AFTER`]; a gap
    /// of more than that between calls restarts from rest.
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
        if *pose != p0 {
            if dt > MOTION_REST_AFTER {
                // A move after a long rest (or a gap in the calls): it starts from here.
                self.reset();
                self.last = Some((now, *pose));
                return;
            }
            let v = (pose.translation.vector - p0.translation.vector) / dt;
            let w = (p0.rotation.inverse() * pose.rotation).scaled_axis() / dt;
            self.raw = [v.x, v.y, v.z, w.x, w.y, w.z];
            self.last = Some((now, *pose));
        } else if dt > MOTION_REST_AFTER {
            self.raw = [0.0; 6];
        }
        let raw = self.raw;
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

    #[test]
    fn an_arm_that_reports_every_8_ms_reads_as_a_smooth_motion() {
        // A steady 0.1 m/s along x, the pose reported every 8 ms, the loop at 1 kHz: the
        // velocity of each report is held, so the filtered motion shows no 125 Hz shaking.
        let (mut slow, mut fast) = (
            MotionEstimator::new(0.001).unwrap(),
            MotionEstimator::new(0.001).unwrap(),
        );
        let mut worst: f64 = 0.0;
        for k in 0..3000u64 {
            let at = |ms: u64| {
                Pose::from_parts(
                    Translation3::new(0.1 * ms as f64 * 1e-3, 0.0, 0.0),
                    UnitQuaternion::identity(),
                )
            };
            fast.observe(Duration::from_millis(k), &at(k));
            slow.observe(Duration::from_millis(k), &at(k - k % 8));
            if k > 1000 {
                worst = worst.max(slow.motion().linear_acceleration.norm());
            }
        }
        assert!(fast.motion().linear_acceleration.norm() < 1e-9);
        // Held velocities make a 125 Hz staircase only in position; what is left after the
        // 25 Hz filter is small against the ~1 m/s² of a real move.
        assert!(worst < 0.05, "{worst} m/s² from a constant speed");
    }
}
