//! Two arms: prioritised planning (the first arm's timed trajectory is a moving obstacle for
//! the second) and the coordinated-mode check of two simultaneous trajectories.
//!
//! The second arm is planned in space-time: a tree of (configuration, time) states rooted at
//! (start, 0), grown forward only, whose edges take at least the nominal time of their move
//! ([`PlannerParams::speed_scale`] of each joint's limit) and may wait in place. Each candidate
//! state is checked against the first arm's configuration at the same time. A node finishes the
//! plan when the straight, nominally timed move to the goal is free and the goal stays free
//! until the first arm has stopped.

use arm_collision::{CellCollisionModel, Contact, Scope};
use arm_kinematics::JointVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::path::{certify, nominal_duration, steps};
use crate::rrt::{check_endpoint, nearest, sample, steer};
use crate::{ArmScene, Endpoint, PlanError, PlanStats, PlannerParams, TimedPath, Validity, plan};

/// Two timed paths that can run together.
#[derive(Clone, Debug, PartialEq)]
pub struct BimanualPlan {
    /// The first arm's path, planned with the second standing at its start.
    pub first: TimedPath,
    /// The second arm's, planned against the first's.
    pub second: TimedPath,
    /// The cost of the first search.
    pub first_stats: PlanStats,
    /// The cost of the second.
    pub second_stats: PlanStats,
}

/// A collision between two simultaneous trajectories.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedConflict {
    /// When (s).
    pub t: f64,
    /// What touches what.
    pub contact: Contact,
}

fn model_error(e: arm_collision::CellModelError) -> PlanError {
    PlanError::Model(e.to_string())
}

/// The number of time samples over `dt` so that neither trajectory's joints move more than
/// `resolution` between two samples, given their largest joint speeds.
fn time_steps(dt: f64, speed: f64, resolution: f64) -> usize {
    if dt <= 0.0 || speed <= 0.0 {
        return 0;
    }
    (dt * speed / resolution).ceil() as usize
}

/// The first time two arms' simultaneous trajectories collide (with each other, themselves or
/// the environment), sampled so that no joint of either moves more than `resolution` rad
/// between samples. Each path holds its last configuration after its end.
pub fn first_conflict(
    cell: &CellCollisionModel,
    arm_a: usize,
    a: &TimedPath,
    arm_b: usize,
    b: &TimedPath,
    resolution: f64,
) -> Result<Option<TimedConflict>, PlanError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(PlanError::BadParams(format!(
            "resolution must be positive and finite, got {resolution}"
        )));
    }
    let end = a.duration().max(b.duration());
    let speed = a.max_joint_speed().max(b.max_joint_speed());
    let n = time_steps(end, speed, resolution).max(1);
    for k in 0..=n {
        let t = end * k as f64 / n as f64;
        let (qa, qb) = (a.at(t), b.at(t));
        let hit = match cell
            .arm_collision(arm_a, &qa, &[(arm_b, qb)])
            .map_err(model_error)?
        {
            Some(c) => Some(c),
            None => cell.arm_collision(arm_b, &qb, &[]).map_err(model_error)?,
        };
        if let Some(contact) = hit {
            return Ok(Some(TimedConflict { t, contact }));
        }
    }
    Ok(None)
}

/// The second arm against the world and the first arm's timed path.
struct TimedScene<'a> {
    cell: &'a CellCollisionModel,
    alone: ArmScene<'a>,
    arm: usize,
    other_arm: usize,
    other: &'a TimedPath,
    other_speed: f64,
    other_speeds: JointVector,
    resolution: f64,
}

impl TimedScene<'_> {
    fn free_at(&self, q: &JointVector, t: f64) -> bool {
        self.alone.is_free(q)
            && matches!(
                self.cell
                    .arm_arm_collision(self.arm, q, self.other_arm, &self.other.at(t)),
                Ok(None)
            )
    }

    /// Whether the straight move (a, ta) → (b, tb) is free all along, against the first arm
    /// moving meanwhile: steps no longer than the resolution for either arm (the first arm's
    /// by its largest joint speeds), each certified as in [`crate::edge_free`].
    fn edge_free(
        &self,
        a: (&JointVector, f64),
        b: (&JointVector, f64),
        checks: &mut usize,
    ) -> bool {
        let dt = b.1 - a.1;
        let n =
            steps(a.0, b.0, self.resolution).max(time_steps(dt, self.other_speed, self.resolution));
        let delta = (b.0 - a.0).abs();
        let count = std::cell::Cell::new(*checks);
        let state = |u: f64| (a.0.lerp(b.0, u), a.1 + dt * u);
        let ok = certify(
            n,
            &mut |u, du| {
                count.set(count.get() + 1);
                let (q, t) = state(u);
                let other = [(
                    self.other_arm,
                    self.other.at(t),
                    self.other_speeds * (dt * du),
                )];
                self.alone.is_free_swept(&q, &(delta * du))
                    && matches!(
                        self.cell.arm_collision_swept(
                            self.arm,
                            &q,
                            &(delta * du),
                            &other,
                            Scope::OthersOnly
                        ),
                        Ok(None)
                    )
            },
            &mut |u| {
                count.set(count.get() + 1);
                let (q, t) = state(u);
                self.free_at(&q, t)
            },
        );
        *checks = count.get();
        ok
    }
}

/// Plans `first` (arm, start, goal) with the second arm standing at its start, times it at the
/// nominal speed, then plans `second` against it in space-time. Both use `params` (the second
/// search with a seed derived from it).
pub fn plan_prioritised(
    cell: &CellCollisionModel,
    first: (usize, JointVector, JointVector),
    second: (usize, JointVector, JointVector),
    params: &PlannerParams,
) -> Result<BimanualPlan, PlanError> {
    params.check()?;
    let (arm_a, start_a, goal_a) = first;
    let (arm_b, start_b, _) = second;
    if arm_a == arm_b {
        return Err(PlanError::BadParams(format!(
            "both requests are for arm {arm_a}; prioritised planning needs two arms"
        )));
    }
    let scene_a = ArmScene::new(cell, arm_a, vec![(arm_b, start_b)])?;
    let plan_a = plan(&scene_a, &start_a, &goal_a, params)?;
    let limits_a = *scene_a.limits();
    let first_path = TimedPath::nominal(&plan_a.path, &limits_a, params.speed_scale)?;

    let (second_path, second_stats) =
        plan_against_trajectory(cell, second, arm_a, &first_path, params)?;
    Ok(BimanualPlan {
        first: first_path,
        second: second_path,
        first_stats: plan_a.stats,
        second_stats,
    })
}

/// Plans `(arm, start, goal)` in space-time against `other_arm` following `other` (any timed
/// path: [`TimedPath::nominal`], or a TOPP-RA trajectory through [`crate::Timing::timed_path`]),
/// which holds its last configuration after its end. The result's timing is part of the plan:
/// the arm must follow it as timed (retiming it would need a new [`first_conflict`] check).
pub fn plan_against_trajectory(
    cell: &CellCollisionModel,
    request: (usize, JointVector, JointVector),
    other_arm: usize,
    other: &TimedPath,
    params: &PlannerParams,
) -> Result<(TimedPath, PlanStats), PlanError> {
    params.check()?;
    other.check()?;
    let (arm_b, start_b, goal_b) = request;
    if arm_b == other_arm {
        return Err(PlanError::BadParams(format!(
            "both requests are for arm {arm_b}; prioritised planning needs two arms"
        )));
    }
    cell.arm(other_arm).map_err(model_error)?;
    let alone = ArmScene::new(cell, arm_b, Vec::new())?;
    check_endpoint(&alone, &start_b, Endpoint::Start)?;
    check_endpoint(&alone, &goal_b, Endpoint::Goal)?;
    let scene = TimedScene {
        cell,
        alone,
        arm: arm_b,
        other_arm,
        other_speed: other.max_joint_speed(),
        other_speeds: other.max_joint_speeds(),
        other,
        resolution: params.resolution,
    };
    if !scene.free_at(&start_b, 0.0) {
        return Err(PlanError::InCollision {
            which: Endpoint::Start,
            what: "the second arm's start touches the first arm's start".into(),
        });
    }
    // The goal must be free of the first arm once it has stopped, or no timing helps.
    if !scene.free_at(&goal_b, other.duration()) {
        return Err(PlanError::InCollision {
            which: Endpoint::Goal,
            what: "the second arm's goal touches the first arm at the first arm's goal".into(),
        });
    }
    space_time(&scene, &start_b, &goal_b, params)
}

fn space_time(
    scene: &TimedScene<'_>,
    start: &JointVector,
    goal: &JointVector,
    params: &PlannerParams,
) -> Result<(TimedPath, PlanStats), PlanError> {
    let limits = *scene.alone.limits();
    let nominal =
        |a: &JointVector, b: &JointVector| nominal_duration(a, b, &limits, params.speed_scale);
    let other_end = scene.other.duration();
    // Long enough to wait for the first arm and then make the move twice over.
    let horizon = other_end + 2.0 * nominal(start, goal) + 1.0;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0xb1_4a_a1);
    let mut stats = PlanStats::default();
    let mut qs = vec![*start];
    let mut ts = vec![0.0];
    let mut parent = vec![0usize];
    let mut newest = 0;
    for it in 0..params.max_iterations {
        stats.iterations = it + 1;
        // Finish from the newest node if the straight move and the wait at the goal are free.
        let (qn, tn) = (qs[newest], ts[newest]);
        let arrive = tn + nominal(&qn, goal);
        if scene.edge_free((&qn, tn), (goal, arrive), &mut stats.checks)
            && (arrive >= other_end
                || scene.edge_free((goal, arrive), (goal, other_end), &mut stats.checks))
        {
            let mut i = newest;
            let mut waypoints = vec![*goal];
            let mut times = vec![arrive];
            loop {
                waypoints.push(qs[i]);
                times.push(ts[i]);
                if i == 0 {
                    break;
                }
                i = parent[i];
            }
            waypoints.reverse();
            times.reverse();
            stats.nodes = qs.len();
            let timed = timed_shortcut(scene, TimedPath { waypoints, times }, params, &mut stats);
            return Ok((timed, stats));
        }
        // Grow: a wait in place (a fifth of the time), or a nominally timed step towards a
        // sample (the goal one time in ten).
        let (from, to, t_to) = if rng.random_bool(0.2) {
            let i = rng.random_range(0..qs.len());
            let dt = rng.random_range(0.0..=0.25 * horizon);
            (i, qs[i], ts[i] + dt)
        } else {
            let target = if rng.random_bool(0.1) {
                *goal
            } else {
                sample(&mut rng, &limits)
            };
            let i = nearest(&qs, &target);
            let to = steer(&qs[i], &target, params.step);
            (i, to, ts[i] + nominal(&qs[i], &to))
        };
        if t_to > horizon || !scene.edge_free((&qs[from], ts[from]), (&to, t_to), &mut stats.checks)
        {
            continue;
        }
        qs.push(to);
        ts.push(t_to);
        parent.push(from);
        newest = qs.len() - 1;
    }
    Err(PlanError::NoPath {
        iterations: params.max_iterations,
        nodes: qs.len(),
    })
}

/// Shortcuts a timed path: waypoints i < j are joined directly when the straight move fits in
/// their time difference at the nominal speed and is free against the first arm at those times.
fn timed_shortcut(
    scene: &TimedScene<'_>,
    mut path: TimedPath,
    params: &PlannerParams,
    stats: &mut PlanStats,
) -> TimedPath {
    let limits = *scene.alone.limits();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed ^ 0x7133_5eed);
    for _ in 0..params.shortcut_attempts {
        let n = path.waypoints.len();
        if n < 3 {
            break;
        }
        let i = rng.random_range(0..n - 2);
        let j = rng.random_range(i + 2..n);
        let (qi, ti, qj, tj) = (
            path.waypoints[i],
            path.times[i],
            path.waypoints[j],
            path.times[j],
        );
        if nominal_duration(&qi, &qj, &limits, params.speed_scale) <= tj - ti
            && scene.edge_free((&qi, ti), (&qj, tj), &mut stats.checks)
        {
            path.waypoints.drain(i + 1..j);
            path.times.drain(i + 1..j);
        }
    }
    path
}
