//! The paper's excitation trajectory: per joint a finite Fourier series (Swevers et al. 1997),
//!
//! ```text
//! q_j(t) = Σ_{k=1..N} (a_jk/(ω_f k)) sin(ω_f k t) − (b_jk/(ω_f k)) cos(ω_f k t) + q_j0
//! q̇_j(t) = Σ a_jk cos(ω_f k t) + b_jk sin(ω_f k t)
//! q̈_j(t) = Σ ω_f k (b_jk cos(ω_f k t) − a_jk sin(ω_f k t))
//! ```
//!
//! with `N = 5` and `ω_f = 2π·0.1 Hz` by default: `2N + 1 = 11` parameters per joint, periodic
//! with period `2π/ω_f` (10 s).
//!
//! **From rest to rest.** At `t = 0` the velocity is `Σ_k a_jk` and the acceleration
//! `ω_f Σ_k k b_jk`, in general not 0. Both are linear in the coefficients, so the trajectories
//! this crate designs satisfy `Σ_k a_jk = 0` and `Σ_k k b_jk = 0` per joint
//! ([`FourierTrajectory::make_rest_to_rest`], an orthogonal projection): the arm moves to
//! `q(0)` and stops, the trajectory starts there at rest, and after whole periods it ends at
//! rest at the same configuration. Velocity and acceleration are continuous; only the jerk
//! steps at the ends. That costs 2 of the 11 parameters per joint and needs no blend, so what
//! is executed is exactly what was optimised. The file loader refuses a trajectory that does
//! not start at rest.

use arm_kinematics::{DOF, JointVector};
use std::f64::consts::TAU;

/// The paper's number of harmonics.
pub const DEFAULT_HARMONICS: usize = 5;
/// The paper's base frequency, Hz.
pub const DEFAULT_BASE_FREQUENCY_HZ: f64 = 0.1;
/// The largest number of harmonics a trajectory may have (a file with more is refused).
pub const MAX_HARMONICS: usize = 50;

/// Joint positions, velocities and accelerations at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample {
    pub q: JointVector,
    pub qd: JointVector,
    pub qdd: JointVector,
}

/// One joint's coefficients: `a` and `b` (one per harmonic, rad/s) and the offset `q0` (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct JointSeries {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub q0: f64,
}

/// A trajectory's shape is wrong (the file loader reports these with the file's field path).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    #[error("the base frequency must be finite and in (0, 10] Hz, got {0}")]
    BaseFrequency(f64),
    #[error("the number of harmonics must be in 1..={MAX_HARMONICS}, got {0}")]
    Harmonics(usize),
    #[error("joint {joint}: `{field}` has {got} coefficients, the trajectory has {want} harmonics")]
    Length {
        joint: usize,
        field: &'static str,
        got: usize,
        want: usize,
    },
    #[error("joint {joint}: `{field}` is not finite")]
    NotFinite { joint: usize, field: &'static str },
}

/// The six joints' Fourier series.
#[derive(Debug, Clone, PartialEq)]
pub struct FourierTrajectory {
    base_frequency_hz: f64,
    harmonics: usize,
    joints: [JointSeries; DOF],
}

impl FourierTrajectory {
    /// Checks the shape: frequency, number of harmonics, one coefficient per harmonic, finite.
    pub fn new(
        base_frequency_hz: f64,
        harmonics: usize,
        joints: [JointSeries; DOF],
    ) -> Result<Self, SeriesError> {
        if !(base_frequency_hz.is_finite() && base_frequency_hz > 0.0 && base_frequency_hz <= 10.0)
        {
            return Err(SeriesError::BaseFrequency(base_frequency_hz));
        }
        if !(1..=MAX_HARMONICS).contains(&harmonics) {
            return Err(SeriesError::Harmonics(harmonics));
        }
        for (joint, s) in joints.iter().enumerate() {
            for (field, v) in [("a", &s.a), ("b", &s.b)] {
                if v.len() != harmonics {
                    return Err(SeriesError::Length {
                        joint,
                        field,
                        got: v.len(),
                        want: harmonics,
                    });
                }
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(SeriesError::NotFinite { joint, field });
                }
            }
            if !s.q0.is_finite() {
                return Err(SeriesError::NotFinite { joint, field: "q0" });
            }
        }
        Ok(Self {
            base_frequency_hz,
            harmonics,
            joints,
        })
    }

    /// Every coefficient zero: the arm holds `q0`.
    pub fn constant(
        base_frequency_hz: f64,
        harmonics: usize,
        q0: &JointVector,
    ) -> Result<Self, SeriesError> {
        let joints = std::array::from_fn(|j| JointSeries {
            a: vec![0.0; harmonics],
            b: vec![0.0; harmonics],
            q0: q0[j],
        });
        Self::new(base_frequency_hz, harmonics, joints)
    }

    pub fn base_frequency_hz(&self) -> f64 {
        self.base_frequency_hz
    }

    pub fn harmonics(&self) -> usize {
        self.harmonics
    }

    pub fn joints(&self) -> &[JointSeries; DOF] {
        &self.joints
    }

    /// `ω_f`, rad/s.
    pub fn omega(&self) -> f64 {
        TAU * self.base_frequency_hz
    }

    /// One period, s.
    pub fn period(&self) -> f64 {
        1.0 / self.base_frequency_hz
    }

    /// Parameters per joint: `2N + 1`.
    pub fn parameters_per_joint(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// `q`, `q̇`, `q̈` at `t`, analytic.
    pub fn sample(&self, t: f64) -> JointSample {
        let w = self.omega();
        let mut out = JointSample {
            q: JointVector::zeros(),
            qd: JointVector::zeros(),
            qdd: JointVector::zeros(),
        };
        for j in 0..DOF {
            out.q[j] = self.joints[j].q0;
        }
        for k in 0..self.harmonics {
            let wk = w * (k + 1) as f64;
            let (s, c) = (wk * t).sin_cos();
            for j in 0..DOF {
                let (a, b) = (self.joints[j].a[k], self.joints[j].b[k]);
                out.q[j] += (a * s - b * c) / wk;
                out.qd[j] += a * c + b * s;
                out.qdd[j] += wk * (b * c - a * s);
            }
        }
        out
    }

    /// A bound on each joint's `|q̈_j(t)|` over all `t`: `Σ_k ω_f k √(a_jk² + b_jk²)` (each
    /// harmonic's acceleration amplitude, added). Analytic, so it holds between any samples.
    pub fn acceleration_bound(&self) -> JointVector {
        let w = self.omega();
        JointVector::from_fn(|j, _| {
            let s = &self.joints[j];
            (0..self.harmonics)
                .map(|k| w * (k + 1) as f64 * s.a[k].hypot(s.b[k]))
                .sum()
        })
    }

    /// The largest `|q̇_j(0)|` and `|q̈_j(0)|` over the joints: both 0 for a trajectory that
    /// starts (and, after whole periods, ends) at rest.
    pub fn start_motion(&self) -> (f64, f64) {
        let s = self.sample(0.0);
        (s.qd.amax(), s.qdd.amax())
    }

    /// Projects each joint's coefficients onto `Σ_k a_k = 0`, `Σ_k k b_k = 0` (the nearest
    /// coefficients, in the Euclidean sense, that start at rest).
    pub fn make_rest_to_rest(&mut self) {
        for s in &mut self.joints {
            project_rest_to_rest(&mut s.a, &mut s.b);
        }
    }

    /// The flat parameter vector: per joint `[a_1..a_N, b_1..b_N, q0]`.
    pub fn to_parameters(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(DOF * self.parameters_per_joint());
        for s in &self.joints {
            x.extend_from_slice(&s.a);
            x.extend_from_slice(&s.b);
            x.push(s.q0);
        }
        x
    }

    /// Back from [`FourierTrajectory::to_parameters`]'s layout. `None` for a wrong length.
    pub fn with_parameters(&self, x: &[f64]) -> Option<Self> {
        let n = self.harmonics;
        let per = self.parameters_per_joint();
        if x.len() != DOF * per {
            return None;
        }
        let joints = std::array::from_fn(|j| {
            let p = &x[j * per..(j + 1) * per];
            JointSeries {
                a: p[..n].to_vec(),
                b: p[n..2 * n].to_vec(),
                q0: p[2 * n],
            }
        });
        Self::new(self.base_frequency_hz, n, joints).ok()
    }
}

/// The orthogonal projection of one joint's `(a, b)` onto the rest-to-rest subspace.
pub(crate) fn project_rest_to_rest(a: &mut [f64], b: &mut [f64]) {
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    a.iter_mut().for_each(|x| *x -= mean);
    let (kb, kk) = b.iter().enumerate().fold((0.0, 0.0), |(kb, kk), (i, x)| {
        let k = (i + 1) as f64;
        (kb + k * x, kk + k * k)
    });
    let s = kb / kk;
    b.iter_mut()
        .enumerate()
        .for_each(|(i, x)| *x -= s * (i + 1) as f64);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> FourierTrajectory {
        let joints = std::array::from_fn(|j| {
            let f = j as f64;
            JointSeries {
                a: (0..5).map(|k| 0.1 * (f + 1.0) / (k as f64 + 1.0)).collect(),
                b: (0..5).map(|k| 0.05 * (k as f64 - 2.0) - 0.02 * f).collect(),
                q0: 0.2 * f - 0.5,
            }
        });
        FourierTrajectory::new(0.1, 5, joints).unwrap()
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_the_position() {
        let tr = example();
        let h = 1e-4;
        for i in 0..50 {
            let t = 0.213 * i as f64;
            let s = tr.sample(t);
            let (m, p) = (tr.sample(t - h), tr.sample(t + h));
            let qd_fd = (p.q - m.q) / (2.0 * h);
            let qdd_fd = (p.qd - m.qd) / (2.0 * h);
            let qdd_fd2 = (p.q - 2.0 * s.q + m.q) / (h * h);
            // Central differences err by h²/6 of the third derivative (~1e-8 here).
            assert!((s.qd - qd_fd).amax() < 1e-7, "q̇ at {t}");
            assert!((s.qdd - qdd_fd).amax() < 1e-7, "q̈ at {t}");
            assert!((s.qdd - qdd_fd2).amax() < 1e-5, "q̈ from q at {t}");
        }
    }

    #[test]
    fn the_acceleration_bound_holds_everywhere_and_is_nearly_reached() {
        let tr = example();
        let bound = tr.acceleration_bound();
        let mut seen = JointVector::zeros();
        for i in 0..20_000 {
            seen = seen.sup(&tr.sample(i as f64 * tr.period() / 20_000.0).qdd.abs());
        }
        for j in 0..DOF {
            assert!(
                seen[j] <= bound[j] + 1e-12,
                "joint {j}: {} > {}",
                seen[j],
                bound[j]
            );
            assert!(seen[j] > 0.3 * bound[j], "joint {j}: the bound is loose");
        }
    }

    #[test]
    fn it_is_periodic() {
        let tr = example();
        for t in [0.0, 1.7, 4.2] {
            let (a, b) = (tr.sample(t), tr.sample(t + tr.period()));
            assert!((a.q - b.q).amax() < 1e-12);
            assert!((a.qd - b.qd).amax() < 1e-12);
            assert!((a.qdd - b.qdd).amax() < 1e-12);
        }
    }

    #[test]
    fn the_projection_makes_it_start_and_end_at_rest() {
        let mut tr = example();
        let (v0, a0) = tr.start_motion();
        assert!(v0 > 0.1 && a0 > 0.01, "the example does not start at rest");
        let before = tr.clone();
        tr.make_rest_to_rest();
        let (v0, a0) = tr.start_motion();
        assert!(v0 < 1e-14 && a0 < 1e-14, "{v0} {a0}");
        // A projection: applying it again changes nothing (to rounding).
        let once = tr.to_parameters();
        tr.make_rest_to_rest();
        let twice = tr.to_parameters();
        assert!(once.iter().zip(&twice).all(|(a, b)| (a - b).abs() < 1e-15));
        assert_ne!(before.to_parameters(), once);
    }

    #[test]
    fn parameters_round_trip_and_bad_shapes_are_refused() {
        let tr = example();
        let x = tr.to_parameters();
        assert_eq!(x.len(), 66);
        assert_eq!(tr.with_parameters(&x).unwrap(), tr);
        assert!(tr.with_parameters(&x[1..]).is_none());
        let mut bad = x.clone();
        bad[3] = f64::NAN;
        assert!(tr.with_parameters(&bad).is_none());
        let mut joints = tr.joints().clone();
        joints[2].b.pop();
        assert_eq!(
            FourierTrajectory::new(0.1, 5, joints),
            Err(SeriesError::Length {
                joint: 2,
                field: "b",
                got: 4,
                want: 5
            })
        );
        assert!(FourierTrajectory::new(0.0, 5, tr.joints().clone()).is_err());
        assert!(FourierTrajectory::new(f64::NAN, 5, tr.joints().clone()).is_err());
        assert!(FourierTrajectory::new(0.1, 0, tr.joints().clone()).is_err());
    }
}
