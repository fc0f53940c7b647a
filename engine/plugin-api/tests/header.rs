//! The C header `include/bt_plugin.h` is generated from `src/abi.rs` with cbindgen, and this test
//! fails when the two drift apart. `UPDATE_HEADER=1 cargo test -p bt-plugin-api --test header`
//! rewrites it.

use bt_plugin_api::abi::*;
use std::fmt::Write;
use std::path::PathBuf;

/// The `u32` code newtypes: cbindgen does not expand `code_type!`, so they are written here,
/// as a `uint32_t` typedef plus one `#define` per constant (C enums have no fixed width).
fn codes() -> String {
    let mut out = String::new();
    fn one<T: Copy>(out: &mut String, name: &str, all: &[(&str, T)], value: fn(T) -> u32) {
        let _ = writeln!(out, "typedef uint32_t {name};");
        let prefix = screaming(name.trim_start_matches("Bt"));
        for (c, v) in all {
            let _ = writeln!(out, "#define BT_{prefix}_{c} (({name}){}u)", value(*v));
        }
        out.push('\n');
    }
    one(&mut out, "BtStatus", BtStatus::ALL, |v| v.0);
    one(&mut out, "BtCode", BtCode::ALL, |v| v.0);
    one(&mut out, "BtLevel", BtLevel::ALL, |v| v.0);
    one(&mut out, "BtValueTag", BtValueTag::ALL, |v| v.0);
    one(&mut out, "BtCommandState", BtCommandState::ALL, |v| v.0);
    one(&mut out, "BtObjectDetection", BtObjectDetection::ALL, |v| {
        v.0
    });
    one(&mut out, "BtSensorStatus", BtSensorStatus::ALL, |v| v.0);
    one(&mut out, "BtAxisModeKind", BtAxisModeKind::ALL, |v| v.0);
    one(&mut out, "BtGainsKind", BtGainsKind::ALL, |v| v.0);
    one(&mut out, "BtStopKind", BtStopKind::ALL, |v| v.0);
    one(&mut out, "BtPhase", BtPhase::ALL, |v| v.0);
    one(&mut out, "BtPlanMode", BtPlanMode::ALL, |v| v.0);
    one(&mut out, "BtControlMode", BtControlMode::ALL, |v| v.0);
    one(&mut out, "BtCategory", BtCategory::ALL, |v| v.0);
    one(&mut out, "BtPortType", BtPortType::ALL, |v| v.0);
    one(&mut out, "BtDirection", BtDirection::ALL, |v| v.0);
    one(&mut out, "BtDefaultKind", BtDefaultKind::ALL, |v| v.0);
    one(&mut out, "BtConstraintFlags", BtConstraintFlags::ALL, |v| {
        v.0
    });
    out.pop();
    let _ = writeln!(
        out,
        "/* Bits 16-31 are metadata: a host ignores one it does not know (it refuses an unknown check bit). */"
    );
    let _ = writeln!(
        out,
        "#define BT_CONSTRAINT_FLAGS_METADATA ((BtConstraintFlags){}u)\n",
        BtConstraintFlags::METADATA.0
    );
    out
}

/// `CommandState` → `COMMAND_STATE`.
fn screaming(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

fn generate() -> String {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut config = cbindgen::Config {
        language: cbindgen::Language::C,
        include_guard: Some("BT_PLUGIN_H".into()),
        no_includes: true,
        sys_includes: vec!["stddef.h".into(), "stdint.h".into()],
        cpp_compat: true,
        usize_is_size_t: true,
        documentation: true,
        style: cbindgen::Style::Type,
        header: Some(format!(
            "/* The bt plugin C ABI, version {ABI_VERSION}. Generated from engine/plugin-api/src/abi.rs by\n \
             * tests/header.rs (cbindgen); do not edit: UPDATE_HEADER=1 cargo test -p bt-plugin-api --test header.\n \
             * A C plugin exports `const BtPluginTable *bt_plugin_entry_v{ABI_VERSION}(void)`; see docs/plugins.md.\n \
             * A v1 plugin (`bt_plugin_entry_v1`, `BtPortDeclV1` ports, no constraints) still loads. */"
        )),
        after_includes: Some(format!(
            "\n#define BT_ABI_VERSION {ABI_VERSION}u\n#define BT_ABI_VERSION_V1 {ABI_VERSION_V1}u\n\n\
             /* Opaque host state for one call; valid only during the tick/halt it is passed to. */\n\
             typedef struct BtHostCtx BtHostCtx;\n\n{}",
            codes()
        )),
        ..Default::default()
    };
    config.export.include = [
        "BtPluginTable",
        "LeafVTable",
        "HostVTable",
        "BtPluginEntry",
        "BtForceTask",
        "BtForceState",
        "BtPortDeclV1",
    ]
    .map(String::from)
    .to_vec();
    // Written by hand above: the opaque context and the code newtypes.
    config.export.exclude = [
        "BtHostCtx",
        "ABI_VERSION",
        "ABI_VERSION_V1",
        "ENTRY_SYMBOL_PREFIX",
    ]
    .map(String::from)
    .to_vec();
    config
        .export
        .rename
        .insert("H".into(), "BtHostCtxPtr".into());
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/abi.rs"))
        .generate()
        .expect("cbindgen could not generate the header");
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).expect("the header is UTF-8")
}

#[test]
fn the_c_header_matches_the_abi() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("include/bt_plugin.h");
    let fresh = generate();
    if std::env::var_os("UPDATE_HEADER").is_some_and(|v| v == "1") {
        std::fs::write(&path, &fresh).expect("writing the header");
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        stored == fresh,
        "{} is out of date with src/abi.rs; regenerate it with \
         UPDATE_HEADER=1 cargo test -p bt-plugin-api --test header",
        path.display()
    );
}
