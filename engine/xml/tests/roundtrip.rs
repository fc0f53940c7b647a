//! YAML → XML → YAML gives the same tree definitions, on every conformance case (the trees
//! of `trees/`, which need the standard primitives, are checked by bt-run's tests).

mod common;

use bt_core::Registry;
use common::{case_tree, comparable};
use std::path::{Path, PathBuf};

fn cases(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("conformance dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            cases(&p, out);
        } else if p.extension().is_some_and(|x| x == "yaml") {
            out.push(p);
        }
    }
}

#[test]
fn every_conformance_case_survives_yaml_to_xml_to_yaml() {
    let registry = Registry::with_builtins();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/conformance");
    let mut files = Vec::new();
    cases(&root, &mut files);
    files.sort();
    assert!(files.len() > 50, "found only {} cases", files.len());
    let scratch = std::env::temp_dir().join(format!("bt-xml-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    let mut failures = Vec::new();
    let mut converted = 0;
    for f in &files {
        let name = f.display().to_string();
        let text = std::fs::read_to_string(f).expect("read case");
        let yaml = match bt_yaml::load_str(case_tree(&text), &name, &registry) {
            Ok(l) => l.library,
            // Cases that pin a load error have no tree to convert.
            Err(_) => continue,
        };
        converted += 1;
        let xml = bt_xml::library_to_xml(&yaml, &registry, "round trip")
            .unwrap_or_else(|e| panic!("{name}: cannot write XML: {e}"));
        let from_xml = match bt_xml::load_str(&xml, &format!("{name}.xml"), &registry) {
            Ok(l) => l.library,
            Err(d) => {
                failures.push(format!(
                    "{name}: the XML does not load:\n{}\n{xml}",
                    bt_yaml::render(&d)
                ));
                continue;
            }
        };
        if comparable(&from_xml) != comparable(&yaml) {
            failures.push(format!(
                "{name}: XML reads back differently\n{xml}\n{:#?}\n{:#?}",
                comparable(&yaml),
                comparable(&from_xml)
            ));
            continue;
        }
        // And back to YAML, through a file (read_library is the export path).
        let back = bt_yaml::library_to_yaml(&from_xml, &registry, "round trip");
        let p = scratch.join("back.yaml");
        std::fs::write(&p, &back).expect("write yaml");
        match bt_yaml::read_library(&p, &registry) {
            Ok(lib) if comparable(&lib) == comparable(&yaml) => {}
            Ok(lib) => failures.push(format!(
                "{name}: YAML reads back differently\n{back}\n{:#?}",
                comparable(&lib)
            )),
            Err(d) => failures.push(format!(
                "{name}: the YAML does not load:\n{}\n{back}",
                bt_yaml::render(&d)
            )),
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(
        converted + 5 >= files.len(),
        "only {converted} of {} cases load",
        files.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n\n")
    );
}
