//! The standard primitives: the taxonomy's six (plus extract), the `Holding` guard and the
//! `EdgeMidline` helper, as plugin tables for `PluginSet::add_static`.
//!
//! `bt-run` links these in through the same C ABI adapter as a dlopen'd plugin, so a fresh clone
//! runs the paper's tree; tests register the same list, so they run what `bt-run` runs.

use bt_plugin_api::abi::BtPluginTable;

/// Each standard primitive's plugin table, with the crate that provides it.
pub fn tables() -> Vec<(&'static BtPluginTable, &'static str)> {
    vec![
        (primitive_approach::bt_plugin_table(), "primitive-approach"),
        (
            primitive_contact_hold::bt_plugin_table(),
            "primitive-contact-hold",
        ),
        (primitive_grasp::bt_plugin_table(), "primitive-grasp"),
        (
            primitive_slide_explore::bt_plugin_table(),
            "primitive-slide-explore",
        ),
        (primitive_insert::bt_plugin_table(), "primitive-insert"),
        (primitive_release::bt_plugin_table(), "primitive-release"),
        (primitive_extract::bt_plugin_table(), "primitive-extract"),
        (primitive_holding::bt_plugin_table(), "primitive-holding"),
        (
            primitive_edge_midline::bt_plugin_table(),
            "primitive-edge-midline",
        ),
    ]
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_table_is_abi_v1_and_names_are_unique() {
        let t = super::tables();
        assert_eq!(t.len(), 9);
        let mut names: Vec<&str> = t.iter().map(|(_, n)| *n).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 9);
        for (table, name) in t {
            assert_eq!(table.abi_version, bt_plugin_api::abi::ABI_VERSION, "{name}");
        }
    }
}
