//! approach (work in progress).
