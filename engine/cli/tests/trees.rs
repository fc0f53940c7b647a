//! Every tree under `trees/` opts into the schema, validates against it, and loads; and the
//! committed schema is what the code generates (regenerate with `UPDATE_SCHEMAS=1`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bt_run() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bt-run"))
}

fn tree_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("trees/ exists") {
        let p = e.expect("dir entry").path();
        if p.is_dir() {
            // Cell descriptions have their own schema and test.
            if p.file_name().is_some_and(|n| n == "cells") {
                continue;
            }
            tree_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "yaml") {
            out.push(p);
        }
    }
}

#[test]
fn committed_schema_matches_the_code() {
    let out = bt_run()
        .args(["--schema", "--no-plugin-discovery"])
        .output()
        .expect("bt-run runs");
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).expect("utf-8");
    let path = root().join("schemas/tree.schema.json");
    if std::env::var_os("UPDATE_SCHEMAS").is_some() {
        std::fs::write(&path, &generated).expect("write schema");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "schemas/tree.schema.json is out of date: run `UPDATE_SCHEMAS=1 cargo test -p bt-run --test trees`"
    );
}

#[test]
fn every_tree_has_the_modeline_validates_and_loads() {
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("schemas/tree.schema.json")).expect("schema file"),
    )
    .expect("schema is JSON");
    let validator = jsonschema::draft7::new(&schema).expect("schema compiles");
    let mut files = Vec::new();
    tree_files(&root().join("trees"), &mut files);
    assert!(files.len() >= 6, "found only {files:?}");
    for f in files {
        let text = std::fs::read_to_string(&f).expect("read tree");
        let first = text.lines().next().unwrap_or("");
        let depth = f
            .strip_prefix(root().join("trees"))
            .expect("under trees")
            .components()
            .count();
        let expected = format!(
            "# yaml-language-server: $schema={}schemas/tree.schema.json",
            "../".repeat(depth)
        );
        assert_eq!(
            first,
            expected,
            "{}: first line must be the modeline",
            f.display()
        );
        let doc: serde_json::Value = serde_yaml_ng::from_str(&text).expect("tree is YAML");
        let errors: Vec<String> = validator
            .iter_errors(&doc)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(
            errors.is_empty(),
            "{} does not match the schema:\n{}",
            f.display(),
            errors.join("\n")
        );
        let out = bt_run()
            .arg("--validate")
            .arg(&f)
            .output()
            .expect("bt-run runs");
        assert!(
            out.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn the_schema_rejects_what_the_loader_rejects() {
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("schemas/tree.schema.json")).expect("schema file"),
    )
    .expect("schema is JSON");
    let validator = jsonschema::draft7::new(&schema).expect("schema compiles");
    let check = |yaml: &str| {
        let doc: serde_json::Value = serde_yaml_ng::from_str(yaml).expect("yaml");
        validator.is_valid(&doc)
    };
    assert!(check("trees: {M: {root: {Sleep: {msec: 5}}}}"));
    assert!(check("trees: {M: {root: {Sleep: {msec: \"{t}\"}}}}"));
    assert!(check("trees: {M: {root: AlwaysSuccess}}"));
    assert!(
        !check("trees: {M: {root: {Sequnce: {children: []}}}}"),
        "misspelt kind"
    );
    assert!(
        !check("trees: {M: {root: {Sleep: {msec: fast}}}}"),
        "wrong port type"
    );
    assert!(
        !check("trees: {M: {root: {Sleep: {msecs: 5}}}}"),
        "misspelt port"
    );
    assert!(
        !check("trees: {M: {root: {Sleep: {}}}}"),
        "missing required port"
    );
    assert!(
        !check("trees: {M: {rot: AlwaysSuccess}}"),
        "misspelt tree field"
    );
    // Port constraints, declared by the primitives.
    assert!(check(
        "trees: {M: {root: {Grasp: {arm: right, width: 0, force: 40}}}}"
    ));
    assert!(
        !check("trees: {M: {root: {Grasp: {arm: middle}}}}"),
        "arm not one_of"
    );
    assert!(
        !check("trees: {M: {root: {Grasp: {width: -1}}}}"),
        "negative width"
    );
    assert!(
        !check("trees: {M: {root: {ContactHold: {force: 1e308}}}}"),
        "force too large"
    );
    assert!(
        !check("trees: {M: {root: {Insert: {approach_speed: 1e308}}}}"),
        "approach speed too large"
    );
    assert!(
        !check("trees: {M: {root: {Approach: {speed: -0.1}}}}"),
        "negative speed"
    );
    assert!(
        !check("trees: {M: {root: {Approach: {tolerance: -0.001}}}}"),
        "negative tolerance"
    );
    assert!(
        !check("trees: {M: {root: {Extract: {axis: [0, 0, 0]}}}}"),
        "zero axis"
    );
    assert!(check("trees: {M: {root: {Extract: {axis: [0, 0, 1]}}}}"));
    assert!(
        check("trees: {M: {root: {Extract: {speed: \"{s}\"}}}}"),
        "a key is checked at run time"
    );
    assert!(
        !check("trees: {M: {ports: {x: {type: poze}}, root: AlwaysSuccess}}"),
        "misspelt port type"
    );
    assert!(check(
        "trees: {M: {ports: {x: {type: pose}}, root: AlwaysSuccess}}"
    ));
}

/// The repros: each is refused at load, exit 2, located at the value.
#[test]
fn out_of_range_literals_exit_2_located_at_the_value() {
    let dir = std::env::temp_dir().join(format!("bt-run-constraints-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (kind, port, value) in [
        ("ContactHold", "force", "1e308"),
        ("ContactHold", "approach_speed", "1e308"),
        ("Grasp", "width", "-1"),
        ("Release", "width", "-1"),
        ("Insert", "axis", "[0, 0, 0]"),
        ("SlideExplore", "approach_speed", "1e308"),
        ("Approach", "tolerance", "-0.001"),
        ("Extract", "speed", "0.5"),
        ("Grasp", "arm", "middle"),
    ] {
        let f = dir.join(format!("{kind}-{port}.yaml"));
        std::fs::write(
            &f,
            format!("trees:\n  Main:\n    root:\n      {kind}:\n        {port}: {value}\n"),
        )
        .unwrap();
        let out = bt_run().arg(&f).arg("--validate").output().expect("bt-run");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{kind}.{port}: {err}");
        let col = 8 + port.len() + 3;
        assert!(
            err.contains(&format!("{}:5:{col}", f.display())),
            "{kind}.{port}: {err}"
        );
        assert!(
            err.contains(&format!("port `{port}`")),
            "{kind}.{port}: {err}"
        );
    }
}

#[test]
fn committed_cell_schema_matches_and_cell_files_validate() {
    let out = bt_run().arg("--cell-schema").output().expect("bt-run runs");
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).expect("utf-8");
    let path = root().join("schemas/cell.schema.json");
    if std::env::var_os("UPDATE_SCHEMAS").is_some() {
        std::fs::write(&path, &generated).expect("write schema");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "schemas/cell.schema.json is out of date: run `UPDATE_SCHEMAS=1 cargo test -p bt-run --test trees`"
    );
    let schema: serde_json::Value = serde_json::from_str(&generated).expect("schema is JSON");
    let validator = jsonschema::draft7::new(&schema).expect("schema compiles");
    // trees/cells and its folders (variation/: the robustness table's rows).
    let mut cells = Vec::new();
    let mut dirs = vec![(
        root().join("trees/cells"),
        "../../schemas/cell.schema.json".to_string(),
    )];
    while let Some((dir, schema_path)) = dirs.pop() {
        for e in std::fs::read_dir(&dir).expect("trees/cells exists") {
            let f = e.expect("entry").path();
            if f.is_dir() {
                dirs.push((f, format!("../{schema_path}")));
            } else {
                cells.push((f, schema_path.clone()));
            }
        }
    }
    let mut n = 0;
    for (f, schema_path) in cells {
        let text = std::fs::read_to_string(&f).expect("read cell");
        assert_eq!(
            text.lines().next().unwrap_or(""),
            format!("# yaml-language-server: $schema={schema_path}"),
            "{}",
            f.display()
        );
        let doc: serde_json::Value = serde_yaml_ng::from_str(&text).expect("cell is YAML");
        let errors: Vec<String> = validator.iter_errors(&doc).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {}", f.display(), errors.join("; "));
        let out = bt_run()
            .args(["trees/examples/try_catch.yaml", "--validate", "--cell"])
            .arg(&f)
            .current_dir(root())
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        n += 1;
    }
    assert!(n >= 30, "{n} cell files");
    let bad = validator
        .is_valid(&serde_json::json!({"name": "x", "devices": {"left": {"arm": "teleport"}}}));
    assert!(!bad, "an unknown driver must not validate");
}

#[test]
fn the_paper_task_validates_against_the_real_cell_without_connecting() {
    // `--validate` only parses the cell file: the placeholder addresses are never contacted.
    let out = bt_run()
        .args([
            "trees/pin_insertion.yaml",
            "--validate",
            "--cell",
            "trees/cells/paper_real.yaml",
        ])
        .current_dir(root())
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("valid"), "{stderr}");
    assert!(
        !stderr.contains("Net F/T at"),
        "nothing connected: {stderr}"
    );
}

#[test]
fn a_misspelt_backend_or_a_bad_address_is_refused_with_a_location() {
    let dir = std::env::temp_dir().join(format!("bt-run-cells-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    for (name, text, line, want) in [
        (
            "misspelt.yaml",
            "name: x\ndevices:\n  left:\n    arm: mock\n    ft: {netf: {address: 127.0.0.1}}\n",
            5,
            "unknown variant `netf`",
        ),
        (
            "address.yaml",
            "name: x\ndevices:\n  left:\n    arm: mock\n    ft: {netft: {address: 127.0.0.300}}\n",
            5,
            "invalid IP address",
        ),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        let out = bt_run()
            .args(["trees/examples/try_catch.yaml", "--validate", "--cell"])
            .arg(&p)
            .current_dir(root())
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("{}:{line}:", p.display())) && stderr.contains(want),
            "{stderr}"
        );
    }
}
