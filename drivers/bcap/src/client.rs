//! A b-CAP client over TCP or UDP: one call at a time, each bounded in time.
//!
//! What the client does with the controller's replies (all untrusted):
//! - a reply with another serial (a late reply to an earlier call, or garbage) is dropped and
//!   counted, and the wait goes on;
//! - S_EXECUTING (0x900) is an interim reply: the wait goes on, each one restarting the per-call
//!   timeout, bounded in all by [`ClientConfig::executing_timeout`];
//! - a failure HRESULT becomes [`BcapError::Controller`], which maps to a typed
//!   [`DeviceError`].
//!
//! Over TCP a broken frame (SOH, length or EOT wrong) leaves the byte stream unsynchronised, so
//! the connection is closed and later calls fail with [`BcapError::Closed`]. Over UDP each
//! datagram stands alone: a broken one is dropped, and a lost request or reply is retried with
//! a new serial and the reserve field set to the first attempt's serial (as bcap_core does).

use crate::protocol::{self, DecodeError, Packet, Variant, frame_len, func, hresult};
use driver_api::DeviceError;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

/// TCP or UDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Transport {
    #[default]
    Tcp,
    Udp,
}

/// How the client waits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClientConfig {
    pub transport: Transport,
    /// Bound on the TCP connect.
    pub connect_timeout: Duration,
    /// Bound on each call, from the request to its final reply (or to the last S_EXECUTING).
    pub call_timeout: Duration,
    /// Bound on a call that keeps answering S_EXECUTING (a Robot_Move, or a storm).
    pub executing_timeout: Duration,
    /// UDP only: attempts after the first when no reply arrives within `call_timeout`.
    pub udp_retries: u32,
}

impl Default for ClientConfig {
    fn default() -> Self {
        Self {
            transport: Transport::Tcp,
            connect_timeout: Duration::from_secs(2),
            call_timeout: Duration::from_millis(500),
            executing_timeout: Duration::from_secs(180),
            udp_retries: 3,
        }
    }
}

/// A failure HRESULT of protocols.md §3, or another one kept as its code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hresult {
    Fail,
    InvalidArg,
    Handle,
    NotImpl,
    Timeout,
    NotConnected,
    TooMuchData,
    /// 0x83500121: slvMove while not in slave mode.
    SlaveNotInMode,
    /// 0x83501032: the command is not allowed in slave mode.
    NotAllowedInSlaveMode,
    Other(u32),
}

impl Hresult {
    pub fn from_code(code: u32) -> Self {
        use hresult::*;
        match code {
            E_FAIL => Hresult::Fail,
            E_INVALIDARG => Hresult::InvalidArg,
            E_HANDLE => Hresult::Handle,
            E_NOTIMPL => Hresult::NotImpl,
            E_TIMEOUT => Hresult::Timeout,
            E_NOT_CONNECTED => Hresult::NotConnected,
            E_TOO_MUCH_DATA => Hresult::TooMuchData,
            E_SLAVE_NOT_IN_MODE => Hresult::SlaveNotInMode,
            E_NOT_IN_SLAVE_MODE => Hresult::NotAllowedInSlaveMode,
            other => Hresult::Other(other),
        }
    }

    pub fn code(self) -> u32 {
        use hresult::*;
        match self {
            Hresult::Fail => E_FAIL,
            Hresult::InvalidArg => E_INVALIDARG,
            Hresult::Handle => E_HANDLE,
            Hresult::NotImpl => E_NOTIMPL,
            Hresult::Timeout => E_TIMEOUT,
            Hresult::NotConnected => E_NOT_CONNECTED,
            Hresult::TooMuchData => E_TOO_MUCH_DATA,
            Hresult::SlaveNotInMode => E_SLAVE_NOT_IN_MODE,
            Hresult::NotAllowedInSlaveMode => E_NOT_IN_SLAVE_MODE,
            Hresult::Other(c) => c,
        }
    }

    fn meaning(self) -> &'static str {
        match self {
            Hresult::Fail => "E_FAIL",
            Hresult::InvalidArg => "E_INVALIDARG",
            Hresult::Handle => "E_HANDLE (stale or unknown handle)",
            Hresult::NotImpl => "E_NOTIMPL",
            Hresult::Timeout => "E_TIMEOUT",
            Hresult::NotConnected => "E_NOT_CONNECTED",
            Hresult::TooMuchData => "E_TOO_MUCH_DATA",
            Hresult::SlaveNotInMode => "slvMove while not in slave mode",
            Hresult::NotAllowedInSlaveMode => "command not allowed in slave mode",
            Hresult::Other(_) => "controller error",
        }
    }
}

impl std::fmt::Display for Hresult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#010x} {}", self.code(), self.meaning())
    }
}

/// Everything that can go wrong talking b-CAP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BcapError {
    #[error("b-CAP {what}: {kind:?}: {message}")]
    Io {
        what: &'static str,
        kind: ErrorKind,
        message: String,
    },
    #[error("b-CAP {call}: no reply within {waited:?}")]
    Timeout { call: String, waited: Duration },
    #[error("b-CAP connection closed{}", if .0.is_empty() { String::new() } else { format!(": {}", .0) })]
    Closed(String),
    #[error("b-CAP framing: {0}")]
    Decode(#[from] DecodeError),
    #[error("b-CAP encode: {0}")]
    Encode(#[from] protocol::EncodeError),
    #[error("b-CAP {call} failed: {hresult}")]
    Controller { call: String, hresult: Hresult },
    #[error("b-CAP {call}: unexpected reply: {detail}")]
    BadReply { call: String, detail: String },
    #[error("RC8 slave mode: {0}")]
    Slave(String),
}

impl BcapError {
    /// The controller's HRESULT, if this is a controller refusal.
    pub fn hresult(&self) -> Option<Hresult> {
        match self {
            BcapError::Controller { hresult, .. } => Some(*hresult),
            _ => None,
        }
    }

    pub(crate) fn io(what: &'static str, e: &std::io::Error) -> Self {
        BcapError::Io {
            what,
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl From<BcapError> for DeviceError {
    fn from(e: BcapError) -> Self {
        let text = e.to_string();
        match e {
            BcapError::Timeout { waited, .. } => DeviceError::Timeout { waited },
            BcapError::Io { kind, .. } => match kind {
                ErrorKind::ConnectionRefused
                | ErrorKind::ConnectionReset
                | ErrorKind::ConnectionAborted
                | ErrorKind::NotConnected
                | ErrorKind::BrokenPipe
                | ErrorKind::UnexpectedEof => DeviceError::NotConnected,
                ErrorKind::TimedOut | ErrorKind::WouldBlock => DeviceError::Timeout {
                    waited: Duration::ZERO,
                },
                _ => DeviceError::Fault(text),
            },
            BcapError::Closed(_) => DeviceError::NotConnected,
            BcapError::Decode(_) | BcapError::Encode(_) | BcapError::BadReply { .. } => {
                DeviceError::Protocol(text)
            }
            BcapError::Slave(_) => DeviceError::Fault(text),
            BcapError::Controller { hresult, .. } => match hresult {
                Hresult::NotImpl => DeviceError::Unsupported(text),
                Hresult::NotConnected => DeviceError::NotConnected,
                // The controller's own timeout: it gives no duration.
                Hresult::Timeout => DeviceError::Timeout {
                    waited: Duration::ZERO,
                },
                Hresult::TooMuchData => DeviceError::Protocol(text),
                Hresult::InvalidArg | Hresult::SlaveNotInMode | Hresult::NotAllowedInSlaveMode => {
                    DeviceError::Refused(text)
                }
                Hresult::Fail | Hresult::Handle | Hresult::Other(_) => DeviceError::Fault(text),
            },
        }
    }
}

/// What the client has skipped, for tests and diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientStats {
    pub calls: u64,
    /// Replies whose serial matched no outstanding request (late or wrong): dropped.
    pub wrong_serial: u64,
    /// S_EXECUTING interim replies waited through.
    pub executing: u64,
    /// UDP: datagrams that did not decode, dropped.
    pub bad_datagrams: u64,
    /// UDP: requests sent again.
    pub retries: u64,
}

enum Link {
    Tcp { stream: TcpStream, buf: Vec<u8> },
    Udp { socket: UdpSocket },
    Closed(String),
}

/// A b-CAP client. Not thread-safe by design: the controller serves one call at a time per
/// connection, so the session owns the client and serialises its calls.
pub struct BcapClient {
    link: Link,
    peer: SocketAddr,
    config: ClientConfig,
    serial: u16,
    stats: ClientStats,
}

impl std::fmt::Debug for BcapClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BcapClient")
            .field("peer", &self.peer)
            .field("transport", &self.config.transport)
            .field("serial", &self.serial)
            .finish()
    }
}

impl BcapClient {
    /// Connects (TCP) or binds an ephemeral UDP socket aimed at `peer`.
    pub fn connect(peer: SocketAddr, config: ClientConfig) -> Result<Self, BcapError> {
        let link = match config.transport {
            Transport::Tcp => {
                let stream = TcpStream::connect_timeout(&peer, config.connect_timeout)
                    .map_err(|e| BcapError::io("connect", &e))?;
                // slvMove every 8 ms: Nagle would hold requests back.
                stream
                    .set_nodelay(true)
                    .map_err(|e| BcapError::io("set_nodelay", &e))?;
                Link::Tcp {
                    stream,
                    buf: Vec::with_capacity(256),
                }
            }
            Transport::Udp => {
                let local: SocketAddr = if peer.is_ipv4() {
                    "0.0.0.0:0".parse().expect("literal")
                } else {
                    "[::]:0".parse().expect("literal")
                };
                let socket = UdpSocket::bind(local).map_err(|e| BcapError::io("bind", &e))?;
                socket
                    .connect(peer)
                    .map_err(|e| BcapError::io("connect", &e))?;
                Link::Udp { socket }
            }
        };
        Ok(Self {
            link,
            peer,
            config,
            serial: 0,
            stats: ClientStats::default(),
        })
    }

    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    pub fn config(&self) -> &ClientConfig {
        &self.config
    }

    /// Changes the per-call timeout (the slave loop uses a short one).
    pub fn set_call_timeout(&mut self, t: Duration) {
        self.config.call_timeout = t;
    }

    pub fn stats(&self) -> ClientStats {
        self.stats
    }

    /// True until a TCP error or a broken frame closed the connection.
    pub fn is_open(&self) -> bool {
        !matches!(self.link, Link::Closed(_))
    }

    fn next_serial(&mut self) -> u16 {
        // 1..=65535, skipping 0.
        self.serial = self.serial.checked_add(1).unwrap_or(1);
        self.serial
    }

    /// Calls `function` and returns its return value (`None` when the reply has no argument).
    pub fn call(
        &mut self,
        function: i32,
        args: Vec<Variant>,
    ) -> Result<Option<Variant>, BcapError> {
        let name = call_name(function, &args);
        self.call_named(&name, function, args)
    }

    fn call_named(
        &mut self,
        name: &str,
        function: i32,
        args: Vec<Variant>,
    ) -> Result<Option<Variant>, BcapError> {
        self.stats.calls += 1;
        let reply = match self.config.transport {
            Transport::Tcp => self.call_tcp(name, function, args)?,
            Transport::Udp => self.call_udp(name, function, args)?,
        };
        let code = reply.hresult();
        if hresult::is_failure(code) {
            return Err(BcapError::Controller {
                call: name.to_string(),
                hresult: Hresult::from_code(code),
            });
        }
        match reply.args.len() {
            0 => Ok(None),
            1 => Ok(reply.args.into_iter().next()),
            n => Err(BcapError::BadReply {
                call: name.to_string(),
                detail: format!("{n} return values (at most 1)"),
            }),
        }
    }

    fn call_tcp(
        &mut self,
        name: &str,
        function: i32,
        args: Vec<Variant>,
    ) -> Result<Packet, BcapError> {
        let serial = self.next_serial();
        let bytes = Packet::request(serial, function, args).encode()?;
        let Link::Tcp { stream, .. } = &mut self.link else {
            return Err(self.closed());
        };
        if let Err(e) = stream.write_all(&bytes) {
            let err = BcapError::io("send", &e);
            self.close_link(&err);
            return Err(err);
        }
        let started = Instant::now();
        let mut deadline = started + self.config.call_timeout;
        let hard = started + self.config.executing_timeout.max(self.config.call_timeout);
        loop {
            let p = match self.read_tcp_packet(deadline.min(hard)) {
                Ok(Some(p)) => p,
                Ok(None) => {
                    return Err(BcapError::Timeout {
                        call: name.to_string(),
                        waited: started.elapsed(),
                    });
                }
                Err(e) => {
                    self.close_link(&e);
                    return Err(e);
                }
            };
            if p.serial != serial {
                self.stats.wrong_serial += 1;
                continue;
            }
            if p.hresult() == hresult::S_EXECUTING {
                self.stats.executing += 1;
                deadline = Instant::now() + self.config.call_timeout;
                continue;
            }
            return Ok(p);
        }
    }

    /// The next whole packet, or `None` at the deadline. A framing error is fatal for the
    /// stream: after it there is no telling where the next packet starts.
    fn read_tcp_packet(&mut self, deadline: Instant) -> Result<Option<Packet>, BcapError> {
        let Link::Tcp { stream, buf } = &mut self.link else {
            return Err(BcapError::Closed(String::new()));
        };
        let mut chunk = [0u8; 512];
        loop {
            if let Some(n) = frame_len(buf)?
                && buf.len() >= n
            {
                let rest = buf.split_off(n);
                let frame = std::mem::replace(buf, rest);
                return Ok(Some(Packet::decode(&frame)?));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            stream
                .set_read_timeout(Some((deadline - now).max(Duration::from_micros(100))))
                .map_err(|e| BcapError::io("set_read_timeout", &e))?;
            match stream.read(&mut chunk) {
                Ok(0) => {
                    return Err(BcapError::Closed(
                        "the controller closed the connection".into(),
                    ));
                }
                Ok(n) => buf.extend_from_slice(&chunk[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(BcapError::io("receive", &e)),
            }
        }
    }

    fn call_udp(
        &mut self,
        name: &str,
        function: i32,
        args: Vec<Variant>,
    ) -> Result<Packet, BcapError> {
        let started = Instant::now();
        let hard = started + self.config.executing_timeout.max(self.config.call_timeout);
        let mut sent: Vec<u16> = Vec::new();
        let mut request = Packet::request(0, function, args);
        let mut buf = vec![0u8; protocol::MAX_PACKET_LEN.min(65536)];
        for attempt in 0..=self.config.udp_retries {
            let serial = self.next_serial();
            request.serial = serial;
            // The first attempt's serial, kept across retries, lets the server spot a retransmit.
            request.reserve = *sent.first().unwrap_or(&serial);
            sent.push(serial);
            if attempt > 0 {
                self.stats.retries += 1;
            }
            let bytes = request.encode()?;
            let Link::Udp { socket } = &self.link else {
                return Err(self.closed());
            };
            // A send error (ICMP unreachable from the previous attempt) is retried like a loss.
            let _ = socket.send(&bytes);
            let mut deadline = Instant::now() + self.config.call_timeout;
            loop {
                let now = Instant::now();
                if now >= deadline.min(hard) {
                    break;
                }
                let Link::Udp { socket } = &self.link else {
                    return Err(self.closed());
                };
                socket
                    .set_read_timeout(Some(
                        (deadline.min(hard) - now).max(Duration::from_micros(100)),
                    ))
                    .map_err(|e| BcapError::io("set_read_timeout", &e))?;
                let n = match socket.recv(&mut buf) {
                    Ok(n) => n,
                    Err(e)
                        if matches!(
                            e.kind(),
                            ErrorKind::WouldBlock
                                | ErrorKind::TimedOut
                                | ErrorKind::Interrupted
                                | ErrorKind::ConnectionRefused
                        ) =>
                    {
                        continue;
                    }
                    Err(e) => return Err(BcapError::io("receive", &e)),
                };
                let p = match Packet::decode(&buf[..n]) {
                    Ok(p) => p,
                    Err(_) => {
                        self.stats.bad_datagrams += 1;
                        continue;
                    }
                };
                if !sent.contains(&p.serial) {
                    self.stats.wrong_serial += 1;
                    continue;
                }
                if p.hresult() == hresult::S_EXECUTING {
                    self.stats.executing += 1;
                    deadline = Instant::now() + self.config.call_timeout;
                    continue;
                }
                return Ok(p);
            }
            if Instant::now() >= hard {
                break;
            }
        }
        Err(BcapError::Timeout {
            call: name.to_string(),
            waited: started.elapsed(),
        })
    }

    fn closed(&self) -> BcapError {
        match &self.link {
            Link::Closed(why) => BcapError::Closed(why.clone()),
            _ => BcapError::Closed(String::new()),
        }
    }

    fn close_link(&mut self, why: &BcapError) {
        if let Link::Tcp { stream, .. } = &self.link {
            let _ = stream.shutdown(std::net::Shutdown::Both);
        }
        self.link = Link::Closed(why.to_string());
    }

    // Typed helpers for the calls the RC8 session makes.

    pub fn service_start(&mut self, option: &str) -> Result<(), BcapError> {
        self.call(func::SERVICE_START, vec![Variant::bstr(option)])
            .map(drop)
    }

    pub fn service_stop(&mut self) -> Result<(), BcapError> {
        self.call(func::SERVICE_STOP, vec![]).map(drop)
    }

    /// Controller_Connect(name, provider, machine, option) → controller handle.
    pub fn controller_connect(
        &mut self,
        name: &str,
        provider: &str,
        machine: &str,
        option: &str,
    ) -> Result<u32, BcapError> {
        let r = self.call(
            func::CONTROLLER_CONNECT,
            vec![
                Variant::bstr(name),
                Variant::bstr(provider),
                Variant::bstr(machine),
                Variant::bstr(option),
            ],
        )?;
        handle_of("Controller_Connect", r)
    }

    pub fn controller_disconnect(&mut self, controller: u32) -> Result<(), BcapError> {
        self.call(func::CONTROLLER_DISCONNECT, vec![handle_arg(controller)])
            .map(drop)
    }

    /// Controller_GetRobot(hCtrl, name, option) → robot handle.
    pub fn controller_get_robot(&mut self, controller: u32, name: &str) -> Result<u32, BcapError> {
        let r = self.call(
            func::CONTROLLER_GET_ROBOT,
            vec![
                handle_arg(controller),
                Variant::bstr(name),
                Variant::bstr(""),
            ],
        )?;
        handle_of("Controller_GetRobot", r)
    }

    /// Controller_GetRobotNames(hCtrl) → names (a BSTR array, or one BSTR).
    pub fn controller_get_robot_names(
        &mut self,
        controller: u32,
    ) -> Result<Vec<String>, BcapError> {
        let r = self.call(
            func::CONTROLLER_GET_ROBOT_NAMES,
            vec![handle_arg(controller)],
        )?;
        match r {
            Some(Variant::Array(protocol::Array::Bstr(v))) => Ok(v),
            Some(Variant::Bstr(s)) => Ok(vec![s]),
            Some(Variant::Array(protocol::Array::Variant(v))) => Ok(v
                .iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect()),
            other => Err(BcapError::BadReply {
                call: "Controller_GetRobotNames".into(),
                detail: format!("{other:?}"),
            }),
        }
    }

    /// Controller_Execute(hCtrl, command, param).
    pub fn controller_execute(
        &mut self,
        controller: u32,
        command: &str,
        param: Variant,
    ) -> Result<Option<Variant>, BcapError> {
        let name = format!("Controller_Execute {command}");
        self.call_named(
            &name,
            func::CONTROLLER_EXECUTE,
            vec![handle_arg(controller), Variant::bstr(command), param],
        )
    }

    /// Robot_Execute(hRob, command, param).
    pub fn robot_execute(
        &mut self,
        robot: u32,
        command: &str,
        param: Variant,
    ) -> Result<Option<Variant>, BcapError> {
        let name = format!("Robot_Execute {command}");
        self.call_named(
            &name,
            func::ROBOT_EXECUTE,
            vec![handle_arg(robot), Variant::bstr(command), param],
        )
    }

    /// Robot_Move(hRob, comp, pose, option): blocks (through S_EXECUTING) until the motion ends.
    pub fn robot_move(
        &mut self,
        robot: u32,
        comp: i32,
        pose: Variant,
        option: &str,
    ) -> Result<(), BcapError> {
        self.call(
            func::ROBOT_MOVE,
            vec![
                handle_arg(robot),
                Variant::I4(comp),
                pose,
                Variant::bstr(option),
            ],
        )
        .map(drop)
    }

    pub fn robot_release(&mut self, robot: u32) -> Result<(), BcapError> {
        self.call(func::ROBOT_RELEASE, vec![handle_arg(robot)])
            .map(drop)
    }
}

/// Handles go out as VT_I4, as bcap_client.c and pybcapclient send them.
pub fn handle_arg(h: u32) -> Variant {
    Variant::I4(h as i32)
}

fn handle_of(call: &str, r: Option<Variant>) -> Result<u32, BcapError> {
    r.as_ref()
        .and_then(Variant::as_handle)
        .ok_or_else(|| BcapError::BadReply {
            call: call.into(),
            detail: format!("expected a VT_I4 or VT_UI4 handle, got {r:?}"),
        })
}

/// A call's name for errors: the function, and the command of an Execute.
fn call_name(function: i32, args: &[Variant]) -> String {
    let base = func::name(function);
    match (function, args.get(1)) {
        (func::ROBOT_EXECUTE | func::CONTROLLER_EXECUTE, Some(Variant::Bstr(cmd))) => {
            format!("{base} {cmd}")
        }
        _ if base == "function" => format!("function {function}"),
        _ => base.to_string(),
    }
}
