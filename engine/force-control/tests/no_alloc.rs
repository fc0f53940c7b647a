//! `update` does not allocate: counted with a global allocator over a full contact run.

use driver_api::{Pose, Wrench};
use force_control::*;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Count only this thread's allocations: the test harness allocates on its own threads.
    static TRACKING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if TRACKING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn update_is_allocation_free() {
    let mut c = ForceController::new(ControllerConfig::default()).unwrap();
    c.configure(
        ForceTask::force_along_z(Pose::identity(), -5.0).with_stop(StopConditions {
            force_drop: Some(ForceDrop {
                amount: DropAmount::Relative(0.9),
                reference: DropReference::Setpoint,
            }),
            timeout: Some(Duration::from_secs(10)),
            ..Default::default()
        }),
    )
    .unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    TRACKING.with(|t| t.set(true));
    let mut z: f64 = 0.0;
    for k in 1..5000u64 {
        // A spring wall 1 mm below, k = 1e4, no lag: exercises free space, contact and estimator.
        let f = (1e4 * (-0.001 - z)).max(0.0);
        let w = Wrench::new(Vector3::new(0.0, 0.0, f), Vector3::zeros());
        let mut p = Pose::identity();
        p.translation.vector.z = z;
        let out = c.update(Duration::from_millis(k), &w, &p, &Pose::identity());
        z = out.commanded_pose.translation.vector.z;
    }
    TRACKING.with(|t| t.set(false));
    let after = ALLOCS.load(Ordering::Relaxed);
    assert_eq!(
        after - before,
        0,
        "update allocated {} times",
        after - before
    );
    assert!(c.state().in_contact);
}
