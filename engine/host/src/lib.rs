//! bt-host (work in progress).
