//! Per-material and per-pair contact parameters: the old single keys still set every pair of
//! their kind, the new keys override their own pairs only, and the physics uses the pair's.

use driver_sim::scenario::{ForceSlide, PIN_PROTRUSION, stick_pose_for_left_arm, tool_for_tip};
use driver_sim::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

fn contact(json: &str) -> ContactConfig {
    let c: SimConfig = serde_json::from_str(&format!(r#"{{"contact": {json}}}"#)).unwrap();
    c.validate().unwrap();
    c.contact
}

fn is_pad_pair(p: ContactPair) -> bool {
    p.materials().0 == Material::Pad
}

#[test]
fn the_old_keys_set_every_pair_of_their_kind() {
    let c = contact(r#"{"stiffness": 1e6}"#);
    for p in ContactPair::ALL {
        assert_eq!(c.pair(p).stiffness, 1e6, "{}", p.name());
    }
    let c = contact(r#"{"friction": 0.45}"#);
    for p in ContactPair::ALL {
        let want = if is_pad_pair(p) { 0.5 } else { 0.45 };
        assert_eq!(c.pair(p).friction, want, "{}", p.name());
        assert_eq!(c.pair(p).stiffness, 4e5, "{}", p.name());
    }
    let c = contact(r#"{"pad_friction": 0.7}"#);
    for p in ContactPair::ALL {
        let want = if is_pad_pair(p) { 0.7 } else { 0.3 };
        assert_eq!(c.pair(p).friction, want, "{}", p.name());
    }
}

#[test]
fn a_material_changes_its_pairs_and_a_pair_overrides_everything() {
    // A softer stick: both pairs with the stick, in series with the other surface's 2 × 1e6.
    let c = contact(r#"{"stiffness": 1e6, "materials": {"stick": {"stiffness": 2e5}}}"#);
    let soft = 2e5 * 2e6 / (2e5 + 2e6);
    for p in ContactPair::ALL {
        let (a, b) = p.materials();
        let k = c.pair(p).stiffness;
        if a == Material::Stick || b == Material::Stick {
            assert!((k - soft).abs() < 1e-6, "{}: {k}", p.name());
        } else {
            assert_eq!(k, 1e6, "{}", p.name());
        }
    }
    // Two materials given: their series value; the pair's own figure wins over both.
    let c = contact(
        r#"{"materials": {"pin": {"stiffness": 3e6}, "table": {"stiffness": 1e6}},
            "pairs": {"pad_pin": {"stiffness": 5e4, "friction": 0.9}, "pin_table": {"friction": 0.1}}}"#,
    );
    let pt = c.pair(ContactPair::PinTable);
    assert!((pt.stiffness - 7.5e5).abs() < 1e-6, "{pt:?}");
    assert_eq!(pt.friction, 0.1);
    assert_eq!(
        c.pair(ContactPair::PadPin),
        PairParams {
            stiffness: 5e4,
            friction: 0.9
        }
    );
    assert_eq!(c.pair(ContactPair::PinStick).friction, 0.3);
    assert_eq!(c.pair(ContactPair::PadStick).stiffness, 4e5);
    // `null` goes back to inheriting.
    let c = contact(r#"{"pairs": {"pin_table": {"friction": null}}}"#);
    assert_eq!(c, SimConfig::paper().contact);
}

#[test]
fn bad_material_and_pair_figures_are_refused_at_their_field() {
    let field = |f: &dyn Fn(&mut ContactConfig)| {
        let mut c = SimConfig::paper();
        f(&mut c.contact);
        c.validate().unwrap_err().field()
    };
    let is = |s: &str| Some(s.to_string());
    assert_eq!(
        field(&|c| c.materials.pad.stiffness = Some(0.0)),
        is("contact.materials.pad.stiffness")
    );
    assert_eq!(
        field(&|c| c.materials.table.stiffness = Some(f64::INFINITY)),
        is("contact.materials.table.stiffness")
    );
    assert_eq!(
        field(&|c| c.pairs.stick_table.stiffness = Some(1e13)),
        is("contact.pairs.stick_table.stiffness")
    );
    assert_eq!(
        field(&|c| c.pairs.pin_stick.friction = Some(-0.1)),
        is("contact.pairs.pin_stick.friction")
    );
    assert_eq!(
        field(&|c| c.pairs.pad_table.friction = Some(f64::NAN)),
        is("contact.pairs.pad_table.friction")
    );
    assert_eq!(field(&|c| c.stiffness = 1e13), is("contact.stiffness"));
    let e = serde_json::from_str::<SimConfig>(r#"{"contact": {"pairs": {"pin_stik": {}}}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `pin_stick`"), "{e}");
    let e = serde_json::from_str::<SimConfig>(
        r#"{"contact": {"materials": {"wood": {"stiffness": 1e5}}}}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`stick`"), "lists the materials: {e}");
}

/// What the pin, held pointing down in the left gripper, does pressed at 3 N onto `tip`
/// (world, on a surface) for 1.5 s and then dragged 10 mm along +x at 6 mm/s: the tip's
/// depth below `tip.z` at rest, the mean |F_x|/F_z of the contact over the last half of the
/// drag, and the bit patterns of every pin pose and true wrench on the way.
fn press_and_drag(config: &SimConfig, tip: Vector3<f64>) -> (f64, f64, Vec<u64>) {
    let cell = SimCell::new(config.clone(), 3).unwrap();
    cell.set_object_pose(ObjectId::Stick, &stick_pose_for_left_arm());
    let in_tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, PIN_PROTRUSION),
        UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
    );
    cell.place_in_gripper(Side::Left, ObjectId::Pin, &in_tool, 40.0);
    let mut s = ForceSlide::new(
        cell.clone(),
        tool_for_tip(&cell, tip + Vector3::new(0.0, 0.0, 0.003)),
    );
    s.move_to_start();
    let mut bits = Vec::new();
    let mut record = |cell: &SimCell| {
        let p = cell.object_pose(ObjectId::Pin);
        bits.extend(p.to_homogeneous().iter().map(|v| v.to_bits()));
        let w = cell.true_wrench(Side::Left).to_vector6();
        bits.extend(w.iter().map(|v| v.to_bits()));
    };
    for _ in 0..1500 {
        s.tick(3.0, Vector3::zeros());
        record(&cell);
    }
    let depth = tip.z - cell.pin_tip().z;
    let mut ratio = 0.0;
    let n = 1700;
    for k in 0..n {
        s.tick(3.0, Vector3::new(0.006 * 0.001, 0.0, 0.0));
        record(&cell);
        if k >= n / 2 {
            let f = cell.contact_force(Side::Left);
            ratio += f.x.abs() / f.z / (n / 2) as f64;
        }
    }
    (depth, ratio, bits)
}

#[test]
fn a_softer_stick_and_a_slipperier_table_change_their_own_contacts_only() {
    let paper = SimConfig::paper();
    let mut soft_stick = SimConfig::paper();
    soft_stick.contact.materials.stick.stiffness = Some(1e5);
    let mut slippery_table = SimConfig::paper();
    slippery_table.contact.pairs.pin_table.friction = Some(0.1);

    // On the stick's top, between holes 1 and 2 (the stick's own frame: x = +25 mm).
    let top = stick_pose_for_left_arm() * nalgebra::Point3::new(0.025, 0.0, 0.010);
    // On the table, 125 mm beside the stick.
    let table = Vector3::new(0.42, 0.40, 0.0);

    let (d_stick, mu_stick, on_stick) = press_and_drag(&paper, top.coords);
    let (d_table, mu_table, on_table) = press_and_drag(&paper, table);
    // Under 3 N the 16 rim probes sink F/(16·k): 0.47 µm at 4e5 N/m.
    for d in [d_stick, d_table] {
        assert!((d - 3.0 / (16.0 * 4e5)).abs() < 0.03 * d, "{d}");
    }
    for mu in [mu_stick, mu_table] {
        assert!((mu - 0.3).abs() < 0.002, "{mu}");
    }

    // The softer stick: pin on stick in series 1e5 with the pin's 8e5, so 8.9e4 N/m.
    let (d, mu, bits) = press_and_drag(&soft_stick, top.coords);
    let k = soft_stick.contact.pair(ContactPair::PinStick).stiffness;
    assert!((k - 8e5 / 9.0).abs() < 1e-6, "{k}");
    assert!((d - 3.0 / (16.0 * k)).abs() < 0.03 * d, "{d}");
    assert!(d > 4.0 * d_stick, "{d} vs {d_stick}");
    assert!((mu - 0.3).abs() < 0.002, "the friction stays: {mu}");
    assert_ne!(bits, on_stick);
    let (_, _, bits) = press_and_drag(&soft_stick, table);
    assert!(bits == on_table, "the table does not notice a softer stick");

    // The slipperier table: the pin drags at μ = 0.1 there, and the stick does not notice.
    let (d, mu, bits) = press_and_drag(&slippery_table, table);
    assert!((mu - 0.1).abs() < 0.001, "{mu}");
    assert_eq!(d.to_bits(), d_table.to_bits(), "no friction at rest");
    assert_ne!(bits, on_table);
    let (_, _, bits) = press_and_drag(&slippery_table, top.coords);
    assert!(
        bits == on_stick,
        "the stick does not notice a slipperier table"
    );
}
