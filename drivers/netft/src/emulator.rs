//! A loopback Net F/T box for tests: RDT over UDP, READCALINFO over TCP, `netftapi2.xml` over
//! HTTP, on 127.0.0.1 ephemeral ports ([`NetFtEmulator::start`]) or on the ports a caller names
//! ([`NetFtEmulator::bind`], for a cell file's `emulate`).
//!
//! The emulator keeps the box's behaviour that the driver depends on: it streams to the address
//! that sent the last start command (or the extended request's destination), numbers records
//! from 1 in each stream, counts ft_sequence from its own start, honours sample_count, stop,
//! the software bias (the current counts become the zero) and the threshold-latch reset. A test
//! scripts the wrench (in SI, turned into counts through the emulator's calibration), the status
//! word, lost datagrams, raw (malformed) datagrams, ignored start commands, and silence.
//!
//! Pacing uses `std::time::Instant`: the emulator plays a device with its own clock, it is not a
//! driver.
//!
//! ```
//! use driver_api::{ForceTorqueSensor, WallClock, Wrench};
//! use driver_netft::{emulator::NetFtEmulator, NetFtSensor};
//! use nalgebra::Vector3;
//! use std::{sync::Arc, time::Duration};
//!
//! let emu = NetFtEmulator::start()?;
//! emu.set_wrench(&Wrench::new(Vector3::new(0.0, 0.0, -5.0), Vector3::zeros()));
//! let ft = NetFtSensor::connect(emu.sensor_config(), Arc::new(WallClock::new()))?;
//! let r = ft.wait_for_record(Duration::from_secs(2))?;
//! assert!((r.wrench.force.z + 5.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::calibration::{CALINFO_REQUEST_LEN, Calibration, READCALINFO};
use crate::protocol::{Command, RECORD_LEN, RdtStatus, Record, Request};
use crate::sensor::{CalibrationSetting, NetFtConfig};
use driver_api::Wrench;
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the emulated box reports about itself in `netftapi2.xml` (see [`crate::info`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorIdentity {
    /// `mfgdigsn`.
    pub serial_number: String,
    /// `mfgdigver`.
    pub firmware_version: String,
    /// `cfgnam`.
    pub configuration_name: String,
    /// `cfgcalsn`.
    pub calibration_serial: String,
}

impl Default for EmulatorIdentity {
    /// Names that say they are emulated, so a probe cannot mistake them for a real box.
    fn default() -> Self {
        Self {
            serial_number: "EMULATED".into(),
            firmware_version: "emulator-0.1".into(),
            configuration_name: "emulated".into(),
            calibration_serial: "FT-EMU".into(),
        }
    }
}

/// How the emulated box is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// The calibration it reports and scales scripted wrenches with.
    pub calibration: Calibration,
    /// Datagrams per second while streaming (`comrdtrate`).
    pub rate_hz: f64,
    /// Records per datagram in buffered mode (`comrdtbsiz`).
    pub buffer_size: u32,
    /// Answer READCALINFO on TCP; when false the connection is accepted and closed unanswered.
    pub serve_calinfo: bool,
    /// Serve `/netftapi2.xml` over HTTP; when false every path is a 404.
    pub serve_xml: bool,
    /// Serial number, firmware and names in `netftapi2.xml`.
    pub identity: EmulatorIdentity,
}

/// Where the emulator listens: one address, three ports (0 = an ephemeral port).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EmulatorBind {
    /// 127.0.0.1 by default. Another address exposes the emulator on that interface.
    pub ip: IpAddr,
    /// RDT, UDP (the box's is 49152).
    pub rdt_port: u16,
    /// READCALINFO, TCP (49151).
    pub calinfo_port: u16,
    /// HTTP `netftapi2.xml` (80).
    pub http_port: u16,
}

impl Default for EmulatorBind {
    /// 127.0.0.1, ephemeral ports.
    fn default() -> Self {
        Self {
            ip: LOOPBACK,
            rdt_port: 0,
            calinfo_port: 0,
            http_port: 0,
        }
    }
}

impl Default for EmulatorConfig {
    /// 1 000 000 counts per N and per N·m (what emulators usually serve), 1 kHz, buffers of 4.
    fn default() -> Self {
        Self {
            calibration: Calibration::si(1_000_000, 1_000_000),
            rate_hz: 1000.0,
            buffer_size: 4,
            serve_calinfo: true,
            serve_xml: true,
            identity: EmulatorIdentity::default(),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Stream {
    client: SocketAddr,
    buffered: bool,
    /// Records left; `None` = until stopped.
    remaining: Option<u32>,
    next_seq: u32,
}

#[derive(Debug)]
struct EmuState {
    counts: [i32; 6],
    bias: [i32; 6],
    status: RdtStatus,
    stream: Option<Stream>,
    ft_sequence: u32,
    /// The next stream's first rdt_sequence (for wraparound tests); normally 1.
    first_seq: u32,
    drop_datagrams: u32,
    raw: VecDeque<Vec<u8>>,
    silent: bool,
    ignore_starts: u32,
    requests: Vec<Request>,
    bad_requests: u64,
    datagrams_sent: u64,
    records_sent: u64,
    calinfo_requests: u64,
    http_requests: u64,
    last_client: Option<SocketAddr>,
}

struct EmuShared {
    state: Mutex<EmuState>,
    stop: AtomicBool,
    config: EmulatorConfig,
}

impl EmuShared {
    fn lock(&self) -> MutexGuard<'_, EmuState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// An emulated Net F/T box on 127.0.0.1. Dropping it stops its threads.
pub struct NetFtEmulator {
    shared: Arc<EmuShared>,
    rdt: SocketAddr,
    calinfo: SocketAddr,
    http: SocketAddr,
    threads: Vec<JoinHandle<()>>,
}

const LOOPBACK: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);
/// The longest lateness the RDT pacing catches up on.
const CATCH_UP_LIMIT: Duration = Duration::from_millis(100);
/// Most datagrams sent in one wakeup of the RDT loop.
const MAX_BURST: u32 = 64;
/// Most requests kept in the log.
const MAX_LOGGED: usize = 10_000;

impl NetFtEmulator {
    /// Starts an emulator with the default configuration.
    pub fn start() -> std::io::Result<Self> {
        Self::with_config(EmulatorConfig::default())
    }

    /// An emulator on 127.0.0.1 ephemeral ports.
    pub fn with_config(config: EmulatorConfig) -> std::io::Result<Self> {
        Self::bind(EmulatorBind::default(), config)
    }

    /// An emulator on the given address and ports. Fails (`AddrInUse`, `PermissionDenied` for a
    /// port below 1024 without privilege, ...) before any thread starts.
    pub fn bind(at: EmulatorBind, config: EmulatorConfig) -> std::io::Result<Self> {
        let udp = UdpSocket::bind((at.ip, at.rdt_port))?;
        let calinfo = TcpListener::bind((at.ip, at.calinfo_port))?;
        let http = TcpListener::bind((at.ip, at.http_port))?;
        calinfo.set_nonblocking(true)?;
        http.set_nonblocking(true)?;
        let (rdt_addr, calinfo_addr, http_addr) =
            (udp.local_addr()?, calinfo.local_addr()?, http.local_addr()?);
        let shared = Arc::new(EmuShared {
            state: Mutex::new(EmuState {
                counts: [0; 6],
                bias: [0; 6],
                status: RdtStatus::HEALTHY,
                stream: None,
                ft_sequence: 0,
                first_seq: 1,
                drop_datagrams: 0,
                raw: VecDeque::new(),
                silent: false,
                ignore_starts: 0,
                requests: Vec::new(),
                bad_requests: 0,
                datagrams_sent: 0,
                records_sent: 0,
                calinfo_requests: 0,
                http_requests: 0,
                last_client: None,
            }),
            stop: AtomicBool::new(false),
            config,
        });
        let s1 = Arc::clone(&shared);
        let s2 = Arc::clone(&shared);
        let threads = vec![
            std::thread::Builder::new()
                .name("netft-emu-rdt".into())
                .spawn(move || rdt_loop(udp, &s1))?,
            std::thread::Builder::new()
                .name("netft-emu-tcp".into())
                .spawn(move || tcp_loop(calinfo, http, &s2))?,
        ];
        Ok(Self {
            shared,
            rdt: rdt_addr,
            calinfo: calinfo_addr,
            http: http_addr,
            threads,
        })
    }

    /// The RDT UDP address.
    pub fn rdt_addr(&self) -> SocketAddr {
        self.rdt
    }

    /// The READCALINFO TCP address.
    pub fn calinfo_addr(&self) -> SocketAddr {
        self.calinfo
    }

    /// The HTTP address serving `/netftapi2.xml`.
    pub fn http_addr(&self) -> SocketAddr {
        self.http
    }

    /// A driver configuration pointed at this emulator (its address, or loopback when it listens
    /// on every interface; its ports; automatic calibration; a local socket on that address).
    pub fn sensor_config(&self) -> NetFtConfig {
        let ip = if self.rdt.ip().is_unspecified() {
            LOOPBACK
        } else {
            self.rdt.ip()
        };
        NetFtConfig {
            rdt_port: self.rdt.port(),
            calinfo_port: self.calinfo.port(),
            http_port: self.http.port(),
            calibration: CalibrationSetting::Auto,
            local: SocketAddr::new(ip, 0),
            ..NetFtConfig::new(ip)
        }
    }

    pub fn config(&self) -> EmulatorConfig {
        self.shared.config.clone()
    }

    /// The raw gauge reading, in SI, turned into counts with the emulator's calibration.
    pub fn set_wrench(&self, w: &Wrench) {
        let v = w.to_vector6();
        let si: [f64; 6] = std::array::from_fn(|i| v[i]);
        self.set_counts(self.shared.config.calibration.to_counts(&si));
    }

    /// The raw gauge reading, in counts.
    pub fn set_counts(&self, counts: [i32; 6]) {
        self.shared.lock().counts = counts;
    }

    /// The status word of the next records.
    pub fn set_status(&self, status: RdtStatus) {
        self.shared.lock().status = status;
    }

    /// Numbers the next stream's records from `seq` (e.g. `u32::MAX - 2` to cross the wrap).
    pub fn set_first_sequence(&self, seq: u32) {
        self.shared.lock().first_seq = seq;
    }

    /// Loses the next `n` datagrams: their records are numbered but never sent.
    pub fn drop_datagrams(&self, n: u32) {
        self.shared.lock().drop_datagrams += n;
    }

    /// Sends these bytes as one datagram to the current client, before the next records.
    pub fn send_raw(&self, bytes: Vec<u8>) {
        self.shared.lock().raw.push_back(bytes);
    }

    /// Ignores the next `n` start commands (the driver must retry).
    pub fn ignore_starts(&self, n: u32) {
        self.shared.lock().ignore_starts = n;
    }

    /// Stops answering anything (UDP and TCP) while `true`: the box has gone away.
    pub fn set_silent(&self, silent: bool) {
        self.shared.lock().silent = silent;
    }

    /// Every request received, decoded, in order (while silent too).
    pub fn requests(&self) -> Vec<Request> {
        self.shared.lock().requests.clone()
    }

    /// Whether a stream is running.
    pub fn streaming(&self) -> bool {
        self.shared.lock().stream.is_some()
    }

    /// The counts the software bias subtracts.
    pub fn bias_counts(&self) -> [i32; 6] {
        self.shared.lock().bias
    }

    /// (datagrams, records) sent so far.
    pub fn sent(&self) -> (u64, u64) {
        let st = self.shared.lock();
        (st.datagrams_sent, st.records_sent)
    }

    /// Requests that did not decode.
    pub fn bad_requests(&self) -> u64 {
        self.shared.lock().bad_requests
    }

    /// (READCALINFO, HTTP) requests answered or refused.
    pub fn tcp_requests(&self) -> (u64, u64) {
        let st = self.shared.lock();
        (st.calinfo_requests, st.http_requests)
    }

    /// The address that sent the last request.
    pub fn last_client(&self) -> Option<SocketAddr> {
        self.shared.lock().last_client
    }

    /// One record as the box would send it now (without sending it).
    pub fn record(&self, rdt_sequence: u32) -> Record {
        let st = self.shared.lock();
        record_of(&st, rdt_sequence)
    }
}

impl Drop for NetFtEmulator {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn record_of(st: &EmuState, rdt_sequence: u32) -> Record {
    Record {
        rdt_sequence,
        ft_sequence: st.ft_sequence,
        status: st.status,
        counts: std::array::from_fn(|i| st.counts[i].wrapping_sub(st.bias[i])),
    }
}

fn rdt_loop(socket: UdpSocket, shared: &EmuShared) {
    let period = Duration::from_secs_f64(1.0 / shared.config.rate_hz.clamp(1.0, 20_000.0));
    let mut next_send = Instant::now();
    let mut buf = [0u8; 512];
    // Paced by sleeps, not by socket read timeouts: SO_RCVTIMEO has a jiffy's granularity
    // (4 ms at HZ=250), which sent the stream in 4 ms bursts; a sleep is an hrtimer.
    let _ = socket.set_nonblocking(true);
    while !shared.stop.load(Ordering::SeqCst) {
        while let Ok((n, from)) = socket.recv_from(&mut buf) {
            let mut st = shared.lock();
            if handle_request(&mut st, &buf[..n], from) {
                next_send = Instant::now();
            }
        }
        let now = Instant::now();
        // Every period that has passed is due: the host may be loaded, so one datagram per
        // wakeup would fall short of `rate_hz`. A long stall is skipped rather than sent as a
        // burst.
        let mut due = 0u32;
        while next_send <= now && due < MAX_BURST {
            next_send += period;
            due += 1;
        }
        if now.saturating_duration_since(next_send) > CATCH_UP_LIMIT {
            next_send = now + period;
        }
        if due == 0 {
            // Requests are read at least every 500 µs; the next datagram is sent on time.
            let wait = next_send
                .saturating_duration_since(Instant::now())
                .min(Duration::from_micros(500));
            std::thread::sleep(wait);
            continue;
        }
        let mut st = shared.lock();
        if st.silent {
            continue;
        }
        let Some(client) = st.stream.map(|s| s.client).or(st.last_client) else {
            continue;
        };
        while let Some(raw) = st.raw.pop_front() {
            let _ = socket.send_to(&raw, client);
        }
        for _ in 0..due {
            if let Some(datagram) = next_datagram(&mut st, shared.config.buffer_size) {
                let _ = socket.send_to(&datagram, client);
            }
        }
    }
}

/// Applies one request; returns whether a stream started.
fn handle_request(st: &mut EmuState, bytes: &[u8], from: SocketAddr) -> bool {
    let Ok(req) = Request::decode(bytes) else {
        st.bad_requests += 1;
        return false;
    };
    if st.requests.len() < MAX_LOGGED {
        st.requests.push(req);
    }
    if st.silent {
        return false;
    }
    st.last_client = Some(from);
    match req.command {
        c if c.starts_stream() => {
            if st.ignore_starts > 0 {
                st.ignore_starts -= 1;
                return false;
            }
            // One stream owner: a start from anyone takes the stream over.
            st.stream = Some(Stream {
                client: req.destination.map_or(from, SocketAddr::V4),
                buffered: c == Command::StartBuffered,
                remaining: (req.sample_count > 0).then_some(req.sample_count),
                next_seq: st.first_seq,
            });
            st.first_seq = 1;
            return true;
        }
        Command::Stop => st.stream = None,
        Command::SetSoftwareBias => st.bias = st.counts,
        Command::ResetThresholdLatch => {
            let mut s = st.status.0 & !RdtStatus::MONITOR_CONDITION;
            if s == RdtStatus::ERROR_SUMMARY {
                s = 0;
            }
            st.status = RdtStatus(s);
        }
        _ => {}
    }
    false
}

/// The next datagram of the running stream, or `None` (no stream, or this one was lost).
fn next_datagram(st: &mut EmuState, buffer_size: u32) -> Option<Vec<u8>> {
    let mut stream = st.stream?;
    let n = if stream.buffered {
        buffer_size.max(1)
    } else {
        1
    };
    let mut out = Vec::with_capacity(RECORD_LEN * n as usize);
    for _ in 0..n {
        if stream.remaining == Some(0) {
            break;
        }
        st.ft_sequence = st.ft_sequence.wrapping_add(1);
        out.extend_from_slice(&record_of(st, stream.next_seq).encode());
        stream.next_seq = stream.next_seq.wrapping_add(1);
        stream.remaining = stream.remaining.map(|r| r - 1);
    }
    st.stream = (stream.remaining != Some(0)).then_some(stream);
    if out.is_empty() {
        return None;
    }
    if st.drop_datagrams > 0 {
        st.drop_datagrams -= 1;
        return None;
    }
    st.datagrams_sent += 1;
    st.records_sent += (out.len() / RECORD_LEN) as u64;
    Some(out)
}

fn tcp_loop(calinfo: TcpListener, http: TcpListener, shared: &EmuShared) {
    while !shared.stop.load(Ordering::SeqCst) {
        let mut idle = true;
        if let Ok((stream, _)) = calinfo.accept() {
            idle = false;
            serve_calinfo(stream, shared);
        }
        if let Ok((stream, _)) = http.accept() {
            idle = false;
            serve_http(stream, shared);
        }
        if idle {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

fn prepare(stream: &TcpStream) -> bool {
    stream.set_nonblocking(false).is_ok()
        && stream
            .set_read_timeout(Some(Duration::from_millis(500)))
            .is_ok()
        && stream
            .set_write_timeout(Some(Duration::from_millis(500)))
            .is_ok()
}

fn serve_calinfo(mut stream: TcpStream, shared: &EmuShared) {
    if !prepare(&stream) {
        return;
    }
    let mut req = [0u8; CALINFO_REQUEST_LEN];
    if stream.read_exact(&mut req).is_err() {
        return;
    }
    let answer = {
        let mut st = shared.lock();
        st.calinfo_requests += 1;
        !st.silent && shared.config.serve_calinfo && req[0] == READCALINFO
    };
    if answer {
        let _ = stream.write_all(&shared.config.calibration.encode_calinfo());
    }
}

fn serve_http(mut stream: TcpStream, shared: &EmuShared) {
    if !prepare(&stream) {
        return;
    }
    let mut head = Vec::new();
    let mut byte = [0u8; 1];
    while head.len() < 8192 && !head.ends_with(b"\r\n\r\n") {
        match stream.read(&mut byte) {
            Ok(1) => head.push(byte[0]),
            _ => break,
        }
    }
    let text = String::from_utf8_lossy(&head);
    let path = text
        .split_whitespace()
        .nth(1)
        .unwrap_or_default()
        .to_string();
    let silent = {
        let mut st = shared.lock();
        st.http_requests += 1;
        st.silent
    };
    if silent {
        return;
    }
    let reply = if shared.config.serve_xml && path == "/netftapi2.xml" {
        let body = netftapi2_xml(&shared.config);
        format!(
            "HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
    } else {
        "HTTP/1.0 404 Not Found\r\nContent-Length: 0\r\n\r\n".to_string()
    };
    let _ = stream.write_all(reply.as_bytes());
}

/// The document the emulator serves: the calibration's elements and the identity's.
fn netftapi2_xml(config: &EmulatorConfig) -> String {
    let calibration = config
        .calibration
        .to_netftapi2_xml(config.rate_hz.round() as u32, config.buffer_size);
    let id = &config.identity;
    let identity = format!(
        "<setcfgsel>0</setcfgsel>\r\n<cfgnam>{}</cfgnam>\r\n<cfgcalsn>{}</cfgcalsn>\r\n\
         <comrdte>Enabled</comrdte>\r\n<runrate>7000</runrate>\r\n<runstat>0x00000000</runstat>\r\n\
         <mfgdigsn>{}</mfgdigsn>\r\n<mfgdigver>{}</mfgdigver>\r\n</netft>",
        escape(&id.configuration_name),
        escape(&id.calibration_serial),
        escape(&id.serial_number),
        escape(&id.firmware_version),
    );
    calibration.replacen("</netft>", &identity, 1)
}

/// Keeps a caller's name from breaking the document (`<`, `>` and `&` are dropped, not escaped:
/// the reader does not decode entities).
fn escape(s: &str) -> String {
    s.chars()
        .filter(|c| !matches!(c, '<' | '>' | '&'))
        .collect()
}
