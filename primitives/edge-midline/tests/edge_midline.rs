//! EdgeMidline in-process through the rlib, and the cdylib through libloading.

use bt_core::{Status, Value};
use bt_host::PluginSearch;
use cell_assembly::testing::TestHost;
use driver_mock::MockCell;

fn host() -> TestHost {
    TestHost::new(MockCell::new())
        .with_plugin(primitive_edge_midline::bt_plugin_table(), "edge-midline")
}

fn tree(a_y: f64, b_y: f64) -> String {
    format!(
        r#"
main: Main
trees:
  Main:
    root:
      EdgeMidline:
        edge_a: [0.40, {a_y}, 0.05, 1.5707963, 0.0, 0.0]
        edge_b: [0.40, {b_y}, 0.0502, 1.5707963, 0.0, 0.0]
        midpoint: "{{mid}}"
        above: "{{above}}"
        span: "{{span}}"
"#
    )
}

fn pose(h: &bt_core::Tree, key: &str) -> [f64; 3] {
    let bb = h.blackboard();
    match bb.get(bb.root_slot(key).unwrap()).unwrap() {
        Value::Pose(p) => [p.translation.x, p.translation.y, p.translation.z],
        other => panic!("{other:?}"),
    }
}

#[test]
fn midpoint_between_the_edges_and_above_it() {
    let mut h = host();
    // Edges found 4.8 mm past each side of a 50 mm bar centred on y = -0.601.
    let (a, b) = (-0.601 + 0.0298, -0.601 - 0.0298);
    let mut loaded = bt_yaml::load_str(&tree(a, b), "t.yaml", &h.registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    let m = pose(&loaded.tree, "mid");
    assert!(
        (m[0] - 0.40).abs() < 1e-12 && (m[1] + 0.601).abs() < 1e-12,
        "{m:?}"
    );
    assert!((m[2] - 0.0501).abs() < 1e-12);
    let up = pose(&loaded.tree, "above");
    assert!((up[2] - 0.0551).abs() < 1e-12, "lift 5 mm: {up:?}");
    let bb = loaded.tree.blackboard();
    assert!(
        matches!(bb.get(bb.root_slot("span").unwrap()), Some(Value::Float(s)) if (s - 0.0596).abs() < 1e-12)
    );
}

#[test]
fn edges_that_do_not_match_the_width_fail_with_both_figures() {
    let mut h = host();
    // One slide stopped 20 mm early (a scratch, not an edge).
    let mut loaded = bt_yaml::load_str(&tree(0.0298, -0.0098), "t.yaml", &h.registry).unwrap();
    let (out, ev) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Failure);
    let errs = TestHost::errors(&ev);
    assert!(
        errs.iter()
            .any(|e| e.contains("39.60 mm apart") && e.contains("expected 59.60 mm")),
        "{errs:?}"
    );
}

#[test]
fn bad_width_literal_is_a_load_error() {
    let h = host();
    let yaml = tree(0.03, -0.03).replace("span: \"{span}\"", "span: \"{span}\"\n        width: -1");
    assert!(bt_yaml::load_str(&yaml, "t.yaml", &h.registry).is_err());
}

#[test]
fn loads_the_cdylib() {
    let name = format!(
        "{}primitive_edge_midline.{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_EXTENSION
    );
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let lib = [deps.parent().unwrap(), deps]
        .iter()
        .map(|d| d.join(&name))
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{name} not found"));
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "EdgeMidline");
    assert!(list[0].taxonomy.is_empty());
    let mut h = TestHost::new(MockCell::new()).with_plugin_set(set);
    let mut loaded = bt_yaml::load_str(&tree(0.0298, -0.0298), "t.yaml", &h.registry).unwrap();
    let (out, _) = h.run(&mut loaded.tree);
    assert_eq!(out.status, Status::Success);
}
