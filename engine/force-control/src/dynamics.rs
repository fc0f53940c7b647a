//! The end-effector's Newton–Euler wrench at the wrist sensor, linear in its ten inertial
//! parameters (paper, Section III-D, eq. `fs_estimation`; Hollerbach et al. 2008).
//!
//! Everything is in the sensor frame S, torques about its origin. With `a` the acceleration of
//! the origin, `ω` and `α` the frame's angular velocity and acceleration, `g` gravity, `m` the
//! mass, `c` the centre of mass and `I_o` the inertia about the origin, the wrench the
//! end-effector puts on the sensor is
//!
//! ```text
//! f = m (g − a) − α × (m c) − ω × (ω × (m c))
//! τ = (m c) × (g − a) − I_o α − ω × (I_o ω)
//! ```
//!
//! which is `A(g, a, ω, α) φ` with `φ = [m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`
//! (`I_o`'s six). At rest it is the weight [`crate::WrenchCompensator`] has always removed.

use driver_api::Wrench;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The number of inertial parameters of a rigid body.
pub const INERTIAL_PARAMETERS: usize = 10;

/// The names of `φ`'s entries, in order, for reports.
pub const PARAMETER_NAMES: [&str; INERTIAL_PARAMETERS] = [
    "m", "m*cx", "m*cy", "m*cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz",
];

/// The regressor of one sample: `wrench = A φ`.
pub type Regressor = SMatrix<f64, 6, INERTIAL_PARAMETERS>;

/// The motion of the sensor frame, expressed in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorMotion {
    /// Linear acceleration of the sensor origin, m/s².
    pub linear_acceleration: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration, rad/s².
    pub angular_acceleration: Vector3<f64>,
}

impl SensorMotion {
    pub const REST: SensorMotion = SensorMotion {
        linear_acceleration: Vector3::new(0.0, 0.0, 0.0),
        angular_velocity: Vector3::new(0.0, 0.0, 0.0),
        angular_acceleration: Vector3::new(0.0, 0.0, 0.0),
    };

    pub fn is_finite(&self) -> bool {
        self.linear_acceleration
            .iter()
            .chain(self.angular_velocity.iter())
            .chain(self.angular_acceleration.iter())
            .all(|x| x.is_finite())
    }
}

/// `[v]×`, so that `[v]× w = v × w`.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `L(v)`, so that `I v = L(v) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`.
fn inertia_operator(v: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::new(
        v.x, v.y, v.z, 0.0, 0.0, 0.0, //
        0.0, v.x, 0.0, v.y, v.z, 0.0, //
        0.0, 0.0, v.x, 0.0, v.y, v.z,
    )
}

/// `A(g, motion)`: the wrench on the sensor is `A φ`. `gravity` is in the sensor frame.
pub fn regressor(gravity: &Vector3<f64>, motion: &SensorMotion) -> Regressor {
    let ga = gravity - motion.linear_acceleration;
    let w = skew(&motion.angular_velocity);
    let mut a = Regressor::zeros();
    a.fixed_view_mut::<3, 1>(0, 0).copy_from(&ga);
    a.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(-(skew(&motion.angular_acceleration) + w * w)));
    a.fixed_view_mut::<3, 3>(3, 1).copy_from(&(-skew(&ga)));
    a.fixed_view_mut::<3, 6>(3, 4).copy_from(
        &(-(inertia_operator(&motion.angular_acceleration)
            + w * inertia_operator(&motion.angular_velocity))),
    );
    a
}

/// A rigid body's inertial parameters as a person states them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialParameters {
    /// kg.
    pub mass: f64,
    /// Centre of mass in the sensor frame, m.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, axes of the sensor frame, kg·m².
    pub inertia_at_com: Matrix3<f64>,
}

impl InertialParameters {
    /// `φ`: the mass, its first moment, and the inertia moved to the sensor origin
    /// (`I_o = I_c + m ([c]×)ᵀ [c]×`).
    pub fn to_vector(&self) -> SVector<f64, INERTIAL_PARAMETERS> {
        let c = skew(&self.com);
        let io = self.inertia_at_com + self.mass * c.transpose() * c;
        let mc = self.com * self.mass;
        SVector::<f64, INERTIAL_PARAMETERS>::from_column_slice(&[
            self.mass,
            mc.x,
            mc.y,
            mc.z,
            io[(0, 0)],
            io[(0, 1)],
            io[(0, 2)],
            io[(1, 1)],
            io[(1, 2)],
            io[(2, 2)],
        ])
    }

    /// Back from `φ`. `None` when the mass is not positive (no centre of mass to speak of).
    pub fn from_vector(phi: &SVector<f64, INERTIAL_PARAMETERS>) -> Option<InertialParameters> {
        let mass = phi[0];
        if !(mass > 0.0 && mass.is_finite()) {
            return None;
        }
        let com = Vector3::new(phi[1], phi[2], phi[3]) / mass;
        let io = Matrix3::new(
            phi[4], phi[5], phi[6], //
            phi[5], phi[7], phi[8], //
            phi[6], phi[8], phi[9],
        );
        let c = skew(&com);
        Some(InertialParameters {
            mass,
            com,
            inertia_at_com: io - mass * c.transpose() * c,
        })
    }

    /// Whether a rigid body can have these parameters: a positive finite mass, a finite centre
    /// of mass, and an inertia about it that is symmetric, positive definite and whose
    /// principal moments keep the triangle inequality (each at most the sum of the other two).
    pub fn check_physical(&self) -> Result<(), String> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(format!("the mass {} kg is not positive", self.mass));
        }
        if !self.com.iter().all(|v| v.is_finite()) {
            return Err("the centre of mass is not finite".into());
        }
        let i = &self.inertia_at_com;
        if !i.iter().all(|v| v.is_finite()) {
            return Err("the inertia is not finite".into());
        }
        if (i - i.transpose()).amax() > 1e-12 * i.amax() {
            return Err("the inertia is not symmetric".into());
        }
        let e = i.symmetric_eigenvalues();
        let mut l = [e[0], e[1], e[2]];
        l.sort_by(f64::total_cmp);
        if l[0] <= 0.0 {
            return Err(format!(
                "the inertia about the centre of mass is not positive definite (principal moments {:.3e}, {:.3e}, {:.3e} kg·m²)",
                l[0], l[1], l[2]
            ));
        }
        if l[2] > l[0] + l[1] + 1e-9 * (l[0] + l[1] + l[2]) {
            return Err(format!(
                "the principal moments {:.3e}, {:.3e}, {:.3e} kg·m² break the triangle inequality ({:.3e} > {:.3e} + {:.3e})",
                l[0], l[1], l[2], l[2], l[0], l[1]
            ));
        }
        Ok(())
    }

    /// The wrench this body puts on the sensor under `motion`.
    pub fn wrench(&self, gravity: &Vector3<f64>, motion: &SensorMotion) -> Wrench {
        let w = regressor(gravity, motion) * self.to_vector();
        Wrench::new(
            Vector3::new(w[0], w[1], w[2]),
            Vector3::new(w[3], w[4], w[5]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn gripper() -> InertialParameters {
        InertialParameters {
            mass: 0.9,
            com: Vector3::new(0.002, -0.001, 0.07),
            inertia_at_com: Matrix3::new(
                2.1e-3, 1.0e-5, -2.0e-5, //
                1.0e-5, 1.9e-3, 3.0e-5, //
                -2.0e-5, 3.0e-5, 1.0e-3,
            ),
        }
    }

    /// The same wrench straight from Newton and Euler about the centre of mass.
    fn newton_euler(p: &InertialParameters, g: &Vector3<f64>, m: &SensorMotion) -> Wrench {
        let (w, al) = (m.angular_velocity, m.angular_acceleration);
        let a_com = m.linear_acceleration + al.cross(&p.com) + w.cross(&w.cross(&p.com));
        let f = (g - a_com) * p.mass;
        let i = p.inertia_at_com;
        let tau = p.com.cross(&f) - (i * al + w.cross(&(i * w)));
        Wrench::new(f, tau)
    }

    #[test]
    fn the_regressor_is_newton_euler() {
        let p = gripper();
        let g = Vector3::new(0.3, -2.0, 9.5);
        for m in [
            SensorMotion::REST,
            SensorMotion {
                linear_acceleration: Vector3::new(0.5, -1.0, 2.0),
                angular_velocity: Vector3::new(0.7, 0.2, -1.1),
                angular_acceleration: Vector3::new(-3.0, 1.5, 0.4),
            },
        ] {
            let got = p.wrench(&g, &m);
            let want = newton_euler(&p, &g, &m);
            assert_relative_eq!(got.force, want.force, epsilon = 1e-12);
            assert_relative_eq!(got.torque, want.torque, epsilon = 1e-12);
        }
    }

    #[test]
    fn at_rest_it_is_the_weight() {
        let p = gripper();
        let g = Vector3::new(0.0, 0.0, 9.80665);
        let w = p.wrench(&g, &SensorMotion::REST);
        assert_relative_eq!(w.force, g * 0.9, epsilon = 1e-12);
        assert_relative_eq!(w.torque, p.com.cross(&(g * 0.9)), epsilon = 1e-12);
    }

    #[test]
    fn impossible_bodies_are_named() {
        assert!(gripper().check_physical().is_ok());
        let with = |mass: f64, i: Matrix3<f64>| InertialParameters {
            mass,
            inertia_at_com: i,
            ..gripper()
        };
        let e = with(0.0, gripper().inertia_at_com)
            .check_physical()
            .unwrap_err();
        assert!(e.contains("mass"), "{e}");
        let e = with(
            0.9,
            Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, -1e-4)),
        )
        .check_physical()
        .unwrap_err();
        assert!(e.contains("positive definite"), "{e}");
        let e = with(0.9, Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 3e-3)))
            .check_physical()
            .unwrap_err();
        assert!(e.contains("triangle"), "{e}");
        // Zero moment: not positive definite; equality in the triangle (a flat plate): a body.
        assert!(
            with(0.9, Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 0.0)))
                .check_physical()
                .is_err()
        );
        assert!(
            with(0.9, Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 2e-3)))
                .check_physical()
                .is_ok()
        );
    }

    #[test]
    fn parameters_round_trip_through_phi() {
        let p = gripper();
        let back = InertialParameters::from_vector(&p.to_vector()).unwrap();
        assert_relative_eq!(back.mass, p.mass, epsilon = 1e-15);
        assert_relative_eq!(back.com, p.com, epsilon = 1e-15);
        assert_relative_eq!(back.inertia_at_com, p.inertia_at_com, epsilon = 1e-15);
        assert!(InertialParameters::from_vector(&SVector::zeros()).is_none());
    }
}
