//! Tick cost of 1,000-leaf trees, and heap allocations per tick.
//!
//! `cargo bench -p bt-core --bench tick`. Per-node time = the reported time / 1,000 (criterion's
//! throughput line shows nodes per second directly). See `docs/benchmarks.md`.

use bt_core::{Literal, NodeDef, NullSink, Registry, Status, Tree, TreeDef, TreeLibrary};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Counts every allocation; the bench reads it around a batch of ticks.
struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as ours.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const N: usize = 1000;

fn build(root: NodeDef) -> Tree {
    let lib = TreeLibrary {
        trees: vec![TreeDef {
            name: "Main".into(),
            ports: None,
            root,
            source: Default::default(),
        }],
        main: "Main".into(),
        enums: Vec::new(),
    };
    bt_core::build(&Registry::with_builtins(), &lib)
        .unwrap_or_else(|e| panic!("build failed: {e:?}"))
        .tree
}

fn successes(n: usize) -> impl Iterator<Item = NodeDef> {
    (0..n).map(|i| NodeDef::new("AlwaysSuccess").named(&format!("s{i}")))
}

/// (a) a Sequence of 1,000 AlwaysSuccess.
fn sequence() -> Tree {
    build(NodeDef::new("Sequence").children(successes(N)))
}

/// (b) a ReactiveSequence of 999 AlwaysSuccess and one Scripted `[running]` leaf.
fn reactive() -> Tree {
    build(
        NodeDef::new("ReactiveSequence")
            .children(successes(N - 1))
            .child(NodeDef::new("Scripted").named("run").port(
                "statuses",
                Literal::List(vec![Literal::Str("running".into())]),
            )),
    )
}

/// Heap allocations per tick over 10,000 ticks (after warm-up); asserted to be 0.
fn allocs_per_tick(name: &str, tree: &mut Tree, expect: Status) {
    let mut sink = NullSink;
    for t in 0..10 {
        assert_eq!(tree.tick(Duration::from_millis(t), &mut sink), expect);
    }
    let ticks = 10_000u64;
    let before = ALLOCS.load(Ordering::Relaxed);
    for t in 0..ticks {
        black_box(tree.tick(Duration::from_millis(10 + t), &mut sink));
    }
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    println!(
        "allocs/{name}: {} heap allocations per tick ({n} in {ticks} ticks)",
        n as f64 / ticks as f64
    );
    assert_eq!(n, 0, "{name}: the steady-state tick allocated");
}

fn bench_tick(c: &mut Criterion) {
    let mut seq = sequence();
    let mut rea = reactive();
    allocs_per_tick("sequence_1000_always_success", &mut seq, Status::Success);
    allocs_per_tick("reactive_999_success_1_running", &mut rea, Status::Running);

    let mut g = c.benchmark_group("tick");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("sequence_1000_always_success", |b| {
        let mut now = Duration::ZERO;
        b.iter(|| {
            now += Duration::from_millis(1);
            black_box(seq.tick(now, &mut NullSink))
        })
    });
    g.bench_function("reactive_999_success_1_running", |b| {
        let mut now = Duration::ZERO;
        b.iter(|| {
            now += Duration::from_millis(1);
            black_box(rea.tick(now, &mut NullSink))
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(50)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = bench_tick
}
criterion_main!(benches);
