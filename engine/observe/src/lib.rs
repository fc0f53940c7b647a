//! The run's observers (`bt-observe`): consumers of the engine's event stream that the `bt-run`
//! binary, tests and a future monitor share.
//!
//! - `live`: the terminal view (transitions, and a status line on a terminal);
//! - `stats`: per-leaf run counts and times;
//! - `timeline`: the paper's Table II and the timeline SVG;
//! - `trace`: a Chrome trace (Perfetto) with force and position counters;
//! - `jsonl`: the stable `--events` JSON lines (`docs/events.md`);
//! - `trials`: the statistics of many trials (`--trials`, `merge`) and their summary's text;
//! - `truth`: the simulator's ground truth at the end of a run, for the summary and the events.

pub mod jsonl;
pub mod live;
pub mod stats;
pub mod timeline;
pub mod trace;
pub mod trials;
pub mod truth;
