//! Nothing a user writes may panic the loader: 10,000 generated documents, from plausible trees
//! with mistakes to mangled text, each either loads or gives located diagnostics.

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
    "Sequnce",
    "sleep",
    "",
    "Main",
];
const FIELDS: &[&str] = &[
    "name",
    "children",
    "child",
    "msec",
    "num_cycles",
    "statuses",
    "expr",
    "tree",
    "variable",
    "cases",
    "skip_if",
    "while",
    "taxonomy",
    "value",
    "output_key",
    "success_count",
    "autoremap",
    "description",
    "bogus",
];

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("5".to_string()),
        Just("-1".to_string()),
        Just("1e400".to_string()),
        Just("true".to_string()),
        Just("\"{key}\"".to_string()),
        Just("\"{}\"".to_string()),
        Just("[running, success]".to_string()),
        Just("[running*3, failure]".to_string()),
        Just("[running*99999999999, success]".to_string()),
        Just("\"{a} >= 2\"".to_string()),
        Just("\"{a} ~ \"".to_string()),
        Just("Main".to_string()),
        Just("~".to_string()),
        Just("[1, 2, 3]".to_string()),
        Just("{position: [0, 0, 1], rpy: [0, 0, 0]}".to_string()),
        Just("!tag x".to_string()),
        "[a-z{}\\[\\]:, ]{0,12}".prop_map(|s| format!("\"{s}\"")),
    ]
}

fn node(depth: u32) -> BoxedStrategy<String> {
    let leaf = (
        prop::sample::select(KINDS),
        prop::collection::vec((prop::sample::select(FIELDS), scalar()), 0..4),
    )
        .prop_map(|(k, fields)| {
            if fields.is_empty() {
                k.to_string()
            } else {
                let f: Vec<String> = fields.iter().map(|(n, v)| format!("{n}: {v}")).collect();
                format!("{{{k}: {{{}}}}}", f.join(", "))
            }
        });
    if depth == 0 {
        return leaf.boxed();
    }
    prop_oneof![
        3 => leaf,
        2 => (prop::sample::select(KINDS), prop::collection::vec(node(depth - 1), 0..4))
            .prop_map(|(k, cs)| format!("{{{k}: {{children: [{}]}}}}", cs.join(", "))),
        1 => (prop::sample::select(KINDS), node(depth - 1))
            .prop_map(|(k, c)| format!("{{{k}: {{child: {c}}}}}")),
    ]
    .boxed()
}

fn document() -> impl Strategy<Value = String> {
    let trees = prop::collection::vec(
        (prop::sample::select(&["Main", "Sub", "A"][..]), node(3)),
        1..3,
    );
    (
        trees,
        prop::option::of(prop::sample::select(&["Main", "Sub", "Nope"][..])),
        any::<bool>(),
    )
        .prop_map(|(trees, main, ports)| {
            let mut s = String::new();
            if let Some(m) = main {
                s.push_str(&format!("main: {m}\n"));
            }
            s.push_str("trees:\n");
            for (name, root) in trees {
                s.push_str(&format!("  {name}:\n"));
                if ports {
                    s.push_str("    ports: {key: {type: int, default: 3}, who: {type: strng}}\n");
                }
                s.push_str(&format!("    root: {root}\n"));
            }
            s
        })
}

/// A document with a few characters deleted, duplicated or replaced.
fn mangled() -> impl Strategy<Value = String> {
    (
        document(),
        prop::collection::vec(
            (
                any::<prop::sample::Index>(),
                0u8..3,
                prop::sample::select(&[':', '{', '}', '[', '-', ' ', '\n', '"', '\t'][..]),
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
    match bt_yaml::load_str(text, "fuzz.yaml", &registry) {
        Ok(mut loaded) => {
            // A tree that loads must also tick and halt without panicking.
            let mut rec = bt_core::Recorder::default();
            for t in 0..30u64 {
                loaded
                    .tree
                    .tick(std::time::Duration::from_millis(t * 10), &mut rec);
            }
            loaded
                .tree
                .halt(std::time::Duration::from_millis(300), &mut rec);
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
    #![proptest_config(ProptestConfig { cases: 5_000, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0001), ..ProptestConfig::default() })]

    #[test]
    fn plausible_trees_never_panic(text in document()) {
        check(&text);
    }

    #[test]
    fn mangled_trees_never_panic(text in mangled()) {
        check(&text);
    }
}
