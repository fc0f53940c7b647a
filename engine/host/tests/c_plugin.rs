//! A plugin written in C against the generated header (`engine/plugin-api/include/bt_plugin.h`),
//! compiled with the system `cc` into a temp dir, loaded by the host and ticked through a tree;
//! plus the loader's behaviour on bad files, the naming rule and the per-process cache.
//!
//! Needs a C compiler: without `cc` on PATH these tests fail with a message saying so.

#![cfg(target_os = "linux")]

use bt_core::{Literal, NodeDef, RecordedKind, Recorder, Registry, Status, TreeDef, TreeLibrary};
use bt_host::{LoadError, PluginSearch, PluginSet};
use bt_plugin_api::abi::*;
use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// A fresh, empty directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-c-plugin-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("creating the test's temp dir");
    d
}

/// `_Static_assert`s of the Rust layout, so the C compiler checks the header against it.
fn layout_asserts() -> String {
    let mut out = String::new();
    let mut a = |c: &str, v: usize| {
        out.push_str(&format!("_Static_assert({c} == {v}, \"{c}\");\n"));
    };
    a("sizeof(BtStr)", size_of::<BtStr>());
    a("sizeof(BtValue)", size_of::<BtValue>());
    a("offsetof(BtValue, wrench)", offset_of!(BtValue, wrench));
    a("sizeof(BtPortDecl)", size_of::<BtPortDecl>());
    a("offsetof(BtPortDecl, doc)", offset_of!(BtPortDecl, doc));
    a(
        "offsetof(BtPortDecl, constraints)",
        offset_of!(BtPortDecl, constraints),
    );
    a("sizeof(BtPortConstraints)", size_of::<BtPortConstraints>());
    a(
        "offsetof(BtPortConstraints, one_of_len)",
        offset_of!(BtPortConstraints, one_of_len),
    );
    a("sizeof(BtPortDeclV1)", size_of::<BtPortDeclV1>());
    a("offsetof(BtPortDeclV1, doc)", offset_of!(BtPortDeclV1, doc));
    a("sizeof(BtManifest)", size_of::<BtManifest>());
    a("sizeof(BtForceTask)", size_of::<BtForceTask>());
    a(
        "offsetof(BtForceTask, reference_velocity)",
        offset_of!(BtForceTask, reference_velocity),
    );
    a("sizeof(BtForceState)", size_of::<BtForceState>());
    a(
        "offsetof(BtForceState, commanded_pose)",
        offset_of!(BtForceState, commanded_pose),
    );
    a("sizeof(HostVTable)", size_of::<HostVTable>());
    a(
        "offsetof(HostVTable, force_release)",
        offset_of!(HostVTable, force_release),
    );
    a("sizeof(LeafVTable)", size_of::<LeafVTable>());
    a("offsetof(LeafVTable, drop)", offset_of!(LeafVTable, drop));
    a("sizeof(BtPluginTable)", size_of::<BtPluginTable>());
    a(
        "offsetof(BtPluginTable, primitives_len)",
        offset_of!(BtPluginTable, primitives_len),
    );
    out
}

/// Compiles `tests/c/doubler.c` with `defines` into `dir/file`.
fn build_c_plugin(dir: &Path, file: &str, defines: &[&str]) -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let include = here.join("../plugin-api/include");
    std::fs::write(
        dir.join("layout_asserts.h"),
        format!("#include <stddef.h>\n{}", layout_asserts()),
    )
    .expect("writing layout_asserts.h");
    let out = dir.join(file);
    let mut cmd = Command::new("cc");
    cmd.args([
        "-std=c11", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-o",
    ])
    .arg(&out)
    .arg("-I")
    .arg(&include)
    .arg("-I")
    .arg(dir)
    .arg(here.join("tests/c/doubler.c"));
    for d in defines {
        cmd.arg(format!("-D{d}"));
    }
    let res = match cmd.output() {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
            "these tests build a C plugin and need a C compiler, but `cc` is not on PATH \
             (install gcc or clang)"
        ),
        Err(e) => panic!("could not run `cc`: {e}"),
    };
    assert!(
        res.status.success(),
        "cc failed to build {}:\n{}",
        out.display(),
        String::from_utf8_lossy(&res.stderr)
    );
    out
}

fn load_err(set: Result<PluginSet, LoadError>) -> LoadError {
    match set {
        Ok(s) => panic!("expected a load error, loaded {s:?}"),
        Err(e) => e,
    }
}

/// Builds a tree of one `CDouble` with `x` (a literal or a `{key}`), ticks it to the end, and
/// returns the status, the log messages and the tree.
fn run_doubler(
    set: &PluginSet,
    x: Literal,
    bb: &[(&str, f64)],
) -> (Status, Vec<String>, bt_core::Tree) {
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, None).expect("register");
    let lib_def = TreeLibrary {
        trees: vec![TreeDef {
            name: "main".into(),
            ports: None,
            root: NodeDef::new("Sequence").child(
                NodeDef::new("CDouble")
                    .port("x", x)
                    .port("y", Literal::Str("{y}".into())),
            ),
            source: Default::default(),
        }],
        main: "main".into(),
        enums: Vec::new(),
    };
    let mut tree = bt_core::build(&registry, &lib_def)
        .unwrap_or_else(|e| panic!("build: {e:?}"))
        .tree;
    for (k, v) in bb {
        tree.blackboard_mut()
            .set_root(k, bt_core::Value::Float(*v))
            .expect("set");
    }
    let mut rec = Recorder::default();
    let mut status = Status::Running;
    for i in 0..10u64 {
        status = tree.tick(Duration::from_millis(10 * i), &mut rec);
        if status != Status::Running {
            break;
        }
    }
    let logs: Vec<String> = rec
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            RecordedKind::Log { message, .. } => Some(message.clone()),
            _ => None,
        })
        .collect();
    (status, logs, tree)
}

#[test]
fn a_c_plugin_loads_and_ticks_through_a_tree() {
    let dir = temp_dir("tick");
    let lib = build_c_plugin(&dir, "libbt_c_doubler.so", &[]);
    let set = PluginSearch::only(&[])
        .file(&lib)
        .load()
        .expect("load the C plugin");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].name, "CDouble");
    assert_eq!(list[0].taxonomy, vec![99]);
    assert_eq!(list[0].ports.len(), 2);
    assert_eq!(list[0].abi_version, ABI_VERSION);
    assert_eq!(list[0].ports[0].constraints.describe(), "in [0, 100)");

    let (status, logs, tree) = run_doubler(&set, Literal::Float(21.0), &[]);
    assert_eq!(status, Status::Success, "logs: {logs:?}");
    assert!(
        logs.iter().any(|m| m == "c plugin: y = 42"),
        "logs: {logs:?}"
    );
    let bb = tree.blackboard();
    let y = bb.root_slot("y").and_then(|s| bb.get(s));
    assert_eq!(y, Some(&bt_core::Value::Float(42.0)));
}

#[test]
fn a_c_plugins_constraints_refuse_a_literal_at_load_and_a_blackboard_value_at_run_time() {
    let dir = temp_dir("constraints");
    let lib = build_c_plugin(&dir, "libbt_c_doubler.so", &[]);
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, None).expect("register");
    let lib_def = TreeLibrary {
        trees: vec![TreeDef {
            name: "main".into(),
            ports: None,
            root: NodeDef::new("CDouble").port("x", Literal::Float(100.0)),
            source: Default::default(),
        }],
        main: "main".into(),
        enums: Vec::new(),
    };
    let errs = bt_core::build(&registry, &lib_def).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].field.as_deref(), Some("x"));
    assert_eq!(
        errs[0].message,
        "port `x` (float) must be in [0, 100), found 100"
    );

    let (status, logs, _) = run_doubler(&set, Literal::Str("{x}".into()), &[("x", -1.0)]);
    assert_eq!(status, Status::Failure, "logs: {logs:?}");
    assert!(
        logs.iter().any(|m| m
            == "port `x` must be in [0, 100), found -1 (read from blackboard entry `x`)"),
        "logs: {logs:?}"
    );
}

#[test]
fn an_abi_v1_c_plugin_still_loads_and_ticks_without_constraints() {
    let dir = temp_dir("v1");
    let lib = build_c_plugin(&dir, "libbt_c_doubler_v1.so", &["ABI_V1"]);
    let set = PluginSearch::only(&[])
        .file(&lib)
        .load()
        .expect("load the v1 plugin");
    let list = set.list_primitives();
    assert_eq!(list[0].abi_version, 1);
    assert_eq!(list[0].ports.len(), 2);
    assert_eq!(list[0].ports[0].doc, "the input");
    assert!(list[0].ports[0].constraints.is_empty());
    // The v1 plugin checks that the host table it gets says v1.
    let (status, logs, _) = run_doubler(&set, Literal::Float(500.0), &[]);
    assert_eq!(status, Status::Success, "logs: {logs:?}");
    assert!(
        logs.iter().any(|m| m == "c plugin: y = 1000"),
        "logs: {logs:?}"
    );
}

#[test]
fn a_c_plugins_names_arm_port_sets_the_nodes_arm_and_an_unknown_metadata_bit_is_ignored() {
    let dir = temp_dir("arm");
    let lib = build_c_plugin(&dir, "libbt_c_doubler_arm.so", &["ARM_PORT"]);
    let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
    let side = &set.list_primitives()[0].ports[2];
    assert!(side.constraints.names_arm, "{side:?}");
    assert_eq!(side.constraints.describe(), "", "metadata is not a check");
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, None).expect("register");
    let lib_def = TreeLibrary {
        trees: vec![TreeDef {
            name: "main".into(),
            ports: None,
            root: NodeDef::new("CDouble").port("side", Literal::Str("right".into())),
            source: Default::default(),
        }],
        main: "main".into(),
        enums: Vec::new(),
    };
    let tree = bt_core::build(&registry, &lib_def)
        .unwrap_or_else(|e| panic!("build: {e:?}"))
        .tree;
    assert_eq!(tree.nodes().next().unwrap().1.arm.as_deref(), Some("right"));
    // Built without the flag (v1 here, or v2 without it): no declared arm.
    let v1 = build_c_plugin(&dir, "libbt_c_doubler_v1_arm.so", &["ABI_V1"]);
    let set = PluginSearch::only(&[]).file(&v1).load().expect("load v1");
    let (_, _, tree) = run_doubler(&set, Literal::Float(1.0), &[]);
    assert!(tree.nodes().all(|(_, i)| i.arm.is_none()));
}

#[test]
fn an_unknown_check_bit_is_a_load_error() {
    let dir = temp_dir("unknown_check");
    let lib = build_c_plugin(&dir, "libbt_c_doubler_unknown.so", &["UNKNOWN_CHECK"]);
    let e = load_err(PluginSearch::only(&[]).file(&lib).load()).to_string();
    assert!(
        e.contains("port `x`: unknown constraint flags 0x400"),
        "{e}"
    );
}

/// Calls the C plugin's own counter of entry-point calls (a second dlopen of one file is the
/// same mapping, so this reads the loader's copy).
fn entry_calls(lib: &Path) -> i32 {
    // SAFETY: the test plugin; the symbol has this signature in doubler.c.
    unsafe {
        let l = libloading::Library::new(lib).expect("reopen");
        let f = l
            .get::<unsafe extern "C" fn() -> i32>(b"bt_test_entry_calls")
            .expect("the counter symbol");
        f()
    }
}

#[test]
fn a_library_is_loaded_once_per_process() {
    let dir = temp_dir("once");
    let lib = build_c_plugin(&dir, "libbt_c_once.so", &[]);
    // Another name for the same file: the cache goes by canonical path.
    let link_dir = dir.join("links");
    std::fs::create_dir_all(&link_dir).expect("mkdir");
    std::os::unix::fs::symlink(&lib, link_dir.join("libbt_c_once.so")).expect("symlink");
    for _ in 0..3 {
        // As `bt-run --trials` does: a fresh search and set per trial.
        let set = PluginSearch::only(&[]).file(&lib).load().expect("load");
        assert_eq!(set.len(), 1);
    }
    let set = PluginSearch::only(std::slice::from_ref(&link_dir))
        .load()
        .expect("load via the link");
    assert_eq!(set.len(), 1);
    assert_eq!(entry_calls(&lib), 1, "the entry point ran more than once");
}

#[test]
fn a_zero_filled_leaf_table_is_a_load_error_naming_the_entry() {
    let dir = temp_dir("zero");
    let zero = build_c_plugin(&dir, "libbt_c_zero.so", &["ZERO_LEAF"]);
    let e = load_err(PluginSearch::only(&[]).file(&zero).load()).to_string();
    assert!(e.contains("`create` entry point is null"), "{e}");
    assert!(e.contains("libbt_c_zero.so"), "{e}");

    let no_tick = build_c_plugin(&dir, "libbt_c_notick.so", &["NULL_TICK"]);
    let e = load_err(PluginSearch::only(&[]).file(&no_tick).load()).to_string();
    assert!(
        e.contains("`CDouble`") && e.contains("`tick` entry point is null"),
        "{e}"
    );
}

#[test]
fn an_explicit_file_without_the_entry_symbol_names_the_file_and_symbol() {
    let dir = temp_dir("noentry");
    let lib = build_c_plugin(&dir, "libbt_c_noentry.so", &["NO_ENTRY"]);
    let e = load_err(PluginSearch::only(&[]).file(&lib).load());
    assert!(matches!(e, LoadError::MissingSymbol { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains(&lib.display().to_string()), "{msg}");
    assert!(msg.contains("`bt_plugin_entry_v1_bt_c_noentry`"), "{msg}");
    assert!(msg.contains("`bt_plugin_entry_v1`"), "{msg}");
    // In a searched directory the same file is skipped: dirs may hold other libraries.
    let set = PluginSearch::only(&[dir])
        .load()
        .expect("a searched dir skips it");
    assert!(set.is_empty());
}

#[test]
fn a_searched_directory_loads_only_files_named_like_libraries() {
    let dir = temp_dir("naming");
    let lib = build_c_plugin(&dir, "libbt_c_named.so", &[]);
    // Copies (distinct files) of one plugin: a second one loaded would be a duplicate primitive.
    for other in [
        "bt_c_named.so",
        "libbt_c_named.so.1",
        ".libhidden.so",
        "lib.so",
    ] {
        std::fs::copy(&lib, dir.join(other)).expect("copy");
    }
    std::fs::write(dir.join("libnotes.txt"), "not a library").expect("write");
    let set = PluginSearch::only(std::slice::from_ref(&dir))
        .load()
        .expect("load the dir");
    let list = set.list_primitives();
    assert_eq!(list.len(), 1, "{list:?}");
    assert_eq!(list[0].provider.file_name().unwrap(), "libbt_c_named.so");
    // An explicit file is loaded whatever its name.
    let set = PluginSearch::only(&[])
        .file(dir.join("bt_c_named.so"))
        .load();
    assert_eq!(set.expect("explicit").len(), 1);
}

#[test]
fn a_file_that_is_not_a_library_reports_the_loaders_reason() {
    let dir = temp_dir("junk");
    let text = dir.join("libtext.so");
    std::fs::write(
        &text,
        "this is a text file, not a shared library\n".repeat(4),
    )
    .expect("w");
    let e = load_err(PluginSearch::only(&[]).file(&text).load());
    let msg = e.to_string();
    assert!(matches!(e, LoadError::LoadFailed { .. }), "{e:?}");
    assert!(msg.contains("invalid ELF header"), "{msg}");
    assert!(msg.contains("libtext.so"), "{msg}");

    let short = dir.join("libshort.so");
    std::fs::write(&short, [0x7f, b'E', b'L', b'F', 0x13, 0x37]).expect("w");
    let msg = load_err(PluginSearch::only(&[]).file(&short).load()).to_string();
    assert!(msg.contains("file too short"), "{msg}");
}

#[test]
fn a_directory_given_as_a_file_says_so() {
    let dir = temp_dir("isdir");
    let e = load_err(PluginSearch::only(&[]).file(&dir).load());
    assert!(matches!(e, LoadError::IsDirectory(_)), "{e:?}");
    assert!(e.to_string().contains("is a directory"), "{e}");

    let f = dir.join("libx.so");
    std::fs::write(&f, "x").expect("w");
    let e = load_err(PluginSearch::only(std::slice::from_ref(&f)).load());
    assert!(matches!(e, LoadError::NotADirectory(_)), "{e:?}");

    let missing = dir.join("nope.so");
    let e = load_err(PluginSearch::only(&[]).file(&missing).load());
    assert!(e.to_string().contains("does not exist"), "{e}");
}
