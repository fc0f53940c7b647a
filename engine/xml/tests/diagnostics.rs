//! Every mistake in an XML tree is an error at its element or attribute (`file:line:col`),
//! rendered like the YAML loader's, with did-you-mean and the nearest equivalent.

use bt_core::{Literal, Registry};
use bt_yaml::Diagnostic;
use std::path::PathBuf;

fn errors(xml: &str) -> Vec<Diagnostic> {
    match bt_xml::load_str(xml, "t.xml", &Registry::with_builtins()) {
        Ok(_) => panic!("loaded:\n{xml}"),
        Err(d) => d,
    }
}

/// The one error of a file, and its rendering.
fn one(xml: &str) -> (Diagnostic, String) {
    let d = errors(xml);
    let errs: Vec<&Diagnostic> = d.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errs.len(), 1, "{}", bt_yaml::render(&d));
    (errs[0].clone(), errs[0].to_string())
}

fn tree(body: &str) -> String {
    format!(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n{body}\n  </BehaviorTree>\n</root>\n"
    )
}

#[test]
fn a_misspelt_kind_is_located_at_the_element_with_did_you_mean() {
    let (d, text) = one(&tree(
        "    <Sequnce>\n      <AlwaysSuccess/>\n    </Sequnce>",
    ));
    assert_eq!((d.line, d.col), (3, 6), "{text}");
    assert!(text.contains("unknown node kind `Sequnce`"), "{text}");
    assert!(text.contains("did you mean `Sequence`?"), "{text}");
    assert!(
        text.contains("  |      ^^^^^^^\n"),
        "the caret underlines the name:\n{text}"
    );
}

#[test]
fn a_misspelt_port_is_located_at_the_attribute_name_and_a_bad_value_at_the_value() {
    let (d, text) = one(&tree("    <Sleep mesc=\"10\"/>"));
    assert_eq!((d.line, d.col), (3, 12), "{text}");
    assert!(text.contains("did you mean `msec`?"), "{text}");
    let (d, text) = one(&tree(
        "    <Timeout msec=\"soon\"><AlwaysSuccess/></Timeout>",
    ));
    assert_eq!((d.line, d.col), (3, 20), "{text}");
    assert!(text.contains("expected an int"), "{text}");
    assert!(text.contains("^^^^\n"), "{text}");
}

#[test]
fn btcpp_nodes_we_lack_name_the_section_and_the_nearest_equivalent() {
    for (node, section, nearest) in [
        (
            "<SequenceStar><AlwaysSuccess/></SequenceStar>",
            "v3",
            "SequenceWithMemory",
        ),
        ("<SubTreePlus ID=\"T\"/>", "v3", "_autoremap"),
    ] {
        let (d, text) = one(&tree(&format!("    {node}")));
        assert_eq!(d.line, 3, "{text}");
        if section.starts_with('§') {
            assert!(
                text.contains(&format!("not supported yet: issue 11 {section}")),
                "{text}"
            );
        } else {
            assert!(text.contains("BT.CPP v3 name"), "{text}");
        }
        assert!(
            text.contains("the nearest here:") && text.contains(nearest),
            "{text}"
        );
    }
}

#[test]
fn post_condition_hooks_map_to_ours_and_a_bad_script_is_located_in_the_attribute() {
    let xml = tree(
        "    <Sequence>\n      <Script code=\"n := 0\"/>\n      <AlwaysSuccess _onSuccess=\"n += 1\" _onFailure=\"n -= 1\" _post=\"n *= 2\" _onHalted=\"n = 0\"/>\n    </Sequence>",
    );
    let loaded = bt_xml::load_str(&xml, "t.xml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    use bt_core::GuardKind as G;
    assert_eq!(
        loaded.library.trees[0].root.children[1].guards,
        vec![
            (G::OnSuccess, "{n} += 1".into()),
            (G::OnFailure, "{n} -= 1".into()),
            (G::Post, "{n} *= 2".into()),
            (G::OnHalted, "{n} = 0".into())
        ]
    );
    // `    <AlwaysSuccess _onSuccess="n += ` : the caret is at the missing operand.
    let (d, text) = one(&tree(
        "    <Sequence>\n      <Script code=\"n := 0\"/>\n      <AlwaysSuccess _onSuccess=\"n += \"/>\n    </Sequence>",
    ));
    assert_eq!(d.line, 5, "{text}");
    assert!(d.col > 33, "{text}");
    // A hook assigning to a key nothing in the tree uses is located too.
    let (d, text) = one(&tree("    <AlwaysSuccess _post=\"missing = 1\"/>"));
    assert_eq!(d.line, 3, "{text}");
    assert!(text.contains("missing"), "{text}");
}

#[test]
fn guards_map_to_ours_and_a_bare_name_is_an_entry_as_in_btcpp() {
    let xml = tree(
        "    <Sequence>\n      <AlwaysSuccess name=\"a\" _skipIf=\"{skip}\" _while=\"{go} == true\"/>\n      <AlwaysFailure _successIf=\"n &gt;= 2\" _failureIf=\"!ok\"/>\n    </Sequence>",
    );
    let loaded = bt_xml::load_str(&xml, "t.xml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let root = &loaded.library.trees[0].root;
    use bt_core::GuardKind as G;
    assert_eq!(
        root.children[0].guards,
        vec![
            (G::SkipIf, "{skip}".into()),
            (G::While, "{go} == true".into())
        ]
    );
    // BT.CPP's bare names are entries, also ones nothing else in the tree uses.
    assert_eq!(
        root.children[1].guards,
        vec![
            (G::SuccessIf, "{n} >= 2".into()),
            (G::FailureIf, "!{ok}".into())
        ]
    );
    // The caret goes to the expression inside the value, past the braces the reader inserted
    // (unless an entity comes before it).
    let (d, text) = one(&tree("    <AlwaysSuccess _skipIf=\"a == 1 || 1 + true\"/>"));
    assert_eq!((d.line, d.col), (3, 39), "{text}"); // at `1 + true`
    let (d, text) = one(&tree(
        "    <AlwaysSuccess _skipIf=\"a &gt; 1 || 1 + true\"/>",
    ));
    assert_eq!((d.line, d.col), (3, 29), "{text}");
    // BT.CPP's form: a bare name is the entry a Script creates.
    let xml = tree(
        "    <Sequence>\n      <Script code=\"door_open := false\"/>\n      <AlwaysFailure _skipIf=\"door_open == false\"/>\n    </Sequence>",
    );
    let mut loaded = bt_xml::load_str(&xml, "t.xml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = bt_core::Recorder::default();
    assert_eq!(
        loaded.tree.tick(std::time::Duration::ZERO, &mut rec),
        bt_core::Status::Success
    );
    let (_, text) = one(&tree("    <AlwaysSuccess _skipIf=\"x := 1\"/>"));
    assert!(text.contains("a condition cannot assign"), "{text}");
    // Our YAML's bare string against a key would mean an entry in BT.CPP: refused.
    let (_, text) = one(&tree("    <AlwaysSuccess _skipIf=\"{mode} == insert\"/>"));
    assert!(text.contains("write `{mode} == {insert}`"), "{text}");
}

#[test]
fn btcpp_forms_load_as_our_definitions() {
    let xml = r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="main">
      <Action ID="SetBlackboard" output_key="n" value="3"/>
      <Control ID="Fallback"><Condition ID="AlwaysFailure"/><AlwaysSuccess/></Control>
      <Decorator ID="Inverter"><AlwaysFailure/></Decorator>
      <RetryUntilSuccessful num_attempts="2"><AlwaysSuccess/></RetryUntilSuccessful>
      <Parallel success_count="1" failure_count="-1"><AlwaysSuccess/><AlwaysSuccess/></Parallel>
      <SubTree ID="Count" n="{=}" label="hello" _autoremap="false"/>
      <SubTree ID="Count" n="{n}" label="5"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Count">
    <Repeat num_cycles="{n}"><AlwaysSuccess/></Repeat>
  </BehaviorTree>
  <TreeNodesModel>
    <SubTree ID="Count">
      <input_port name="n" type="int">how many times</input_port>
      <input_port name="label" type="std::string" default="x"/>
    </SubTree>
    <Action ID="Whatever"><input_port name="p"/></Action>
  </TreeNodesModel>
</root>"#;
    let loaded = bt_xml::load_str(xml, "t.xml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert!(
        loaded.warnings.is_empty(),
        "{}",
        bt_yaml::render(&loaded.warnings)
    );
    let lib = &loaded.library;
    assert_eq!(lib.main, "Main");
    let main = &lib.get("Main").expect("Main").root;
    let kinds: Vec<&str> = main.children.iter().map(|c| c.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "SetBlackboard",
            "Fallback",
            "Inverter",
            "RetryUntilSuccessful",
            "Parallel",
            "SubTree",
            "SubTree"
        ]
    );
    let s = |v: &str| Literal::Str(v.into());
    // BT.CPP's bare entry name is our `{n}`; the value is typed (an int here, not BT.CPP's string).
    assert_eq!(
        main.children[0].ports,
        vec![
            ("output_key".into(), s("{n}")),
            ("value".into(), Literal::Int(3))
        ]
    );
    assert_eq!(
        main.children[4].ports[1],
        ("failure_count".into(), Literal::Int(-1))
    );
    assert_eq!(
        main.children[5].ports,
        vec![
            ("tree".into(), s("Count")),
            ("n".into(), s("{=}")),
            ("label".into(), s("hello")),
            ("autoremap".into(), Literal::Bool(false)),
        ]
    );
    // The model types the remapping: `label` is a string, so "5" stays text.
    assert_eq!(main.children[6].ports[2], ("label".into(), s("5")));
    let count = lib.get("Count").expect("Count");
    let ports = count.ports.as_ref().expect("declared by the model");
    assert_eq!(ports[0].name, "n");
    assert_eq!(ports[0].doc, "how many times");
    assert!(ports[0].is_required());
    assert_eq!(ports[1].default, bt_core::PortDefault::Literal(s("x")));
}

#[test]
fn file_level_mistakes_are_located() {
    let (d, text) = one(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Mian\">\n  <BehaviorTree ID=\"Main\"><AlwaysSuccess/></BehaviorTree>\n</root>",
    );
    assert_eq!((d.line, d.col), (1, 46), "{text}");
    assert!(text.contains("did you mean `Main`?"), "{text}");
    let (d, text) = one(
        "<root BTCPP_format=\"3\">\n  <BehaviorTree ID=\"Main\"><AlwaysSuccess/></BehaviorTree>\n</root>",
    );
    assert_eq!((d.line, d.col), (1, 21), "{text}");
    let (d, text) = one(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n  <BehaviorTree ID=\"B\"><AlwaysSuccess/></BehaviorTree>\n</root>",
    );
    assert_eq!(d.line, 1, "{text}");
    assert!(
        text.contains("say which one runs") && text.contains("main_tree_to_execute"),
        "{text}"
    );
    let (d, text) = one(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n  <BehaviorTree ID=\"A\"><AlwaysFailure/></BehaviorTree>\n</root>",
    );
    assert_eq!((d.line, d.col), (3, 21), "{text}");
    assert!(
        text.contains("defined twice") && text.contains("t.xml:2:21"),
        "{text}"
    );
    let (d, text) = one(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"A\"><AlwaysSuccess/><AlwaysSuccess/></BehaviorTree>\n</root>",
    );
    assert_eq!((d.line, d.col), (2, 4), "{text}");
    assert!(text.contains("exactly one root node, found 2"), "{text}");
    let (d, text) = one("<tree/>");
    assert_eq!((d.line, d.col), (1, 2), "{text}");
    let (d, text) = one(
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"A\">\n    <Sequence>\n  </BehaviorTree>\n</root>",
    );
    assert_eq!((d.line, d.col), (4, 3), "{text}");
    assert!(text.starts_with("error: malformed XML:"), "{text}");
    let (_, text) = one("<root BTCPP_format=\"4\"><!DOCTYPE x></root>");
    assert!(text.contains("malformed XML"), "{text}");
}

#[test]
fn a_missing_btcpp_format_is_a_warning_and_yaml_spellings_are_corrected() {
    let loaded = bt_xml::load_str(
        "<root><BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree></root>",
        "t.xml",
        &Registry::with_builtins(),
    )
    .expect("loads");
    assert_eq!(loaded.warnings.len(), 1);
    assert!(loaded.warnings[0].message.contains("BTCPP_format"));
    let (_, text) = one(&tree("    <AlwaysSuccess skip_if=\"{x}\"/>"));
    assert!(text.contains("in XML it is `_skipIf`"), "{text}");
    let (_, text) = one(&tree("    <AlwaysSuccess description=\"x\"/>"));
    assert!(text.contains("`_description`"), "{text}");
}

#[test]
fn errors_stop_after_fifty_and_say_how_many_more() {
    let body: String = (0..70)
        .map(|i| format!("      <Sleep name=\"s{i}\" msec=\"x\"/>\n"))
        .collect();
    let d = errors(&tree(&format!("    <Sequence>\n{body}    </Sequence>")));
    assert_eq!(d.len(), 51, "{}", bt_yaml::render(&d));
    assert!(
        d[50].message.starts_with("20 more errors not shown"),
        "{}",
        d[50].message
    );
    // Front-end errors are capped the same way.
    let body: String = (0..70)
        .map(|_| "      <Script code=\"x +\"/>\n".to_string())
        .collect();
    let d = errors(&tree(&format!("    <Sequence>\n{body}    </Sequence>")));
    assert_eq!(d.len(), 51);
}

#[test]
fn nesting_past_the_limit_is_an_error_not_a_stack_overflow() {
    let depth = 10_000;
    let xml = tree(&format!(
        "{}<AlwaysSuccess/>{}",
        "<Inverter>".repeat(depth),
        "</Inverter>".repeat(depth)
    ));
    let (_, text) = one(&xml);
    assert!(text.contains("nests deeper than"), "{text}");
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-xml-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

#[test]
fn includes_are_relative_to_the_including_file_and_cycles_are_located() {
    let dir = scratch("includes");
    std::fs::create_dir_all(dir.join("sub")).expect("sub");
    std::fs::write(
        dir.join("main.xml"),
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\n  <include path=\"sub/a.xml\"/>\n  <BehaviorTree ID=\"Main\"><SubTree ID=\"A\"/></BehaviorTree>\n</root>\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("sub/a.xml"),
        "<root BTCPP_format=\"4\">\n  <include path=\"b.xml\"/>\n  <BehaviorTree ID=\"A\"><SubTree ID=\"B\"/></BehaviorTree>\n</root>\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("sub/b.xml"),
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"B\"><AlwaysSuccess/></BehaviorTree>\n</root>\n",
    )
    .expect("write");
    let registry = Registry::with_builtins();
    let loaded = bt_xml::load_file(&dir.join("main.xml"), &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert_eq!(loaded.library.trees.len(), 3);
    // b.xml includes main.xml: a cycle, reported at the include that closes it.
    std::fs::write(
        dir.join("sub/b.xml"),
        "<root BTCPP_format=\"4\">\n  <include path=\"../main.xml\"/>\n  <BehaviorTree ID=\"B\"><AlwaysSuccess/></BehaviorTree>\n</root>\n",
    )
    .expect("write");
    let d = bt_xml::load_file(&dir.join("main.xml"), &registry).unwrap_err();
    let text = bt_yaml::render(&d);
    assert_eq!(d.len(), 1, "{text}");
    assert!(d[0].message.starts_with("include cycle: "), "{text}");
    assert!(
        d[0].file.ends_with("b.xml") && (d[0].line, d[0].col) == (2, 18),
        "{text}"
    );
    std::fs::write(
        dir.join("sub/b.xml"),
        "<root BTCPP_format=\"4\">\n  <include path=\"nope.xml\"/>\n</root>\n",
    )
    .expect("write");
    let d = bt_xml::load_file(&dir.join("main.xml"), &registry).unwrap_err();
    assert!(
        d[0].message.contains("cannot read included file"),
        "{}",
        bt_yaml::render(&d)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn precondition_reads_btcpp_statuses_and_writes_them_in_capitals() {
    let xml = tree(
        "    <Precondition if=\"1 &lt; 2\" else=\"SKIPPED\">\n      <AlwaysSuccess/>\n    </Precondition>",
    );
    let reg = Registry::with_builtins();
    let loaded =
        bt_xml::load_str(&xml, "t.xml", &reg).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let root = &loaded.library.trees[0].root;
    assert_eq!(root.kind, "Precondition");
    assert!(
        root.ports
            .contains(&("else".into(), bt_core::Literal::Str("skipped".into()))),
        "{:?}",
        root.ports
    );
    let out = bt_xml::library_to_xml(&loaded.library, &reg, "t").expect("writes");
    assert!(out.contains("else=\"SKIPPED\""), "{out}");
    assert!(out.contains("if=\"1 &lt; 2\""), "{out}");
    let (d, text) = one(&tree(
        "    <Precondition if=\"true\" else=\"MAYBE\"><AlwaysSuccess/></Precondition>",
    ));
    assert_eq!(d.line, 3, "{text}");
    assert!(text.contains("`else: maybe` is not a status"), "{text}");
}
