use arm_collision::{ArmCollisionModel, BodyPair};
use arm_kinematics::urdf::UrdfArm;
use arm_kinematics::{JointVector, VS060_URDF};
use rand::{Rng, SeedableRng};

#[test]
fn the_home_configuration_is_clear() {
    let arm = ArmCollisionModel::vs060();
    let q = JointVector::zeros();
    assert_eq!(arm.self_collision(&q), None);
    let d = arm.self_distance(&q);
    println!("home: {d:?}");
    assert!(d.distance > 0.02, "{d:?}");
}

#[test]
fn only_bodies_not_joined_by_a_joint_are_checked() {
    let arm = ArmCollisionModel::vs060();
    let pairs = arm.checked_body_pairs();
    // 7 bodies with one shape each: 21 pairs less the 6 joined by a joint.
    assert_eq!(pairs.len(), 15);
    assert!(pairs.iter().all(|p| p.b > p.a + 1), "{pairs:?}");
    assert!(pairs.contains(&BodyPair { a: 0, b: 2 }));
}

/// The elbow folded to its limit brings the forearm onto the upper arm.
#[test]
fn a_folded_elbow_self_collides() {
    let arm = ArmCollisionModel::vs060();
    let folded = JointVector::new(0.0, 0.0, 2.70, 0.0, 0.0, 0.0);
    let hit = arm.self_collision(&folded);
    println!("folded: {hit:?}, {:?}", arm.self_distance(&folded));
    assert_eq!(hit, Some(BodyPair { a: 2, b: 4 }), "{:?}", arm.body_names());
    assert_eq!(arm.self_distance(&folded).distance, 0.0);
}

/// Folding the elbow: the upper arm (body 2) and the wrist roll body (4) close in, step by step,
/// until they touch. Up to q3 ≈ 1.6 rad the body-4 capsule circles the upper arm's end cap
/// about the elbow, so their distance stays 0.0598 m (checked by hand below); past that the
/// upper arm's side comes nearer.
#[test]
fn the_distance_shrinks_as_two_links_approach() {
    let arm = ArmCollisionModel::vs060();
    let at = |q3: f64| arm.body_distance(&JointVector::new(0.0, 0.0, q3, 0.0, 0.0, 0.0), 2, 4);
    // |(−0.010, 0, 0.1645)| from the elbow to the body-4 segment, less both radii. parry's GJK
    // answers to about 1e-5 m.
    let by_hand = (0.010f64.hypot(0.1645)) - 0.06 - 0.045;
    assert!((at(0.0) - by_hand).abs() < 5e-5, "{} vs {by_hand}", at(0.0));
    let mut last = at(1.7);
    let mut q3 = 1.7;
    let touched_at = loop {
        q3 += 0.05;
        let d = at(q3);
        if d == 0.0 {
            break q3;
        }
        assert!(d < last - 1e-4, "q3 = {q3}: {d} after {last}");
        last = d;
        assert!(q3 < 2.7, "never touched");
    };
    println!("J2-J4 touch at q3 = {touched_at:.2}");
    let q = JointVector::new(0.0, 0.0, touched_at, 0.0, 0.0, 0.0);
    assert_eq!(arm.self_collision(&q), Some(BodyPair { a: 2, b: 4 }));
}

#[test]
fn the_whole_wrist_range_is_clear_with_the_other_joints_at_zero() {
    let arm = ArmCollisionModel::vs060();
    let l = arm.kinematics().limits()[4];
    for k in 0..=40 {
        let q5 = l.lower + (l.upper - l.lower) * k as f64 / 40.0;
        let q = JointVector::new(0.0, 0.0, 0.0, 0.0, q5, 0.0);
        assert_eq!(
            arm.self_collision(&q),
            None,
            "q5 = {q5}: {:?}",
            arm.self_distance(&q)
        );
    }
}

/// The boolean and the distance agree (distance 0 exactly when some pair intersects), over
/// seeded random configurations within the limits.
#[test]
fn the_boolean_and_the_distance_agree() {
    let arm = ArmCollisionModel::vs060();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(60);
    let mut colliding = 0;
    let n = 2000;
    for _ in 0..n {
        let q = JointVector::from_fn(|i, _| {
            let l = arm.kinematics().limits()[i];
            rng.random_range(l.lower..l.upper)
        });
        let hit = arm.self_collision(&q);
        let d = arm.self_distance(&q);
        assert_eq!(hit.is_some(), d.distance == 0.0, "{q:?}: {hit:?} {d:?}");
        colliding += usize::from(hit.is_some());
    }
    println!("random in-limit configurations self-colliding: {colliding}/{n}");
    assert!(colliding > 0 && colliding < n);
}

#[test]
fn a_mesh_collision_element_is_a_located_error() {
    let text = VS060_URDF.replace(
        r#"<geometry><capsule radius="0.045" length="0.04"/></geometry>"#,
        r#"<geometry><mesh filename="package://vs060/J4.dae"/></geometry>"#,
    );
    let urdf = UrdfArm::parse(&text).unwrap();
    let e = ArmCollisionModel::from_urdf(&urdf).unwrap_err();
    assert_eq!(e.link, "J4");
    let at = text
        .find("<collision>\n      <origin xyz=\"0 0 0.02\" rpy=\"0 0 0\"/>\n      <geometry><mesh")
        .unwrap();
    let line = text[..at].matches('\n').count() as u32 + 1;
    assert_eq!(e.location.line, line, "{e}");
    assert!(
        e.to_string().contains("approximate the link with capsules"),
        "{e}"
    );
}
