mod common;

use arm_collision::CellCollisionModel;
use arm_kinematics::JointVector;
use common::{sideways_at, solve};
use motion_planning::{
    ArmScene, PlanError, PlannerParams, TimedPath, Validity, first_conflict, plan_prioritised,
};

/// The tools face each other over the middle of the table; the left one rises from z = 0.15
/// to 0.45 while the right one sinks from 0.45 to 0.15, both moving 0.1 m along x. Moved
/// together along their straight joint-space lines, the fingers meet half way.
fn crossing() -> (CellCollisionModel, [JointVector; 4]) {
    let cell = CellCollisionModel::paper();
    let l0 = solve(&cell, 0, sideways_at(0.30, 0.0, 0.15, true));
    let l1 = solve(&cell, 0, sideways_at(0.40, 0.0, 0.45, true));
    let r0 = solve(&cell, 1, sideways_at(0.30, 0.0, 0.45, false));
    let r1 = solve(&cell, 1, sideways_at(0.40, 0.0, 0.15, false));
    (cell, [l0, l1, r0, r1])
}

#[test]
fn straight_lines_that_cross_in_the_middle_collide_and_prioritised_plans_do_not() {
    let (cell, [l0, l1, r0, r1]) = crossing();
    let params = PlannerParams::default();
    let limits = *ArmScene::new(&cell, 0, Vec::new()).unwrap().limits();
    // The coordinated-mode check sees the straight lines meet.
    let left = TimedPath::nominal(&[l0, l1], &limits, params.speed_scale).unwrap();
    let right = TimedPath::nominal(&[r0, r1], &limits, params.speed_scale).unwrap();
    let conflict = first_conflict(&cell, 0, &left, 1, &right, params.resolution).unwrap();
    println!(
        "straight lines: {conflict:?} (durations {:.3} s, {:.3} s)",
        left.duration(),
        right.duration()
    );
    let conflict =
        conflict.expect("the straight lines must collide for this test to mean anything");
    assert!(conflict.t > 0.0 && conflict.t < left.duration().max(right.duration()));

    let plan = plan_prioritised(&cell, (0, l0, l1), (1, r0, r1), &params).unwrap();
    println!(
        "prioritised: first {:.3} s ({} waypoints, {:?}), second {:.3} s ({} waypoints, {:?})",
        plan.first.duration(),
        plan.first.waypoints.len(),
        plan.first_stats,
        plan.second.duration(),
        plan.second.waypoints.len(),
        plan.second_stats
    );
    assert_eq!(plan.first.waypoints[0], l0);
    assert_eq!(*plan.first.waypoints.last().unwrap(), l1);
    assert_eq!(plan.second.waypoints[0], r0);
    assert_eq!(*plan.second.waypoints.last().unwrap(), r1);
    // Run together, at a 4x finer resolution than planned: no conflict.
    assert_eq!(
        first_conflict(
            &cell,
            0,
            &plan.first,
            1,
            &plan.second,
            params.resolution / 4.0
        )
        .unwrap(),
        None
    );
    // The second arm keeps to its nominal speed on every segment.
    for (w, t) in plan
        .second
        .waypoints
        .windows(2)
        .zip(plan.second.times.windows(2))
    {
        for i in 0..6 {
            let v = (w[1][i] - w[0][i]).abs() / (t[1] - t[0]).max(1e-12);
            assert!(
                v <= params.speed_scale * limits[i].velocity * (1.0 + 1e-9),
                "joint {i}: {v}"
            );
        }
    }
    // Deterministic.
    assert_eq!(
        plan,
        plan_prioritised(&cell, (0, l0, l1), (1, r0, r1), &params).unwrap()
    );
}

#[test]
fn a_second_goal_the_first_arm_ends_on_is_refused() {
    let (cell, [l0, l1, r0, _]) = crossing();
    // The right arm's goal where the left's tool ends up.
    let onto = solve(&cell, 1, sideways_at(0.40, 0.0, 0.45, false));
    let e =
        plan_prioritised(&cell, (0, l0, l1), (1, r0, onto), &PlannerParams::default()).unwrap_err();
    println!("{e}");
    assert!(matches!(e, PlanError::InCollision { .. }), "{e:?}");
    let e =
        plan_prioritised(&cell, (0, l0, l1), (0, r0, onto), &PlannerParams::default()).unwrap_err();
    assert!(matches!(e, PlanError::BadParams(_)), "{e:?}");
}

/// The first arm on its TOPP-RA trajectory (full limits, through the checked spline), the
/// second planned against it.
#[test]
fn the_second_arm_plans_against_a_time_optimal_first_trajectory() {
    use motion_planning::{free_spline, plan, plan_against_trajectory, toppra};
    let (cell, [l0, l1, r0, r1]) = crossing();
    let params = PlannerParams::default();
    let scene = ArmScene::new(&cell, 0, vec![(1, r0)]).unwrap();
    let path = plan(&scene, &l0, &l1, &params).unwrap().path;
    let spline = free_spline(&scene, &path, params.resolution, 20)
        .unwrap()
        .spline;
    let timing = toppra(&spline, scene.limits(), 1.0, 400).unwrap();
    let first = timing.timed_path(&spline, 1e-3).unwrap();
    let (second, stats) = plan_against_trajectory(&cell, (1, r0, r1), 0, &first, &params).unwrap();
    println!(
        "first (TOPP-RA) {:.3} s, second {:.3} s ({} waypoints, {stats:?})",
        first.duration(),
        second.duration(),
        second.waypoints.len()
    );
    assert_eq!(
        first_conflict(&cell, 0, &first, 1, &second, params.resolution / 4.0).unwrap(),
        None
    );
    // The right arm's straight line, nominally timed, would hit the fast left arm.
    let limits = *scene.limits();
    let straight = TimedPath::nominal(&[r0, r1], &limits, params.speed_scale).unwrap();
    assert!(
        first_conflict(&cell, 0, &first, 1, &straight, params.resolution)
            .unwrap()
            .is_some()
    );
    // A malformed trajectory is refused.
    let broken = TimedPath {
        waypoints: first.waypoints.clone(),
        times: vec![0.0],
    };
    assert!(matches!(
        plan_against_trajectory(&cell, (1, r0, r1), 0, &broken, &params),
        Err(PlanError::BadParams(_))
    ));
}
