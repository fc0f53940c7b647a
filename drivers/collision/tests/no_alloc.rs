//! `CellCollisionModel::cell_contact` allocates nothing once its scratch has grown: the host's
//! force loop runs it every few periods (invariant 9 of docs/ARCHITECTURE.md).

use arm_collision::{CellCollisionModel, FixedObject, QueryScratch, Scope};
use arm_kinematics::JointVector;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded to the system allocator with the caller's pointer and layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_live_check_allocates_nothing_and_finds_a_contact() {
    let mut cell = CellCollisionModel::paper();
    cell.add_obstacle(FixedObject::aabb(
        "wall",
        [0.20, 0.30, 0.0],
        [0.55, 0.36, 0.50],
    ))
    .expect("wall");
    let home = cell.paper_home().expect("home");
    let mut scratch = QueryScratch::default();
    let qs = [home, home];
    assert_eq!(cell.cell_contact(&qs, Scope::Guard, &mut scratch), Ok(None));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..200 {
        let mut q = home;
        q[0] += 0.001 * k as f64;
        let qs = [q, home];
        for scope in [Scope::Guard, Scope::All, Scope::ToolsMeet] {
            assert_eq!(cell.cell_contact(&qs, scope, &mut scratch), Ok(None));
        }
    }
    assert_eq!(
        ALLOCATIONS.load(Ordering::Relaxed) - before,
        0,
        "allocations"
    );
    // The left arm's tool down into the wall's middle (the open fingers straddle it; the
    // gripper's body does not): found.
    let into = cell
        .inverse_kinematics(
            0,
            &arm_kinematics::Pose::from_parts(
                nalgebra::Translation3::new(0.40, 0.33, 0.10),
                nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
            ),
            &home,
        )
        .expect("reachable");
    let hit = cell
        .cell_contact(&[into, home], Scope::Guard, &mut scratch)
        .expect("query")
        .expect("the tool is in the wall");
    assert!(
        matches!(hit.b, arm_collision::Where::Obstacle(0))
            || matches!(hit.a, arm_collision::Where::Obstacle(0)),
        "{hit:?}"
    );
    let _: JointVector = into;
}
