//! Joint-space paths: checking them at a resolution, and timing them.

use arm_kinematics::{JointLimits, JointVector};

use crate::{PlanError, Validity};

/// How many equal steps split `a → b` so that no joint moves more than `resolution` per step.
pub(crate) fn steps(a: &JointVector, b: &JointVector, resolution: f64) -> usize {
    let largest = (b - a).amax();
    // The float→int cast saturates; a step count this large is refused by path sizes anyway.
    ((largest / resolution).ceil() as usize).max(1)
}

/// How many times a step that fails the swept check is halved before the edge is refused.
const MAX_SPLITS: u32 = 6;

/// Whether a straight edge is free everywhere, not only at samples. The edge is cut into `n`
/// equal steps; a step passes when both its ends pass the swept check for it (each end clear
/// by half the step's sweep, so every state between is free), and a step that does not is
/// halved, up to [`MAX_SPLITS`] times, unless an end is plainly in collision.
/// `swept_free(u, du)` checks the state at parameter `u` for a step of `du`; `free(u)` the
/// plain state.
pub(crate) fn certify(
    n: usize,
    swept_free: &mut dyn FnMut(f64, f64) -> bool,
    free: &mut dyn FnMut(f64) -> bool,
) -> bool {
    fn interval(
        u0: f64,
        u1: f64,
        depth: u32,
        swept_free: &mut dyn FnMut(f64, f64) -> bool,
        free: &mut dyn FnMut(f64) -> bool,
    ) -> bool {
        let du = u1 - u0;
        if swept_free(u0, du) && swept_free(u1, du) {
            return true;
        }
        if depth >= MAX_SPLITS || !free(u0) || !free(u1) {
            return false;
        }
        let mid = 0.5 * (u0 + u1);
        interval(u0, mid, depth + 1, swept_free, free)
            && interval(mid, u1, depth + 1, swept_free, free)
    }
    (0..n).all(|k| {
        let (u0, u1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        interval(u0, u1, 0, swept_free, free)
    })
}

/// Whether the straight segment `a → b` is free all along: checked at states no more than
/// `resolution` rad apart in any joint, each with a clearance that covers the motion to its
/// neighbours (see [`Validity::is_free_swept`]), refining a step where that clearance is
/// missing. Counts the state checks.
pub fn edge_free(
    validity: &dyn Validity,
    a: &JointVector,
    b: &JointVector,
    resolution: f64,
    counter: &mut usize,
) -> bool {
    let n = steps(a, b, resolution);
    let delta = (b - a).abs();
    let checks = std::cell::Cell::new(*counter);
    let out = certify(
        n,
        &mut |u, du| {
            checks.set(checks.get() + 1);
            validity.is_free_swept(&a.lerp(b, u), &(delta * du))
        },
        &mut |u| {
            checks.set(checks.get() + 1);
            validity.is_free(&a.lerp(b, u))
        },
    );
    *counter = checks.get();
    out
}

/// The first state of `path` (its waypoints and the states between them at `resolution`) that
/// collides, as (segment index, configuration); `None` when the whole path is free.
pub fn path_free(
    validity: &dyn Validity,
    path: &[JointVector],
    resolution: f64,
) -> Option<(usize, JointVector)> {
    let first = path.first()?;
    if !validity.is_free(first) {
        return Some((0, *first));
    }
    for (i, w) in path.windows(2).enumerate() {
        let n = steps(&w[0], &w[1], resolution);
        for k in 1..=n {
            let q = w[0].lerp(&w[1], k as f64 / n as f64);
            if !validity.is_free(&q) {
                return Some((i, q));
            }
        }
    }
    None
}

/// A path with a time at each waypoint, linear in between (each segment at constant joint
/// velocity), holding the last waypoint after the end.
#[derive(Clone, Debug, PartialEq)]
pub struct TimedPath {
    /// The configurations.
    pub waypoints: Vec<JointVector>,
    /// Their times, from 0, non-decreasing.
    pub times: Vec<f64>,
}

/// The time a straight move takes with every joint at most `scale` of its speed limit.
pub(crate) fn nominal_duration(
    a: &JointVector,
    b: &JointVector,
    limits: &[JointLimits; 6],
    scale: f64,
) -> f64 {
    (0..6)
        .map(|i| (b[i] - a[i]).abs() / (scale * limits[i].velocity))
        .fold(0.0, f64::max)
}

impl TimedPath {
    /// `path` timed segment by segment, each at the speed where its slowest joint runs at
    /// `scale` of its velocity limit (constant velocity, no acceleration phase: a timing for
    /// checking two arms against each other, not a trajectory to send).
    pub fn nominal(
        path: &[JointVector],
        limits: &[JointLimits; 6],
        scale: f64,
    ) -> Result<Self, PlanError> {
        if path.is_empty() {
            return Err(PlanError::BadParams("an empty path has no timing".into()));
        }
        if !(scale.is_finite() && scale > 0.0 && scale <= 1.0) {
            return Err(PlanError::BadParams(format!(
                "speed_scale must be in (0, 1], got {scale}"
            )));
        }
        let mut times = Vec::with_capacity(path.len());
        let mut t = 0.0;
        times.push(t);
        for w in path.windows(2) {
            t += nominal_duration(&w[0], &w[1], limits, scale);
            times.push(t);
        }
        Ok(TimedPath {
            waypoints: path.to_vec(),
            times,
        })
    }

    /// Refuses a timed path that is empty, has a time per waypoint missing, a non-finite
    /// value, or times that go backwards.
    pub fn check(&self) -> Result<(), PlanError> {
        let bad = |what: String| Err(PlanError::BadParams(format!("timed path: {what}")));
        if self.waypoints.is_empty() || self.waypoints.len() != self.times.len() {
            return bad(format!(
                "{} waypoints and {} times",
                self.waypoints.len(),
                self.times.len()
            ));
        }
        if self
            .waypoints
            .iter()
            .any(|q| !q.iter().all(|v| v.is_finite()))
            || self.times.iter().any(|t| !t.is_finite())
        {
            return bad("a value is not finite".into());
        }
        if self.times.windows(2).any(|w| w[1] < w[0]) {
            return bad("times go backwards".into());
        }
        Ok(())
    }

    /// The time of the last waypoint.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The configuration at `t` (the first waypoint before 0, the last after the end).
    pub fn at(&self, t: f64) -> JointVector {
        let n = self.waypoints.len();
        if n == 1 || t <= self.times[0] {
            return self.waypoints[0];
        }
        if t >= self.times[n - 1] {
            return self.waypoints[n - 1];
        }
        // The segment [times[i], times[i + 1]] holding t.
        let i = self
            .times
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(n - 2);
        let span = self.times[i + 1] - self.times[i];
        if span <= 0.0 {
            return self.waypoints[i + 1];
        }
        let u = (t - self.times[i]) / span;
        self.waypoints[i].lerp(&self.waypoints[i + 1], u)
    }

    /// Each joint's largest speed over the path (rad/s).
    pub fn max_joint_speeds(&self) -> JointVector {
        let mut out = JointVector::zeros();
        for (w, t) in self.waypoints.windows(2).zip(self.times.windows(2)) {
            let dt = t[1] - t[0];
            for i in 0..6 {
                let dq = (w[1][i] - w[0][i]).abs();
                let v = if dt > 0.0 {
                    dq / dt
                } else if dq > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
                out[i] = out[i].max(v);
            }
        }
        out
    }

    /// The largest joint speed over the path (rad/s), the bound for time sampling.
    pub fn max_joint_speed(&self) -> f64 {
        self.waypoints
            .windows(2)
            .zip(self.times.windows(2))
            .map(|(w, t)| {
                let dt = t[1] - t[0];
                let dq = (w[1] - w[0]).amax();
                if dt > 0.0 {
                    dq / dt
                } else if dq > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max)
    }
}
