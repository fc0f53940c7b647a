//! `NatNetTracker`: the `PoseTracker` over NatNet.

use crate::config::{NatNetConfig, Transport};
use crate::wire::{
    self, BodyDescription, DecodeError, Frame, Incoming, Layout, ServerDescription, Version,
};
use driver_api::{DeviceError, Pose, PoseTracker, SharedClock, Timestamp, TrackedPose};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::{HashMap, VecDeque};
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Why the driver could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NatNetError {
    #[error("NatNet UDP socket: {0}")]
    Socket(String),
    #[error("no SERVERINFO from {server} after {attempts} CONNECT(s)")]
    NoServerInfo { server: SocketAddr, attempts: u32 },
    #[error("no MODELDEF from {server} after {attempts} request(s)")]
    NoModelDef { server: SocketAddr, attempts: u32 },
    #[error("NatNet {0} is not a version this driver decodes (3.0, 3.1, 4.0, 4.1)")]
    UnsupportedVersion(Version),
}

impl From<NatNetError> for DeviceError {
    fn from(e: NatNetError) -> Self {
        match e {
            NatNetError::UnsupportedVersion(_) => DeviceError::Protocol(e.to_string()),
            NatNetError::Socket(_) => DeviceError::Fault(e.to_string()),
            NatNetError::NoServerInfo { .. } | NatNetError::NoModelDef { .. } => {
                DeviceError::NotConnected
            }
        }
    }
}

/// What a probe shows: the server, the version in use, the bodies, the rate.
#[derive(Debug, Clone, PartialEq)]
pub struct NatNetInfo {
    /// SERVERINFO's application name and version (e.g. "Motive", 3.1.2.1).
    pub app_name: String,
    pub app_version: Version,
    /// The NatNet version SERVERINFO advertises.
    pub server_natnet_version: Version,
    /// The version frames are decoded with (the override, or the advertised one).
    pub natnet_version: Version,
    pub layout: Layout,
    pub high_res_clock_frequency: u64,
    /// SERVERINFO's data port, multicast flag and group (what the server says it does).
    pub data_port: u16,
    pub multicast: bool,
    pub multicast_group: Ipv4Addr,
    /// MODELDEF's rigid bodies, (name, streaming id).
    pub bodies: Vec<(String, i32)>,
    /// Frames per second, from the last frames' Motive timestamps (None before two frames).
    pub frame_rate_hz: Option<f64>,
}

/// What the receiver has counted since the driver started.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NatNetStats {
    /// Datagrams from the server (any message).
    pub datagrams: u64,
    /// Frames accepted (newer than the last one).
    pub frames: u64,
    /// Datagrams that did not decode (truncated, garbage, a layout mismatch, implausible).
    pub decode_errors: u64,
    /// Frames lost, from gaps in frameNumber.
    pub dropped_frames: u64,
    /// Duplicate or reordered frames, ignored.
    pub stale_frames: u64,
    /// Forward jumps in frameNumber larger than [`FRAME_JUMP`].
    pub frame_jumps: u64,
    /// frameNumber fell far back (a Motive restart): accepted and counted.
    pub frame_resets: u64,
    /// Rigid-body ids in frames that MODELDEF does not name.
    pub unknown_ids: u64,
    pub serverinfos: u64,
    pub modeldefs: u64,
    pub modeldef_requests: u64,
    pub connects_sent: u64,
    pub keepalives_sent: u64,
    /// Messages other than SERVERINFO, MODELDEF and FRAMEOFDATA (RESPONSE, unknown ids ...).
    pub other_messages: u64,
    /// Datagrams from hosts other than the server, ignored.
    pub foreign: u64,
    pub receive_errors: u64,
}

/// A body's latest state, with the frame's own stamps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyReport {
    /// What `PoseTracker::pose` returns: the cell-frame pose, valid, and the arrival stamp on
    /// the injected clock.
    pub tracked: TrackedPose,
    pub id: i32,
    pub frame_number: i32,
    /// Motive's software timestamp of the frame, seconds.
    pub motive_timestamp: f64,
    /// Camera mid-exposure of the frame, seconds on Motive's high-resolution clock.
    pub mid_exposure_secs: Option<f64>,
    /// Motive's mean marker error, metres.
    pub mean_marker_error: f32,
}

/// frameNumber steps above this are counted as jumps (still accepted).
pub const FRAME_JUMP: i64 = 1000;
/// frameNumber steps back by at most this are reordering (ignored); further back is a reset.
pub const REORDER_WINDOW: i64 = 64;
const POLL: Duration = Duration::from_millis(5);
const MAX_DATAGRAM: usize = 65_536;
const RATE_WINDOW: usize = 64;
/// The least time between two REQUEST_MODELDEFs the receiver sends by itself.
const MODELDEF_RETRY: Duration = Duration::from_millis(100);

#[derive(Debug, Clone, Copy)]
struct Latest {
    /// The last valid pose, cell frame.
    good: Option<Pose>,
    valid: bool,
    stamp: Timestamp,
    frame_number: i32,
    motive_timestamp: f64,
    mid_exposure_ticks: u64,
    mean_marker_error: f32,
}

#[derive(Debug)]
struct State {
    server: ServerDescription,
    version: Version,
    names: HashMap<String, i32>,
    order: Vec<(String, i32)>,
    latest: HashMap<i32, Latest>,
    last_frame: Option<i32>,
    rate: VecDeque<f64>,
    stats: NatNetStats,
    last_decode_error: Option<DecodeError>,
    last_frame_at: Instant,
    last_modeldef_request: Option<Instant>,
}

struct Shared {
    state: Mutex<State>,
    arrived: Condvar,
    stop: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic in a receiver must not poison the device.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// OptiTrack Motive over NatNet, as a `PoseTracker`.
///
/// `connect` does the handshake (CONNECT → SERVERINFO, REQUEST_MODELDEF → MODELDEF) on the
/// calling thread, bounded by the configured timeouts; then receiver threads keep the latest
/// pose of each body, send KEEPALIVE (unicast), re-read MODELDEF when Motive flags a change or
/// an unknown id appears, and re-CONNECT after silence. `pose()` never blocks on the network.
pub struct NatNetTracker {
    config: NatNetConfig,
    clock: SharedClock,
    command: UdpSocket,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    started_at: Timestamp,
}

fn sock_err(e: std::io::Error) -> NatNetError {
    NatNetError::Socket(e.to_string())
}

impl NatNetTracker {
    /// Connects to Motive and starts receiving. Blocks at most
    /// `2 × handshake_attempts × handshake_timeout`. Does not wait for a first frame
    /// (see [`NatNetTracker::wait_for_frames`]).
    pub fn connect(config: NatNetConfig, clock: SharedClock) -> Result<Self, NatNetError> {
        let server = SocketAddr::V4(SocketAddrV4::new(config.server, config.command_port));
        let command = UdpSocket::bind((config.local_interface, 0)).map_err(sock_err)?;
        command.set_read_timeout(Some(POLL)).map_err(sock_err)?;
        let data = match config.transport {
            Transport::Unicast => None,
            Transport::Multicast { group } => {
                // Bound to the group, not 0.0.0.0: only that group's datagrams arrive.
                let s = UdpSocket::bind((group, config.data_port)).map_err(sock_err)?;
                s.join_multicast_v4(&group, &config.local_interface)
                    .map_err(sock_err)?;
                s.set_read_timeout(Some(POLL)).map_err(sock_err)?;
                Some(s)
            }
        };
        let mut stats = NatNetStats::default();
        let mut buf = vec![0u8; MAX_DATAGRAM];
        let connect = wire::connect_datagram(config.version_override);

        // CONNECT → SERVERINFO.
        let mut info = None;
        for _ in 0..config.handshake_attempts.max(1) {
            command.send_to(&connect, server).map_err(sock_err)?;
            stats.connects_sent += 1;
            if let Some(Incoming::ServerInfo(s)) = await_reply(
                &command,
                &mut buf,
                config.server,
                wire::id::SERVERINFO,
                Version::new(0, 0, 0, 0),
                config.handshake_timeout,
            ) {
                info = Some(s);
                break;
            }
        }
        let Some(server_info) = info else {
            return Err(NatNetError::NoServerInfo {
                server,
                attempts: stats.connects_sent as u32,
            });
        };
        stats.serverinfos += 1;
        let version = config
            .version_override
            .unwrap_or(server_info.natnet_version);
        if Layout::of(version).is_none() {
            return Err(NatNetError::UnsupportedVersion(version));
        }

        // REQUEST_MODELDEF → MODELDEF.
        let mut model = None;
        for _ in 0..config.handshake_attempts.max(1) {
            command
                .send_to(&wire::request_modeldef_datagram(), server)
                .map_err(sock_err)?;
            stats.modeldef_requests += 1;
            if let Some(Incoming::ModelDef(m)) = await_reply(
                &command,
                &mut buf,
                config.server,
                wire::id::MODELDEF,
                version,
                config.handshake_timeout,
            ) {
                model = Some(m);
                break;
            }
        }
        let Some(model) = model else {
            return Err(NatNetError::NoModelDef {
                server,
                attempts: stats.modeldef_requests as u32,
            });
        };
        stats.modeldefs += 1;

        let mut state = State {
            server: server_info,
            version,
            names: HashMap::new(),
            order: Vec::new(),
            latest: HashMap::new(),
            last_frame: None,
            rate: VecDeque::with_capacity(RATE_WINDOW),
            stats,
            last_decode_error: None,
            last_frame_at: Instant::now(),
            last_modeldef_request: None,
        };
        state.set_model(&model);
        let shared = Arc::new(Shared {
            state: Mutex::new(state),
            arrived: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let started_at = clock.now();
        let mut threads = Vec::new();
        let cmd = Receiver {
            socket: command.try_clone().map_err(sock_err)?,
            shared: Arc::clone(&shared),
            clock: Arc::clone(&clock),
            config: config.clone(),
            server,
            maintains_link: true,
        };
        threads.push(
            std::thread::Builder::new()
                .name("natnet-command".into())
                .spawn(move || cmd.run())
                .map_err(sock_err)?,
        );
        if let Some(data) = data {
            let rx = Receiver {
                socket: data,
                shared: Arc::clone(&shared),
                clock: Arc::clone(&clock),
                config: config.clone(),
                server,
                maintains_link: false,
            };
            threads.push(
                std::thread::Builder::new()
                    .name("natnet-data".into())
                    .spawn(move || rx.run())
                    .map_err(sock_err)?,
            );
        }
        Ok(Self {
            config,
            clock,
            command,
            shared,
            threads,
            started_at,
        })
    }

    pub fn config(&self) -> &NatNetConfig {
        &self.config
    }

    /// The server, the version in use, the bodies and the measured frame rate.
    pub fn info(&self) -> NatNetInfo {
        let st = self.shared.lock();
        NatNetInfo {
            app_name: st.server.app_name.clone(),
            app_version: st.server.app_version,
            server_natnet_version: st.server.natnet_version,
            natnet_version: st.version,
            // `connect` refused versions without a layout; the fallback is never used.
            layout: Layout::of(st.version).unwrap_or(Layout::V4_1),
            high_res_clock_frequency: st.server.high_res_clock_frequency,
            data_port: st.server.data_port,
            multicast: st.server.multicast,
            multicast_group: st.server.multicast_group,
            bodies: st.order.clone(),
            frame_rate_hz: st.frame_rate(),
        }
    }

    pub fn stats(&self) -> NatNetStats {
        self.shared.lock().stats.clone()
    }

    /// Why the last rejected datagram was rejected.
    pub fn last_decode_error(&self) -> Option<DecodeError> {
        self.shared.lock().last_decode_error.clone()
    }

    /// Blocks until `n` frames have been accepted in total, or `timeout` (wall time) passes.
    pub fn wait_for_frames(&self, n: u64, timeout: Duration) -> bool {
        let st = self.shared.lock();
        let (st, _) = self
            .shared
            .arrived
            .wait_timeout_while(st, timeout, |s| s.stats.frames < n)
            .unwrap_or_else(|p| p.into_inner());
        st.stats.frames >= n
    }

    /// Asks Motive for MODELDEF again (the receiver also does this by itself when a frame
    /// flags a change or carries an unknown id).
    pub fn refresh_model(&self) -> Result<(), DeviceError> {
        self.shared.lock().stats.modeldef_requests += 1;
        self.command
            .send_to(
                &wire::request_modeldef_datagram(),
                SocketAddrV4::new(self.config.server, self.config.command_port),
            )
            .map(|_| ())
            .map_err(|e| DeviceError::Fault(format!("NatNet: cannot send REQUEST_MODELDEF: {e}")))
    }

    /// The body's latest state with the frame's stamps. Errors as [`PoseTracker::pose`].
    pub fn report(&self, body: &str) -> Result<BodyReport, DeviceError> {
        let now = self.clock.now();
        let st = self.shared.lock();
        let Some(&id) = st.names.get(body) else {
            return Err(DeviceError::UnknownBody {
                body: body.into(),
                known: st
                    .order
                    .iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let Some(latest) = st.latest.get(&id).copied() else {
            // Named by MODELDEF, never in a frame yet.
            return Err(DeviceError::StaleData {
                age: now.saturating_sub(self.started_at),
            });
        };
        let freq = st.server.high_res_clock_frequency;
        drop(st);
        let age = now.saturating_sub(latest.stamp);
        if age > self.config.stale_after {
            return Err(DeviceError::StaleData { age });
        }
        let Some(pose) = latest.good else {
            return Err(DeviceError::LostTrack { body: body.into() });
        };
        Ok(BodyReport {
            tracked: TrackedPose {
                pose,
                valid: latest.valid,
                stamp: latest.stamp,
            },
            id,
            frame_number: latest.frame_number,
            motive_timestamp: latest.motive_timestamp,
            mid_exposure_secs: (freq > 0).then(|| latest.mid_exposure_ticks as f64 / freq as f64),
            mean_marker_error: latest.mean_marker_error,
        })
    }

    /// Sends DISCONNECT (best effort) and joins the receivers; returns the final counters.
    pub fn close(mut self) -> NatNetStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        if self.threads.is_empty() {
            return;
        }
        let _ = self.command.send_to(
            &wire::disconnect_datagram(),
            SocketAddrV4::new(self.config.server, self.config.command_port),
        );
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for NatNetTracker {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl std::fmt::Debug for NatNetTracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NatNetTracker")
            .field("server", &self.config.server)
            .field("command_port", &self.config.command_port)
            .field("transport", &self.config.transport)
            .finish_non_exhaustive()
    }
}

impl PoseTracker for NatNetTracker {
    /// MODELDEF's rigid-body names, in MODELDEF order.
    fn bodies(&self) -> Vec<String> {
        self.shared
            .lock()
            .order
            .iter()
            .map(|(n, _)| n.clone())
            .collect()
    }

    /// The latest pose of `body`, in the cell frame.
    ///
    /// - a name MODELDEF does not (or no longer) list: `UnknownBody`;
    /// - no frame with the body for `stale_after` (injected clock), or none yet: `StaleData`;
    /// - tracking-valid bit clear: `valid: false` with the last good pose, or `LostTrack` if
    ///   the body was never tracked since connecting.
    fn pose(&self, body: &str) -> Result<TrackedPose, DeviceError> {
        self.report(body).map(|r| r.tracked)
    }
}

/// Waits for a datagram of message `want` from `server`, skipping others (frames arrive on the
/// same socket in unicast). `None` after `timeout`.
fn await_reply(
    socket: &UdpSocket,
    buf: &mut [u8],
    server: Ipv4Addr,
    want: u16,
    version: Version,
    timeout: Duration,
) -> Option<Incoming> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        match socket.recv_from(buf) {
            Ok((n, from)) if from.ip() == IpAddr::V4(server) => {
                let Some(datagram) = buf.get(..n) else {
                    continue;
                };
                if wire::message_id(datagram) == Ok(want)
                    && let Ok(m) = wire::decode(datagram, version)
                {
                    return Some(m);
                }
            }
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            // ICMP port unreachable (no server yet) and the like: wait, then retry.
            Err(_) => std::thread::sleep(POLL),
        }
    }
    None
}

impl State {
    fn set_model(&mut self, bodies: &[BodyDescription]) {
        self.names = bodies.iter().map(|b| (b.name.clone(), b.id)).collect();
        self.order = bodies.iter().map(|b| (b.name.clone(), b.id)).collect();
        let ids: Vec<i32> = bodies.iter().map(|b| b.id).collect();
        // A body that left MODELDEF takes its last pose with it.
        self.latest.retain(|id, _| ids.contains(id));
    }

    fn frame_rate(&self) -> Option<f64> {
        let (first, last) = (self.rate.front()?, self.rate.back()?);
        let span = last - first;
        (self.rate.len() >= 2 && span > 0.0).then(|| (self.rate.len() - 1) as f64 / span)
    }
}

struct Receiver {
    socket: UdpSocket,
    shared: Arc<Shared>,
    clock: SharedClock,
    config: NatNetConfig,
    server: SocketAddr,
    /// The command-socket receiver also sends KEEPALIVE and re-CONNECTs.
    maintains_link: bool,
}

impl Receiver {
    fn run(self) {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        let mut last_keepalive = Instant::now();
        let mut last_connect = Instant::now();
        while !self.shared.stop.load(Ordering::SeqCst) {
            match self.socket.recv_from(&mut buf) {
                Ok((n, from)) => {
                    if from.ip() != IpAddr::V4(self.config.server) {
                        self.shared.lock().stats.foreign += 1;
                    } else if let Some(d) = buf.get(..n) {
                        self.handle(d);
                    }
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(_) => {
                    self.shared.lock().stats.receive_errors += 1;
                    std::thread::sleep(POLL);
                }
            }
            if self.maintains_link {
                self.maintain(&mut last_keepalive, &mut last_connect);
            }
        }
    }

    fn send(&self, datagram: &[u8]) -> bool {
        self.socket.send_to(datagram, self.server).is_ok()
    }

    fn maintain(&self, last_keepalive: &mut Instant, last_connect: &mut Instant) {
        let ka = self.config.keepalive_interval;
        if self.config.transport == Transport::Unicast
            && !ka.is_zero()
            && last_keepalive.elapsed() >= ka
        {
            *last_keepalive = Instant::now();
            if self.send(&wire::keepalive_datagram()) {
                self.shared.lock().stats.keepalives_sent += 1;
            }
        }
        let silent_for = self.shared.lock().last_frame_at.elapsed();
        let every = self.config.reconnect_after;
        if silent_for >= every && last_connect.elapsed() >= every {
            *last_connect = Instant::now();
            let mut st = self.shared.lock();
            st.stats.connects_sent += 1;
            // A restarted Motive counts frames from its start again.
            st.last_frame = None;
            drop(st);
            self.send(&wire::connect_datagram(self.config.version_override));
        }
    }

    fn request_modeldef(&self, st: &mut State) {
        if st
            .last_modeldef_request
            .is_some_and(|t| t.elapsed() < MODELDEF_RETRY)
        {
            return;
        }
        st.last_modeldef_request = Some(Instant::now());
        st.stats.modeldef_requests += 1;
        let _ = self
            .socket
            .send_to(&wire::request_modeldef_datagram(), self.server);
    }

    fn handle(&self, datagram: &[u8]) {
        let stamp = self.clock.now();
        let mut st = self.shared.lock();
        st.stats.datagrams += 1;
        let decoded = wire::decode(datagram, st.version);
        match decoded {
            Err(e) => {
                st.stats.decode_errors += 1;
                st.last_decode_error = Some(e);
            }
            Ok(Incoming::ServerInfo(s)) => {
                st.stats.serverinfos += 1;
                if self.config.version_override.is_none() && Layout::of(s.natnet_version).is_some()
                {
                    st.version = s.natnet_version;
                }
                st.server = s;
                st.last_frame = None;
                // After a (re)connect the bodies may have changed.
                st.last_modeldef_request = None;
                self.request_modeldef(&mut st);
            }
            Ok(Incoming::ModelDef(m)) => {
                st.stats.modeldefs += 1;
                st.set_model(&m);
            }
            Ok(Incoming::Frame(f)) => {
                if self.accept(&mut st, &f, stamp) {
                    drop(st);
                    self.shared.arrived.notify_all();
                }
            }
            Ok(Incoming::Other { .. }) => st.stats.other_messages += 1,
        }
    }

    /// Sequencing by frameNumber, then the bodies. Returns whether the frame was accepted.
    fn accept(&self, st: &mut State, f: &Frame, stamp: Timestamp) -> bool {
        if let Some(last) = st.last_frame {
            let step = i64::from(f.frame_number.wrapping_sub(last));
            if (-REORDER_WINDOW..=0).contains(&step) {
                st.stats.stale_frames += 1;
                return false;
            }
            if step < -REORDER_WINDOW {
                st.stats.frame_resets += 1;
                st.rate.clear();
            } else if step > FRAME_JUMP {
                st.stats.frame_jumps += 1;
                st.rate.clear();
            } else {
                st.stats.dropped_frames += (step - 1) as u64;
            }
        }
        st.last_frame = Some(f.frame_number);
        st.last_frame_at = Instant::now();
        st.stats.frames += 1;
        if st.rate.len() == RATE_WINDOW {
            st.rate.pop_front();
        }
        if st.rate.back().is_some_and(|&t| f.timestamp <= t) {
            st.rate.clear();
        }
        st.rate.push_back(f.timestamp);

        let mut unknown = false;
        for b in &f.bodies {
            if !st.order.iter().any(|(_, id)| *id == b.id) {
                st.stats.unknown_ids += 1;
                unknown = true;
                continue;
            }
            let previous = st.latest.get(&b.id).and_then(|l| l.good);
            let good = if b.tracking_valid {
                Some(self.config.motive_to_cell * motive_pose(b.position, b.orientation))
            } else {
                previous
            };
            st.latest.insert(
                b.id,
                Latest {
                    good,
                    valid: b.tracking_valid,
                    stamp,
                    frame_number: f.frame_number,
                    motive_timestamp: f.timestamp,
                    mid_exposure_ticks: f.camera_mid_exposure,
                    mean_marker_error: b.mean_marker_error,
                },
            );
        }
        if unknown || f.models_changed() {
            self.request_modeldef(st);
        }
        true
    }
}

/// A Motive pose from the wire's f32 position and `[qx, qy, qz, qw]` (normalised: decoding
/// already refused quaternions far from unit length).
pub fn motive_pose(position: [f32; 3], q: [f32; 4]) -> Pose {
    let quat = Quaternion::new(
        f64::from(q[3]),
        f64::from(q[0]),
        f64::from(q[1]),
        f64::from(q[2]),
    );
    let rotation = if quat.norm() > 0.0 {
        UnitQuaternion::from_quaternion(quat)
    } else {
        UnitQuaternion::identity()
    };
    Isometry3::from_parts(
        Translation3::new(
            f64::from(position[0]),
            f64::from(position[1]),
            f64::from(position[2]),
        ),
        rotation,
    )
}
