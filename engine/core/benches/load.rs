//! Time to load and validate a 1,000-node YAML tree with `bt_yaml::load_str`.
//!
//! `cargo bench -p bt-core --bench load`. See `docs/benchmarks.md`.

use bt_core::Registry;
use criterion::{Criterion, criterion_group, criterion_main};
use std::fmt::Write;
use std::hint::black_box;
use std::time::Duration;

/// A 1,000-node tree: a root Sequence of 111 groups, each a control node (cycling through
/// `controls`) with 8 nodes that have ports to check (Sleep `msec`, Scripted `statuses`, Check
/// `expr`, a Timeout decorator).
pub fn tree_yaml(controls: &[&str]) -> (String, usize) {
    let mut s = String::from("trees:\n  Main:\n    root:\n      Sequence:\n        children:\n");
    let mut nodes = 1;
    for g in 0..111 {
        let kind = controls[g % controls.len()];
        writeln!(
            s,
            "          - {kind}:\n              name: g{g}\n              children:"
        )
        .unwrap();
        nodes += 1;
        for l in 0..4 {
            writeln!(s, "                - AlwaysSuccess: {{name: a{l}}}").unwrap();
        }
        writeln!(s, "                - Sleep: {{name: s, msec: 5}}").unwrap();
        writeln!(
            s,
            "                - Check: {{name: c, expr: \"{{x{g}}} < 3\"}}"
        )
        .unwrap();
        writeln!(
            s,
            "                - Timeout: {{name: t, msec: 100, child: {{Scripted: {{name: r, statuses: [running, success]}}}}}}"
        )
        .unwrap();
        nodes += 8;
    }
    (s, nodes)
}

fn write_temp(text: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("bt-core-bench-{}.yaml", std::process::id()));
    std::fs::write(&p, text).expect("write the bench tree");
    p
}

fn bench_load(c: &mut Criterion) {
    let reg = Registry::with_builtins();
    // Clean: no diagnostics at all. Warnings: every third group is a ReactiveSequence with two
    // children that can run, so the loader emits 37 located warnings.
    let clean = tree_yaml(&["Sequence", "Fallback", "SequenceWithMemory"]);
    let warned = tree_yaml(&["Sequence", "Fallback", "ReactiveSequence"]);
    for (name, (text, nodes), warnings) in [("clean", &clean, 0), ("warnings", &warned, 37)] {
        let loaded = bt_yaml::load_str(text, "bench.yaml", &reg)
            .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
        assert_eq!(loaded.tree.len(), *nodes);
        assert_eq!(loaded.warnings.len(), warnings, "{name}");
        println!(
            "load/{name}: {nodes} nodes, {} bytes of YAML, {warnings} warnings",
            text.len()
        );
    }
    // Issue 10 §2: 400k-leaf flat lists (10 MB), timed once each (too slow for criterion's
    // loop before the fixes: 327 s and ~17 h).
    for kind in ["AlwaysSuccess", "AlwaysSucess"] {
        let mut s =
            String::from("trees:\n  Main:\n    root:\n      Sequence:\n        children:\n");
        for _ in 0..400_000 {
            writeln!(s, "          - {kind}").unwrap();
        }
        let t = std::time::Instant::now();
        let d = bt_yaml::load_str(&s, "big.yaml", &reg)
            .err()
            .unwrap_or_default();
        println!(
            "load/flat_400k_{kind}: {:.2} s, {} bytes, {} diagnostics, last: {}",
            t.elapsed().as_secs_f64(),
            s.len(),
            d.len(),
            d.last().map_or(String::new(), |d| d.message.clone())
        );
    }
    let mut g = c.benchmark_group("load");
    g.bench_function("yaml_1000_nodes", |b| {
        b.iter(|| black_box(bt_yaml::load_str(black_box(&clean.0), "bench.yaml", &reg).is_ok()))
    });
    g.bench_function("yaml_1000_nodes_37_warnings", |b| {
        b.iter(|| black_box(bt_yaml::load_str(black_box(&warned.0), "bench.yaml", &reg).is_ok()))
    });
    g.bench_function("parse_only_serde_yaml_ng", |b| {
        b.iter(|| {
            black_box(serde_yaml_ng::from_str::<serde_yaml_ng::Value>(black_box(&clean.0)).is_ok())
        })
    });
    // The core's share: flatten and validate 1,000 definitions (no YAML).
    let (lib, _) = bt_yaml::parse_library(&write_temp(&clean.0), &reg)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    g.bench_function("core_build_1000_nodes", |b| {
        b.iter(|| black_box(bt_core::build(&reg, black_box(&lib)).is_ok()))
    });
    g.bench_function("registry_with_builtins", |b| {
        b.iter(|| black_box(Registry::with_builtins()))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = bench_load
}
criterion_main!(benches);
