//! No allocation in the steady-state tick (DESIGN.md invariant 8), measured with a counting
//! global allocator that counts only on the thread that asks for it.

use bt_core::{NullSink, Status, Tree};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use workspace_tests::{build, wide_reactive, wide_sequence};

struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as ours.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations per tick over `ticks` ticks, after two warm-up ticks.
fn allocs_per_tick(tree: &mut Tree, ticks: u64, expect: Status) -> f64 {
    let mut sink = NullSink;
    for t in 0..2 {
        assert_eq!(tree.tick(Duration::from_millis(t), &mut sink), expect);
    }
    let before = ALLOCS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    for t in 2..2 + ticks {
        let st = tree.tick(Duration::from_millis(t), &mut sink);
        assert_eq!(st, expect);
    }
    COUNTING.with(|c| c.set(false));
    (ALLOCS.load(Ordering::Relaxed) - before) as f64 / ticks as f64
}

#[test]
fn counting_allocator_counts() {
    COUNTING.with(|c| c.set(true));
    let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(4));
    COUNTING.with(|c| c.set(false));
    drop(v);
    assert!(ALLOCS.load(Ordering::Relaxed) >= 1);
}

#[test]
fn sequence_of_1000_successes_does_not_allocate() {
    let mut tree = build(wide_sequence(1000));
    assert_eq!(allocs_per_tick(&mut tree, 200, Status::Success), 0.0);
}

#[test]
fn reactive_sequence_with_a_running_leaf_does_not_allocate() {
    let mut tree = build(wide_reactive(1000));
    assert_eq!(allocs_per_tick(&mut tree, 200, Status::Running), 0.0);
}

#[test]
fn halting_and_restarting_does_not_allocate() {
    let mut tree = build(wide_reactive(100));
    let mut sink = NullSink;
    tree.tick(Duration::ZERO, &mut sink);
    let before = ALLOCS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    for t in 1..50 {
        tree.halt(Duration::from_millis(t), &mut sink);
        tree.tick(Duration::from_millis(t), &mut sink);
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCS.load(Ordering::Relaxed) - before, 0);
}
