mod common;

use arm_kinematics::urdf::{UrdfErrorKind, UrdfGeometry};
use arm_kinematics::{
    ArmModel, JointVector, ToolStack, UrdfArm, UrdfError, VS060_URDF, Vs060Limits, vs060_joints,
};
use rand::Rng;

fn pose_gap(a: &arm_kinematics::Pose, b: &arm_kinematics::Pose) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

/// The shipped URDF and the built-in model are one set of numbers: same joints, same FK.
#[test]
fn the_vs060_urdf_does_not_drift_from_the_built_in_model() {
    let arm = UrdfArm::parse(VS060_URDF).unwrap();
    assert_eq!(arm.name, "vs060");
    assert_eq!(arm.joints, vs060_joints(Vs060Limits::Urdf));
    let tool = ToolStack::lab_default();
    for (from_urdf, built_in) in [
        (arm.model(), ArmModel::vs060()),
        (
            ArmModel::from_urdf(VS060_URDF)
                .unwrap()
                .with_tool_stack(&tool),
            ArmModel::vs060().with_tool_stack(&tool),
        ),
    ] {
        assert_eq!(from_urdf.limits(), built_in.limits());
        let mut rng = common::rng(50);
        for _ in 0..2000 {
            // Beyond the limits too: the FK must agree everywhere, not only where it is used.
            let q = JointVector::from_fn(|_, _| rng.random_range(-7.0..7.0));
            let (dp, dr) = pose_gap(&from_urdf.tool_pose(&q), &built_in.tool_pose(&q));
            assert!(dp < 1e-9 && dr < 1e-9, "{q:?}: {dp:e} m, {dr:e} rad");
        }
    }
}

#[test]
fn the_vs060_urdf_has_a_collision_shape_on_every_link() {
    let arm = UrdfArm::parse(VS060_URDF).unwrap();
    let names: Vec<&str> = arm.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["base_link", "J1", "J2", "J3", "J4", "J5", "J6"]);
    assert!(matches!(
        arm.links[0].collisions[..],
        [arm_kinematics::urdf::UrdfCollision {
            geometry: UrdfGeometry::Cylinder { .. },
            ..
        }]
    ));
    for l in &arm.links[1..] {
        assert!(
            matches!(
                l.collisions[..],
                [arm_kinematics::urdf::UrdfCollision {
                    geometry: UrdfGeometry::Capsule { .. },
                    ..
                }]
            ),
            "{l:?}"
        );
    }
}

/// A fixed joint between two revolute ones folds into the next joint's origin, and the fixed
/// link's collision element joins the moving body it hangs on, in that body's frame.
#[test]
fn fixed_joints_fold_into_the_chain() {
    let split = VS060_URDF
        .replace(
            r#"<parent link="J3"/>
    <child link="J4"/>
    <origin xyz="-0.010 0 0.1645" rpy="0 0 0"/>"#,
            r#"<parent link="J3_mount"/>
    <child link="J4"/>
    <origin xyz="0 0 0.0645" rpy="0 0 0"/>"#,
        )
        .replace(
            "</robot>",
            r#"<link name="J3_mount">
    <collision><origin xyz="0 0 0.01"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="j3_mount" type="fixed">
    <parent link="J3"/><child link="J3_mount"/><origin xyz="-0.010 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>"#,
        );
    let arm = UrdfArm::parse(&split).unwrap();
    let built_in = ArmModel::vs060();
    let m = arm.model();
    let mut rng = common::rng(51);
    for _ in 0..200 {
        let q = common::random_q(&m, &mut rng, 0.0);
        let (dp, dr) = pose_gap(&m.flange_pose(&q), &built_in.flange_pose(&q));
        assert!(dp < 1e-12 && dr < 1e-12, "{dp:e} {dr:e}");
    }
    let j3 = &arm.links[3];
    assert_eq!(j3.collisions.len(), 2);
    let sphere = &j3.collisions[1];
    assert_eq!(sphere.geometry, UrdfGeometry::Sphere { radius: 0.05 });
    let t = sphere.origin.translation.vector;
    assert!(
        (t - nalgebra::Vector3::new(-0.010, 0.0, 0.11)).norm() < 1e-12,
        "{t}"
    );
}

fn error_of(text: &str) -> UrdfError {
    UrdfArm::parse(text).expect_err("must be refused")
}

/// Line and column of the first occurrence of `needle` in `text` (1-based).
fn position_of(text: &str, needle: &str) -> (u32, u32) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in the text"));
    let line = text[..at].matches('\n').count() as u32 + 1;
    let col = text[..at].rsplit('\n').next().unwrap().chars().count() as u32 + 1;
    (line, col)
}

fn assert_at(e: &UrdfError, text: &str, needle: &str) {
    let (line, column) = position_of(text, needle);
    assert_eq!((e.location.line, e.location.column), (line, column), "{e}");
    assert!(
        e.to_string().starts_with(&format!("{line}:{column}: ")),
        "{e}"
    );
}

#[test]
fn a_missing_limit_is_located_at_its_joint() {
    let text = VS060_URDF.replace(
        r#"<limit lower="-2.181662" upper="2.70526" effort="1" velocity="2.858" acceleration="20.71"/>"#,
        "",
    );
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, UrdfErrorKind::MissingElement { parent, child: "limit" } if parent == "joint"),
        "{e}"
    );
    assert_at(&e, &text, r#"<joint name="joint_3""#);
}

#[test]
fn a_missing_position_limit_or_acceleration_is_refused_with_a_hint() {
    let text = VS060_URDF.replace(r#"lower="-2.181662" upper="2.70526""#, r#"upper="2.70526""#);
    let e = error_of(&text);
    assert!(
        matches!(
            e.kind,
            UrdfErrorKind::MissingAttribute {
                attribute: "lower",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("URDF would default it to 0"), "{e}");
    assert_at(&e, &text, r#"<limit upper="2.70526""#);

    let text = VS060_URDF.replace(r#" acceleration="33.51""#, "");
    let e = error_of(&text);
    assert!(
        matches!(
            e.kind,
            UrdfErrorKind::MissingAttribute {
                attribute: "acceleration",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("max_acceleration"), "{e}");
    assert_at(&e, &text, r#"<limit lower="-6.283185""#);
}

#[test]
fn a_bad_number_is_located_at_its_value() {
    for bad in ["abc", "NaN", "inf", "1 2", ""] {
        let text = VS060_URDF.replace(r#"velocity="3.022""#, &format!(r#"velocity="{bad}""#));
        let e = error_of(&text);
        assert!(
            matches!(
                e.kind,
                UrdfErrorKind::BadNumber {
                    attribute: "velocity",
                    ..
                }
            ),
            "{bad}: {e}"
        );
        let needle = format!(r#"{bad}" acceleration="23.72""#);
        assert_at(&e, &text, &needle);
    }
    let text = VS060_URDF.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1"/>"#);
    let e = error_of(&text);
    assert!(e.to_string().contains("three finite numbers"), "{e}");
    assert_at(&e, &text, "0 1\"/>\n    <limit lower=\"-2.094395\"");
}

#[test]
fn a_branching_tree_is_not_a_serial_chain() {
    let text = VS060_URDF.replace(
        "</robot>",
        r#"<link name="camera"/>
  <joint name="camera_mount" type="fixed"><parent link="J2"/><child link="camera"/></joint>
</robot>"#,
    );
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, UrdfErrorKind::NotSerial { link, first, second }
        if link == "J2" && first == "joint_3" && second == "camera_mount"),
        "{e}"
    );
    assert_at(&e, &text, r#"<joint name="camera_mount""#);
}

#[test]
fn the_chain_needs_exactly_six_revolute_joints() {
    // joint_6 fixed: five.
    let text = VS060_URDF.replace(
        r#"<joint name="joint_6" type="revolute">"#,
        r#"<joint name="joint_6" type="fixed">"#,
    );
    let e = error_of(&text);
    assert!(
        matches!(e.kind, UrdfErrorKind::JointCount { found: 5, .. }),
        "{e}"
    );
    assert_at(&e, &text, "<robot");
    // A seventh.
    let text = VS060_URDF.replace(
        "</robot>",
        r#"<link name="J7"/>
  <joint name="joint_7" type="revolute"><parent link="J6"/><child link="J7"/>
    <limit lower="-1" upper="1" velocity="1" acceleration="1"/></joint>
</robot>"#,
    );
    let e = error_of(&text);
    assert!(
        matches!(e.kind, UrdfErrorKind::JointCount { found: 7, .. }),
        "{e}"
    );
    assert_at(&e, &text, r#"<joint name="joint_7""#);
}

#[test]
fn unsupported_joint_types_are_refused_at_the_joint() {
    for (kind, why) in [
        ("continuous", "no position limits"),
        ("prismatic", "revolute joints only"),
        ("floating", "revolute joints only"),
        ("hinge", "not a URDF joint type"),
    ] {
        let text = VS060_URDF.replace(
            r#"<joint name="joint_4" type="revolute">"#,
            &format!(r#"<joint name="joint_4" type="{kind}">"#),
        );
        let e = error_of(&text);
        assert!(e.to_string().contains(why), "{kind}: {e}");
        assert!(e.to_string().contains("joint `joint_4`"), "{e}");
        let (line, _) = position_of(&text, r#"<joint name="joint_4""#);
        assert_eq!(e.location.line, line, "{e}");
    }
    let text = VS060_URDF.replace(
        r#"<axis xyz="0 0 1"/>
    <limit lower="-4.712389""#,
        r#"<axis xyz="0 0 1"/><mimic joint="joint_3"/>
    <limit lower="-4.712389""#,
    );
    assert!(error_of(&text).to_string().contains("mimic"));
}

#[test]
fn links_and_joints_must_form_one_rooted_tree() {
    // Unknown child link.
    let text = VS060_URDF.replace(r#"<child link="J5"/>"#, r#"<child link="J55"/>"#);
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, UrdfErrorKind::UnknownLink { role: "child", link, .. } if link == "J55"),
        "{e}"
    );
    assert_at(&e, &text, r#"J55"/>"#);
    // Duplicate link.
    let text = VS060_URDF.replace("</robot>", "<link name=\"J3\"/>\n</robot>");
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, UrdfErrorKind::Duplicate { what: "link", name } if name == "J3"),
        "{e}"
    );
    assert_at(&e, &text, "<link name=\"J3\"/>");
    // Two parents.
    let text = VS060_URDF.replace(
        "</robot>",
        r#"<joint name="again" type="fixed"><parent link="J1"/><child link="J6"/></joint></robot>"#,
    );
    let e = error_of(&text);
    assert!(matches!(e.kind, UrdfErrorKind::TwoParents { .. }), "{e}");
    // Two roots.
    let text = VS060_URDF.replace("</robot>", "<link name=\"loose\"/></robot>");
    let e = error_of(&text);
    assert!(matches!(e.kind, UrdfErrorKind::Roots(2)), "{e}");
    assert_at(&e, &text, "<link name=\"loose\"/>");
    // A loop off the chain: every link has a parent but two are not reachable from the root.
    let text = VS060_URDF.replace(
        "</robot>",
        r#"<link name="a"/><link name="b"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, UrdfErrorKind::Disconnected(l) if l == "a"),
        "{e}"
    );
    assert_at(&e, &text, "<link name=\"a\"/>");
}

#[test]
fn bad_joint_data_is_refused_with_the_model_s_reason_at_the_joint() {
    let text = VS060_URDF.replace(
        r#"<axis xyz="0 0 1"/>
    <limit lower="-6.283185""#,
        r#"<axis xyz="0 0 0"/>
    <limit lower="-6.283185""#,
    );
    let e = error_of(&text);
    assert!(e.to_string().contains("joint `joint_6`: axis"), "{e}");
    assert_at(&e, &text, r#"<joint name="joint_6""#);
    let text = VS060_URDF.replace(
        r#"lower="-2.96706" upper="2.96706""#,
        r#"lower="1" upper="-1""#,
    );
    let e = error_of(&text);
    assert!(e.to_string().contains("lower <= upper"), "{e}");
    assert_at(&e, &text, r#"<joint name="joint_1""#);
}

#[test]
fn bad_collision_geometry_is_located() {
    let text = VS060_URDF.replace(r#"<capsule radius="0.045""#, r#"<capsule radius="-0.045""#);
    let e = error_of(&text);
    assert!(
        matches!(
            e.kind,
            UrdfErrorKind::NotPositive {
                attribute: "radius",
                ..
            }
        ),
        "{e}"
    );
    assert_at(&e, &text, r#"-0.045""#);
    let text = VS060_URDF.replace(
        r#"<geometry><capsule radius="0.04" length="0.04"/></geometry>"#,
        r#"<geometry><cone radius="0.04"/></geometry>"#,
    );
    let e = error_of(&text);
    assert!(matches!(e.kind, UrdfErrorKind::BadGeometry), "{e}");
    assert_at(&e, &text, "<cone");
}

#[test]
fn malformed_xml_and_dtds_are_refused_with_a_position() {
    let text = VS060_URDF.replace(
        "</joint>\n  <joint name=\"joint_2\"",
        "\n  <joint name=\"joint_2\"",
    );
    let e = error_of(&text);
    assert!(matches!(e.kind, UrdfErrorKind::Xml(_)), "{e}");
    assert!(e.location.line > 1);
    let e = error_of("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [<!ENTITY a \"aaaa\">]>\n<robot/>");
    assert!(matches!(e.kind, UrdfErrorKind::Xml(_)), "{e}");
    let e = error_of("<model name=\"x\"/>");
    assert!(
        matches!(&e.kind, UrdfErrorKind::NotARobot(n) if n == "model"),
        "{e}"
    );
    let e = error_of("");
    assert!(matches!(e.kind, UrdfErrorKind::Xml(_)), "{e}");
}

/// Untrusted input never panics: thousands of corruptions of the shipped file (cuts, deletions,
/// byte swaps, duplicated spans) each load or give a located error.
#[test]
fn corrupted_urdfs_never_panic() {
    let base = VS060_URDF.as_bytes();
    let mut rng = common::rng(52);
    let (mut ok, mut refused) = (0, 0);
    for _ in 0..3000 {
        let mut bytes = base.to_vec();
        for _ in 0..rng.random_range(1..4) {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..4) {
                0 => bytes.truncate(at),
                1 => {
                    let end = (at + rng.random_range(1..40)).min(bytes.len());
                    bytes.drain(at..end);
                }
                2 => bytes[at] = b"<>/=\" 0-.eaz\n"[rng.random_range(0..13)],
                _ => {
                    let end = (at + rng.random_range(1..80)).min(bytes.len());
                    let span = bytes[at..end].to_vec();
                    let to = rng.random_range(0..=bytes.len());
                    bytes.splice(to..to, span);
                }
            }
            if bytes.is_empty() {
                break;
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        match std::panic::catch_unwind(|| UrdfArm::parse(&text)) {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                assert!(e.location.line >= 1 && e.location.column >= 1, "{e}");
                refused += 1;
            }
            Err(_) => panic!("panicked on:\n{text}"),
        }
    }
    println!("corrupted URDFs: {ok} loaded, {refused} refused");
    assert!(refused > 2000, "{refused}");
}
