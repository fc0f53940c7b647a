//! Loads the real cdylib through libloading and runs a tree with it (see approach's dlopen test
//! for how the cdylib gets built next to the test executable).

use bt_core::{Literal, NodeDef, Status};
use bt_host::PluginSearch;
use cell_assembly::testing::TestHost;
use driver_mock::{MockCell, Side};
use std::path::PathBuf;

fn cdylib() -> PathBuf {
    cell_assembly::testing::built_cdylib("primitive_release")
}

#[test]
fn loads_the_cdylib_and_runs_a_tree() {
    let lib = cdylib();
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "Release");
    assert_eq!(list[0].taxonomy, vec![3]);
    assert_eq!(list[0].control_mode, Some("position"));

    let mock = MockCell::new();
    let z0 = MockCell::home_pose().translation.z;
    let mut h = TestHost::new(mock.clone()).with_plugin_set(set);
    let node = NodeDef::new("Sequence")
        .child(NodeDef::new("Release").port("distance", Literal::Float(0.01)));
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((mock.arm(Side::Left).current_pose().translation.z - (z0 + 0.01)).abs() < 1e-6);
}
