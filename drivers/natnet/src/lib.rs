//! OptiTrack Motive over NatNet 3.x / 4.0 / 4.1: a `driver_api::PoseTracker`.
//!
//! - [`wire`]: the messages the driver uses, over the `natnet` crate's codecs (strict decoding,
//!   plausibility checks on every rigid body; nothing panics on a bad packet).
//! - [`NatNetConfig`]: server, ports, unicast or multicast, local interface, version override,
//!   staleness and the Motive-to-cell transform (default: Motive's y-up to the cell's z-up).
//! - [`NatNetTracker`]: CONNECT → SERVERINFO (selects the layout), MODELDEF (names ↔ ids),
//!   receiver threads keeping the latest pose per body, KEEPALIVE in unicast, re-CONNECT after
//!   silence; [`NatNetTracker::info`] for a probe.
//! - [`emulator::NatNetEmulator`]: a loopback Motive for tests and `emulate`, with faults.
//!
//! ```no_run
//! use driver_api::{PoseTracker, SharedClock, WallClock};
//! use driver_natnet::{NatNetConfig, NatNetTracker};
//! use std::sync::Arc;
//! use std::time::Duration;
//!
//! let clock: SharedClock = Arc::new(WallClock::new());
//! let tracker = NatNetTracker::connect(NatNetConfig::new("192.168.1.10".parse()?), clock)?;
//! tracker.wait_for_frames(1, Duration::from_secs(1));
//! println!("{:?}", tracker.info());
//! let pin = tracker.pose("pin")?;
//! println!("{} valid={} at {:?}", pin.pose.translation.vector, pin.valid, pin.stamp);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
pub mod emulator;
mod tracker;
pub mod wire;

pub use config::{NatNetConfig, Transport};
pub use tracker::{
    BodyReport, FRAME_JUMP, NatNetError, NatNetInfo, NatNetStats, NatNetTracker, REORDER_WINDOW,
    motive_pose,
};
pub use wire::{DecodeError, Layout, Version};
