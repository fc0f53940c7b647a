//! Loads the real cdylib through libloading and runs a tree with it.
//!
//! How the cdylib gets built: `primitive-approach` is a workspace member with
//! `crate-type = ["cdylib", "rlib"]`, so building it for this test (or for any dependent in
//! `cargo test --workspace`) makes rustc emit both artifacts in one compilation; the cdylib lands
//! in `target/<profile>/` (and `deps/`), next to this test executable's `deps/` directory.

use bt_core::{Literal, NodeDef, Status};
use bt_host::{LoadError, PluginSearch, PluginSet};
use cell_assembly::testing::TestHost;
use driver_api::pose_from_xyz_rpy;
use driver_mock::{MockCell, Side};
use std::path::PathBuf;

fn cdylib() -> PathBuf {
    cell_assembly::testing::built_cdylib("primitive_approach")
}

#[test]
fn loads_the_cdylib_and_runs_a_tree() {
    let lib = cdylib();
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "Approach");
    assert_eq!(list[0].taxonomy, vec![2, 10, 11]);
    assert_eq!(list[0].control_mode, Some("position"));
    assert_eq!(list[0].provider, lib.canonicalize().unwrap());

    let mock = MockCell::new();
    let base = MockCell::base_pose(Side::Left);
    mock.tracker()
        .set_body("pin", base * pose_from_xyz_rpy([0.4, 0.0, 0.0], [0.0; 3]));
    let mut h = TestHost::new(mock.clone()).with_plugin_set(set);
    let kind = h.registry.get("Approach").unwrap();
    assert!(
        kind.meta
            .provider
            .ends_with(lib.file_name().unwrap().to_str().unwrap())
    );
    let node = NodeDef::new("Sequence").child(
        NodeDef::new("Approach")
            .port("object", Literal::Str("pin".into()))
            .port(
                "offset",
                Literal::List(
                    [0.0, 0.0, 0.05, std::f64::consts::PI, 0.0, 0.0]
                        .into_iter()
                        .map(Literal::Float)
                        .collect(),
                ),
            ),
    );
    let (out, ev) = h.run_node(node);
    assert_eq!(out.status, Status::Success, "{:?}", TestHost::errors(&ev));
    assert!((mock.arm(Side::Left).current_pose().translation.vector.z - 0.05).abs() < 1e-6);
}

#[test]
fn directory_discovery_finds_it_and_duplicates_are_errors() {
    let lib = cdylib();
    let dir = lib.parent().unwrap().to_path_buf();
    let set = PluginSearch::only(std::slice::from_ref(&dir))
        .load()
        .expect("load dir");
    assert!(set.list_primitives().iter().any(|p| p.name == "Approach"));
    // The same primitive in-process and from the file: a duplicate, naming both.
    let mut set = PluginSet::default();
    set.add_static(primitive_approach::bt_plugin_table(), "primitive_approach")
        .unwrap();
    match set.load_file(&lib) {
        Err(LoadError::DuplicatePrimitive {
            name,
            first,
            second,
        }) => {
            assert_eq!(name, "Approach");
            assert!(first.to_string_lossy().contains("in-process"));
            assert_eq!(second, lib);
        }
        other => panic!("expected a duplicate, got {other:?}"),
    }
}

#[test]
fn missing_file_and_missing_dir_are_typed_errors() {
    let e = PluginSearch::only(&[])
        .file("/nonexistent/libx.so")
        .load()
        .unwrap_err();
    assert!(matches!(e, LoadError::MissingFile(_)), "{e}");
    let e = PluginSearch::only(&[PathBuf::from("/nonexistent-dir")])
        .load()
        .unwrap_err();
    assert!(matches!(e, LoadError::MissingDir(_)), "{e}");
}
