//! Ctrl-C (SIGINT), SIGTERM and SIGHUP: each asks the run to stop, so the tree is halted, the
//! arms stopped and force tasks released before the summary, instead of the default action
//! killing the process with the cell mid-motion.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<()> = OnceLock::new();

/// What the summary says stopped the run (ctrlc does not tell which of the three it was).
pub const STOPPED_BY: &str = "a signal (Ctrl-C, SIGTERM or SIGHUP)";

/// Installs the handler (once; later calls do nothing). Until it is installed the signals keep
/// their default action, which is right while nothing has moved yet.
pub fn install() {
    INSTALLED.get_or_init(|| {
        if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
            tracing::warn!("cannot handle Ctrl-C, SIGTERM and SIGHUP ({e}); they will kill bt-run");
        }
    });
}

/// True once a signal asked the run to stop.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}
