//! Loads the real cdylib through libloading and runs a tree with it (see approach's dlopen test
//! for how the cdylib gets built next to the test executable).

use bt_core::{Literal, NodeDef, Status};
use bt_host::PluginSearch;
use cell_assembly::testing::TestHost;
use driver_api::Wrench;
use driver_mock::{MockCell, Side, WrenchScript};
use nalgebra::Vector3;
use std::path::PathBuf;

fn cdylib() -> PathBuf {
    cell_assembly::testing::built_cdylib("primitive_insert")
}

#[test]
fn loads_the_cdylib_and_runs_a_tree() {
    let lib = cdylib();
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "Insert");
    assert_eq!(list[0].taxonomy, vec![14]);
    assert_eq!(list[0].control_mode, Some("compliant"));

    let mock = MockCell::new();
    // 2 N of friction in the hole.
    let top = MockCell::home_pose().translation.z;
    mock.ft(Side::Left)
        .set_script(WrenchScript::Custom(Box::new(move |i| {
            let p = i.tool_pose.unwrap();
            let f = if p.translation.z < top - 0.0001 {
                2.0
            } else {
                0.0
            };
            Wrench::new(
                p.rotation.inverse() * Vector3::new(0.0, 0.0, f),
                Vector3::zeros(),
            )
        })));
    let mut h = TestHost::new(mock.clone()).with_plugin_set(set);
    let node =
        NodeDef::new("Sequence").child(NodeDef::new("Insert").port("depth", Literal::Float(0.005)));
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!(mock.arm(Side::Left).current_pose().translation.z < top - 0.0045);
}
