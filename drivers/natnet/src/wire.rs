//! The NatNet messages this driver uses, over the `natnet` crate's codecs.
//!
//! `natnet` 0.1 does the byte work (bounds-checked readers, the 3.x / 4.0 / 4.1 layouts, checked
//! encoders); this module narrows it to what a pose tracker needs and turns its errors into
//! [`DecodeError`]. Decoding is strict: a nonzero end-of-data marker or unexplained trailing
//! bytes reject the frame, which is what catches a 4.1 frame read with a 3.x layout (the sizes
//! would otherwise be read as counts and yield a plausible-looking but wrong frame).

use natnet::{
    ConnectionInfo, DataSet, Decoder, FrameOfData, FrameTiming, Message, ModelDef, ParsePolicy,
    RawSection, RigidBody, RigidBodyDef, ServerInfo,
};

pub use natnet::Version;

/// NatNet message ids (protocols.md §4).
pub mod id {
    pub const CONNECT: u16 = natnet::NAT_CONNECT;
    pub const SERVERINFO: u16 = natnet::NAT_SERVERINFO;
    pub const REQUEST: u16 = natnet::NAT_REQUEST;
    pub const RESPONSE: u16 = natnet::NAT_RESPONSE;
    pub const REQUEST_MODELDEF: u16 = natnet::NAT_REQUEST_MODELDEF;
    pub const MODELDEF: u16 = natnet::NAT_MODELDEF;
    pub const REQUEST_FRAMEOFDATA: u16 = natnet::NAT_REQUEST_FRAMEOFDATA;
    pub const FRAMEOFDATA: u16 = natnet::NAT_FRAMEOFDATA;
    pub const MESSAGESTRING: u16 = natnet::NAT_MESSAGESTRING;
    pub const DISCONNECT: u16 = natnet::NAT_DISCONNECT;
    pub const KEEPALIVE: u16 = natnet::NAT_KEEPALIVE;
    pub const UNRECOGNIZED_REQUEST: u16 = natnet::NAT_UNRECOGNIZED_REQUEST;
}

/// Default ports and group (protocols.md §4).
pub const COMMAND_PORT: u16 = 1510;
pub const DATA_PORT: u16 = 1511;
pub const MULTICAST_GROUP: std::net::Ipv4Addr = std::net::Ipv4Addr::new(239, 255, 42, 99);

/// Frame params bit 1: Motive's set of tracked models changed (re-read MODELDEF).
pub const FRAME_MODELS_CHANGED: u16 = 0x02;
/// Rigid-body params bit 0: tracking valid.
pub const BODY_TRACKING_VALID: u16 = 0x01;

/// The FRAMEOFDATA layout a version selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layout {
    /// NatNet 3.0 and 3.1: count-only sections.
    V3,
    /// NatNet 4.0: the 3.x frame; MODELDEF rigid bodies gain marker names.
    V4_0,
    /// NatNet 4.1: a byte size after every section count, assets, the precision timestamp.
    V4_1,
}

impl Layout {
    /// The layout `version` selects, or `None` for a version this driver cannot decode.
    pub fn of(version: Version) -> Option<Layout> {
        match (version.major, version.minor) {
            (3, 0 | 1) => Some(Layout::V3),
            (4, 0) => Some(Layout::V4_0),
            (4, 1) => Some(Layout::V4_1),
            _ => None,
        }
    }
}

/// Why a datagram was not accepted. Packets are untrusted: every failure is a value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("NatNet {0} has no supported FRAMEOFDATA layout (3.0, 3.1, 4.0, 4.1)")]
    UnsupportedVersion(Version),
    #[error("malformed NatNet message {id}: {reason}")]
    Malformed { id: u16, reason: String },
    #[error("datagram shorter than the 4-byte header ({0} bytes)")]
    NoHeader(usize),
    #[error("rigid body {id}: {reason}")]
    Implausible { id: i32, reason: &'static str },
}

/// SERVERINFO as the driver uses it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerDescription {
    pub app_name: String,
    pub app_version: Version,
    pub natnet_version: Version,
    pub high_res_clock_frequency: u64,
    pub data_port: u16,
    pub multicast: bool,
    pub multicast_group: std::net::Ipv4Addr,
}

/// One rigid-body description from MODELDEF.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyDescription {
    pub name: String,
    pub id: i32,
    pub parent_id: i32,
    /// Pivot offset in Motive's frame, metres.
    pub offset: [f32; 3],
}

/// One rigid body in a frame, in Motive's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySample {
    pub id: i32,
    pub position: [f32; 3],
    /// `[qx, qy, qz, qw]`.
    pub orientation: [f32; 4],
    pub mean_marker_error: f32,
    /// params bit 0.
    pub tracking_valid: bool,
}

/// The parts of FRAMEOFDATA a pose tracker uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub frame_number: i32,
    pub bodies: Vec<BodySample>,
    /// Motive's software timestamp, seconds.
    pub timestamp: f64,
    /// Camera mid-exposure, in high-resolution clock ticks (SERVERINFO's frequency).
    pub camera_mid_exposure: u64,
    pub transmit: u64,
    /// Frame params (bit 0 recording, bit 1 tracked models changed).
    pub params: u16,
}

impl Frame {
    pub fn models_changed(&self) -> bool {
        self.params & FRAME_MODELS_CHANGED != 0
    }
}

/// A decoded datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    ServerInfo(ServerDescription),
    ModelDef(Vec<BodyDescription>),
    Frame(Frame),
    /// Any other message (RESPONSE, MESSAGESTRING, KEEPALIVE, an unknown id): not an error.
    Other {
        id: u16,
    },
}

fn malformed(id: u16) -> impl Fn(natnet::Error) -> DecodeError {
    move |e| DecodeError::Malformed {
        id,
        reason: e.to_string(),
    }
}

/// The message id of a datagram, if it has a header.
pub fn message_id(datagram: &[u8]) -> Result<u16, DecodeError> {
    match datagram {
        [a, b, _, _, ..] => Ok(u16::from_le_bytes([*a, *b])),
        _ => Err(DecodeError::NoHeader(datagram.len())),
    }
}

/// Decodes one datagram. SERVERINFO needs no version; MODELDEF and FRAMEOFDATA use `version`'s
/// layout. Rigid bodies with non-finite values or a quaternion far from unit length reject the
/// frame: they would otherwise become a pose.
pub fn decode(datagram: &[u8], version: Version) -> Result<Incoming, DecodeError> {
    let id = message_id(datagram)?;
    match id {
        id::SERVERINFO => {
            // Compatible: a newer Motive may append fields to SERVERINFO.
            let info = ServerInfo::parse_with_policy(datagram, ParsePolicy::Compatible)
                .map_err(malformed(id))?;
            Ok(Incoming::ServerInfo(ServerDescription {
                app_name: info.application_name.clone(),
                app_version: info.server_version,
                natnet_version: info.protocol_version,
                high_res_clock_frequency: info.high_res_clock_frequency,
                data_port: info.connection.data_port,
                multicast: info.connection.multicast,
                multicast_group: info.multicast_group(),
            }))
        }
        id::MODELDEF | id::FRAMEOFDATA => {
            Layout::of(version).ok_or(DecodeError::UnsupportedVersion(version))?;
            let decoder = Decoder::new(version)
                .map_err(malformed(id))?
                .with_policy(ParsePolicy::Strict);
            match decoder
                .parse(datagram)
                .map_err(malformed(id))?
                .into_message()
            {
                Message::ModelDef(m) => Ok(Incoming::ModelDef(bodies_of(&m))),
                Message::FrameOfData(f) => frame_of(&f).map(Incoming::Frame),
                _ => Ok(Incoming::Other { id }),
            }
        }
        other => Ok(Incoming::Other { id: other }),
    }
}

fn bodies_of(model: &ModelDef) -> Vec<BodyDescription> {
    model
        .datasets
        .iter()
        .filter_map(|d| match d {
            DataSet::RigidBody(rb) => Some(BodyDescription {
                name: rb.name.clone(),
                id: rb.id,
                parent_id: rb.parent_id,
                offset: rb.offset,
            }),
            _ => None,
        })
        .collect()
}

fn frame_of(f: &FrameOfData) -> Result<Frame, DecodeError> {
    let mut bodies = Vec::with_capacity(f.rigid_bodies.len());
    for rb in &f.rigid_bodies {
        check_plausible(rb)?;
        bodies.push(BodySample {
            id: rb.id,
            position: rb.position,
            orientation: rb.orientation,
            mean_marker_error: rb.mean_marker_error,
            tracking_valid: rb.tracking_valid(),
        });
    }
    Ok(Frame {
        frame_number: f.frame_number,
        bodies,
        timestamp: f.timing.timestamp,
        camera_mid_exposure: f.timing.camera_mid_exposure,
        transmit: f.timing.transmit,
        params: f.params,
    })
}

/// A tracked body must be finite with a unit quaternion (±10 %: f32 noise is far smaller, and
/// a wrong layout lands far outside). Motive zeroes or repeats the pose of an untracked body,
/// so only finiteness is required of those.
fn check_plausible(rb: &RigidBody) -> Result<(), DecodeError> {
    let finite = rb
        .position
        .iter()
        .chain(&rb.orientation)
        .all(|v| v.is_finite());
    if !finite {
        return Err(DecodeError::Implausible {
            id: rb.id,
            reason: "non-finite position or orientation",
        });
    }
    if rb.tracking_valid() {
        let n2: f32 = rb.orientation.iter().map(|v| v * v).sum();
        if !(0.81..=1.21).contains(&n2) {
            return Err(DecodeError::Implausible {
                id: rb.id,
                reason: "orientation is not a unit quaternion",
            });
        }
        if rb.position.iter().any(|v| v.abs() > 1.0e4) {
            return Err(DecodeError::Implausible {
                id: rb.id,
                reason: "position beyond 10 km",
            });
        }
    }
    Ok(())
}

// ---- encoders (the client's requests, and the emulator's replies) ----

fn frame_bytes(id: u16, payload: &[u8]) -> Vec<u8> {
    // Payloads here are far below 64 KiB; saturate rather than wrap if one is not.
    let len = u16::try_from(payload.len()).unwrap_or(u16::MAX);
    let mut out = Vec::with_capacity(4 + payload.len());
    out.extend_from_slice(&id.to_le_bytes());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// NAT_CONNECT with the 270-byte options block (the natnet crate's form), requesting
/// `bitstream` (None = the server's current version).
pub fn connect_datagram(bitstream: Option<Version>) -> Vec<u8> {
    let options = natnet::command::ConnectOptions {
        subscribed_data_only: false,
        bitstream_version: bitstream,
    };
    match natnet::command::connect_request_with(options) {
        Ok(req) => req.as_bytes().to_vec(),
        // Cannot fail (fixed size); fall back to the header-only form ROS sends.
        Err(_) => frame_bytes(id::CONNECT, &[]),
    }
}

/// The requested bitstream version of a CONNECT payload, if it names one.
pub fn connect_requested_version(datagram: &[u8]) -> Option<Version> {
    let payload = datagram.get(4..)?;
    natnet::command::ConnectOptions::parse(payload)?.bitstream_version
}

pub fn keepalive_datagram() -> Vec<u8> {
    frame_bytes(id::KEEPALIVE, &[])
}

pub fn request_modeldef_datagram() -> Vec<u8> {
    frame_bytes(id::REQUEST_MODELDEF, &[])
}

pub fn disconnect_datagram() -> Vec<u8> {
    frame_bytes(id::DISCONNECT, &[])
}

/// An empty message with this id (e.g. UNRECOGNIZED_REQUEST, or an unknown id for a fault).
pub fn bare_datagram(id: u16) -> Vec<u8> {
    frame_bytes(id, &[])
}

/// A 4-byte int RESPONSE.
pub fn response_int_datagram(value: i32) -> Vec<u8> {
    frame_bytes(id::RESPONSE, &value.to_le_bytes())
}

/// SERVERINFO (279 bytes with the header). A name over 255 bytes is truncated.
pub fn serverinfo_datagram(info: &ServerDescription) -> Vec<u8> {
    ServerInfo {
        application_name: info.app_name.clone(),
        server_version: info.app_version,
        protocol_version: info.natnet_version,
        high_res_clock_frequency: info.high_res_clock_frequency,
        connection: ConnectionInfo {
            data_port: info.data_port,
            multicast: info.multicast,
            multicast_group: info.multicast_group.octets(),
        },
    }
    .to_datagram_lossy()
}

/// MODELDEF with these rigid bodies (no markers) in `version`'s layout.
pub fn modeldef_datagram(
    bodies: &[BodyDescription],
    version: Version,
) -> Result<Vec<u8>, DecodeError> {
    let model = ModelDef {
        datasets: bodies
            .iter()
            .map(|b| {
                DataSet::RigidBody(RigidBodyDef {
                    name: b.name.clone(),
                    id: b.id,
                    parent_id: b.parent_id,
                    offset: b.offset,
                    // The marker description: nMarkers = 0 (same in every layout).
                    tail: 0i32.to_le_bytes().to_vec(),
                })
            })
            .collect(),
    };
    model.to_datagram(version).map_err(malformed(id::MODELDEF))
}

/// FRAMEOFDATA in `version`'s layout, with eod = 0. Sections other than rigid bodies are empty.
pub fn frame_datagram(frame: &Frame, version: Version) -> Result<Vec<u8>, DecodeError> {
    let empty = || RawSection {
        count: 0,
        payload: Vec::new(),
    };
    let f = FrameOfData {
        frame_number: frame.frame_number,
        marker_sets: Vec::new(),
        other_markers: Vec::new(),
        rigid_bodies: frame
            .bodies
            .iter()
            .map(|b| RigidBody {
                id: b.id,
                position: b.position,
                orientation: b.orientation,
                mean_marker_error: b.mean_marker_error,
                params: if b.tracking_valid {
                    BODY_TRACKING_VALID
                } else {
                    0
                },
            })
            .collect(),
        skeletons: empty(),
        assets: empty(),
        labeled_markers: Vec::new(),
        force_plates: empty(),
        devices: empty(),
        timing: FrameTiming {
            timecode: 0,
            timecode_subframe: 0,
            timestamp: frame.timestamp,
            camera_mid_exposure: frame.camera_mid_exposure,
            camera_data_received: frame.camera_mid_exposure,
            transmit: frame.transmit,
            precision_timestamp_secs: 0,
            precision_timestamp_fractional_secs: 0,
        },
        params: frame.params,
    };
    f.to_datagram(version).map_err(malformed(id::FRAMEOFDATA))
}
