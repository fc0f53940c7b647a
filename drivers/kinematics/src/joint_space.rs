//! Joint-space helpers: limit checks and a velocity- and acceleration-limited step.

use crate::{ArmModel, DOF, JointLimits, JointVector};

/// A joint value outside its limits. `index` is 0-based; `name` is the joint's name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// A position outside `[lower, upper]`.
    #[error("joint {index} (`{name}`) position {value:.6} rad is outside [{lower:.6}, {upper:.6}]")]
    Position {
        /// 0-based joint index.
        index: usize,
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A speed above the velocity limit.
    #[error("joint {index} (`{name}`) velocity {value:.6} rad/s exceeds the limit ±{max:.6}")]
    Velocity {
        /// 0-based joint index.
        index: usize,
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
        /// The velocity limit.
        max: f64,
    },
    /// NaN or infinity.
    #[error("joint {index} (`{name}`) value is not finite")]
    NonFinite {
        /// 0-based joint index.
        index: usize,
        /// Joint name.
        name: String,
    },
}

impl ArmModel {
    /// `Ok` if every joint is within its position limits; otherwise the first offending joint.
    pub fn check_position(&self, q: &JointVector) -> Result<(), LimitError> {
        for i in 0..DOF {
            let l = &self.limits[i];
            let name = || self.specs[i].name.clone();
            if !q[i].is_finite() {
                return Err(LimitError::NonFinite {
                    index: i,
                    name: name(),
                });
            }
            if !l.contains(q[i]) {
                return Err(LimitError::Position {
                    index: i,
                    name: name(),
                    value: q[i],
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
        Ok(())
    }

    /// `Ok` if every joint speed is within its velocity limit; otherwise the first offender.
    pub fn check_velocity(&self, qdot: &JointVector) -> Result<(), LimitError> {
        for i in 0..DOF {
            let name = || self.specs[i].name.clone();
            if !qdot[i].is_finite() {
                return Err(LimitError::NonFinite {
                    index: i,
                    name: name(),
                });
            }
            let max = self.limits[i].velocity;
            if qdot[i].abs() > max {
                return Err(LimitError::Velocity {
                    index: i,
                    name: name(),
                    value: qdot[i],
                    max,
                });
            }
        }
        Ok(())
    }

    /// `q` clamped into the position limits.
    pub fn clamp_to_limits(&self, q: &JointVector) -> JointVector {
        JointVector::from_fn(|i, _| self.limits[i].clamp(q[i]))
    }

    /// [`step_toward`] with this model's limits.
    pub fn step_toward(
        &self,
        q: &JointVector,
        qdot: &JointVector,
        q_target: &JointVector,
        dt: f64,
    ) -> (JointVector, JointVector) {
        step_toward(q, qdot, q_target, dt, &self.limits)
    }
}

/// One control period of a velocity- and acceleration-limited move of every joint towards
/// `q_target` (each joint independently, time-optimal bang-bang / trapezoidal profile in discrete
/// time). Returns the new `(q, qdot)`. See [`step_joint`].
pub fn step_toward(
    q: &JointVector,
    qdot: &JointVector,
    q_target: &JointVector,
    dt: f64,
    limits: &[JointLimits; DOF],
) -> (JointVector, JointVector) {
    let mut qn = *q;
    let mut vn = *qdot;
    for i in 0..DOF {
        (qn[i], vn[i]) = step_joint(q[i], qdot[i], q_target[i], dt, &limits[i]);
    }
    (qn, vn)
}

/// One period `dt` of one joint. The target is first clamped into the position limits.
///
/// The new velocity is the largest speed towards the target from which the joint can still stop
/// exactly on the target in whole periods at the acceleration limit, capped at `v_max`; its change
/// is limited to `±a·dt`. Position integrates the new velocity (semi-implicit Euler:
/// `q⁺ = q + v⁺·dt`). With `D = d/(a·dt²)` (`d` the remaining distance), the stopping speed is
/// `v_stop = a·dt·(n + f)` where `n(n+1)/2 ≤ D < (n+1)(n+2)/2` and `f = (D − n(n+1)/2)/(n+1)`:
/// the exact inverse of the discrete braking distance `dt·Σₖ max(v − k·a·dt, 0)`.
///
/// Guarantees, for `dt > 0`: `|v_new − v| ≤ a·dt`, and `|v_new| ≤ v_max` unless `|v|` was already
/// above it (it then decelerates at `a`). Starting at rest (or with a feasible speed towards the
/// target), the joint reaches the target exactly in finite time without overshoot and stays
/// there; the time is the continuous trapezoid's within a few periods. With an initial velocity
/// too high to stop in time it overshoots and comes back. `dt <= 0` returns the input unchanged.
/// The position itself is not clamped: only an infeasible initial velocity can carry it past a
/// limit.
pub fn step_joint(q: f64, v: f64, target: f64, dt: f64, limits: &JointLimits) -> (f64, f64) {
    if dt <= 0.0 || !dt.is_finite() {
        return (q, v);
    }
    let target = limits.clamp(target);
    let e = target - q;
    let d = e.abs();
    let adt = limits.acceleration * dt;
    let big_d = d / (adt * dt);
    let mut n = (0.5 * ((1.0 + 8.0 * big_d).sqrt() - 1.0)).floor().max(0.0);
    // Guard the floor against round-off at the boundaries.
    if n * (n + 1.0) / 2.0 > big_d {
        n -= 1.0;
    } else if (n + 1.0) * (n + 2.0) / 2.0 <= big_d {
        n += 1.0;
    }
    let f = ((big_d - n * (n + 1.0) / 2.0) / (n + 1.0)).clamp(0.0, 1.0);
    let v_stop = adt * (n + f);
    let v_des = e.signum() * limits.velocity.min(v_stop);
    let v_new = v_des.clamp(v - adt, v + adt);
    let q_new = if v_new == v_des && v_des.abs() * dt >= d * (1.0 - 1e-12) {
        target // the last period lands on the target, without rounding
    } else {
        q + v_new * dt
    };
    (q_new, v_new)
}
