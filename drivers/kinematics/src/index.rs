//! Manipulability and joint-limit penalty (the paper's "Bimanual Workspace Optimization").

use crate::{ArmModel, DOF, Jacobian, JointLimits, JointVector};

/// Yoshikawa's manipulability `w = sqrt(det(J·Jᵀ))` of a Jacobian (0 at a singularity).
///
/// For the square 6×6 Jacobian, `det(J·Jᵀ) = det(J)²`, so this computes `|det J|` (LU), which
/// is the same number without squaring the round-off (the squared form leaves ~1e-9 at an exact
/// singularity). It does not depend on the Jacobian's reference point: moving the point
/// multiplies `J` by a block-triangular matrix of determinant 1.
pub fn manipulability(j: &Jacobian) -> f64 {
    j.determinant().abs()
}

/// The paper's joint-limit penalty, its Eq. (penalization), after Dubey et al.:
///
/// `P(q) = Σ_j (l⁺_j − l⁻_j)² / (4·(l⁺_j − q_j)·(q_j − l⁻_j))`
///
/// Each term is 1 at the middle of its range and grows without bound towards either limit, so
/// `P ≥ n` (= 6) inside the limits. At or beyond a limit (or for a zero-width range) it returns
/// `f64::INFINITY`.
pub fn dubey_penalty(q: &JointVector, limits: &[JointLimits; DOF]) -> f64 {
    let mut p = 0.0;
    for i in 0..DOF {
        let (lo, hi) = (limits[i].lower, limits[i].upper);
        let den = 4.0 * (hi - q[i]) * (q[i] - lo);
        if den <= 0.0 || q[i].is_nan() {
            return f64::INFINITY;
        }
        p += (hi - lo) * (hi - lo) / den;
    }
    p
}

/// The paper's modified index `w* = w / P(q)` (0 at or beyond a limit).
pub fn modified_manipulability(w: f64, penalty: f64) -> f64 {
    if penalty.is_infinite() {
        0.0
    } else {
        w / penalty
    }
}

/// The multiplicative penalty often used instead (Tsai; Vahrenkamp et al. 2012), *not* the
/// paper's: `P_exp(q) = 1 − exp(−k·Π_j (q_j − l⁻_j)(l⁺_j − q_j)/(l⁺_j − l⁻_j)²)`, in `[0, 1)`,
/// used as `w·P_exp`. Returns 0 at or beyond a limit.
pub fn exponential_penalty(q: &JointVector, limits: &[JointLimits; DOF], k: f64) -> f64 {
    let mut prod = 1.0;
    for i in 0..DOF {
        let (lo, hi) = (limits[i].lower, limits[i].upper);
        let r = hi - lo;
        if r <= 0.0 {
            return 0.0;
        }
        prod *= ((q[i] - lo) * (hi - q[i]) / (r * r)).max(0.0);
    }
    1.0 - (-k * prod).exp()
}

impl ArmModel {
    /// Yoshikawa manipulability at `q` (tool-point Jacobian; the value is point-independent).
    pub fn manipulability(&self, q: &JointVector) -> f64 {
        manipulability(&self.jacobian(q))
    }

    /// The paper's (Dubey) joint-limit penalty `P(q)` with this model's limits.
    pub fn joint_limit_penalty(&self, q: &JointVector) -> f64 {
        dubey_penalty(q, &self.limits)
    }

    /// The paper's modified manipulability `w* = w / P(q)`.
    pub fn modified_manipulability(&self, q: &JointVector) -> f64 {
        modified_manipulability(self.manipulability(q), self.joint_limit_penalty(q))
    }
}
