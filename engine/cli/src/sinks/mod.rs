//! Event consumers: the live terminal view, JSON lines, Chrome trace, and run statistics.

pub mod jsonl;
pub mod live;
pub mod stats;
pub mod timeline;
pub mod trace;
