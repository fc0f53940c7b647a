mod common;

use arm_collision::{CellCollisionModel, FixedObject};
use arm_kinematics::JointVector;
use common::{down_at, solve};
use motion_planning::{
    ArmScene, Endpoint, PlanError, PlannerParams, Validity, edge_free, path_free, plan,
};

const Y: f64 = 0.521;

/// The left arm moving its tool from one side of a wall to the other, 0.2 m above the table;
/// the wall stands between them, 0.30 m high.
fn wall_problem() -> (CellCollisionModel, JointVector, JointVector) {
    let mut cell = CellCollisionModel::paper();
    let start = solve(&cell, 0, down_at(0.40, Y + 0.20, 0.15));
    let goal = solve(&cell, 0, down_at(0.40, Y - 0.20, 0.15));
    cell.add_obstacle(FixedObject::aabb(
        "wall",
        [0.25, Y - 0.03, 0.0],
        [0.60, Y + 0.03, 0.30],
    ))
    .unwrap();
    (cell, start, goal)
}

#[test]
fn a_wall_across_the_straight_line_is_planned_around() {
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    let params = PlannerParams::default();
    let mut checks = 0;
    assert!(
        !edge_free(&scene, &start, &goal, params.resolution, &mut checks),
        "the straight joint-space line must hit the wall for this test to mean anything"
    );
    let plan = plan(&scene, &start, &goal, &params).unwrap();
    println!(
        "wall: {:?}, raw {} waypoints, smoothed {}",
        plan.stats,
        plan.raw.len(),
        plan.path.len()
    );
    assert_eq!(plan.path.first(), Some(&start));
    assert_eq!(plan.path.last(), Some(&goal));
    assert!(plan.path.len() >= 3, "a detour needs a waypoint");
    // Re-checked at a 4x finer resolution than the planner used.
    assert_eq!(path_free(&scene, &plan.path, params.resolution / 4.0), None);
    assert_eq!(path_free(&scene, &plan.raw, params.resolution / 4.0), None);
    // The smoother shortened it.
    let length = |p: &[JointVector]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
    assert!(
        length(&plan.path) < length(&plan.raw),
        "{} vs {}",
        length(&plan.path),
        length(&plan.raw)
    );
    // Within the limits everywhere (the waypoints; segments between in-limit points stay in).
    for q in &plan.path {
        for (i, l) in scene.limits().iter().enumerate() {
            assert!(l.contains(q[i]), "{q:?}");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_path_and_another_seed_another() {
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    let params = PlannerParams {
        seed: 7,
        ..PlannerParams::default()
    };
    let a = plan(&scene, &start, &goal, &params).unwrap();
    let b = plan(&scene, &start, &goal, &params).unwrap();
    assert_eq!(a, b);
    let c = plan(&scene, &start, &goal, &PlannerParams { seed: 8, ..params }).unwrap();
    assert_ne!(a.raw, c.raw);
}

#[test]
fn planned_paths_stay_free_at_a_finer_resolution_over_many_seeds() {
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    for seed in 0..10 {
        let params = PlannerParams {
            seed,
            resolution: 0.05,
            step: 0.4,
            ..PlannerParams::default()
        };
        let plan = plan(&scene, &start, &goal, &params).unwrap();
        let fine = params.resolution / 4.0;
        assert_eq!(path_free(&scene, &plan.path, fine), None, "seed {seed}");
        assert_eq!(path_free(&scene, &plan.raw, fine), None, "seed {seed}");
    }
}

#[test]
fn a_goal_in_collision_is_a_clear_error() {
    let (cell, start, _) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    // The tool point 5 mm above the table: the fingers are in it.
    let in_table = solve(&cell, 0, down_at(0.40, Y + 0.2, 0.005));
    let e = plan(&scene, &start, &in_table, &PlannerParams::default()).unwrap_err();
    println!("{e}");
    assert!(
        matches!(
            e,
            PlanError::InCollision {
                which: Endpoint::Goal,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("Table"), "{e}");
    // Inside the wall.
    let in_wall = solve(&cell, 0, down_at(0.40, Y, 0.15));
    let e = plan(&scene, &start, &in_wall, &PlannerParams::default()).unwrap_err();
    assert!(e.to_string().contains("Obstacle(0)"), "{e}");
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    let p = PlannerParams::default();
    let mut outside = goal;
    outside[1] = 2.5;
    let e = plan(&scene, &start, &outside, &p).unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::OutsideLimits {
                which: Endpoint::Goal,
                index: 1,
                ..
            }
        ),
        "{e:?}"
    );
    let mut nan = start;
    nan[0] = f64::NAN;
    assert!(matches!(
        plan(&scene, &nan, &goal, &p),
        Err(PlanError::NonFinite {
            which: Endpoint::Start,
            ..
        })
    ));
    for bad in [
        PlannerParams {
            step: f64::NAN,
            ..p.clone()
        },
        PlannerParams {
            resolution: 0.0,
            ..p.clone()
        },
        PlannerParams {
            resolution: 0.5,
            step: 0.3,
            ..p.clone()
        },
        PlannerParams {
            max_iterations: 0,
            ..p.clone()
        },
        PlannerParams {
            speed_scale: 1.5,
            ..p.clone()
        },
    ] {
        assert!(
            matches!(
                plan(&scene, &start, &goal, &bad),
                Err(PlanError::BadParams(_))
            ),
            "{bad:?}"
        );
    }
    // A budget too small to go round the wall.
    let e = plan(
        &scene,
        &start,
        &goal,
        &PlannerParams {
            max_iterations: 1,
            ..p
        },
    )
    .unwrap_err();
    assert!(
        matches!(e, PlanError::NoPath { iterations: 1, .. }),
        "{e:?}"
    );
    assert!(ArmScene::new(&cell, 3, Vec::new()).is_err());
}

/// The spline through a planned path strays from the checked polyline; `free_spline` checks
/// it and refines where it collides. Re-checked here by dense sampling (4x finer).
#[test]
fn the_spline_through_a_planned_path_is_checked_free() {
    use motion_planning::{CubicSpline, free_spline};
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    let params = PlannerParams::default();
    for seed in 0..5 {
        let plan = plan(
            &scene,
            &start,
            &goal,
            &PlannerParams {
                seed,
                ..params.clone()
            },
        )
        .unwrap();
        let raw_spline = CubicSpline::natural(&plan.path).unwrap();
        let free = free_spline(&scene, &plan.path, params.resolution, 20).unwrap();
        let spline = &free.spline;
        let n = 4 * (spline.length() * 3.0 / params.resolution).ceil() as usize;
        let colliding = (0..=n)
            .filter(|&k| !scene.is_free(&spline.eval(spline.length() * k as f64 / n as f64).0))
            .count();
        let raw_colliding = (0..=n)
            .filter(|&k| {
                !scene.is_free(&raw_spline.eval(raw_spline.length() * k as f64 / n as f64).0)
            })
            .count();
        println!(
            "seed {seed}: {} refinements; the unchecked spline had {raw_colliding}/{n} colliding samples",
            free.refinements
        );
        assert_eq!(colliding, 0, "seed {seed}");
        assert!((spline.eval(0.0).0 - start).amax() < 1e-12);
        assert!((spline.eval(spline.length()).0 - goal).amax() < 1e-12);
    }
}

#[test]
fn a_spline_that_cannot_be_made_free_is_a_clear_error() {
    use motion_planning::free_spline;
    let (cell, start, goal) = wall_problem();
    let scene = ArmScene::new(&cell, 0, Vec::new()).unwrap();
    // Straight through the wall: no refinement helps.
    let e = free_spline(&scene, &[start, goal], 0.02, 3).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, PlanError::SplineCollides { refinements: 3, .. }),
        "{e:?}"
    );
    assert!(matches!(
        free_spline(&scene, &[start, goal], f64::NAN, 3),
        Err(PlanError::BadParams(_))
    ));
}
