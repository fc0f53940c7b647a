//! TOPP-RA: time-optimal path parameterisation by reachability analysis (Pham & Pham, IEEE
//! T-RO 2018), under joint velocity and acceleration limits, for a [`CubicSpline`].
//!
//! The path parameter `s ∈ [0, L]` is cut into `N` equal stages. Per stage the unknowns are
//! `x = ṡ²` at the stage's start and `u = s̈`, constant over the stage, so
//! `x_{i+1} = x_i + 2·Δ·u_i`. The joints' `q̇ = q'·ṡ` and `q̈ = q'·u + q''·x` make every limit
//! linear in `(u, x)`:
//!
//! - velocity, at each grid point: `x ≤ min_j (v_j / |q'_j|)²`;
//! - acceleration, `|q'_j·u + q''_j·x| ≤ a_j`, at the stage's start and, toppra's
//!   "interpolation" discretisation, also at its end with `x_{i+1}` substituted.
//!
//! Backward pass: the controllable sets `K_i = [lo, hi]` of `x`, from `K_N = {0}` (stop at the
//! end), each the `x`-extent of the stage's polygon of feasible `(u, x)` with
//! `x + 2Δu ∈ K_{i+1}` (a two-variable LP, solved by clipping a box with each half-plane).
//! Forward pass: from `x_0 = 0`, the largest `u` that keeps `x_{i+1}` in `K_{i+1}`. Time:
//! `Δt_i = 2Δ / (ṡ_i + ṡ_{i+1})` (constant `s̈` per stage, toppra's `ParametrizeConstAccel`).
//!
//! Allocations: one array per quantity over the grid, nothing per stage (the polygons live on
//! the stack).

use arm_kinematics::{JointLimits, JointVector};

use crate::spline::CubicSpline;

/// Why a path could not be timed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// A velocity or acceleration limit that is not positive and finite.
    #[error("joint {joint}: the {what} limit must be positive and finite, got {value}")]
    BadLimit {
        /// Joint index.
        joint: usize,
        /// "velocity" or "acceleration".
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A tool speed limit that is not positive and finite.
    #[error("the tool speed limit must be positive and finite, got {0} m/s")]
    BadToolSpeed(f64),
    /// Fewer than one stage, or more than the grid cap.
    #[error("the grid needs 1 ..= {max} stages, got {stages}")]
    BadGrid {
        /// Asked for.
        stages: usize,
        /// The cap.
        max: usize,
    },
    /// A stage with no feasible state (numerically; with only velocity and acceleration limits
    /// and rest at both ends, a path is always feasible in exact arithmetic).
    #[error("stage {stage} of {stages} has no feasible path velocity")]
    Infeasible {
        /// The stage.
        stage: usize,
        /// How many.
        stages: usize,
    },
}

/// The most stages a call accepts (a million grid points is far past useful).
pub const MAX_STAGES: usize = 1_000_000;

/// `x = ṡ²` is capped here where no joint moves along the path (`q' = 0`), instead of +∞.
const X_CAP: f64 = 1e10;

/// The timing of a path: `ṡ` at each grid point and `s̈` over each stage.
#[derive(Clone, Debug, PartialEq)]
pub struct Timing {
    /// The grid, `s_0 = 0 … s_N = L`.
    pub s: Vec<f64>,
    /// Path speed ṡ at each grid point.
    pub sd: Vec<f64>,
    /// Path acceleration s̈ over each stage (`N` values).
    pub sdd: Vec<f64>,
    /// Time at each grid point.
    pub t: Vec<f64>,
    /// The controllable sets `[lo, hi]` of `ṡ²` (for inspection).
    pub controllable: Vec<[f64; 2]>,
}

/// One sample of a timed path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time (s).
    pub t: f64,
    /// Joint positions.
    pub q: JointVector,
    /// Joint velocities.
    pub qd: JointVector,
    /// Joint accelerations.
    pub qdd: JointVector,
}

impl Timing {
    /// The total time.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The state at time `t` (clamped into `[0, duration]`), within the stage holding it at
    /// constant `s̈`.
    pub fn sample(&self, path: &CubicSpline, t: f64) -> TrajectorySample {
        let t = t.clamp(0.0, self.duration());
        let i = self
            .t
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(self.sdd.len() - 1);
        let tau = t - self.t[i];
        let u = self.sdd[i];
        let s = (self.s[i] + self.sd[i] * tau + 0.5 * u * tau * tau).min(self.s[i + 1]);
        let sd = (self.sd[i] + u * tau).max(0.0);
        let (q, dq, ddq) = path.eval(s);
        TrajectorySample {
            t,
            q,
            qd: dq * sd,
            qdd: dq * u + ddq * (sd * sd),
        }
    }
}

impl Timing {
    /// The trajectory sampled every `dt` seconds (and at its end) as a [`crate::TimedPath`],
    /// linear between samples, for checking it against another arm (the position error between
    /// samples is at most `max|q̈|·dt²/8`: 4e-6 rad at 1 ms and 33 rad/s²).
    pub fn timed_path(
        &self,
        path: &CubicSpline,
        dt: f64,
    ) -> Result<crate::TimedPath, crate::PlanError> {
        let end = self.duration();
        if !(dt.is_finite() && dt > 0.0) || end / dt > 1e7 {
            return Err(crate::PlanError::BadParams(format!(
                "sampling period {dt} s is not positive or too fine for a {end} s trajectory"
            )));
        }
        let n = (end / dt).ceil() as usize;
        let mut waypoints = Vec::with_capacity(n + 1);
        let mut times = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let t = (k as f64 * dt).min(end);
            waypoints.push(self.sample(path, t).q);
            times.push(t);
        }
        Ok(crate::TimedPath { waypoints, times })
    }
}

/// The time-optimal timing of `path` over `stages` equal stages of `s`, starting and ending at
/// rest, under `limits`' velocity and acceleration (scaled by `scale` ∈ (0, 1]).
pub fn toppra(
    path: &CubicSpline,
    limits: &[JointLimits; 6],
    scale: f64,
    stages: usize,
) -> Result<Timing, TimingError> {
    let mut vmax = JointVector::zeros();
    let mut amax = JointVector::zeros();
    for (j, l) in limits.iter().enumerate() {
        for (what, value) in [
            ("velocity", l.velocity * scale),
            ("acceleration", l.acceleration * scale),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(TimingError::BadLimit {
                    joint: j,
                    what,
                    value,
                });
            }
        }
        vmax[j] = l.velocity * scale;
        amax[j] = l.acceleration * scale;
    }
    toppra_with(path, &vmax, &amax, stages)
}

/// [`toppra`] with explicit per-joint velocity and acceleration limits.
pub fn toppra_with(
    path: &CubicSpline,
    vmax: &JointVector,
    amax: &JointVector,
    stages: usize,
) -> Result<Timing, TimingError> {
    toppra_bounded(path, vmax, amax, stages, &|_, _| X_CAP)
}

/// [`toppra_with`] with the tool point's linear speed also limited to `max_speed` (m/s):
/// the tool moves at `J_v(q)·q'(s)·ṡ`, so each grid point adds `ṡ² ≤ v²/|J_v q'|²`, one more
/// velocity bound on `x = ṡ²` like the joints' (Pham & Pham's "first-order" constraints).
/// `kinematics` must be the arm's model with the tool the limit applies to.
pub fn toppra_tool_speed(
    path: &CubicSpline,
    vmax: &JointVector,
    amax: &JointVector,
    stages: usize,
    kinematics: &arm_kinematics::ArmModel,
    max_speed: f64,
) -> Result<Timing, TimingError> {
    if !(max_speed.is_finite() && max_speed > 0.0) {
        return Err(TimingError::BadToolSpeed(max_speed));
    }
    toppra_bounded(path, vmax, amax, stages, &|q, dq| {
        let j = kinematics.jacobian(q);
        let v = (j.fixed_rows::<3>(0) * dq).norm();
        if v > 1e-12 {
            (max_speed / v).powi(2)
        } else {
            X_CAP
        }
    })
}

/// The TOPP-RA passes, with `extra(q, q')` an upper bound on `ṡ²` at each grid point besides
/// the joints' velocity limits.
fn toppra_bounded(
    path: &CubicSpline,
    vmax: &JointVector,
    amax: &JointVector,
    stages: usize,
    extra: &dyn Fn(&JointVector, &JointVector) -> f64,
) -> Result<Timing, TimingError> {
    for j in 0..6 {
        for (what, value) in [("velocity", vmax[j]), ("acceleration", amax[j])] {
            if !(value.is_finite() && value > 0.0) {
                return Err(TimingError::BadLimit {
                    joint: j,
                    what,
                    value,
                });
            }
        }
    }
    if stages == 0 || stages > MAX_STAGES {
        return Err(TimingError::BadGrid {
            stages,
            max: MAX_STAGES,
        });
    }
    let n = stages;
    let delta = path.length() / n as f64;
    let s: Vec<f64> = (0..=n)
        .map(|i| {
            if i == n {
                path.length()
            } else {
                i as f64 * delta
            }
        })
        .collect();
    let mut x_bound = Vec::with_capacity(n + 1);
    let extra_at = |si: f64| {
        let (q, d, _) = path.eval(si.clamp(0.0, path.length()));
        extra(&q, &d)
    };
    let derivs: Vec<(JointVector, JointVector)> = s
        .iter()
        .map(|&si| {
            let (q, d, dd) = path.eval(si);
            let joints = (0..6)
                .filter(|&j| d[j].abs() > 1e-12)
                .map(|j| (vmax[j] / d[j]).powi(2))
                .fold(X_CAP, f64::min);
            // The extra bound also at the half stages on either side: ṡ² is linear in s over a
            // stage while the bound curves, and a tool speed overshoots between grid points
            // otherwise (2 % on the tests' paths; the joints' bounds are left as toppra has them).
            let extra_bound = extra(&q, &d)
                .min(extra_at(si - 0.5 * delta))
                .min(extra_at(si + 0.5 * delta));
            x_bound.push(joints.min(extra_bound).min(X_CAP));
            (d, dd)
        })
        .collect();

    // Backward pass.
    let mut k = vec![[0.0, 0.0]; n + 1];
    for i in (0..n).rev() {
        let stage = Stage::new(&derivs[i], &derivs[i + 1], amax, delta);
        let next = k[i + 1];
        let (lo, hi) = stage
            .x_extent(x_bound[i], next)
            .ok_or(TimingError::Infeasible {
                stage: i,
                stages: n,
            })?;
        k[i] = [lo.max(0.0), hi];
    }
    if k[0][0] > 0.0 {
        return Err(TimingError::Infeasible {
            stage: 0,
            stages: n,
        });
    }

    // Forward pass.
    let mut x = vec![0.0; n + 1];
    let mut sdd = vec![0.0; n];
    for i in 0..n {
        let stage = Stage::new(&derivs[i], &derivs[i + 1], amax, delta);
        let u = stage.max_u(x[i], k[i + 1]);
        let next = (x[i] + 2.0 * delta * u)
            .clamp(k[i + 1][0], k[i + 1][1])
            .max(0.0);
        // The stage's s̈ from the x actually reached (equal to u unless clamped).
        sdd[i] = (next - x[i]) / (2.0 * delta);
        x[i + 1] = next;
    }
    let sd: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let mut t = vec![0.0; n + 1];
    for i in 0..n {
        let v = sd[i] + sd[i + 1];
        if v <= 0.0 {
            return Err(TimingError::Infeasible {
                stage: i,
                stages: n,
            });
        }
        t[i + 1] = t[i] + 2.0 * delta / v;
    }
    Ok(Timing {
        s,
        sd,
        sdd,
        t,
        controllable: k,
    })
}

/// Half-planes per stage: two per joint at each end of the stage, two for `K_{i+1}`, two for
/// the `x` range.
const MAX_HALF_PLANES: usize = 4 * 6 + 4;
/// A convex polygon clipped by `h` half-planes from a box has at most `4 + h` vertices.
const MAX_VERTICES: usize = 4 + MAX_HALF_PLANES;

/// One stage's acceleration half-planes `α·u + β·x ≤ γ`.
struct Stage {
    alpha: [f64; 24],
    beta: [f64; 24],
    gamma: [f64; 24],
    delta: f64,
}

impl Stage {
    fn new(
        at: &(JointVector, JointVector),
        end: &(JointVector, JointVector),
        amax: &JointVector,
        delta: f64,
    ) -> Self {
        let mut st = Stage {
            alpha: [0.0; 24],
            beta: [0.0; 24],
            gamma: [0.0; 24],
            delta,
        };
        for j in 0..6 {
            // At the stage's start: q'·u + q''·x; at its end, with x + 2Δu for x.
            let rows = [
                (at.0[j], at.1[j]),
                (end.0[j] + 2.0 * delta * end.1[j], end.1[j]),
            ];
            for (r, (a, b)) in rows.into_iter().enumerate() {
                let base = 4 * j + 2 * r;
                st.alpha[base] = a;
                st.beta[base] = b;
                st.gamma[base] = amax[j];
                st.alpha[base + 1] = -a;
                st.beta[base + 1] = -b;
                st.gamma[base + 1] = amax[j];
            }
        }
        st
    }

    /// The range of `x` in `[0, x_max]` from which some `u` satisfies the stage's limits and
    /// lands `x + 2Δu` in `next`; `None` if there is none.
    fn x_extent(&self, x_max: f64, next: [f64; 2]) -> Option<(f64, f64)> {
        let two_d = 2.0 * self.delta;
        // A box that holds every feasible (u, x): x ∈ [0, x_max], u from the K_{i+1} bounds.
        let (u_lo, u_hi) = ((next[0] - x_max) / two_d, next[1] / two_d);
        let mut poly = [(0.0, 0.0); MAX_VERTICES];
        poly[..4].copy_from_slice(&[(u_lo, 0.0), (u_hi, 0.0), (u_hi, x_max), (u_lo, x_max)]);
        let mut len = 4;
        let mut scratch = [(0.0, 0.0); MAX_VERTICES];
        let k_rows = [(two_d, 1.0, next[1]), (-two_d, -1.0, -next[0])];
        let rows = (0..24)
            .map(|h| (self.alpha[h], self.beta[h], self.gamma[h]))
            .chain(k_rows);
        for (a, b, c) in rows {
            len = clip(&poly[..len], a, b, c, &mut scratch);
            if len == 0 {
                return None;
            }
            poly[..len].copy_from_slice(&scratch[..len]);
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(_, x) in &poly[..len] {
            lo = lo.min(x);
            hi = hi.max(x);
        }
        Some((lo, hi))
    }

    /// The largest `u` at `x` within the stage's limits with `x + 2Δu ≤ next[1]`.
    fn max_u(&self, x: f64, next: [f64; 2]) -> f64 {
        let two_d = 2.0 * self.delta;
        let mut hi = (next[1] - x) / two_d;
        for h in 0..24 {
            let (a, b, c) = (self.alpha[h], self.beta[h], self.gamma[h]);
            let rest = c - b * x;
            if a > 1e-12 {
                hi = hi.min(rest / a);
            }
        }
        // The lower bounds (the stage's and K_{i+1}'s) hold at this u whenever x lies in K_i;
        // off by round-off only, and the caller clamps x_{i+1} into K_{i+1}.
        hi
    }
}

/// Sutherland–Hodgman: the convex polygon `poly` cut by `a·u + b·x ≤ c`, into `out`; returns
/// the vertex count.
fn clip(
    poly: &[(f64, f64)],
    a: f64,
    b: f64,
    c: f64,
    out: &mut [(f64, f64); MAX_VERTICES],
) -> usize {
    let eps = 1e-12 * (c.abs() + 1.0);
    let side = |p: (f64, f64)| a * p.0 + b * p.1 - c;
    let mut len = 0;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (fp, fq) = (side(p), side(q));
        let p_in = fp <= eps;
        if p_in && len < MAX_VERTICES {
            out[len] = p;
            len += 1;
        }
        if (fp <= eps) != (fq <= eps) && len < MAX_VERTICES {
            let w = fp / (fp - fq);
            out[len] = (p.0 + w * (q.0 - p.0), p.1 + w * (q.1 - p.1));
            len += 1;
        }
    }
    len
}

/// The time of a rest-to-rest move of each segment of a polyline, each joint on a trapezoidal
/// (or triangular) velocity profile, all joints of a segment taking the slowest joint's time:
/// the simple baseline TOPP-RA should beat.
pub fn trapezoidal_duration(
    waypoints: &[JointVector],
    vmax: &JointVector,
    amax: &JointVector,
) -> f64 {
    waypoints
        .windows(2)
        .map(|w| {
            (0..6)
                .map(|j| {
                    let d = (w[1][j] - w[0][j]).abs();
                    let (v, a) = (vmax[j], amax[j]);
                    if d >= v * v / a {
                        d / v + v / a
                    } else {
                        2.0 * (d / a).sqrt()
                    }
                })
                .fold(0.0, f64::max)
        })
        .sum()
}
