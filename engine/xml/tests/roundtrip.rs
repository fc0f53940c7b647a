//! YAML → XML → YAML gives the same tree definitions: on every tree of `trees/` (with the
//! standard primitives registered, as bt-run does) and on every conformance case.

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

/// The built-ins and the standard primitives, as `bt-run` registers them.
fn standard_registry() -> Registry {
    let mut set = bt_host::PluginSearch::only(&[])
        .load()
        .expect("empty plugin set");
    for (table, name) in primitives_standard::tables() {
        set.add_static(table, name)
            .expect("add a standard primitive");
    }
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, None).expect("register");
    registry
}

fn tree_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("trees dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            // Cell files are not trees.
            if p.file_name().is_some_and(|n| n != "cells") {
                tree_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "yaml") {
            out.push(p);
        }
    }
}

#[test]
fn every_tree_survives_yaml_to_xml_to_yaml_with_a_model_of_each_primitive() {
    let registry = standard_registry();
    let mut files = Vec::new();
    tree_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../trees"),
        &mut files,
    );
    files.sort();
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("trees/pin_insertion.yaml")),
        "{files:?}"
    );
    assert!(files.len() >= 10, "{files:?}");
    let scratch = std::env::temp_dir().join(format!("bt-xml-trees-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch dir");
    for f in &files {
        let name = f.display().to_string();
        let yaml = bt_yaml::read_library(f, &registry)
            .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
        let xml =
            bt_xml::library_to_xml(&yaml, &registry, "").unwrap_or_else(|e| panic!("{name}: {e}"));
        let xml_path = scratch.join("t.xml");
        std::fs::write(&xml_path, &xml).expect("write xml");
        let from_xml = bt_xml::read_library(&xml_path, &registry)
            .unwrap_or_else(|d| panic!("{name}:\n{}\n{xml}", bt_yaml::render(&d)));
        assert_eq!(comparable(&from_xml), comparable(&yaml), "{name}:\n{xml}");
        // A library file (no main tree) validates in XML as in YAML, tree by tree.
        bt_xml::validate_file(&xml_path, &registry)
            .unwrap_or_else(|d| panic!("{name}:\n{}", bt_yaml::render(&d)));
        let back = bt_yaml::library_to_yaml(&from_xml, &registry, "");
        let yaml_path = scratch.join("t.yaml");
        std::fs::write(&yaml_path, &back).expect("write yaml");
        let again = bt_yaml::read_library(&yaml_path, &registry)
            .unwrap_or_else(|d| panic!("{name}:\n{}\n{back}", bt_yaml::render(&d)));
        assert_eq!(comparable(&again), comparable(&yaml), "{name}:\n{back}");
        // Every primitive used is described, with every port, for Groot2 and BT.CPP.
        for k in registry.kinds().filter(|k| k.meta.provider != "builtin") {
            if !xml.contains(&format!("<{} ", k.name)) {
                continue;
            }
            let model = format!("<Action ID=\"{}\"", k.name);
            let model = xml
                .find(&model)
                .or_else(|| xml.find(&format!("<Condition ID=\"{}\"", k.name)));
            let at = model.unwrap_or_else(|| panic!("{name}: no model of `{}`:\n{xml}", k.name));
            let body = &xml[at..at
                + xml[at..]
                    .find("</Action>")
                    .or(xml[at..].find("</Condition>"))
                    .unwrap_or(0)];
            for p in k.ports.iter() {
                assert!(
                    body.contains(&format!("name=\"{}\" type=\"{}\"", p.name, p.ty.name())),
                    "{name}: `{}` port `{}`:\n{body}",
                    k.name,
                    p.name
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn a_guard_is_written_with_bare_keys_and_quoted_words_and_reads_back_the_same() {
    let registry = Registry::with_builtins();
    let yaml = "trees:\n  Main:\n    root: {AlwaysSuccess: {skip_if: \"{mode} == insert\", while: \"!{stop}\"}}\n";
    let lib = bt_yaml::load_str(yaml, "t.yaml", &registry)
        .expect("loads")
        .library;
    let xml = bt_xml::library_to_xml(&lib, &registry, "").expect("writes");
    assert!(
        xml.contains("_skipIf=\"mode == 'insert'\" _while=\"!stop\""),
        "{xml}"
    );
    let back = bt_xml::load_str(&xml, "t.xml", &registry)
        .unwrap_or_else(|d| panic!("{}\n{xml}", bt_yaml::render(&d)))
        .library;
    assert_eq!(comparable(&back), comparable(&lib));
}

/// The same for the scripts of Check, ScriptCondition and Script, and both script nodes
/// read back as themselves.
#[test]
fn scripts_with_a_bare_word_are_written_quoted_and_read_back_the_same() {
    let registry = Registry::with_builtins();
    let yaml = "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"n := 1; label := {mode} == insert ? 'a' : 'b'\"}\n          - ScriptCondition: {code: \"{mode} != fast && n > 0\"}\n          - Check: {expr: \"{mode} == insert\"}\n";
    let lib = bt_yaml::load_str(yaml, "t.yaml", &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)))
        .library;
    let xml = bt_xml::library_to_xml(&lib, &registry, "").expect("writes");
    assert!(
        xml.contains("<Script code=\"n := 1; label := mode == 'insert' ? 'a' : 'b'\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<ScriptCondition code=\"mode != 'fast' &amp;&amp; n &gt; 0\"/>"),
        "{xml}"
    );
    assert!(xml.contains("<Check expr=\"mode == 'insert'\"/>"), "{xml}");
    let back = bt_xml::load_str(&xml, "t.xml", &registry)
        .unwrap_or_else(|d| panic!("{}\n{xml}", bt_yaml::render(&d)))
        .library;
    assert_eq!(comparable(&back), comparable(&lib));
}

/// BT.CPP's Switch2..Switch6 read as our Switch (cases `case_1`..`case_N` become the list), a
/// missing case is a located error, and our Switch of 2..6 cases is written back as SwitchN.
#[test]
fn switch_n_reads_as_switch_and_writes_back() {
    let registry = bt_core::Registry::with_builtins();
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Switch3 variable="{mode}" case_1="a" case_2="2" case_3="c">
      <AlwaysSuccess/><AlwaysFailure/><AlwaysSuccess/><AlwaysFailure/>
    </Switch3>
  </BehaviorTree>
</root>"#;
    let loaded = bt_xml::load_str(xml, "s.xml", &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let root = &loaded.library.get("Main").unwrap().root;
    assert_eq!(root.kind, "Switch");
    let cases = root
        .ports
        .iter()
        .find(|(k, _)| k == "cases")
        .map(|(_, v)| v.clone());
    // Mixed texts are all strings (our Switch takes cases of one type).
    assert_eq!(
        cases,
        Some(bt_core::Literal::List(vec![
            bt_core::Literal::Str("a".into()),
            bt_core::Literal::Str("2".into()),
            bt_core::Literal::Str("c".into()),
        ]))
    );
    let back = bt_xml::library_to_xml(&loaded.library, &registry, "").expect("writes");
    assert!(
        back.contains(r#"<Switch3 variable="{mode}" case_1="a" case_2="2" case_3="c">"#),
        "{back}"
    );
    assert!(back.contains("</Switch3>"), "{back}");
    let bad = xml.replace(r#" case_2="2""#, "");
    let d = match bt_xml::load_str(&bad, "s.xml", &registry) {
        Ok(_) => panic!("a missing case loads"),
        Err(d) => d,
    };
    let text = bt_yaml::render(&d);
    assert!(
        text.contains("`case_2` is missing") && text.contains("s.xml:3:"),
        "{text}"
    );
}
