//! A C2 joint-space path through waypoints: a natural cubic spline per joint, with knots at the
//! cumulative chord length (Euclidean joint distance), as scipy's
//! `CubicSpline(knots, waypoints, bc_type="natural")`, which is what toppra's
//! `SplineInterpolator` builds.
//!
//! Why a spline and not the planner's polyline: a polyline's corners need zero speed (its
//! tangent jumps), so time-optimal timing would stop at every waypoint. Why chord-length knots:
//! with uniform (index) knots, unevenly spaced waypoints make the curve overshoot and loop.
//! Why natural ends: they need no end tangents, and the curve leaves the start towards the next
//! waypoint.

use arm_kinematics::JointVector;

use crate::PlanError;

/// A cubic spline `q(s)` through waypoints, `s` from 0 to the path's chord length (rad).
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    knots: Vec<f64>,
    points: Vec<JointVector>,
    /// Second derivatives at the knots.
    curvature: Vec<JointVector>,
}

impl CubicSpline {
    /// The natural cubic spline through `waypoints` at chord-length knots. Repeated waypoints
    /// are dropped; at least two distinct finite ones are needed.
    pub fn natural(waypoints: &[JointVector]) -> Result<Self, PlanError> {
        if let Some(q) = waypoints.iter().find(|q| !q.iter().all(|v| v.is_finite())) {
            return Err(PlanError::BadParams(format!(
                "waypoint {:?} is not finite",
                q.as_slice()
            )));
        }
        let mut points: Vec<JointVector> = Vec::with_capacity(waypoints.len());
        let mut knots = Vec::with_capacity(waypoints.len());
        for q in waypoints {
            match points.last() {
                None => {
                    points.push(*q);
                    knots.push(0.0);
                }
                Some(last) => {
                    let d = (q - last).norm();
                    if d > 1e-12 {
                        knots.push(knots[knots.len() - 1] + d);
                        points.push(*q);
                    }
                }
            }
        }
        if points.len() < 2 {
            return Err(PlanError::BadParams(
                "a path needs at least two distinct waypoints".into(),
            ));
        }
        let curvature = natural_curvature(&knots, &points);
        Ok(CubicSpline {
            knots,
            points,
            curvature,
        })
    }

    /// The knots (cumulative chord lengths, from 0).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The waypoints it passes through (repeats dropped).
    pub fn waypoints(&self) -> &[JointVector] {
        &self.points
    }

    /// The path parameter's end (the chord length).
    pub fn length(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// `q(s)`, `q'(s)` and `q''(s)`; `s` is clamped into `[0, length]`.
    pub fn eval(&self, s: f64) -> (JointVector, JointVector, JointVector) {
        let s = s.clamp(0.0, self.length());
        let k = self
            .knots
            .partition_point(|&x| x <= s)
            .saturating_sub(1)
            .min(self.knots.len() - 2);
        let (s0, s1) = (self.knots[k], self.knots[k + 1]);
        let h = s1 - s0;
        let (a, b) = (s1 - s, s - s0);
        let (m0, m1) = (&self.curvature[k], &self.curvature[k + 1]);
        let (y0, y1) = (&self.points[k], &self.points[k + 1]);
        let c0 = y0 / h - m0 * (h / 6.0);
        let c1 = y1 / h - m1 * (h / 6.0);
        let q = m0 * (a * a * a / (6.0 * h)) + m1 * (b * b * b / (6.0 * h)) + c0 * a + c1 * b;
        let dq = m1 * (b * b / (2.0 * h)) - m0 * (a * a / (2.0 * h)) + c1 - c0;
        let ddq = m0 * (a / h) + m1 * (b / h);
        (q, dq, ddq)
    }
}

/// The knots' second derivatives of the natural spline: the tridiagonal system
/// `h₋·M₋ + 2(h₋ + h₊)·M + h₊·M₊ = 6·(Δy₊/h₊ − Δy₋/h₋)`, `M = 0` at both ends, by the Thomas
/// algorithm (all six joints at once).
fn natural_curvature(knots: &[f64], points: &[JointVector]) -> Vec<JointVector> {
    let n = knots.len();
    let mut m = vec![JointVector::zeros(); n];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
    // Forward elimination over the interior unknowns 1 ..= n-2.
    let mut diag = vec![0.0; n];
    let mut rhs = vec![JointVector::zeros(); n];
    for i in 1..n - 1 {
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        rhs[i] =
            ((points[i + 1] - points[i]) / h[i] - (points[i] - points[i - 1]) / h[i - 1]) * 6.0;
        if i > 1 {
            let w = h[i - 1] / diag[i - 1];
            diag[i] -= w * h[i - 1];
            let prev = rhs[i - 1];
            rhs[i] -= prev * w;
        }
    }
    for i in (1..n - 1).rev() {
        let next = if i + 1 < n - 1 {
            m[i + 1] * h[i]
        } else {
            JointVector::zeros()
        };
        m[i] = (rhs[i] - next) / diag[i];
    }
    m
}

/// A spline through a collision-free polyline, itself checked free.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeSpline {
    /// The spline.
    pub spline: CubicSpline,
    /// How many times a span was found colliding and its polyline segment split.
    pub refinements: usize,
}

/// The natural spline through `path` (a polyline the planner certified free), checked along
/// its length: consecutive samples at most `resolution` apart in every joint, each chord
/// between them certified as an edge ([`crate::edge_free`]); the spline strays from a chord by
/// at most `h²·max|q''|/8` for a chord of parameter length `h`, which the samples keep below
/// a millimetre of joint motion for the default resolution. A span that collides has its
/// polyline segment split at the midpoint (the spline then hugs the polyline closer there),
/// up to `max_refinements` times; then the error names where it still collides.
pub fn free_spline(
    validity: &dyn crate::Validity,
    path: &[JointVector],
    resolution: f64,
    max_refinements: usize,
) -> Result<FreeSpline, PlanError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(PlanError::BadParams(format!(
            "resolution must be positive and finite, got {resolution}"
        )));
    }
    let mut points = path.to_vec();
    let mut refinements = 0;
    loop {
        let spline = CubicSpline::natural(&points)?;
        match first_colliding_span(validity, &spline, resolution) {
            None => {
                return Ok(FreeSpline {
                    spline,
                    refinements,
                });
            }
            Some((span, s)) => {
                if refinements >= max_refinements {
                    return Err(PlanError::SplineCollides {
                        s,
                        span,
                        refinements,
                        what: validity.explain(&spline.eval(s).0),
                    });
                }
                let points_now = spline.waypoints();
                let mid = points_now[span].lerp(&points_now[span + 1], 0.5);
                points = points_now.to_vec();
                points.insert(span + 1, mid);
                refinements += 1;
            }
        }
    }
}

/// The first span (index of its first knot) and parameter where the spline collides.
fn first_colliding_span(
    validity: &dyn crate::Validity,
    spline: &CubicSpline,
    resolution: f64,
) -> Option<(usize, f64)> {
    let mut checks = 0;
    let knots = spline.knots();
    for span in 0..knots.len() - 1 {
        let (s0, s1) = (knots[span], knots[span + 1]);
        // Enough samples that no joint moves more than the resolution between two.
        let speed = (0..=8)
            .map(|k| spline.eval(s0 + (s1 - s0) * k as f64 / 8.0).1.amax())
            .fold(0.0, f64::max);
        let n = (((s1 - s0) * speed * 1.5 / resolution).ceil() as usize).max(1);
        let mut prev = spline.eval(s0).0;
        for k in 1..=n {
            let s = s0 + (s1 - s0) * k as f64 / n as f64;
            let q = spline.eval(s).0;
            if !crate::edge_free(validity, &prev, &q, resolution, &mut checks) {
                return Some((span, s));
            }
            prev = q;
        }
    }
    None
}
