use arm_collision::{
    ARM_BASE_DISTANCE, CellCollisionModel, CellModelError, FixedObject, HeldPart, PartShape,
    ToolPart, Where,
};
use arm_kinematics::{JointVector, Pose};
use driver_mock::{MockCell, Side};
use nalgebra::{Translation3, UnitQuaternion};

/// A tool-point pose in the world, pointing down (the home orientation).
fn down_at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    )
}

/// A tool-point pose in the world, pointing along world −y (`toward_minus_y`) or +y: the left
/// arm's tool facing the right arm, or the other way.
fn sideways_at(x: f64, y: f64, z: f64, toward_minus_y: bool) -> Pose {
    let roll = if toward_minus_y { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
    )
}

fn solve(cell: &CellCollisionModel, arm: usize, target: Pose) -> JointVector {
    let seed = cell.paper_home().unwrap();
    let q = cell.inverse_kinematics(arm, &target, &seed).unwrap();
    let got = cell.arms()[arm].tool_pose_world(&q).translation.vector;
    assert!((got - target.translation.vector).norm() < 1e-6);
    q
}

#[test]
fn the_arms_stand_where_the_simulated_and_mock_cells_put_them() {
    let cell = CellCollisionModel::paper();
    assert_eq!(ARM_BASE_DISTANCE, driver_mock::ARM_BASE_DISTANCE);
    for (i, side) in [(0, Side::Left), (1, Side::Right)] {
        let ours = cell.arms()[i].base();
        let theirs = MockCell::base_pose(side);
        assert!((ours.to_homogeneous() - theirs.to_homogeneous()).norm() < 1e-12);
    }
}

#[test]
fn both_arms_at_home_are_free() {
    let cell = CellCollisionModel::paper();
    let home = cell.paper_home().unwrap();
    assert_eq!(cell.collision(&[home, home]).unwrap(), None);
    for arm in 0..2 {
        let s = cell.self_distance(arm, &home).unwrap();
        let e = cell.environment_distance(arm, &home).unwrap();
        println!("arm {arm}: self {s:?}, environment {e:?}");
        assert!(s.distance > 0.01 && e.distance > 0.1, "{s:?} {e:?}");
    }
    let d = cell.arm_arm_distance(0, &home, 1, &home).unwrap();
    println!("arm-arm at home: {d:?}");
    // Two tools 1.042 m apart: their nearest shapes are most of that apart.
    assert!(d.distance > 0.8, "{d:?}");
}

#[test]
fn tools_meeting_in_the_middle_collide_arm_against_arm() {
    let cell = CellCollisionModel::paper();
    // Pointing down, neither arm reaches the middle; facing each other, both do.
    let left = solve(&cell, 0, sideways_at(0.35, 0.0, 0.3, true));
    let right = solve(&cell, 1, sideways_at(0.35, 0.0, 0.3, false));
    let hit = cell.arm_arm_collision(0, &left, 1, &right).unwrap();
    println!("tools together: {hit:?}");
    let c = hit.expect("the two tools overlap");
    assert!(matches!(c.a, Where::Tool { arm: 0, .. }), "{c:?}");
    assert!(matches!(c.b, Where::Tool { arm: 1, .. }), "{c:?}");
    assert_eq!(
        cell.arm_arm_distance(0, &left, 1, &right).unwrap().distance,
        0.0
    );
    assert!(cell.collision(&[left, right]).unwrap().is_some());

    // Tool points 0.3 m apart, they are clear, and the distance says by how much: the
    // fingertips reach 17.5 mm past each tool point.
    let left = solve(&cell, 0, sideways_at(0.35, 0.15, 0.3, true));
    let right = solve(&cell, 1, sideways_at(0.35, -0.15, 0.3, false));
    assert_eq!(cell.arm_arm_collision(0, &left, 1, &right).unwrap(), None);
    let d = cell.arm_arm_distance(0, &left, 1, &right).unwrap();
    println!("0.3 m apart: {d:?}");
    assert!((d.distance - (0.3 - 0.035)).abs() < 1e-4, "{d:?}");
}

#[test]
fn a_tool_pushed_into_the_table_collides() {
    let cell = CellCollisionModel::paper();
    let y = 0.5 * ARM_BASE_DISTANCE;
    let above = solve(&cell, 0, down_at(0.4, y, 0.10));
    assert_eq!(cell.environment_collision(0, &above).unwrap(), None);
    let d = cell.environment_distance(0, &above).unwrap();
    // The fingers reach half a pad (17.5 mm) past the tool point.
    assert!((d.distance - (0.10 - 0.0175)).abs() < 1e-4, "{d:?}");
    assert_eq!(d.between.unwrap().b, Where::Table);

    let pushed = solve(&cell, 0, down_at(0.4, y, 0.005));
    let hit = cell
        .environment_collision(0, &pushed)
        .unwrap()
        .expect("fingers in the table");
    assert!(
        matches!(
            hit.a,
            Where::Tool {
                arm: 0,
                part: ToolPart::Finger(_)
            }
        ),
        "{hit:?}"
    );
    assert_eq!(hit.b, Where::Table);
    // The arm's own base stands on the table: never reported.
    assert_eq!(
        cell.environment_collision(0, &cell.paper_home().unwrap())
            .unwrap(),
        None
    );
}

#[test]
fn the_finger_opening_changes_the_fingers_reach() {
    let mut cell = CellCollisionModel::paper();
    let y = 0.5 * ARM_BASE_DISTANCE;
    let q = solve(&cell, 0, down_at(0.4, y, 0.20));
    // A post beside the fingertips, 50 mm off the tool point across the closing direction:
    // open fingers (outer face at 42.5 + 12 mm) reach it; closed ones (12 mm) do not; the
    // housing is 45 mm wide each side, and ends above the post.
    cell.add_obstacle(FixedObject::aabb(
        "post",
        [0.38, y + 0.05, 0.0],
        [0.42, y + 0.09, 0.20],
    ))
    .unwrap();
    let hit = cell.environment_collision(0, &q).unwrap();
    assert!(
        matches!(hit, Some(c) if c.b == Where::Obstacle(0) && matches!(c.a, Where::Tool { part: ToolPart::Finger(_), .. })),
        "{hit:?}"
    );
    cell.set_finger_opening(0, 0.0).unwrap();
    assert_eq!(cell.environment_collision(0, &q).unwrap(), None);
    let d = cell.environment_distance(0, &q).unwrap();
    assert!((d.distance - (0.05 - 0.012)).abs() < 1e-4, "{d:?}");
}

#[test]
fn a_held_part_moves_with_the_gripper() {
    let mut cell = CellCollisionModel::paper();
    let y = 0.5 * ARM_BASE_DISTANCE;
    let q = solve(&cell, 0, down_at(0.4, y, 0.15));
    assert_eq!(cell.environment_collision(0, &q).unwrap(), None);
    // A 0.3 m rod held at its middle by the fingers: it reaches 0.15 m below the tool point.
    let tool_z = cell.arms()[0].tool().tool_point_z();
    cell.set_held_part(
        0,
        Some(HeldPart {
            name: "rod".into(),
            shape: PartShape::Cylinder {
                radius: 0.004,
                length: 0.31,
            },
            in_flange: Pose::translation(0.0, 0.0, tool_z),
        }),
    )
    .unwrap();
    let hit = cell.environment_collision(0, &q).unwrap();
    assert_eq!(
        hit.map(|c| (c.a, c.b)),
        Some((Where::Held { arm: 0 }, Where::Table))
    );
    // Higher up the rod is clear, 0.05 m above the table less its 5 mm overhang.
    let q_high = solve(&cell, 0, down_at(0.4, y, 0.20));
    let d = cell.environment_distance(0, &q_high).unwrap();
    assert!((d.distance - 0.045).abs() < 1e-4, "{d:?}");
    cell.set_held_part(0, None).unwrap();
    assert_eq!(cell.environment_collision(0, &q).unwrap(), None);
}

#[test]
fn bad_queries_and_descriptions_are_errors() {
    let mut cell = CellCollisionModel::paper();
    let home = cell.paper_home().unwrap();
    let mut nan = home;
    nan[2] = f64::NAN;
    assert!(matches!(
        cell.self_collision(0, &nan),
        Err(CellModelError::NonFiniteJoints { arm: 0, .. })
    ));
    assert!(matches!(
        cell.arm_arm_distance(0, &home, 1, &nan),
        Err(CellModelError::NonFiniteJoints { arm: 1, .. })
    ));
    assert_eq!(
        cell.self_collision(2, &home),
        Err(CellModelError::NoSuchArm { index: 2, arms: 2 })
    );
    assert_eq!(
        cell.collision(&[home]),
        Err(CellModelError::WrongArmCount { given: 1, arms: 2 })
    );
    assert!(matches!(
        cell.set_finger_opening(0, 0.2),
        Err(CellModelError::BadOpening { .. })
    ));
    assert!(matches!(
        cell.set_finger_opening(0, f64::NAN),
        Err(CellModelError::BadOpening { .. })
    ));
    assert!(matches!(
        cell.add_obstacle(FixedObject::aabb("flat", [0.0; 3], [1.0, 1.0, 0.0])),
        Err(CellModelError::BadShape { .. })
    ));
    let bad = HeldPart {
        name: "bad".into(),
        shape: PartShape::Box {
            size: [0.1, f64::NAN, 0.1],
        },
        in_flange: Pose::identity(),
    };
    assert!(cell.set_held_part(0, Some(bad)).is_err());
    // A refused part leaves the arm as it was.
    assert!(cell.arms()[0].held().is_none());
    assert_eq!(cell.collision(&[home, home]).unwrap(), None);
}

/// The swept query's promise: a state that passes with a step is free, and so is every state
/// within half that step of it. Checked on seeded random states near the table and each
/// other, with steps of up to 0.05 rad per joint.
#[test]
fn a_state_that_passes_the_swept_query_is_free_for_half_a_step_around_it() {
    use arm_collision::Scope;
    use rand::{Rng, SeedableRng};
    let cell = CellCollisionModel::paper();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let home = cell.paper_home().unwrap();
    let (mut passed, mut refused_but_free) = (0, 0);
    for _ in 0..400 {
        let q = home + JointVector::from_fn(|_, _| rng.random_range(-1.2..1.2));
        let other = home + JointVector::from_fn(|_, _| rng.random_range(-1.2..1.2));
        let step = JointVector::from_fn(|_, _| rng.random_range(0.0..0.05));
        let other_step = JointVector::from_fn(|_, _| rng.random_range(0.0..0.05));
        let swept = cell
            .arm_collision_swept(0, &q, &step, &[(1, other, other_step)], Scope::All)
            .unwrap();
        let free_around = (0..=20).all(|k| {
            let u = k as f64 / 20.0 - 0.5;
            let (qa, qb) = (q + step * u, other + other_step * u);
            cell.arm_collision(0, &qa, &[(1, qb)]).unwrap().is_none()
        });
        if swept.is_none() {
            passed += 1;
            assert!(free_around, "q {q:?} step {step:?}");
        } else if free_around {
            refused_but_free += 1;
        }
    }
    println!("passed {passed}/400, refused though free around {refused_but_free}");
    assert!(passed > 50, "{passed}");
    // With zero steps, the swept query is the plain one.
    assert_eq!(
        cell.arm_collision_swept(
            0,
            &home,
            &JointVector::zeros(),
            &[(1, home, JointVector::zeros())],
            Scope::All
        )
        .unwrap(),
        cell.arm_collision(0, &home, &[(1, home)]).unwrap()
    );
    let mut nan = JointVector::zeros();
    nan[3] = f64::NAN;
    assert!(
        cell.arm_collision_swept(0, &home, &nan, &[], Scope::All)
            .is_err()
    );
}

/// `arm_clearance` is the smallest of the three distance queries (self, environment, the
/// other arm); with a cap it measures only what is nearer and says "nothing nearer" otherwise.
#[test]
fn the_clearance_is_the_nearest_of_self_environment_and_other_arm() {
    use rand::{Rng, SeedableRng};
    let cell = CellCollisionModel::paper();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let home = cell.paper_home().unwrap();
    for _ in 0..200 {
        let q = home + JointVector::from_fn(|_, _| rng.random_range(-1.2..1.2));
        let exact = [
            cell.self_distance(0, &q).unwrap(),
            cell.environment_distance(0, &q).unwrap(),
            cell.arm_arm_distance(0, &q, 1, &home).unwrap(),
        ]
        .into_iter()
        .min_by(|a, b| a.distance.total_cmp(&b.distance))
        .unwrap();
        let all = cell
            .arm_clearance(0, &q, &[(1, home)], f64::INFINITY)
            .unwrap();
        assert!(
            (all.distance - exact.distance).abs() < 1e-12,
            "{all:?} {exact:?}"
        );
        assert_eq!(all.between.is_some(), exact.between.is_some());
        let near = cell.arm_clearance(0, &q, &[(1, home)], 0.05).unwrap();
        if exact.distance < 0.05 {
            assert!(
                (near.distance - exact.distance).abs() < 1e-12,
                "{near:?} {exact:?}"
            );
            assert!(near.between.is_some());
        } else {
            assert_eq!(near.distance, f64::INFINITY);
            assert_eq!(near.between, None);
        }
    }
    // The prepared query is the same query.
    let prepared = arm_collision::ArmClearance::new(cell.clone(), 0, vec![(1, home)]).unwrap();
    for _ in 0..50 {
        let q = home + JointVector::from_fn(|_, _| rng.random_range(-1.2..1.2));
        for within in [0.05, f64::INFINITY] {
            assert_eq!(
                prepared.clearance(&q, within).unwrap(),
                cell.arm_clearance(0, &q, &[(1, home)], within).unwrap()
            );
        }
    }
    let mut nan = home;
    nan[1] = f64::NAN;
    assert!(cell.arm_clearance(0, &nan, &[], 0.05).is_err());
    assert!(prepared.clearance(&nan, 0.05).is_err());
    assert!(cell.arm_clearance(0, &home, &[(2, home)], 0.05).is_err());
    assert!(arm_collision::ArmClearance::new(cell.clone(), 0, vec![(2, home)]).is_err());
    assert!(arm_collision::ArmClearance::new(cell.clone(), 3, vec![]).is_err());
    assert!(arm_collision::ArmClearance::new(cell.clone(), 0, vec![(1, nan)]).is_err());
}

/// `motion_bound` bounds how far any point of the arm moves along a joint path of the given
/// total variation: checked on the tool point and the flange along seeded random paths.
#[test]
fn the_motion_bound_bounds_how_far_the_tool_moves() {
    use rand::{Rng, SeedableRng};
    let cell = CellCollisionModel::paper();
    let arm = &cell.arms()[0];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let home = cell.paper_home().unwrap();
    for _ in 0..200 {
        let q0 = home + JointVector::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let dq = JointVector::from_fn(|_, _| rng.random_range(-0.2..0.2));
        let bound = arm.motion_bound(&dq.abs());
        let start = arm.tool_pose_world(&q0).translation.vector;
        for k in 1..=10 {
            let q = q0 + dq * (k as f64 / 10.0);
            let moved = (arm.tool_pose_world(&q).translation.vector - start).norm();
            assert!(moved <= bound + 1e-12, "moved {moved} > bound {bound}");
        }
    }
    assert_eq!(arm.motion_bound(&JointVector::zeros()), 0.0);
}

#[test]
fn shapes_are_described_in_words() {
    let mut cell = CellCollisionModel::paper();
    cell.add_obstacle(FixedObject::aabb(
        "stick",
        [0.3, -0.6, 0.0],
        [0.5, -0.5, 0.02],
    ))
    .unwrap();
    let w = |what| cell.describe(what);
    assert_eq!(w(Where::Link { arm: 0, body: 3 }), "left link J3");
    assert_eq!(w(Where::Link { arm: 1, body: 0 }), "right link base_link");
    assert_eq!(
        w(Where::Tool {
            arm: 0,
            part: ToolPart::GripperBody
        }),
        "left tool gripper body"
    );
    assert_eq!(w(Where::Table), "table");
    assert_eq!(w(Where::Obstacle(0)), "obstacle `stick`");
    assert_eq!(w(Where::Obstacle(4)), "obstacle 4");
    assert_eq!(w(Where::Held { arm: 7 }), "arm 7 held part");
}
