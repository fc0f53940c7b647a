//! `NatNetConfig`: where Motive is, how it streams, and the Motive-to-cell transform.

use crate::wire::{COMMAND_PORT, DATA_PORT, MULTICAST_GROUP, Version};
use driver_api::Pose;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::net::Ipv4Addr;
use std::time::Duration;

/// How frames reach this host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// Motive sends frames to the client that connected; the client sends KEEPALIVE.
    Unicast,
    /// Motive sends frames to `group` on the data port; the client joins it on
    /// [`NatNetConfig::local_interface`].
    Multicast { group: Ipv4Addr },
}

/// Where Motive is and how to talk to it.
#[derive(Debug, Clone, PartialEq)]
pub struct NatNetConfig {
    /// Motive's address (datagrams from other hosts are ignored).
    pub server: Ipv4Addr,
    /// Motive's command port (1510): CONNECT, REQUEST_MODELDEF, KEEPALIVE go here.
    pub command_port: u16,
    /// The data port (1511): multicast frames arrive on it. Unicast frames arrive on the
    /// command socket instead, whatever SERVERINFO advertises.
    pub data_port: u16,
    pub transport: Transport,
    /// The local interface: the command socket binds to it and multicast is joined on it.
    pub local_interface: Ipv4Addr,
    /// Decode with this NatNet version instead of SERVERINFO's, and request it in CONNECT.
    /// For a server that streams a version other than the one it advertises.
    pub version_override: Option<Version>,
    /// A pose older than this (on the injected clock) is `StaleData`, never a fresh pose.
    pub stale_after: Duration,
    /// Maps Motive's world frame to the cell's: `pose_cell = motive_to_cell * pose_motive`.
    /// Default: [`NatNetConfig::motive_y_up_to_cell_z_up`].
    pub motive_to_cell: Pose,
    /// How long each CONNECT and REQUEST_MODELDEF waits for its reply at start-up, and how
    /// many times each is sent.
    pub handshake_timeout: Duration,
    pub handshake_attempts: u32,
    /// KEEPALIVE period in unicast (none in multicast). `Duration::ZERO` sends none.
    pub keepalive_interval: Duration,
    /// With no frame for this long (wall time), CONNECT is sent again, and again each period:
    /// that is how the driver finds a restarted Motive.
    pub reconnect_after: Duration,
}

impl NatNetConfig {
    /// Motive at `server` on the standard ports, unicast, from any local interface that routes
    /// there ([`Ipv4Addr::UNSPECIFIED`]), with the y-up-to-z-up transform.
    pub fn new(server: Ipv4Addr) -> Self {
        Self {
            server,
            command_port: COMMAND_PORT,
            data_port: DATA_PORT,
            transport: Transport::Unicast,
            local_interface: Ipv4Addr::UNSPECIFIED,
            version_override: None,
            // 120 Hz is 8.3 ms a frame; 100 ms is a dozen frames lost in a row.
            stale_after: Duration::from_millis(100),
            motive_to_cell: Self::motive_y_up_to_cell_z_up(),
            handshake_timeout: Duration::from_millis(500),
            handshake_attempts: 4,
            keepalive_interval: Duration::from_secs(1),
            reconnect_after: Duration::from_secs(1),
        }
    }

    /// As [`NatNetConfig::new`], multicast on the standard group 239.255.42.99.
    pub fn multicast(server: Ipv4Addr, local_interface: Ipv4Addr) -> Self {
        Self {
            transport: Transport::Multicast {
                group: MULTICAST_GROUP,
            },
            local_interface,
            ..Self::new(server)
        }
    }

    /// Motive's default frame is y-up (x right, z toward the viewer); the cell is z-up. This is
    /// +90° about x: Motive +y becomes cell +z, Motive +z becomes cell −y, x stays x. It is only
    /// the axis convention: the cell's origin and heading come from calibrating the ground plane
    /// against the cell (set `motive_to_cell` to that result).
    pub fn motive_y_up_to_cell_z_up() -> Pose {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        )
    }
}
