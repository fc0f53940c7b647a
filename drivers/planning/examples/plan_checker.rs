//! `libplan_checker.so`: our collision model and planner behind a C ABI, so that another
//! planner (OMPL, through `bench/ompl_compare.py` and ctypes) checks states and motions exactly
//! as ours does, and ours runs in the same process on the same checker.
//!
//! `cargo build --release -p motion-planning --example plan_checker`
//! → `target/release/examples/libplan_checker.so`
//!
//! A handle is one problem of a `bt-plan-problems-v1` file (`bench_problems`). Every function
//! catches panics and reports errors as return codes (negative: [`ERR_NULL`], …), with the
//! message in [`bt_plan_last_error`]. A handle is not thread-safe: one per thread.
//!
//! Every state check of either planner goes through one counting wrapper ([`Counted`]), which
//! also adds up the time spent inside the checks, so the two planners' counts and checker times
//! are comparable one to one.
//!
//! ```c
//! uint32_t bt_plan_abi_version(void);                                  // 1
//! int32_t  bt_plan_count(const char *path, uint64_t *count);
//! int32_t  bt_plan_load(const char *path, uint64_t index, BtPlanProblem **out);
//! void     bt_plan_free(BtPlanProblem *h);
//! int64_t  bt_plan_name(const BtPlanProblem *h, char *buf, uint64_t cap);   // length
//! int32_t  bt_plan_arm(const BtPlanProblem *h);
//! int32_t  bt_plan_start(const BtPlanProblem *h, double q[6]);
//! int32_t  bt_plan_goal(const BtPlanProblem *h, double q[6]);
//! int32_t  bt_plan_limits(const BtPlanProblem *h, double lower[6], double upper[6]);
//! int32_t  bt_plan_params(const BtPlanProblem *h, double *step, double *resolution,
//!                         uint64_t *max_iterations, uint64_t *shortcut_attempts);
//! int32_t  bt_plan_is_state_valid(const BtPlanProblem *h, const double q[6]);   // 1, 0, <0
//! int32_t  bt_plan_is_motion_valid(const BtPlanProblem *h, const double a[6],
//!                                  const double b[6]);                          // 1, 0, <0
//! int32_t  bt_plan_counters(const BtPlanProblem *h, BtPlanCounters *out);
//! int32_t  bt_plan_reset_counters(const BtPlanProblem *h);
//! int32_t  bt_plan_solve(const BtPlanProblem *h, uint64_t seed, uint64_t shortcut_attempts,
//!                        BtPlanResult *out, double *path, uint64_t path_cap);  // 0, 1, <0
//! int32_t  bt_plan_noop_state(const BtPlanProblem *h, const double q[6]);       // 1
//! int32_t  bt_plan_noop_motion(const BtPlanProblem *h, const double a[6],
//!                              const double b[6]);                              // 1
//! int64_t  bt_plan_last_error(char *buf, uint64_t cap);                        // length
//! ```

// The entry points are called from C: their raw-pointer arguments are the caller's promise.
#![allow(clippy::missing_safety_doc)]

mod bench_problems;

use std::cell::{Cell, RefCell};
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use arm_kinematics::{JointLimits, JointVector};
use bench_problems::Problem;
use motion_planning::{PlannerParams, Validity, edge_free, plan, shortcut};

/// The ABI's version, [`bt_plan_abi_version`].
pub const ABI_VERSION: u32 = 1;

/// Success (or, for a check, "invalid" is 0 and "valid" 1).
pub const OK: i32 = 0;
/// `bt_plan_solve`: the planner found no path within its iterations.
pub const NO_PATH: i32 = 1;
/// A null pointer where one was needed.
pub const ERR_NULL: i32 = -1;
/// The file could not be read, parsed or built, or the index is out of range.
pub const ERR_LOAD: i32 = -2;
/// A non-finite joint value.
pub const ERR_NON_FINITE: i32 = -3;
/// The planner refused the request (bad parameters, an end outside the limits or in
/// collision).
pub const ERR_REQUEST: i32 = -4;
/// The path buffer is too small (the result's `path_waypoints` says how many are needed).
pub const ERR_BUFFER: i32 = -5;
/// A panic was caught (a bug of ours).
pub const ERR_PANIC: i32 = -99;

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_error(message: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
}

/// Runs `f`, turning a panic into [`ERR_PANIC`] (and `Err` into its code), the message kept.
fn guarded<T: From<i32>>(f: impl FnOnce() -> Result<T, (i32, String)>) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => v,
        Ok(Err((code, message))) => {
            set_error(message);
            T::from(code)
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            set_error(format!("panic: {what}"));
            T::from(ERR_PANIC)
        }
    }
}

/// What the checks cost so far.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtPlanCounters {
    /// State checks: every plain and swept collision query, from either entry.
    pub state_checks: u64,
    /// Calls of `bt_plan_is_state_valid`.
    pub state_calls: u64,
    /// Calls of `bt_plan_is_motion_valid`.
    pub motion_calls: u64,
    /// Time inside the collision queries (ns).
    pub check_nanos: u64,
}

/// What `bt_plan_solve` did.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtPlanResult {
    /// RRT-Connect iterations (0 when the straight line was free).
    pub iterations: u64,
    /// Nodes in both trees.
    pub nodes: u64,
    /// State checks of the search (start and goal checks included).
    pub search_checks: u64,
    /// State checks of the smoothing.
    pub smooth_checks: u64,
    /// Waypoints of the raw and of the smoothed path.
    pub raw_waypoints: u64,
    pub path_waypoints: u64,
    /// Joint-space (Euclidean) lengths of the raw and of the smoothed path (rad).
    pub raw_length: f64,
    pub path_length: f64,
    /// Wall time of the search and of the smoothing (s).
    pub search_seconds: f64,
    pub smooth_seconds: f64,
    /// Time inside the collision queries during the search and the smoothing (s).
    pub search_check_seconds: f64,
    pub smooth_check_seconds: f64,
}

/// A loaded problem and its counters.
pub struct BtPlanProblem {
    problem: Problem,
    checks: Cell<u64>,
    nanos: Cell<u64>,
    state_calls: Cell<u64>,
    motion_calls: Cell<u64>,
}

/// The problem's scene, every query counted and timed.
struct Counted<'a> {
    inner: motion_planning::ArmScene<'a>,
    checks: &'a Cell<u64>,
    nanos: &'a Cell<u64>,
}

impl Counted<'_> {
    fn timed(&self, f: impl FnOnce() -> bool) -> bool {
        let t = Instant::now();
        let out = f();
        self.nanos
            .set(self.nanos.get() + t.elapsed().as_nanos() as u64);
        self.checks.set(self.checks.get() + 1);
        out
    }
}

impl Validity for Counted<'_> {
    fn limits(&self) -> &[JointLimits; 6] {
        self.inner.limits()
    }
    fn is_free(&self, q: &JointVector) -> bool {
        self.timed(|| self.inner.is_free(q))
    }
    fn is_free_swept(&self, q: &JointVector, step: &JointVector) -> bool {
        self.timed(|| self.inner.is_free_swept(q, step))
    }
    fn explain(&self, q: &JointVector) -> String {
        self.inner.explain(q)
    }
}

impl BtPlanProblem {
    fn counted(&self) -> Counted<'_> {
        Counted {
            inner: self.problem.scene(),
            checks: &self.checks,
            nanos: &self.nanos,
        }
    }
}

unsafe fn handle<'a>(h: *const BtPlanProblem) -> Result<&'a BtPlanProblem, (i32, String)> {
    // SAFETY: the caller passes a handle from `bt_plan_load` not yet freed, or null.
    unsafe { h.as_ref() }.ok_or((ERR_NULL, "null problem handle".into()))
}

unsafe fn joints(q: *const f64, what: &str) -> Result<JointVector, (i32, String)> {
    if q.is_null() {
        return Err((ERR_NULL, format!("null {what}")));
    }
    // SAFETY: the caller passes 6 readable doubles.
    let s = unsafe { std::slice::from_raw_parts(q, 6) };
    if !s.iter().all(|v| v.is_finite()) {
        return Err((ERR_NON_FINITE, format!("{what} is not finite: {s:?}")));
    }
    Ok(JointVector::from_row_slice(s))
}

unsafe fn write6(out: *mut f64, q: &JointVector, what: &str) -> Result<(), (i32, String)> {
    if out.is_null() {
        return Err((ERR_NULL, format!("null {what}")));
    }
    // SAFETY: the caller passes room for 6 doubles.
    unsafe { std::slice::from_raw_parts_mut(out, 6) }.copy_from_slice(q.as_slice());
    Ok(())
}

unsafe fn path_of<'a>(path: *const c_char) -> Result<&'a Path, (i32, String)> {
    if path.is_null() {
        return Err((ERR_NULL, "null path".into()));
    }
    // SAFETY: the caller passes a NUL-terminated string.
    let s = unsafe { CStr::from_ptr(path) }
        .to_str()
        .map_err(|e| (ERR_LOAD, format!("the path is not UTF-8: {e}")))?;
    Ok(Path::new(s))
}

/// Copies `text` into `buf` (NUL-terminated, cut to `cap - 1` bytes); returns its full length.
unsafe fn copy_out(text: &str, buf: *mut c_char, cap: u64) -> i64 {
    if !buf.is_null() && cap > 0 {
        let n = text.len().min(cap as usize - 1);
        // SAFETY: the caller passes `cap` writable bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), n);
            *buf.add(n) = 0;
        }
    }
    text.len() as i64
}

/// The ABI version (1).
#[unsafe(no_mangle)]
pub extern "C" fn bt_plan_abi_version() -> u32 {
    ABI_VERSION
}

/// The number of problems in a file (parsed, not built).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_count(path: *const c_char, count: *mut u64) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let path = unsafe { path_of(path) }?;
        let spec = bench_problems::read_spec(path).map_err(|e| (ERR_LOAD, e))?;
        // SAFETY: the caller passes a writable u64 or null.
        let out = unsafe { count.as_mut() }.ok_or((ERR_NULL, "null count".into()))?;
        *out = spec.problems.len() as u64;
        Ok(OK)
    })
}

/// Loads problem `index` of a file (IK solved for poses): `*out` a handle for
/// `bt_plan_free`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_load(
    path: *const c_char,
    index: u64,
    out: *mut *mut BtPlanProblem,
) -> i32 {
    guarded(|| {
        if out.is_null() {
            return Err((ERR_NULL, "null out".into()));
        }
        // SAFETY: forwarded from the caller.
        let path = unsafe { path_of(path) }?;
        let spec = bench_problems::read_spec(path).map_err(|e| (ERR_LOAD, e))?;
        let p = spec.problems.get(index as usize).ok_or((
            ERR_LOAD,
            format!(
                "{}: no problem {index} (the file has {})",
                path.display(),
                spec.problems.len()
            ),
        ))?;
        let problem = bench_problems::build(p)
            .map_err(|e| (ERR_LOAD, format!("{}: {:?}: {e}", path.display(), p.name)))?;
        let h = Box::new(BtPlanProblem {
            problem,
            checks: Cell::new(0),
            nanos: Cell::new(0),
            state_calls: Cell::new(0),
            motion_calls: Cell::new(0),
        });
        // SAFETY: checked non-null above; the caller passes a writable pointer.
        unsafe { *out = Box::into_raw(h) };
        Ok(OK)
    })
}

/// Frees a handle (null is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_free(h: *mut BtPlanProblem) {
    if !h.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: a handle from `bt_plan_load`, freed once.
            drop(unsafe { Box::from_raw(h) })
        }));
    }
}

/// The problem's name into `buf`; returns its length in bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_name(h: *const BtPlanProblem, buf: *mut c_char, cap: u64) -> i64 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = unsafe { handle(h) }?;
        // SAFETY: forwarded from the caller.
        Ok(unsafe { copy_out(&h.problem.name, buf, cap) })
    })
}

/// The arm (0 left, 1 right).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_arm(h: *const BtPlanProblem) -> i32 {
    // SAFETY: forwarded from the caller.
    guarded(|| Ok(unsafe { handle(h) }?.problem.arm as i32))
}

/// The start configuration.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_start(h: *const BtPlanProblem, q: *mut f64) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        unsafe { write6(q, &handle(h)?.problem.start, "q") }?;
        Ok(OK)
    })
}

/// The goal configuration.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_goal(h: *const BtPlanProblem, q: *mut f64) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        unsafe { write6(q, &handle(h)?.problem.goal, "q") }?;
        Ok(OK)
    })
}

/// The arm's joint position limits.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_limits(
    h: *const BtPlanProblem,
    lower: *mut f64,
    upper: *mut f64,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = unsafe { handle(h) }?;
        let scene = h.problem.scene();
        let l = scene.limits();
        // SAFETY: forwarded from the caller.
        unsafe {
            write6(lower, &JointVector::from_fn(|i, _| l[i].lower), "lower")?;
            write6(upper, &JointVector::from_fn(|i, _| l[i].upper), "upper")?;
        }
        Ok(OK)
    })
}

/// The problem's planner parameters (any pointer may be null).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_params(
    h: *const BtPlanProblem,
    step: *mut f64,
    resolution: *mut f64,
    max_iterations: *mut u64,
    shortcut_attempts: *mut u64,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let p = &unsafe { handle(h) }?.problem.params;
        // SAFETY: the caller passes writable pointers or nulls.
        unsafe {
            if let Some(s) = step.as_mut() {
                *s = p.step;
            }
            if let Some(r) = resolution.as_mut() {
                *r = p.resolution;
            }
            if let Some(m) = max_iterations.as_mut() {
                *m = p.max_iterations as u64;
            }
            if let Some(a) = shortcut_attempts.as_mut() {
                *a = p.shortcut_attempts as u64;
            }
        }
        Ok(OK)
    })
}

/// 1 when `q` is within the joint limits and free (one state check, as `Validity::is_free`),
/// 0 when not, negative on an error.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_is_state_valid(h: *const BtPlanProblem, q: *const f64) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let (h, q) = unsafe { (handle(h)?, joints(q, "q")?) };
        h.state_calls.set(h.state_calls.get() + 1);
        let v = h.counted();
        let within = v.limits().iter().enumerate().all(|(i, l)| l.contains(q[i]));
        Ok(i32::from(within && v.is_free(&q)))
    })
}

/// 1 when the straight motion `a → b` is certified free at the problem's resolution (our
/// planner's edge check, `motion_planning::edge_free`), 0 when not, negative on an error.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_is_motion_valid(
    h: *const BtPlanProblem,
    a: *const f64,
    b: *const f64,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let (h, a, b) = unsafe { (handle(h)?, joints(a, "a")?, joints(b, "b")?) };
        h.motion_calls.set(h.motion_calls.get() + 1);
        let mut n = 0;
        Ok(i32::from(edge_free(
            &h.counted(),
            &a,
            &b,
            h.problem.params.resolution,
            &mut n,
        )))
    })
}

/// The counters since the load or the last reset.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_counters(
    h: *const BtPlanProblem,
    out: *mut BtPlanCounters,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = unsafe { handle(h) }?;
        // SAFETY: the caller passes a writable struct or null.
        let out = unsafe { out.as_mut() }.ok_or((ERR_NULL, "null out".into()))?;
        *out = BtPlanCounters {
            state_checks: h.checks.get(),
            state_calls: h.state_calls.get(),
            motion_calls: h.motion_calls.get(),
            check_nanos: h.nanos.get(),
        };
        Ok(OK)
    })
}

/// Zeroes the counters.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_reset_counters(h: *const BtPlanProblem) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = unsafe { handle(h) }?;
        for c in [&h.checks, &h.nanos, &h.state_calls, &h.motion_calls] {
            c.set(0);
        }
        Ok(OK)
    })
}

/// Our planner on the problem: `motion_planning::plan` with `seed` and no smoothing (the
/// search), then `motion_planning::shortcut` with `shortcut_attempts` on its raw path (what
/// `plan` does with that many attempts, timed apart). Writes the smoothed path's waypoints
/// (6 doubles each) to `path` when `path_cap` (in waypoints) is enough, and the figures to
/// `out`. Returns 0, [`NO_PATH`], or a negative error. The counters advance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_solve(
    h: *const BtPlanProblem,
    seed: u64,
    shortcut_attempts: u64,
    out: *mut BtPlanResult,
    path: *mut f64,
    path_cap: u64,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = unsafe { handle(h) }?;
        // SAFETY: the caller passes a writable struct or null.
        let out = unsafe { out.as_mut() }.ok_or((ERR_NULL, "null out".into()))?;
        *out = BtPlanResult::default();
        let v = h.counted();
        let p = &h.problem;
        let params = PlannerParams {
            seed,
            shortcut_attempts: 0,
            ..p.params.clone()
        };
        let (c0, n0) = (h.checks.get(), h.nanos.get());
        let t = Instant::now();
        let result = plan(&v, &p.start, &p.goal, &params);
        out.search_seconds = t.elapsed().as_secs_f64();
        out.search_checks = h.checks.get() - c0;
        out.search_check_seconds = (h.nanos.get() - n0) as f64 * 1e-9;
        let found = match result {
            Ok(found) => found,
            Err(motion_planning::PlanError::NoPath { iterations, nodes }) => {
                out.iterations = iterations as u64;
                out.nodes = nodes as u64;
                set_error(format!("no path in {iterations} iterations"));
                return Ok(NO_PATH);
            }
            Err(e) => return Err((ERR_REQUEST, e.to_string())),
        };
        let (c1, n1) = (h.checks.get(), h.nanos.get());
        let t = Instant::now();
        let mut unused = 0;
        let smoothed = shortcut(
            &v,
            &found.raw,
            params.resolution,
            shortcut_attempts as usize,
            seed,
            &mut unused,
        );
        out.smooth_seconds = t.elapsed().as_secs_f64();
        out.smooth_checks = h.checks.get() - c1;
        out.smooth_check_seconds = (h.nanos.get() - n1) as f64 * 1e-9;
        let length = |w: &[JointVector]| w.windows(2).map(|s| (s[1] - s[0]).norm()).sum::<f64>();
        out.iterations = found.stats.iterations as u64;
        out.nodes = found.stats.nodes as u64;
        out.raw_waypoints = found.raw.len() as u64;
        out.path_waypoints = smoothed.len() as u64;
        out.raw_length = length(&found.raw);
        out.path_length = length(&smoothed);
        if !path.is_null() {
            if (path_cap as usize) < smoothed.len() {
                return Err((
                    ERR_BUFFER,
                    format!(
                        "the path has {} waypoints, the buffer room for {path_cap}",
                        smoothed.len()
                    ),
                ));
            }
            // SAFETY: the caller passes room for `path_cap` waypoints of 6 doubles.
            let buf = unsafe { std::slice::from_raw_parts_mut(path, 6 * smoothed.len()) };
            for (k, q) in smoothed.iter().enumerate() {
                buf[6 * k..6 * k + 6].copy_from_slice(q.as_slice());
            }
        }
        Ok(OK)
    })
}

/// Reads its arguments as `bt_plan_is_state_valid` does and checks nothing: 1. For measuring
/// the per-call cost of the binding.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_noop_state(h: *const BtPlanProblem, q: *const f64) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        unsafe { (handle(h)?, joints(q, "q")?) };
        Ok(1)
    })
}

/// Reads its arguments as `bt_plan_is_motion_valid` does and checks nothing: 1.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_noop_motion(
    h: *const BtPlanProblem,
    a: *const f64,
    b: *const f64,
) -> i32 {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        unsafe { (handle(h)?, joints(a, "a")?, joints(b, "b")?) };
        Ok(1)
    })
}

/// The last error's message on this thread into `buf`; returns its length in bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bt_plan_last_error(buf: *mut c_char, cap: u64) -> i64 {
    // SAFETY: forwarded from the caller.
    LAST_ERROR.with(|e| unsafe { copy_out(&e.borrow(), buf, cap) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    fn problems_file() -> CString {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/bench/problems.json");
        CString::new(p).unwrap()
    }

    fn last_error() -> String {
        let mut buf = vec![0u8; 512];
        let n = unsafe { bt_plan_last_error(buf.as_mut_ptr().cast(), buf.len() as u64) };
        buf.truncate((n as usize).min(511));
        String::from_utf8(buf).unwrap()
    }

    /// The wall problem through the C ABI: the ends are valid, the straight motion is not,
    /// the answers and the count agree with the library's, and our planner solves it with
    /// a path every segment of which the motion check passes.
    #[test]
    fn the_wall_problem_through_the_c_abi() {
        let file = problems_file();
        let mut count = 0;
        assert_eq!(unsafe { bt_plan_count(file.as_ptr(), &mut count) }, OK);
        assert!(count >= 1);
        let mut h = std::ptr::null_mut();
        assert_eq!(
            unsafe { bt_plan_load(file.as_ptr(), 0, &mut h) },
            OK,
            "{}",
            last_error()
        );
        let mut name = [0u8; 64];
        let n = unsafe { bt_plan_name(h, name.as_mut_ptr().cast(), 64) } as usize;
        assert_eq!(&name[..n], b"wall-left");
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        assert_eq!(unsafe { bt_plan_start(h, a.as_mut_ptr()) }, OK);
        assert_eq!(unsafe { bt_plan_goal(h, b.as_mut_ptr()) }, OK);
        assert_eq!(unsafe { bt_plan_is_state_valid(h, a.as_ptr()) }, 1);
        assert_eq!(unsafe { bt_plan_is_state_valid(h, b.as_ptr()) }, 1);
        assert_eq!(unsafe { bt_plan_reset_counters(h) }, OK);
        assert_eq!(
            unsafe { bt_plan_is_motion_valid(h, a.as_ptr(), b.as_ptr()) },
            0
        );
        let mut c = BtPlanCounters::default();
        assert_eq!(unsafe { bt_plan_counters(h, &mut c) }, OK);
        // The same edge through the library, counted by it.
        let problem = unsafe { &*h }.problem.clone();
        let scene = problem.scene();
        let mut n = 0;
        let (qa, qb) = (JointVector::from(a), JointVector::from(b));
        assert!(!edge_free(
            &scene,
            &qa,
            &qb,
            problem.params.resolution,
            &mut n
        ));
        assert_eq!(c.state_checks, n as u64);
        assert_eq!((c.state_calls, c.motion_calls), (0, 1));

        // Out of the limits, NaN, null: answers and codes, no panic.
        let mut far = a;
        far[0] = 100.0;
        assert_eq!(unsafe { bt_plan_is_state_valid(h, far.as_ptr()) }, 0);
        let nan = [f64::NAN; 6];
        assert_eq!(
            unsafe { bt_plan_is_state_valid(h, nan.as_ptr()) },
            ERR_NON_FINITE
        );
        assert!(last_error().contains("not finite"));
        assert_eq!(
            unsafe { bt_plan_is_motion_valid(h, a.as_ptr(), std::ptr::null()) },
            ERR_NULL
        );
        assert_eq!(
            unsafe { bt_plan_is_state_valid(std::ptr::null(), a.as_ptr()) },
            ERR_NULL
        );

        // Our planner through the same handle: the path the library's `plan` gives.
        let mut r = BtPlanResult::default();
        let mut path = vec![0.0; 6 * 256];
        assert_eq!(
            unsafe { bt_plan_solve(h, 3, 200, &mut r, path.as_mut_ptr(), 256) },
            OK,
            "{}",
            last_error()
        );
        let lib = plan(
            &scene,
            &qa,
            &qb,
            &PlannerParams {
                seed: 3,
                ..problem.params.clone()
            },
        )
        .unwrap();
        assert_eq!(r.path_waypoints as usize, lib.path.len());
        assert_eq!(r.raw_waypoints as usize, lib.raw.len());
        for (k, q) in lib.path.iter().enumerate() {
            assert_eq!(&path[6 * k..6 * k + 6], q.as_slice());
        }
        for k in 1..r.path_waypoints as usize {
            let (p, q) = (&path[6 * (k - 1)..], &path[6 * k..]);
            assert_eq!(
                unsafe { bt_plan_is_motion_valid(h, p.as_ptr(), q.as_ptr()) },
                1
            );
        }
        assert_eq!(
            unsafe { bt_plan_solve(h, 3, 200, &mut r, path.as_mut_ptr(), 1) },
            ERR_BUFFER
        );
        unsafe { bt_plan_free(h) };
    }

    /// Every shipped problem loads (its joints put the tool at its poses), its ends are free,
    /// and `plan_problems resolve` writes the file back byte for byte.
    #[test]
    fn the_shipped_problems_are_consistent() {
        let file = problems_file();
        let path = Path::new(file.to_str().unwrap());
        let problems = bench_problems::load(path).unwrap();
        assert!(problems.len() >= 4);
        for p in &problems {
            let scene = p.scene();
            assert!(scene.is_free(&p.start), "{}: start", p.name);
            assert!(scene.is_free(&p.goal), "{}: goal", p.name);
        }
        let spec = bench_problems::read_spec(path).unwrap();
        let text = std::fs::read_to_string(path).unwrap();
        assert_eq!(bench_problems::resolved_json(&spec).unwrap(), text);
    }

    #[test]
    fn a_missing_file_or_index_is_an_error_code() {
        let mut h = std::ptr::null_mut();
        let missing = CString::new("/nonexistent/problems.json").unwrap();
        assert_eq!(
            unsafe { bt_plan_load(missing.as_ptr(), 0, &mut h) },
            ERR_LOAD
        );
        assert!(last_error().contains("reading"));
        let file = problems_file();
        assert_eq!(
            unsafe { bt_plan_load(file.as_ptr(), 1_000, &mut h) },
            ERR_LOAD
        );
        assert!(h.is_null());
        assert_eq!(
            unsafe { bt_plan_load(std::ptr::null(), 0, &mut h) },
            ERR_NULL
        );
    }
}
