//! Wrench compensation ahead of the controller: range check on the raw reading, bias (tare)
//! removal, and the gravity of the end-effector from its inertial parameters (paper,
//! Section III-D, static part).
//!
//! Convention: the sensor reports the wrench that the tool side exerts on the sensor, expressed
//! in the sensor frame, torques about the sensor origin:
//! `raw = bias + gravity(end-effector) + external`, where `external` is the wrench the
//! environment applies to the tool. [`WrenchCompensator::compensate`] returns `external`.

use crate::dynamics::{InertialParameters, SensorMotion};
use crate::error::{ConfigError, finite, non_negative, positive};
use driver_api::{Pose, Wrench};
use nalgebra::{Matrix3, Vector3};

/// Standard gravity (m/s^2).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The declared measuring range of a force/torque sensor (symmetric, per axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorRange {
    /// |Fx|, |Fy|, |Fz| limits (N).
    pub force: Vector3<f64>,
    /// |Tx|, |Ty|, |Tz| limits (N·m).
    pub torque: Vector3<f64>,
}

impl SensorRange {
    /// ATI Gamma SI-32-2.5: Fx, Fy ±32 N; Fz ±100 N; Tx, Ty, Tz ±2.5 N·m (the paper's calibration).
    pub const ATI_GAMMA_SI_32_2_5: SensorRange = SensorRange {
        force: Vector3::new(32.0, 32.0, 100.0),
        torque: Vector3::new(2.5, 2.5, 2.5),
    };

    /// The limit of axis `i` in `[fx, fy, fz, tx, ty, tz]` order.
    pub fn limit(&self, axis: usize) -> f64 {
        if axis < 3 {
            self.force[axis]
        } else {
            self.torque[axis.min(5) - 3]
        }
    }

    /// `Err((axis, value, limit))` for the first component of `w` beyond the range
    /// (`|w_i| > limit_i`).
    pub fn check(&self, w: &Wrench) -> Result<(), (usize, f64, f64)> {
        let v = w.to_vector6();
        for i in 0..6 {
            let lim = self.limit(i);
            if v[i].abs() > lim {
                return Err((i, v[i], lim));
            }
        }
        Ok(())
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        for i in 0..6 {
            positive("sensor_range", self.limit(i))?;
        }
        Ok(())
    }
}

impl Default for SensorRange {
    fn default() -> Self {
        Self::ATI_GAMMA_SI_32_2_5
    }
}

/// The inertial parameters of what hangs below the sensor (given, or identified by
/// `bt-cell identify`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the sensor frame (m).
    pub com_in_sensor: Vector3<f64>,
    /// Inertia about the centre of mass, sensor axes (kg·m²); zero when only the weight is
    /// known.
    pub inertia: Matrix3<f64>,
}

impl Payload {
    /// Nothing below the sensor.
    pub const NONE: Payload = Payload {
        mass: 0.0,
        com_in_sensor: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A mass at a point: the weight alone.
    pub fn point(mass: f64, com_in_sensor: Vector3<f64>) -> Payload {
        Payload {
            mass,
            com_in_sensor,
            ..Payload::NONE
        }
    }

    /// The inertia matrix of `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`, the order cell files and
    /// payload files write it in.
    pub fn inertia_from_components(i: &[f64; 6]) -> Matrix3<f64> {
        Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
    }

    pub fn inertial_parameters(&self) -> InertialParameters {
        InertialParameters {
            mass: self.mass,
            com: self.com_in_sensor,
            inertia_at_com: self.inertia,
        }
    }
}

/// Which of the end-effector's loads the compensation removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CompensationModel {
    /// The weight only, at the current orientation.
    Gravity,
    /// The whole Newton–Euler wrench: the weight, and the inertial load of the arm's
    /// acceleration and rotation (needs the sensor's motion).
    #[default]
    Dynamic,
}

impl Default for Payload {
    fn default() -> Self {
        Self::NONE
    }
}

/// The compensation chain `raw -> bias -> gravity`, per sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchCompensator {
    /// Sensor offset, subtracted from every raw reading (sensor frame).
    pub bias: Wrench,
    /// End-effector mass and centre of mass.
    pub payload: Payload,
    /// Gravity acceleration in the base frame (default `[0, 0, -g]`).
    pub gravity_in_base: Vector3<f64>,
    /// Gravity only, or the full dynamic model (the default).
    pub model: CompensationModel,
}

impl Default for WrenchCompensator {
    fn default() -> Self {
        Self {
            bias: Wrench::ZERO,
            payload: Payload::NONE,
            gravity_in_base: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
            model: CompensationModel::Dynamic,
        }
    }
}

impl WrenchCompensator {
    /// A compensator for `payload`, zero bias, standard gravity along −z of the base.
    pub fn new(payload: Payload) -> Self {
        Self {
            payload,
            ..Self::default()
        }
    }

    /// The wrench the end-effector's weight puts on the sensor, in the sensor frame, for a
    /// sensor whose orientation in the base frame is that of `sensor_pose`:
    /// `F = m R^T g`, `T = c x F`.
    pub fn gravity_wrench(&self, sensor_pose: &Pose) -> Wrench {
        let g_sensor = sensor_pose
            .rotation
            .inverse_transform_vector(&self.gravity_in_base);
        let force = g_sensor * self.payload.mass;
        let torque = self.payload.com_in_sensor.cross(&force);
        Wrench::new(force, torque)
    }

    /// `raw − bias − gravity`: the external wrench on the tool, sensor frame, about the sensor
    /// origin, for a sensor at rest.
    pub fn compensate(&self, raw: &Wrench, sensor_pose: &Pose) -> Wrench {
        *raw - self.bias - self.gravity_wrench(sensor_pose)
    }

    /// The end-effector's whole wrench on the sensor under `motion` (sensor frame): with
    /// [`CompensationModel::Gravity`], or a non-finite motion, the weight alone.
    pub fn end_effector_wrench(&self, sensor_pose: &Pose, motion: &SensorMotion) -> Wrench {
        if self.model == CompensationModel::Gravity || !motion.is_finite() {
            return self.gravity_wrench(sensor_pose);
        }
        let g = sensor_pose
            .rotation
            .inverse_transform_vector(&self.gravity_in_base);
        self.payload.inertial_parameters().wrench(&g, motion)
    }

    /// `raw − bias − the end-effector's wrench under motion`: the external wrench on a moving
    /// tool.
    pub fn compensate_moving(
        &self,
        raw: &Wrench,
        sensor_pose: &Pose,
        motion: &SensorMotion,
    ) -> Wrench {
        *raw - self.bias - self.end_effector_wrench(sensor_pose, motion)
    }

    /// Tare: takes `raw` (read with no contact, at `sensor_pose`) as the new bias, so that
    /// `compensate(raw, sensor_pose)` is zero. Refuses non-finite input.
    pub fn tare(&mut self, raw: &Wrench, sensor_pose: &Pose) -> Result<(), ConfigError> {
        let v = raw.to_vector6();
        for i in 0..6 {
            finite("tare wrench", v[i])?;
        }
        if !pose_is_finite(sensor_pose) {
            return Err(ConfigError::NonFinitePose("tare sensor pose"));
        }
        self.bias = *raw - self.gravity_wrench(sensor_pose);
        Ok(())
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        non_negative("payload.mass", self.payload.mass)?;
        for v in self.payload.inertia.iter() {
            finite("payload.inertia", *v)?;
        }
        for i in 0..3 {
            finite("payload.com_in_sensor", self.payload.com_in_sensor[i])?;
            finite("gravity_in_base", self.gravity_in_base[i])?;
            finite("bias.force", self.bias.force[i])?;
            finite("bias.torque", self.bias.torque[i])?;
        }
        Ok(())
    }
}

/// `true` when every component of the pose is finite.
pub fn pose_is_finite(p: &Pose) -> bool {
    p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

/// `true` when every component of the wrench is finite.
pub fn wrench_is_finite(w: &Wrench) -> bool {
    w.force.iter().chain(w.torque.iter()).all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use driver_api::pose_from_xyz_rpy;
    use std::f64::consts::FRAC_PI_2;

    fn gripper() -> Payload {
        Payload::point(0.9, Vector3::new(0.0, 0.01, 0.07))
    }

    #[test]
    fn gravity_rotates_with_the_sensor() {
        let c = WrenchCompensator::new(gripper());
        // Sensor z down (flange pointing at the table): gravity is +z in the sensor frame.
        let down = pose_from_xyz_rpy([0.3, 0.0, 0.5], [std::f64::consts::PI, 0.0, 0.0]);
        let w = c.gravity_wrench(&down);
        assert_relative_eq!(
            w.force,
            Vector3::new(0.0, 0.0, 0.9 * STANDARD_GRAVITY),
            epsilon = 1e-9
        );
        // Torque = c x F: (0, 0.01, 0.07) x (0, 0, mg) = (0.01 mg, 0, 0).
        assert_relative_eq!(
            w.torque,
            Vector3::new(0.01 * 0.9 * STANDARD_GRAVITY, 0.0, 0.0),
            epsilon = 1e-9
        );
        // Sensor tilted +90° about y: its x axis points along base −z, so gravity is sensor +x.
        let side = pose_from_xyz_rpy([0.0; 3], [0.0, FRAC_PI_2, 0.0]);
        let w = c.gravity_wrench(&side);
        assert_relative_eq!(
            w.force,
            Vector3::new(0.9 * STANDARD_GRAVITY, 0.0, 0.0),
            epsilon = 1e-9
        );
    }

    #[test]
    fn compensation_recovers_the_external_wrench_in_any_orientation() {
        let mut c = WrenchCompensator::new(gripper());
        let bias = Wrench::new(
            Vector3::new(0.3, -1.2, 4.0),
            Vector3::new(0.01, 0.02, -0.03),
        );
        let external = Wrench::new(Vector3::new(1.0, 2.0, -5.0), Vector3::new(0.1, 0.0, 0.05));
        // Tare at one orientation...
        let p0 = pose_from_xyz_rpy([0.0; 3], [3.0, 0.1, 0.2]);
        c.tare(&(bias + c.gravity_wrench(&p0)), &p0).unwrap();
        assert_relative_eq!(c.bias.force, bias.force, epsilon = 1e-12);
        // ...and compensate at others.
        for rpy in [[0.0, 0.0, 0.0], [1.0, -0.5, 2.0], [3.1, 0.0, -1.0]] {
            let p = pose_from_xyz_rpy([0.1, 0.2, 0.3], rpy);
            let raw = bias + c.gravity_wrench(&p) + external;
            let got = c.compensate(&raw, &p);
            assert_relative_eq!(got.force, external.force, epsilon = 1e-9);
            assert_relative_eq!(got.torque, external.torque, epsilon = 1e-9);
        }
    }

    #[test]
    fn tare_refuses_nan() {
        let mut c = WrenchCompensator::default();
        let nan = Wrench::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros());
        assert!(c.tare(&nan, &Pose::identity()).is_err());
        assert_eq!(c.bias, Wrench::ZERO);
    }

    #[test]
    fn range_check_uses_the_gamma_limits() {
        let r = SensorRange::default();
        let ok = Wrench::new(
            Vector3::new(31.9, -31.9, 99.0),
            Vector3::new(2.4, -2.4, 2.5),
        );
        assert!(r.check(&ok).is_ok());
        let fz = Wrench::new(Vector3::new(0.0, 0.0, -100.5), Vector3::zeros());
        assert_eq!(r.check(&fz), Err((2, -100.5, 100.0)));
        let fx = Wrench::new(Vector3::new(33.0, 0.0, 0.0), Vector3::zeros());
        assert_eq!(r.check(&fx), Err((0, 33.0, 32.0)));
        let tz = Wrench::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 2.6));
        assert_eq!(r.check(&tz), Err((5, 2.6, 2.5)));
    }
}
