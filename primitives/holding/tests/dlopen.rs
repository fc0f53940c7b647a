//! Loads the real cdylib through libloading and checks its manifest.

use bt_host::PluginSearch;

#[test]
fn loads_the_cdylib() {
    let lib = cell_assembly::testing::built_cdylib("primitive-holding");
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "Holding");
    assert_eq!(list[0].category, bt_core::NodeCategory::Condition);
}
