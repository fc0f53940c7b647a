//! The live browser monitor (`bt-run … --monitor`, `bt-run replay FILE --monitor`).
//!
//! A run's records are the `--events` JSON lines (`docs/events.md`): the `tree` line, node
//! `status`, `halt` and `log` events, `sample` lines (each arm's force and tool position),
//! `blackboard` lines and the final `truth`. The run appends them to a [`Feed`]; a small HTTP
//! server on its own thread serves the page (HTML, JS and CSS bundled into the binary, no CDN)
//! and streams the feed to each browser over server-sent events, from the first line, so a page
//! opened late, reloaded, or opened on a recording, draws the same thing. A replay is a feed
//! that is already finished.
//!
//! **The monitor is read-only and local by default**: it answers only `GET` and `HEAD`, and the
//! CLI binds it to 127.0.0.1 unless given an address. **It never blocks the run**: the run only
//! appends to the feed under a short lock; a slow browser falls behind on its own thread.

mod feed;
mod server;

pub use feed::{Feed, FeedWriter};
pub use server::{Mode, Monitor, MonitorError};
