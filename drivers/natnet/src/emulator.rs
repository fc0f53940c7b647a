//! A loopback Motive for tests and `emulate`: NatNet on 127.0.0.1 (command port ephemeral or
//! chosen), CONNECT → SERVERINFO, REQUEST_MODELDEF → MODELDEF, REQUEST → RESPONSE, KEEPALIVE,
//! FRAMEOFDATA at a set rate by unicast to connected clients or to a multicast group on the
//! loopback interface (TTL 0: nothing leaves the host).
//!
//! A test sets the rigid bodies (name, id, Motive-frame pose, tracking valid), the version it
//! speaks, and the faults of protocols.md §5 as switches ([`Faults`]), plus one-shot faults:
//! [`NatNetEmulator::send_raw`], [`NatNetEmulator::jump_frames`], [`NatNetEmulator::restart`].
//!
//! Pacing uses `std::time::Instant`: the emulator plays a device with its own clock.
//!
//! ```
//! use driver_api::{PoseTracker, WallClock};
//! use driver_natnet::emulator::{EmulatedBody, NatNetEmulator};
//! use driver_natnet::NatNetTracker;
//! use std::{sync::Arc, time::Duration};
//!
//! let emu = NatNetEmulator::start()?;
//! emu.set_body(EmulatedBody::at("pin", 1, [0.1, 0.2, 0.3]));
//! let tracker = NatNetTracker::connect(emu.tracker_config(), Arc::new(WallClock::new()))?;
//! assert!(tracker.wait_for_frames(2, Duration::from_secs(2)));
//! assert_eq!(tracker.bodies(), vec!["pin".to_string()]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::config::{NatNetConfig, Transport};
use crate::wire::{
    self, BodyDescription, BodySample, Frame, MULTICAST_GROUP, ServerDescription, Version,
};
use driver_api::Pose;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const LOOPBACK: Ipv4Addr = Ipv4Addr::LOCALHOST;
const POLL: Duration = Duration::from_millis(2);
/// High-resolution clock the emulator reports (Motive reports its QPC frequency; 10 MHz is
/// typical).
pub const CLOCK_HZ: u64 = 10_000_000;

/// How the emulated Motive streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmulatorTransport {
    /// To every client that sent CONNECT, from the command socket.
    Unicast,
    /// To `group:data_port` via the loopback interface (`data_port` 0: a free port is chosen).
    Multicast { group: Ipv4Addr, data_port: u16 },
}

/// The emulated Motive's setup.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// The NatNet version SERVERINFO advertises and frames use (see [`Faults::stream_version`]).
    pub version: Version,
    /// Frames per second (Motive streams at the camera rate: 120 or 240 Hz for Prime 17W).
    pub rate_hz: f64,
    pub app_name: String,
    pub app_version: Version,
    pub transport: EmulatorTransport,
    /// The command port on 127.0.0.1 (0 = ephemeral).
    pub command_port: u16,
    /// A unicast client that sent nothing (no KEEPALIVE) for this long is dropped.
    pub client_timeout: Duration,
}

impl Default for EmulatorConfig {
    /// NatNet 4.1 at 120 Hz, unicast, an ephemeral port, clients dropped after 5 s of silence.
    fn default() -> Self {
        Self {
            version: Version::new(4, 1, 0, 0),
            rate_hz: 120.0,
            // Says it is emulated, so a probe cannot mistake it for Motive.
            app_name: "NatNet emulator".into(),
            app_version: Version::new(0, 1, 0, 0),
            transport: EmulatorTransport::Unicast,
            command_port: 0,
            client_timeout: Duration::from_secs(5),
        }
    }
}

/// A rigid body as the emulator streams it, in Motive's (y-up) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatedBody {
    pub name: String,
    pub id: i32,
    pub pose: Pose,
    pub valid: bool,
    /// Listed in MODELDEF (false: streamed in frames under an id MODELDEF does not name).
    pub in_modeldef: bool,
}

impl EmulatedBody {
    /// A tracked body at `xyz` (Motive frame), identity orientation.
    pub fn at(name: &str, id: i32, xyz: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            id,
            pose: Isometry3::from_parts(
                Translation3::new(xyz[0], xyz[1], xyz[2]),
                UnitQuaternion::identity(),
            ),
            valid: true,
            in_modeldef: true,
        }
    }
}

/// Fault switches (protocols.md §5). All off by default.
#[derive(Debug, Clone, PartialEq)]
pub struct Faults {
    /// Stop streaming (frames are not sent; commands are still answered).
    pub silent: bool,
    /// Send an untracked body's pose as zeros (Motive may zero or repeat it).
    pub zero_pose_when_lost: bool,
    /// Cut every frame to this many bytes.
    pub truncate_frames_to: Option<usize>,
    /// Stream frames in this version while SERVERINFO advertises `EmulatorConfig::version`.
    pub stream_version: Option<Version>,
    /// Do not answer CONNECT (no SERVERINFO reply).
    pub ignore_connect: bool,
    /// Do not answer REQUEST_MODELDEF.
    pub ignore_modeldef: bool,
    /// frameNumber advances by this much per frame (1 normally; 3 loses two in between).
    pub frame_step: i32,
    /// Send every frame twice.
    pub duplicate_frames: bool,
    /// Send every second pair of frames in swapped order.
    pub reorder_frames: bool,
    /// Set the tracked-models-changed bit (params bit 1) in every frame.
    pub models_changed_bit: bool,
    /// Send a message with an unknown id (77) before every frame.
    pub unknown_message: bool,
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            silent: false,
            zero_pose_when_lost: false,
            truncate_frames_to: None,
            stream_version: None,
            ignore_connect: false,
            ignore_modeldef: false,
            frame_step: 1,
            duplicate_frames: false,
            reorder_frames: false,
            models_changed_bit: false,
            unknown_message: false,
        }
    }
}

/// What the emulator received and sent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EmulatorCounts {
    pub connects: u64,
    /// The bitstream versions CONNECTs asked for (None: the current one).
    pub requested_versions: Vec<Option<Version>>,
    pub modeldef_requests: u64,
    pub keepalives: u64,
    pub requests: u64,
    pub disconnects: u64,
    pub unknown: u64,
    pub frames_sent: u64,
    pub clients_dropped: u64,
}

#[derive(Debug, Clone, Copy)]
struct Client {
    addr: SocketAddr,
    last_heard: Instant,
}

#[derive(Debug)]
struct EmuState {
    bodies: Vec<EmulatedBody>,
    faults: Faults,
    frame_number: i32,
    /// The frame held back by reordering.
    held: Option<Vec<u8>>,
    pair: u64,
    clients: Vec<Client>,
    raw: VecDeque<Vec<u8>>,
    counts: EmuCountsInner,
    models_changed_once: bool,
}

type EmuCountsInner = EmulatorCounts;

struct EmuShared {
    state: Mutex<EmuState>,
    stop: AtomicBool,
    config: EmulatorConfig,
    data_port: u16,
    group: Option<Ipv4Addr>,
}

impl EmuShared {
    fn lock(&self) -> MutexGuard<'_, EmuState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// An emulated Motive on 127.0.0.1. Dropping it stops its threads.
pub struct NatNetEmulator {
    shared: Arc<EmuShared>,
    command: SocketAddr,
    threads: Vec<JoinHandle<()>>,
}

impl NatNetEmulator {
    /// NatNet 4.1 at 120 Hz, unicast, on an ephemeral port.
    pub fn start() -> std::io::Result<Self> {
        Self::with_config(EmulatorConfig::default())
    }

    /// Binds 127.0.0.1 and starts the command and stream threads. Fails before any thread
    /// starts (e.g. `AddrInUse`).
    pub fn with_config(config: EmulatorConfig) -> std::io::Result<Self> {
        let command = UdpSocket::bind((LOOPBACK, config.command_port))?;
        command.set_read_timeout(Some(POLL))?;
        let command_addr = command.local_addr()?;
        let (group, data_port, out) = match config.transport {
            EmulatorTransport::Unicast => (None, command_addr.port(), command.try_clone()?),
            EmulatorTransport::Multicast { group, data_port } => {
                let port = if data_port == 0 {
                    // A port free right now on loopback; the client binds it after SERVERINFO.
                    UdpSocket::bind((LOOPBACK, 0))?.local_addr()?.port()
                } else {
                    data_port
                };
                // Bound to 127.0.0.1, so Linux routes the group via lo; TTL 0 keeps every
                // datagram on this host even if it did not.
                let s = UdpSocket::bind((LOOPBACK, 0))?;
                s.set_multicast_ttl_v4(0)?;
                s.set_multicast_loop_v4(true)?;
                (Some(group), port, s)
            }
        };
        let shared = Arc::new(EmuShared {
            state: Mutex::new(EmuState {
                bodies: Vec::new(),
                faults: Faults::default(),
                frame_number: 0,
                held: None,
                pair: 0,
                clients: Vec::new(),
                raw: VecDeque::new(),
                counts: EmulatorCounts::default(),
                models_changed_once: false,
            }),
            stop: AtomicBool::new(false),
            config,
            data_port,
            group,
        });
        let cmd = {
            let shared = Arc::clone(&shared);
            let socket = command.try_clone()?;
            std::thread::Builder::new()
                .name("natnet-emu-command".into())
                .spawn(move || command_loop(&shared, &socket))?
        };
        let stream = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("natnet-emu-stream".into())
                .spawn(move || stream_loop(&shared, &out))?
        };
        Ok(Self {
            shared,
            command: command_addr,
            threads: vec![cmd, stream],
        })
    }

    /// The command socket's address (127.0.0.1:port).
    pub fn command_addr(&self) -> SocketAddr {
        self.command
    }

    /// The data port SERVERINFO advertises (in unicast, the command port).
    pub fn data_port(&self) -> u16 {
        self.shared.data_port
    }

    /// A tracker configuration for this emulator: loopback, its ports and transport, the
    /// default transform, and timeouts short enough for tests.
    pub fn tracker_config(&self) -> NatNetConfig {
        let mut c = NatNetConfig::new(LOOPBACK);
        c.command_port = self.command.port();
        c.data_port = self.shared.data_port;
        c.local_interface = LOOPBACK;
        if let Some(group) = self.shared.group {
            c.transport = Transport::Multicast { group };
        }
        c.handshake_timeout = Duration::from_millis(200);
        c.reconnect_after = Duration::from_millis(200);
        c
    }

    /// Adds the body, or replaces the one with the same name.
    pub fn set_body(&self, body: EmulatedBody) {
        let mut st = self.shared.lock();
        st.bodies.retain(|b| b.name != body.name);
        st.bodies.push(body);
    }

    /// Moves a body (Motive frame).
    pub fn set_pose(&self, name: &str, pose: Pose) {
        self.with_body(name, |b| b.pose = pose);
    }

    /// Sets a body's tracking-valid bit.
    pub fn set_valid(&self, name: &str, valid: bool) {
        self.with_body(name, |b| b.valid = valid);
    }

    /// Lists or unlists a body in MODELDEF; frames keep streaming it. The next frame flags the
    /// change (params bit 1), as Motive does when its asset list changes.
    pub fn set_in_modeldef(&self, name: &str, listed: bool) {
        self.with_body(name, |b| b.in_modeldef = listed);
        self.shared.lock().models_changed_once = true;
    }

    /// Removes a body from frames and MODELDEF, flagging the change in the next frame.
    pub fn remove_body(&self, name: &str) {
        let mut st = self.shared.lock();
        st.bodies.retain(|b| b.name != name);
        st.models_changed_once = true;
    }

    fn with_body(&self, name: &str, f: impl FnOnce(&mut EmulatedBody)) {
        if let Some(b) = self
            .shared
            .lock()
            .bodies
            .iter_mut()
            .find(|b| b.name == name)
        {
            f(b);
        }
    }

    /// Changes the fault switches.
    pub fn set_faults(&self, f: impl FnOnce(&mut Faults)) {
        f(&mut self.shared.lock().faults);
    }

    /// Sends these bytes to every client (or the group) before the next frame: garbage,
    /// truncated or foreign datagrams.
    pub fn send_raw(&self, datagram: Vec<u8>) {
        self.shared.lock().raw.push_back(datagram);
    }

    /// frameNumber jumps by `n` (negative: backwards) at the next frame.
    pub fn jump_frames(&self, n: i32) {
        let mut st = self.shared.lock();
        st.frame_number = st.frame_number.wrapping_add(n);
    }

    /// A Motive restart: clients are forgotten (a unicast client must CONNECT again) and
    /// frameNumber starts again from 0.
    pub fn restart(&self) {
        let mut st = self.shared.lock();
        st.clients.clear();
        st.frame_number = 0;
        st.held = None;
    }

    pub fn counts(&self) -> EmulatorCounts {
        self.shared.lock().counts.clone()
    }

    /// Unicast clients currently streamed to.
    pub fn clients(&self) -> Vec<SocketAddr> {
        self.shared.lock().clients.iter().map(|c| c.addr).collect()
    }

    /// The datagram the emulator would send as MODELDEF now (for byte-level tests).
    pub fn modeldef_datagram(&self) -> Vec<u8> {
        let st = self.shared.lock();
        modeldef_bytes(&st, self.shared.config.version)
    }

    /// Stops the threads.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for NatNetEmulator {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl std::fmt::Debug for NatNetEmulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NatNetEmulator")
            .field("command", &self.command)
            .field("version", &self.shared.config.version)
            .finish_non_exhaustive()
    }
}

fn modeldef_bytes(st: &EmuState, version: Version) -> Vec<u8> {
    let bodies: Vec<BodyDescription> = st
        .bodies
        .iter()
        .filter(|b| b.in_modeldef)
        .map(|b| BodyDescription {
            name: b.name.clone(),
            id: b.id,
            parent_id: -1,
            offset: [0.0; 3],
        })
        .collect();
    // Names with interior NULs are the only refusal; fall back to an empty MODELDEF.
    wire::modeldef_datagram(&bodies, version)
        .or_else(|_| wire::modeldef_datagram(&[], version))
        .unwrap_or_default()
}

fn serverinfo(shared: &EmuShared) -> Vec<u8> {
    let c = &shared.config;
    wire::serverinfo_datagram(&ServerDescription {
        app_name: c.app_name.clone(),
        app_version: c.app_version,
        natnet_version: c.version,
        high_res_clock_frequency: CLOCK_HZ,
        data_port: shared.data_port,
        multicast: shared.group.is_some(),
        multicast_group: shared.group.unwrap_or(MULTICAST_GROUP),
    })
}

fn command_loop(shared: &EmuShared, socket: &UdpSocket) {
    let mut buf = vec![0u8; 65_536];
    while !shared.stop.load(Ordering::SeqCst) {
        let (n, from) = match socket.recv_from(&mut buf) {
            Ok(r) => r,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            // ICMP from a client that went away: keep serving.
            Err(_) => continue,
        };
        let Some(datagram) = buf.get(..n) else {
            continue;
        };
        let Ok(id) = wire::message_id(datagram) else {
            shared.lock().counts.unknown += 1;
            continue;
        };
        let mut st = shared.lock();
        if let Some(c) = st.clients.iter_mut().find(|c| c.addr == from) {
            c.last_heard = Instant::now();
        }
        let reply = match id {
            wire::id::CONNECT => {
                st.counts.connects += 1;
                st.counts
                    .requested_versions
                    .push(wire::connect_requested_version(datagram));
                if st.faults.ignore_connect {
                    None
                } else {
                    if shared.group.is_none() && !st.clients.iter().any(|c| c.addr == from) {
                        st.clients.push(Client {
                            addr: from,
                            last_heard: Instant::now(),
                        });
                    }
                    Some(serverinfo(shared))
                }
            }
            wire::id::REQUEST_MODELDEF => {
                st.counts.modeldef_requests += 1;
                (!st.faults.ignore_modeldef).then(|| modeldef_bytes(&st, shared.config.version))
            }
            wire::id::KEEPALIVE => {
                st.counts.keepalives += 1;
                None
            }
            wire::id::REQUEST => {
                st.counts.requests += 1;
                Some(wire::response_int_datagram(0))
            }
            wire::id::DISCONNECT => {
                st.counts.disconnects += 1;
                st.clients.retain(|c| c.addr != from);
                None
            }
            _ => {
                st.counts.unknown += 1;
                Some(wire::bare_datagram(wire::id::UNRECOGNIZED_REQUEST))
            }
        };
        drop(st);
        if let Some(r) = reply {
            let _ = socket.send_to(&r, from);
        }
    }
}

fn frame_bytes(shared: &EmuShared, st: &mut EmuState) -> Vec<u8> {
    let version = st.faults.stream_version.unwrap_or(shared.config.version);
    let frame_number = st.frame_number;
    let secs = f64::from(frame_number) / shared.config.rate_hz.max(1.0);
    let ticks = (secs.max(0.0) * CLOCK_HZ as f64) as u64;
    let zero = st.faults.zero_pose_when_lost;
    let bodies = st
        .bodies
        .iter()
        .map(|b| {
            let (p, q) = if !b.valid && zero {
                ([0.0; 3], [0.0, 0.0, 0.0, 0.0])
            } else {
                let t = b.pose.translation.vector;
                let q = b.pose.rotation.into_inner();
                (
                    [t.x as f32, t.y as f32, t.z as f32],
                    [q.i as f32, q.j as f32, q.k as f32, q.w as f32],
                )
            };
            BodySample {
                id: b.id,
                position: p,
                orientation: q,
                mean_marker_error: 0.0002,
                tracking_valid: b.valid,
            }
        })
        .collect();
    let changed = st.faults.models_changed_bit || std::mem::take(&mut st.models_changed_once);
    let frame = Frame {
        frame_number,
        bodies,
        timestamp: secs,
        camera_mid_exposure: ticks,
        transmit: ticks,
        params: if changed {
            wire::FRAME_MODELS_CHANGED
        } else {
            0
        },
    };
    let mut bytes = wire::frame_datagram(&frame, version).unwrap_or_default();
    if let Some(n) = st.faults.truncate_frames_to {
        bytes.truncate(n);
    }
    bytes
}

fn stream_loop(shared: &EmuShared, out: &UdpSocket) {
    let period = Duration::from_secs_f64(1.0 / shared.config.rate_hz.clamp(1.0, 10_000.0));
    let mut next = Instant::now();
    while !shared.stop.load(Ordering::SeqCst) {
        let now = Instant::now();
        if now < next {
            std::thread::sleep((next - now).min(POLL));
            continue;
        }
        next += period;
        // Lateness beyond a few frames is not caught up (as a real stream would not).
        if next + period * 4 < now {
            next = now + period;
        }
        let mut st = shared.lock();
        let timeout = shared.config.client_timeout;
        let before = st.clients.len();
        st.clients.retain(|c| c.last_heard.elapsed() < timeout);
        st.counts.clients_dropped += (before - st.clients.len()) as u64;
        let targets: Vec<SocketAddr> = match shared.group {
            Some(g) => vec![SocketAddr::V4(SocketAddrV4::new(g, shared.data_port))],
            None => st.clients.iter().map(|c| c.addr).collect(),
        };
        let mut datagrams: Vec<Vec<u8>> = st.raw.drain(..).collect();
        if !st.faults.silent {
            if st.faults.unknown_message {
                datagrams.push(wire::bare_datagram(77));
            }
            let frame = frame_bytes(shared, &mut st);
            st.frame_number = st.frame_number.wrapping_add(st.faults.frame_step);
            st.counts.frames_sent += 1;
            if st.faults.reorder_frames {
                // Pairs (a, b) go out as (b, a) every other pair.
                st.pair += 1;
                match st.held.take() {
                    Some(a) => {
                        datagrams.push(frame);
                        datagrams.push(a);
                    }
                    None if st.pair % 4 == 1 => st.held = Some(frame),
                    None => datagrams.push(frame),
                }
            } else if st.faults.duplicate_frames {
                datagrams.push(frame.clone());
                datagrams.push(frame);
            } else {
                datagrams.push(frame);
            }
        }
        drop(st);
        for d in &datagrams {
            for t in &targets {
                let _ = out.send_to(d, *t);
            }
        }
    }
}

impl NatNetEmulator {
    /// The IP the emulator is bound to (always 127.0.0.1).
    pub fn ip(&self) -> IpAddr {
        IpAddr::V4(LOOPBACK)
    }
}
