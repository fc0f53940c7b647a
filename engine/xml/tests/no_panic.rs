//! Nothing a user writes may panic the XML loader: generated BT.CPP-style documents, plausible
//! and mangled, each either loads (and then ticks and halts) or gives located diagnostics.

use bt_core::Registry;
use proptest::prelude::*;

const KINDS: &[&str] = &[
    "Sequence",
    "Fallback",
    "ReactiveSequence",
    "Parallel",
    "Inverter",
    "Repeat",
    "Timeout",
    "Delay",
    "Switch",
    "TryCatch",
    "SubTree",
    "AlwaysSuccess",
    "Sleep",
    "Scripted",
    "Check",
    "SetBlackboard",
    "IfThenElse",
    "RunOnce",
    "Script",
    "Switch3",
    "Action",
    "Control",
    "Sequnce",
    "BehaviorTree",
    "include",
];
const ATTRIBUTES: &[&str] = &[
    "name",
    "ID",
    "msec",
    "delay_msec",
    "num_cycles",
    "statuses",
    "expr",
    "variable",
    "cases",
    "_skipIf",
    "_while",
    "_onSuccess",
    "_autoremap",
    "_description",
    "_taxonomy",
    "value",
    "output_key",
    "success_count",
    "tree",
    "path",
    "bogus",
];
const VALUES: &[&str] = &[
    "5",
    "-1",
    "1e400",
    "true",
    "{key}",
    "{=}",
    "{}",
    "{a b}",
    "running;success",
    "[running*3, failure]",
    "running*99999999999",
    "{a} &gt;= 2",
    "{a} ~ ",
    "x == 1",
    "Main",
    "Sub",
    "AlwaysSuccess",
    "[a, b]",
    "{position: [0, 0, 1]}",
    "&amp;&lt;",
    "",
    "9,11",
    "sub.xml",
];

fn element(depth: u32) -> BoxedStrategy<String> {
    let attrs = prop::collection::vec(
        (
            prop::sample::select(ATTRIBUTES),
            prop::sample::select(VALUES),
        ),
        0..4,
    )
    .prop_map(|a| {
        let mut seen = Vec::new();
        a.into_iter()
            .filter(|(k, _)| {
                // XML forbids an attribute written twice: keep the generator to valid XML.
                let fresh = !seen.contains(k);
                seen.push(*k);
                fresh
            })
            .map(|(k, v)| format!(" {k}=\"{v}\""))
            .collect::<String>()
    });
    let leaf = (prop::sample::select(KINDS), attrs.clone()).prop_map(|(k, a)| format!("<{k}{a}/>"));
    if depth == 0 {
        return leaf.boxed();
    }
    prop_oneof![
        2 => leaf,
        2 => (prop::sample::select(KINDS), attrs, prop::collection::vec(element(depth - 1), 0..4))
            .prop_map(|(k, a, cs)| format!("<{k}{a}>{}</{k}>", cs.concat())),
    ]
    .boxed()
}

/// Nodes that are mostly right (kinds with their own ports), so that many documents load and
/// the write-back check has something to check.
fn sound_element(depth: u32) -> BoxedStrategy<String> {
    let extra = prop::option::of(prop::sample::select(
        &[
            " name=\"n\"",
            " _skipIf=\"{skip}\"",
            " _while=\"{go} == true\"",
            " _successIf=\"{n} &gt;= 2\"",
            " _description=\"a &amp; b\"",
            " _taxonomy=\"9,11\"",
            " _taxonomy=\"\"",
            " msec=\"x\"",
        ][..],
    ))
    .prop_map(Option::unwrap_or_default);
    let leaf = (
        prop::sample::select(
            &[
                "<AlwaysSuccess",
                "<AlwaysFailure",
                "<Sleep msec=\"20\"",
                "<Scripted statuses=\"running;success\"",
                "<Scripted statuses=\"[running*2, failure]\"",
                "<Check expr=\"{k} == 1\"",
                "<SetBlackboard output_key=\"k\" value=\"1\"",
                "<SetBlackboard output_key=\"{s}\" value=\"'text'\"",
                "<SubTree ID=\"Sub\" key=\"{=}\"",
                "<SubTree ID=\"Sub\" _autoremap=\"true\"",
                "<Action ID=\"AlwaysSuccess\"",
            ][..],
        ),
        extra.clone(),
    )
        .prop_map(|(open, x)| format!("{open}{x}/>"));
    if depth == 0 {
        return leaf.boxed();
    }
    let one = prop::sample::select(
        &[
            "Inverter",
            "ForceSuccess",
            "RunOnce",
            "Repeat num_cycles=\"2\"",
            "Timeout msec=\"30\"",
            "Delay delay_msec=\"10\"",
        ][..],
    );
    let many = prop::sample::select(
        &[
            "Sequence",
            "Fallback",
            "ReactiveSequence",
            "ReactiveFallback",
            "SequenceWithMemory",
            "Parallel success_count=\"1\"",
            "Switch variable=\"{m}\" cases=\"[a, 'b c']\"",
        ][..],
    );
    prop_oneof![
        2 => leaf,
        1 => (one, extra.clone(), sound_element(depth - 1)).prop_map(|(k, x, c)| {
            let tag = k.split(' ').next().unwrap_or(k);
            format!("<{k}{x}>{c}</{tag}>")
        }),
        2 => (many, extra, prop::collection::vec(sound_element(depth - 1), 1..4)).prop_map(|(k, x, cs)| {
            let tag = k.split(' ').next().unwrap_or(k);
            format!("<{k}{x}>{}</{tag}>", cs.concat())
        }),
    ]
    .boxed()
}

fn document() -> impl Strategy<Value = String> {
    let node = prop_oneof![1 => element(3), 3 => sound_element(3)];
    (
        prop::collection::vec(
            (prop::sample::select(&["Main", "Sub", "A"][..]), node),
            1..3,
        ),
        prop::option::of(prop::sample::select(&["Main", "Sub", "Nope"][..])),
        any::<bool>(),
    )
        .prop_map(|(trees, main, model)| {
            let mut s = String::from("<root BTCPP_format=\"4\"");
            if let Some(m) = main {
                s.push_str(&format!(" main_tree_to_execute=\"{m}\""));
            }
            s.push_str(">\n");
            for (id, root) in trees {
                s.push_str(&format!("  <BehaviorTree ID=\"{id}\">{root}</BehaviorTree>\n"));
            }
            if model {
                s.push_str("  <TreeNodesModel><SubTree ID=\"Sub\"><input_port name=\"key\" type=\"int\" default=\"3\"/><output_port name=\"who\" type=\"strng\"/></SubTree></TreeNodesModel>\n");
            }
            s.push_str("</root>\n");
            s
        })
}

/// A document with a few characters deleted, inserted or replaced.
fn mangled() -> impl Strategy<Value = String> {
    (
        document(),
        prop::collection::vec(
            (
                any::<prop::sample::Index>(),
                0u8..3,
                prop::sample::select(&['<', '>', '/', '"', '=', '&', ' ', '{', ';', '\0', 'é'][..]),
            ),
            1..4,
        ),
    )
        .prop_map(|(doc, edits)| {
            let mut chars: Vec<char> = doc.chars().collect();
            for (idx, op, c) in edits {
                if chars.is_empty() {
                    break;
                }
                let i = idx.index(chars.len());
                match op {
                    0 => {
                        chars.remove(i);
                    }
                    1 => chars.insert(i, c),
                    _ => chars[i] = c,
                }
            }
            chars.into_iter().collect()
        })
}

fn check(text: &str) {
    let registry = Registry::with_builtins();
    match bt_xml::load_str(text, "fuzz.xml", &registry) {
        Ok(mut loaded) => {
            let mut rec = bt_core::Recorder::default();
            for t in 0..30u64 {
                loaded
                    .tree
                    .tick(std::time::Duration::from_millis(t * 10), &mut rec);
            }
            loaded
                .tree
                .halt(std::time::Duration::from_millis(300), &mut rec);
            // What loads also converts: written out, it reads back.
            let xml = bt_xml::library_to_xml(&loaded.library, &registry, "")
                .unwrap_or_else(|e| panic!("cannot write back: {e}\n{text}"));
            if let Err(d) = bt_xml::load_str(&xml, "back.xml", &registry) {
                panic!(
                    "written back, it does not load:\n{}\n{xml}\nfrom:\n{text}",
                    bt_yaml::render(&d)
                );
            }
        }
        Err(diags) => {
            assert!(!diags.is_empty());
            for d in &diags {
                assert!(!d.message.is_empty(), "empty message for:\n{text}");
                let _ = d.to_string();
            }
        }
    }
}

proptest! {
    // A fixed seed: CI must be repeatable; the fuzz targets and fuzz_trees explore further.
    #![proptest_config(ProptestConfig { cases: 3_000, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0001), ..ProptestConfig::default() })]

    #[test]
    fn plausible_trees_never_panic(text in document()) {
        check(&text);
    }

    #[test]
    fn mangled_trees_never_panic(text in mangled()) {
        check(&text);
    }
}
