//! Inverse kinematics by damped least squares with adaptive damping and joint-limit clamping.

use nalgebra::Vector6;

use crate::fk::jacobian_from_frames;
use crate::{ArmModel, DOF, JointVector, Pose};

/// Parameters of [`ArmModel::inverse_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkParams {
    /// Converged when the tool-point position error is below this (m).
    pub position_tolerance: f64,
    /// ... and the orientation error (angle of `R_target·Rᵀ`) is below this (rad).
    pub orientation_tolerance: f64,
    /// Iterations per attempt.
    pub max_iterations: u32,
    /// Extra attempts from deterministic restart seeds after the first (from the caller's seed).
    pub restarts: u32,
    /// Adaptive damping: the damping is zero while the smallest singular value of J is above
    /// `singular_threshold` (ε), and rises to `max_damping` (λ_max) as it falls to zero, scaled
    /// down with the residual so that the last iterations are undamped Gauss–Newton steps:
    /// `λ² = (1 − (σ_min/ε)²)·λ_max²·min(1, ‖e‖/e₀)` for `σ_min < ε`, else 0
    /// (Nakamura & Hanafusa's singularity-robust inverse, Chiaverini's σ_min form).
    pub singular_threshold: f64,
    /// `λ_max` of the adaptive damping.
    pub max_damping: f64,
    /// `e₀`: the residual norm (m and rad combined, `‖[Δp; Δθ]‖`) below which the damping is
    /// scaled down in proportion.
    pub damping_residual_scale: f64,
    /// Largest change of any joint per iteration (rad); the step is scaled down to it.
    pub max_step: f64,
    /// Clamp the iterate into the joint limits after every step.
    pub respect_limits: bool,
}

impl Default for IkParams {
    fn default() -> Self {
        IkParams {
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-6,
            max_iterations: 100,
            restarts: 8,
            singular_threshold: 0.05,
            max_damping: 0.05,
            damping_residual_scale: 0.01,
            max_step: 0.5,
            respect_limits: true,
        }
    }
}

/// A converged IK solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint values (within the limits unless `respect_limits` was false).
    pub q: JointVector,
    /// Iterations used, over all attempts.
    pub iterations: u32,
    /// Attempts used (1 = converged from the caller's seed).
    pub attempts: u32,
    /// Final position error (m).
    pub position_residual: f64,
    /// Final orientation error (rad).
    pub orientation_residual: f64,
}

/// Why a pose could not be reached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The target contains NaN or infinity.
    #[error("target pose is not finite")]
    NonFiniteTarget,
    /// The tool point is farther from the shoulder than the arm can reach.
    #[error(
        "target out of reach: the tool point is {distance:.4} m from the shoulder, the arm reaches at most {max_reach:.4} m"
    )]
    OutOfReach {
        /// Distance from the shoulder point to the target tool point (m).
        distance: f64,
        /// The model's reach bound (m).
        max_reach: f64,
    },
    /// Solutions exist, but none within the joint limits, even with joints shifted by multiples
    /// of 2π. With `exhaustive`, every closed-form branch was checked, so none exists; without
    /// (an arm with no closed form), the free solves from the attempts' seeds found only these.
    #[error(
        "{}: joint {index} (`{name}`) would be at {value:.4} rad, limits [{lower:.4}, {upper:.4}]",
        if *exhaustive {
            "target reachable only outside the joint limits (every IK branch checked)"
        } else {
            "no solution within the joint limits found (the solutions found lie outside them)"
        }
    )]
    WouldViolateLimits {
        /// 0-based joint index.
        index: usize,
        /// Joint name.
        name: String,
        /// The joint's value in the branch nearest the seed, shifted by 2π nearest its range.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
        /// Whether every solution branch was checked (see above).
        exhaustive: bool,
    },
    /// No attempt converged.
    #[error(
        "IK did not converge in {iterations} iterations over {attempts} attempts: best residual {position_residual:.3e} m, {orientation_residual:.3e} rad (tolerance {position_tolerance:.1e} m, {orientation_tolerance:.1e} rad)"
    )]
    NotConverged {
        /// Iterations used over all attempts.
        iterations: u32,
        /// Attempts made.
        attempts: u32,
        /// Best position residual (m).
        position_residual: f64,
        /// Orientation residual at the best iterate (rad).
        orientation_residual: f64,
        /// Position tolerance asked for (m).
        position_tolerance: f64,
        /// Orientation tolerance asked for (rad).
        orientation_tolerance: f64,
        /// The best iterate (within the limits).
        best: JointVector,
    },
}

/// The 6-vector pose error `[p_t − p; θ·u]`, `θ·u` the rotation vector of `R_t·Rᵀ` (base frame).
pub fn pose_error(target: &Pose, current: &Pose) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

struct Attempt {
    q: JointVector,
    iterations: u32,
    pos: f64,
    rot: f64,
    converged: bool,
}

/// Radical-inverse (van der Corput) of `i` in `base`: a deterministic low-discrepancy number in [0, 1).
fn radical_inverse(mut i: u32, base: u32) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut r = 0.0;
    while i > 0 {
        r += f * (i % base) as f64;
        i /= base;
        f *= inv;
    }
    r
}

/// The state of one IK search: the attempts so far and the best one.
struct Search<'a> {
    model: &'a ArmModel,
    target: &'a Pose,
    params: &'a IkParams,
    iterations: u32,
    attempts: u32,
    best: Option<Attempt>,
}

impl Search<'_> {
    /// One constrained (or, with `respect_limits` off, free) attempt from `q0`.
    fn attempt(&mut self, q0: JointVector) -> Option<IkSolution> {
        let a = self
            .model
            .dls(self.target, q0, self.params, self.params.respect_limits);
        self.iterations += a.iterations;
        self.attempts += 1;
        if a.converged {
            return Some(IkSolution {
                q: a.q,
                iterations: self.iterations,
                attempts: self.attempts,
                position_residual: a.pos,
                orientation_residual: a.rot,
            });
        }
        if self
            .best
            .as_ref()
            .is_none_or(|b| a.pos + a.rot < b.pos + b.rot)
        {
            self.best = Some(a);
        }
        None
    }
}

/// A closed-form branch that no 2π shift brings into the limits: its first offending joint.
struct Violation {
    index: usize,
    value: f64,
    distance: f64,
}

impl ArmModel {
    /// Solves for joint values putting the tool point at `target`, starting from `seed`.
    ///
    /// Attempt 1 starts from `seed` (clamped into the limits). If it fails and the arm has
    /// closed-form branches ([`ArmModel::has_closed_form_branches`]), every branch (shoulder,
    /// elbow, wrist) is shifted by 2π per joint into the limits, nearest the seed, and refined,
    /// nearest first. Then `restarts` more attempts: the seed's wrist-flipped twin
    /// `(q4 + π, −q5, q6 + π)` and a Halton sequence over the joint ranges. Deterministic.
    pub fn inverse_kinematics(
        &self,
        target: &Pose,
        seed: &JointVector,
        params: &IkParams,
    ) -> Result<IkSolution, IkError> {
        if !target.to_homogeneous().iter().all(|x| x.is_finite())
            || !seed.iter().all(|x| x.is_finite())
        {
            return Err(IkError::NonFiniteTarget);
        }
        let distance = (target.translation.vector - self.reach_anchor).norm();
        if distance > self.max_reach + params.position_tolerance {
            return Err(IkError::OutOfReach {
                distance,
                max_reach: self.max_reach,
            });
        }
        let mut search = Search {
            model: self,
            target,
            params,
            iterations: 0,
            attempts: 0,
            best: None,
        };
        if let Some(sol) = search.attempt(self.restart_seed(seed, 0)) {
            return Ok(sol);
        }

        // Closed-form branches: in-limit ones refined nearest first; the others kept to say
        // why, if nothing else converges.
        let mut nearest_violation: Option<Violation> = None;
        let mut in_limit_branches = 0;
        if let Some(decoupled) = &self.decoupled {
            let branches = decoupled.solve(&(target * self.tool.inverse()));
            let mut candidates = [(0.0, JointVector::zeros()); crate::analytic::MAX_BRANCHES];
            let mut n = 0;
            for raw in branches.as_slice() {
                // Round-off at the workspace's edge can make a branch that does not exist.
                let free = self.dls(target, *raw, params, false);
                search.iterations += free.iterations;
                if !free.converged {
                    continue;
                }
                match self.shift_into_limits(&free.q, seed, params.respect_limits) {
                    Ok(q) => {
                        candidates[n] = ((q - seed).abs().sum(), q);
                        n += 1;
                    }
                    Err(v) => {
                        if nearest_violation
                            .as_ref()
                            .is_none_or(|b| v.distance < b.distance)
                        {
                            nearest_violation = Some(v);
                        }
                    }
                }
            }
            in_limit_branches = n;
            let candidates = &mut candidates[..n];
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (_, q) in candidates.iter() {
                if let Some(sol) = search.attempt(*q) {
                    return Ok(sol);
                }
            }
        }

        for k in 1..=params.restarts {
            if let Some(sol) = search.attempt(self.restart_seed(seed, k)) {
                return Ok(sol);
            }
        }

        if params.respect_limits {
            // Every branch that exists lies outside the limits.
            if let Some(v) = nearest_violation.filter(|_| in_limit_branches == 0) {
                let l = &self.limits[v.index];
                return Err(IkError::WouldViolateLimits {
                    index: v.index,
                    name: self.specs[v.index].name.clone(),
                    value: v.value,
                    lower: l.lower,
                    upper: l.upper,
                    exhaustive: true,
                });
            }
            if self.decoupled.is_none()
                && let Some(result) = self.free_diagnosis(&mut search, seed)
            {
                return result;
            }
        }
        let best = search.best.expect("at least one attempt");
        Err(IkError::NotConverged {
            iterations: search.iterations,
            attempts: search.attempts,
            position_residual: best.pos,
            orientation_residual: best.rot,
            position_tolerance: params.position_tolerance,
            orientation_tolerance: params.orientation_tolerance,
            best: best.q,
        })
    }

    /// Without closed-form branches: free (unconstrained) solves from the same seeds as the
    /// attempts. The first one that 2π shifts bring into the limits is the answer; if some
    /// converge but none fits, the nearest one's offending joint is reported, as not exhaustive.
    fn free_diagnosis(
        &self,
        search: &mut Search<'_>,
        seed: &JointVector,
    ) -> Option<Result<IkSolution, IkError>> {
        let params = search.params;
        let mut nearest: Option<Violation> = None;
        for k in 0..=params.restarts {
            let free = self.dls(search.target, self.restart_seed(seed, k), params, false);
            search.iterations += free.iterations;
            search.attempts += 1;
            if !free.converged {
                continue;
            }
            match self.shift_into_limits(&free.q, seed, true) {
                Ok(q) => {
                    return Some(Ok(IkSolution {
                        q,
                        iterations: search.iterations,
                        attempts: search.attempts,
                        position_residual: free.pos,
                        orientation_residual: free.rot,
                    }));
                }
                Err(v) => {
                    if nearest.as_ref().is_none_or(|b| v.distance < b.distance) {
                        nearest = Some(v);
                    }
                }
            }
        }
        let v = nearest?;
        let l = &self.limits[v.index];
        Some(Err(IkError::WouldViolateLimits {
            index: v.index,
            name: self.specs[v.index].name.clone(),
            value: v.value,
            lower: l.lower,
            upper: l.upper,
            exhaustive: false,
        }))
    }

    /// `q` with each joint shifted by a multiple of 2π into its limits, nearest `seed`; without
    /// `respect_limits`, only nearest `seed`. Else the first joint that does not fit, with its
    /// value shifted nearest its range.
    fn shift_into_limits(
        &self,
        q: &JointVector,
        seed: &JointVector,
        respect_limits: bool,
    ) -> Result<JointVector, Violation> {
        let tau = std::f64::consts::TAU;
        let mut out = *q;
        for i in 0..DOF {
            let near_seed = q[i] + tau * ((seed[i] - q[i]) / tau).round();
            if !respect_limits {
                out[i] = near_seed;
                continue;
            }
            match self.wrap_into_limits(i, q[i], seed[i]) {
                Some(v) => out[i] = v,
                None => {
                    let l = &self.limits[i];
                    let value = q[i] + tau * ((l.mid() - q[i]) / tau).round();
                    let shifted =
                        JointVector::from_fn(|j, _| q[j] + tau * ((seed[j] - q[j]) / tau).round());
                    return Err(Violation {
                        index: i,
                        value,
                        distance: (shifted - seed).abs().sum(),
                    });
                }
            }
        }
        Ok(out)
    }

    /// `q + 2πk` inside joint `i`'s limits, the one closest to `near`, if any.
    fn wrap_into_limits(&self, i: usize, q: f64, near: f64) -> Option<f64> {
        let l = &self.limits[i];
        let tau = std::f64::consts::TAU;
        let k0 = ((near - q) / tau).round();
        [k0, k0 - 1.0, k0 + 1.0, k0 - 2.0, k0 + 2.0]
            .iter()
            .map(|k| q + k * tau)
            .filter(|v| l.contains(*v))
            .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))
    }

    fn restart_seed(&self, seed: &JointVector, k: u32) -> JointVector {
        let clamp = |q: JointVector| JointVector::from_fn(|i, _| self.limits[i].clamp(q[i]));
        match k {
            0 => clamp(*seed),
            1 => {
                let pi = std::f64::consts::PI;
                let mut q = *seed;
                q[3] += pi;
                q[4] = -q[4];
                q[5] += pi;
                for i in [3, 5] {
                    q[i] = self
                        .wrap_into_limits(i, q[i], seed[i])
                        .unwrap_or(self.limits[i].clamp(q[i]));
                }
                clamp(q)
            }
            _ => {
                const PRIMES: [u32; DOF] = [2, 3, 5, 7, 11, 13];
                JointVector::from_fn(|i, _| {
                    let l = &self.limits[i];
                    let (lo, hi) = (
                        l.lower.max(-std::f64::consts::PI),
                        l.upper.min(std::f64::consts::PI),
                    );
                    // Shrink 10 % from the limits so the restart is not pinned to one.
                    let u = 0.05 + 0.9 * radical_inverse(k - 1, PRIMES[i]);
                    lo + u * (hi - lo)
                })
            }
        }
    }

    /// One damped-least-squares attempt. Allocation-free: fixed-size 6×6 matrices and SVD.
    fn dls(&self, target: &Pose, mut q: JointVector, p: &IkParams, clamp: bool) -> Attempt {
        let eps2 = p.singular_threshold * p.singular_threshold;
        let lmax2 = p.max_damping * p.max_damping;
        let mut it = 0;
        loop {
            let frames = self.joint_frames(&q);
            let e = pose_error(target, &frames.tool);
            let pos = e.fixed_rows::<3>(0).norm();
            let rot = e.fixed_rows::<3>(3).norm();
            if pos < p.position_tolerance && rot < p.orientation_tolerance {
                return Attempt {
                    q,
                    iterations: it,
                    pos,
                    rot,
                    converged: true,
                };
            }
            if it >= p.max_iterations || !pos.is_finite() || !rot.is_finite() {
                return Attempt {
                    q,
                    iterations: it,
                    pos,
                    rot,
                    converged: false,
                };
            }
            it += 1;
            let j = jacobian_from_frames(&frames, &frames.tool.translation.vector);
            let svd = j.svd(true, true);
            let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
            let s = svd.singular_values;
            let smin = s.min();
            let lambda2 = if smin * smin < eps2 {
                let scale = (e.norm() / p.damping_residual_scale).min(1.0);
                (1.0 - smin * smin / eps2) * lmax2 * scale
            } else {
                0.0
            };
            // dq = V · diag(σ / (σ² + λ²)) · Uᵀ · e
            let ue = u.transpose() * e;
            let mut w = Vector6::zeros();
            for i in 0..DOF {
                let si = s[i];
                let d = si * si + lambda2;
                w[i] = if d > 1e-300 { si / d * ue[i] } else { 0.0 };
            }
            let mut dq = vt.transpose() * w;
            let m = dq.amax();
            if m > p.max_step {
                dq *= p.max_step / m;
            }
            q += dq;
            if clamp {
                for i in 0..DOF {
                    q[i] = self.limits[i].clamp(q[i]);
                }
            }
        }
    }
}

impl ArmModel {
    /// At most `steps` undamped Newton steps from `seed` towards `target`, as a servo takes
    /// them: the solution when they converge (1e-8 m and rad) within the joint limits, else
    /// `None` (a singular Jacobian, a step over 0.2 rad, no convergence, out of limits). The
    /// state a continuous motion ends in, where a full solve may jump to another branch.
    pub fn newton_steps(
        &self,
        target: &Pose,
        seed: &JointVector,
        steps: usize,
    ) -> Option<JointVector> {
        let mut q = *seed;
        for _ in 0..steps {
            let e = pose_error(target, &self.tool_pose(&q));
            if e.fixed_rows::<3>(0).norm() < 1e-8 && e.fixed_rows::<3>(3).norm() < 1e-8 {
                return self.check_position(&q).is_ok().then_some(q);
            }
            let dq = self.jacobian(&q).lu().solve(&e)?;
            if dq.amax() > 0.2 {
                return None;
            }
            q += dq;
        }
        None
    }
}

/// Every closed-form solution of one tool pose: up to 8 joint vectors, each exact to the IK's
/// default tolerances, without the joint limits applied (each joint in (−π, π] or wherever its
/// polishing solve left it; shift by 2π as the caller's limits allow).
#[derive(Clone, Copy, Debug)]
pub struct ClosedFormSolutions {
    q: [JointVector; crate::analytic::MAX_BRANCHES],
    len: usize,
}

impl ClosedFormSolutions {
    /// The solutions found (empty when the pose is out of reach).
    pub fn as_slice(&self) -> &[JointVector] {
        &self.q[..self.len]
    }
}

impl ArmModel {
    /// Every closed-form branch (shoulder × elbow × wrist) of the tool pose `target`, or `None`
    /// if the arm has no closed form ([`ArmModel::has_closed_form_branches`]). A branch that
    /// does not meet [`IkParams::default`]'s tolerances by FK (round-off at the workspace's edge)
    /// gets one free DLS polish and is dropped if that does not converge.
    ///
    /// For workspace analysis: the caller picks the best branch by its own criterion, which
    /// [`ArmModel::inverse_kinematics`] (nearest the seed) does not.
    pub fn closed_form_solutions(&self, target: &Pose) -> Option<ClosedFormSolutions> {
        let decoupled = self.decoupled.as_ref()?;
        let mut out = ClosedFormSolutions {
            q: [JointVector::zeros(); crate::analytic::MAX_BRANCHES],
            len: 0,
        };
        if !target.to_homogeneous().iter().all(|x| x.is_finite()) {
            return Some(out);
        }
        let params = IkParams::default();
        let branches = decoupled.solve(&(target * self.tool.inverse()));
        for raw in branches.as_slice() {
            let e = pose_error(target, &self.tool_pose(raw));
            let exact = e.fixed_rows::<3>(0).norm() < params.position_tolerance
                && e.fixed_rows::<3>(3).norm() < params.orientation_tolerance;
            let q = if exact {
                *raw
            } else {
                let polished = self.dls(target, *raw, &params, false);
                if !polished.converged {
                    continue;
                }
                polished.q
            };
            out.q[out.len] = q;
            out.len += 1;
        }
        Some(out)
    }
}
