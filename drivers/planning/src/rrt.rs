//! RRT-Connect in joint space (Kuffner & LaValle, ICRA 2000): two trees, from the start and
//! the goal, each step extending one towards a random sample and then greedily connecting the
//! other to the new node, swapping roles each iteration.

use arm_kinematics::{JointLimits, JointVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::path::edge_free;
use crate::{Endpoint, PlanError, Validity, shortcut};

/// Planner settings. The budget is an iteration count, not a time, so a plan is a pure
/// function of the request and the seed.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerParams {
    /// The longest extension of a tree per iteration, Euclidean in joint space (rad).
    pub step: f64,
    /// Collision-checking resolution: the largest joint step between two checked states on
    /// an edge (rad).
    pub resolution: f64,
    /// Iterations before giving up.
    pub max_iterations: usize,
    /// The random seed.
    pub seed: u64,
    /// Shortcut attempts on the result (0: no smoothing).
    pub shortcut_attempts: usize,
    /// For timed (bimanual) planning: each joint's nominal speed as a fraction of its limit.
    pub speed_scale: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            step: 0.3,
            resolution: 0.02,
            max_iterations: 5000,
            seed: 1,
            shortcut_attempts: 200,
            speed_scale: 0.5,
        }
    }
}

impl PlannerParams {
    pub(crate) fn check(&self) -> Result<(), PlanError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(PlanError::BadParams(format!(
                    "{name} must be positive and finite, got {v}"
                )))
            }
        };
        positive("step", self.step)?;
        positive("resolution", self.resolution)?;
        positive("speed_scale", self.speed_scale)?;
        if self.resolution > self.step {
            return Err(PlanError::BadParams(format!(
                "resolution {} rad is coarser than the step {} rad",
                self.resolution, self.step
            )));
        }
        if self.speed_scale > 1.0 {
            return Err(PlanError::BadParams(format!(
                "speed_scale {} is above the limits (at most 1)",
                self.speed_scale
            )));
        }
        if self.max_iterations == 0 {
            return Err(PlanError::BadParams(
                "max_iterations must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// What a search cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanStats {
    /// Iterations used.
    pub iterations: usize,
    /// Nodes in both trees (or the one space-time tree).
    pub nodes: usize,
    /// State validity checks.
    pub checks: usize,
}

/// A planned path, from the start to the goal exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The smoothed path (the raw one if `shortcut_attempts` is 0).
    pub path: Vec<JointVector>,
    /// The path as the trees found it.
    pub raw: Vec<JointVector>,
    /// The cost.
    pub stats: PlanStats,
}

/// Refuses an endpoint that is not finite, outside the limits or in collision.
pub(crate) fn check_endpoint(
    validity: &dyn Validity,
    q: &JointVector,
    which: Endpoint,
) -> Result<(), PlanError> {
    if !q.iter().all(|v| v.is_finite()) {
        return Err(PlanError::NonFinite {
            which,
            q: std::array::from_fn(|i| q[i]),
        });
    }
    check_limits(validity.limits(), q, which)?;
    if !validity.is_free(q) {
        return Err(PlanError::InCollision {
            which,
            what: validity.explain(q),
        });
    }
    Ok(())
}

fn check_limits(
    limits: &[JointLimits; 6],
    q: &JointVector,
    which: Endpoint,
) -> Result<(), PlanError> {
    for (index, l) in limits.iter().enumerate() {
        if !l.contains(q[index]) {
            return Err(PlanError::OutsideLimits {
                which,
                index,
                name: format!("joint_{}", index + 1),
                value: q[index],
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    Ok(())
}

/// A uniform sample within the limits.
pub(crate) fn sample(rng: &mut ChaCha8Rng, limits: &[JointLimits; 6]) -> JointVector {
    JointVector::from_fn(|i, _| rng.random_range(limits[i].lower..=limits[i].upper))
}

/// The index of the node nearest `q` (Euclidean joint distance); a linear scan, which is
/// enough for the few thousand nodes a 6-joint query grows.
pub(crate) fn nearest(nodes: &[JointVector], q: &JointVector) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, n) in nodes.iter().enumerate() {
        let d = (n - q).norm_squared();
        if d < best.1 {
            best = (i, d);
        }
    }
    best.0
}

/// `from` moved towards `to` by at most `step` (Euclidean).
pub(crate) fn steer(from: &JointVector, to: &JointVector, step: f64) -> JointVector {
    let d = to - from;
    let n = d.norm();
    if n <= step {
        *to
    } else {
        from + d * (step / n)
    }
}

struct Tree {
    nodes: Vec<JointVector>,
    parent: Vec<usize>,
}

impl Tree {
    fn new(root: JointVector) -> Self {
        Tree {
            nodes: vec![root],
            parent: vec![0],
        }
    }

    fn push(&mut self, q: JointVector, parent: usize) -> usize {
        self.nodes.push(q);
        self.parent.push(parent);
        self.nodes.len() - 1
    }

    /// From node `i` back to the root.
    fn branch(&self, mut i: usize) -> Vec<JointVector> {
        let mut out = vec![self.nodes[i]];
        while i != 0 {
            i = self.parent[i];
            out.push(self.nodes[i]);
        }
        out
    }
}

enum Extend {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

fn extend(
    tree: &mut Tree,
    target: &JointVector,
    validity: &dyn Validity,
    params: &PlannerParams,
    stats: &mut PlanStats,
) -> Extend {
    let near = nearest(&tree.nodes, target);
    let from = tree.nodes[near];
    let new = steer(&from, target, params.step);
    // The new state first (as OMPL's RRTConnect does): most trapped extensions end in
    // collision, and one check finds that before the edge's certification does. The same
    // plans, fewer checks (the edge fails on a colliding end anyway).
    stats.checks += 1;
    if !validity.is_free(&new)
        || !edge_free(validity, &from, &new, params.resolution, &mut stats.checks)
    {
        return Extend::Trapped;
    }
    let i = tree.push(new, near);
    if new == *target {
        Extend::Reached(i)
    } else {
        Extend::Advanced(i)
    }
}

fn connect(
    tree: &mut Tree,
    target: &JointVector,
    validity: &dyn Validity,
    params: &PlannerParams,
    stats: &mut PlanStats,
) -> Option<usize> {
    loop {
        match extend(tree, target, validity, params, stats) {
            Extend::Reached(i) => return Some(i),
            Extend::Advanced(_) => continue,
            Extend::Trapped => return None,
        }
    }
}

/// Plans a collision-free joint-space path from `start` to `goal` for the arm `validity`
/// describes: checks the request, tries the straight line, then runs RRT-Connect and shortcuts
/// the result. Every edge of the result is free at `params.resolution`.
pub fn plan(
    validity: &dyn Validity,
    start: &JointVector,
    goal: &JointVector,
    params: &PlannerParams,
) -> Result<Plan, PlanError> {
    params.check()?;
    check_endpoint(validity, start, Endpoint::Start)?;
    check_endpoint(validity, goal, Endpoint::Goal)?;
    let mut stats = PlanStats::default();
    if edge_free(validity, start, goal, params.resolution, &mut stats.checks) {
        stats.nodes = 2;
        let path = vec![*start, *goal];
        return Ok(Plan {
            raw: path.clone(),
            path,
            stats,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let limits = *validity.limits();
    let (mut a, mut b) = (Tree::new(*start), Tree::new(*goal));
    // Whether `a` is the start tree (the trees swap every iteration).
    let mut a_is_start = true;
    for it in 0..params.max_iterations {
        stats.iterations = it + 1;
        let q = sample(&mut rng, &limits);
        let new = match extend(&mut a, &q, validity, params, &mut stats) {
            Extend::Reached(i) | Extend::Advanced(i) => Some(i),
            Extend::Trapped => None,
        };
        if let Some(i) = new {
            let target = a.nodes[i];
            if let Some(j) = connect(&mut b, &target, validity, params, &mut stats) {
                let (mut from_a, from_b) = (a.branch(i), b.branch(j));
                // from_a ends at a's root, from_b at b's root; both start at the meeting node.
                from_a.reverse();
                let mut raw = from_a;
                raw.extend(from_b.into_iter().skip(1));
                if !a_is_start {
                    raw.reverse();
                }
                stats.nodes = a.nodes.len() + b.nodes.len();
                let path = shortcut(
                    validity,
                    &raw,
                    params.resolution,
                    params.shortcut_attempts,
                    params.seed,
                    &mut stats.checks,
                );
                return Ok(Plan { path, raw, stats });
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    Err(PlanError::NoPath {
        iterations: params.max_iterations,
        nodes: a.nodes.len() + b.nodes.len(),
    })
}
