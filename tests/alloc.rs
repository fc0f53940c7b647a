//! No allocation in the steady-state tick (DESIGN.md invariant 8), measured with a counting
//! global allocator that counts only on the thread that asks for it.

use bt_core::{NullSink, Status, Tree};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;
use workspace_tests::{build, wide_reactive, wide_sequence};

struct Counting;

/// This thread's count: the tests run in parallel, and one test's allocations must not show in
/// another's window.
fn allocs() -> u64 {
    COUNT.with(Cell::get)
}

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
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
            COUNT.with(|c| c.set(c.get() + 1));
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
    let before = allocs();
    COUNTING.with(|c| c.set(true));
    for t in 2..2 + ticks {
        let st = tree.tick(Duration::from_millis(t), &mut sink);
        assert_eq!(st, expect);
    }
    COUNTING.with(|c| c.set(false));
    (allocs() - before) as f64 / ticks as f64
}

#[test]
fn counting_allocator_counts() {
    COUNTING.with(|c| c.set(true));
    let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(4));
    COUNTING.with(|c| c.set(false));
    drop(v);
    assert!(allocs() >= 1);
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

/// Scripts and script guards over numbers, bools, vec3s and poses evaluate without allocating
/// (strings are shared; only `..` and string `+` would allocate).
#[test]
fn scripts_over_numbers_and_poses_do_not_allocate() {
    let text = r#"
trees:
  Main:
    ports:
      err: {type: float, default: 0.002}
      n: {type: int, default: 0}
    root:
      Sequence:
        children:
          - Script: {code: "n += 1; window := 2 * err + 0.003; start := pose(-(err + 0.0015), 0, 0, 0, 0, 0); off := vec3(1, 2, 3) * window"}
          - ScriptCondition: {code: "window > 0.005 && start.x < 0 && off.z > 0 && (n & 1) >= 0"}
          - AlwaysSuccess: {skip_if: "n < 0 || window == 0.0", while: "n > 0 ? true : false"}
"#;
    let mut tree = bt_yaml::load_str(text, "t.yaml", &bt_core::Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)))
        .tree;
    assert_eq!(allocs_per_tick(&mut tree, 200, Status::Success), 0.0);
}

#[test]
fn halting_and_restarting_does_not_allocate() {
    let mut tree = build(wide_reactive(100));
    let mut sink = NullSink;
    tree.tick(Duration::ZERO, &mut sink);
    let before = allocs();
    COUNTING.with(|c| c.set(true));
    for t in 1..50 {
        tree.halt(Duration::from_millis(t), &mut sink);
        tree.tick(Duration::from_millis(t), &mut sink);
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(allocs() - before, 0);
}

/// Notes whether a tick changed any node's status or logged: a tick that did neither is
/// steady state. Allocates nothing itself.
#[derive(Default)]
struct Steady {
    changed: bool,
}

impl bt_core::EventSink for Steady {
    fn on_event(&mut self, e: &bt_core::Event<'_>) {
        if matches!(
            e.kind,
            bt_core::EventKind::Status { .. } | bt_core::EventKind::Log { .. }
        ) {
            self.changed = true;
        }
    }
    fn mask(&self) -> bt_core::EventMask {
        bt_core::EventMask {
            status: true,
            log: true,
            ..bt_core::EventMask::NONE
        }
    }
}

/// The product's tick, not only the built-ins': `trees/pin_insertion.yaml` with the standard
/// primitives through the C ABI on the simulated cell. Every steady-state tick (no node
/// started, finished or logged, no device command issued) and the 1 kHz force-loop steps
/// after it allocate nothing.
/// The simulator's own step (the world) is not counted: on a real cell it is the hardware.
/// The cell's collision model is installed, so the force steps include its live check.
#[test]
fn the_pin_insertions_steady_ticks_and_force_steps_do_not_allocate() {
    use bt_host::{SafetyLimits, SharedCell, World, lock_cell};
    use std::sync::{Arc, Mutex};
    let sim = driver_sim::SimCell::paper(1);
    let mut cell = cell_assembly::cell_from_sim(&sim);
    cell.set_limits(SafetyLimits {
        max_force: 30.0,
        max_torque: 2.0,
    });
    // The collision model, as `bt-run` installs it: its live check runs in the force steps.
    let bases = [
        cell.arm_base_pose("left").expect("left"),
        cell.arm_base_pose("right").expect("right"),
    ];
    let guard = cell_assembly::guard::CellGuard::new(
        &cell_assembly::guard::CollisionConfig::default(),
        bases,
        &arm_kinematics::ToolStack::lab_default(),
        0.001,
    )
    .expect("the paper cell's collision model");
    cell.set_guard(Arc::new(guard));
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let registry = workspace_tests::standard_registry(&shared);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../trees/pin_insertion.yaml");
    let mut tree = bt_yaml::load_file(&path, &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)))
        .tree;
    let mut world = sim.clone();
    let (mut steady, mut allocating) = (0u64, Vec::new());
    let mut status = Status::Running;
    for tick in 0..20_000u64 {
        let now = World::now(&world);
        let mut sink = Steady::default();
        let commands = lock_cell(&shared).commands_issued();
        let before = allocs();
        COUNTING.with(|c| c.set(true));
        status = tree.tick(now, &mut sink);
        COUNTING.with(|c| c.set(false));
        let in_tick = allocs() - before;
        let mut n = in_tick;
        if status != Status::Running {
            break;
        }
        for _ in 0..10 {
            World::advance(&mut world, Duration::from_millis(1));
            let t = World::now(&world);
            let before = allocs();
            COUNTING.with(|c| c.set(true));
            lock_cell(&shared).step(t);
            COUNTING.with(|c| c.set(false));
            n += allocs() - before;
        }
        // A tick that issued a device command is an event too (a primitive's next phase).
        let commanded = lock_cell(&shared).commands_issued() != commands;
        if !sink.changed && !commanded {
            steady += 1;
            if n > 0 {
                allocating.push((tick, now, in_tick, n - in_tick));
            }
        }
    }
    assert_eq!(status, Status::Success, "the task itself must complete");
    assert!(steady > 1000, "only {steady} steady ticks");
    assert!(
        allocating.is_empty(),
        "{} of {steady} steady ticks allocated; the first (tick, time, in the tick, in the 10 force steps): {:?}",
        allocating.len(),
        &allocating[..allocating.len().min(10)]
    );
}
