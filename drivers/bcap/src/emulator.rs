//! A loopback RC8 for tests (and later a simulator bridge): b-CAP over TCP on 127.0.0.1
//! (5007 by default, port 0 for an ephemeral one), optionally UDP on the same port number.
//!
//! It keeps what the driver depends on (protocols.md §5): a handle table, an 8-axis joint model
//! in degrees, TakeArm/GiveArm, the motor, ExtSpeed, CurJnt, the slave mode (slvRecvFormat,
//! slvChangeMode, slvMove; in a 0x2xx mode slvMove blocks until the next 8 ms tick), Robot_Move
//! with S_EXECUTING while it runs, the WDT of Service_Start, and it echoes serial and reserve.
//! Every fault of §5 is a switch a test flips ([`Rc8Emulator::invalidate_handles`],
//! [`Rc8Emulator::miss_deadline`], …); [`Rc8Emulator::calls`] lists the calls in the order seen.
//!
//! Pacing uses `std::time::Instant`: the emulator plays a controller with its own clock.

use crate::protocol::{Array, Packet, Variant, frame_len, func, hresult};
use std::collections::{HashMap, VecDeque};
use std::io::{ErrorKind, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The number of axes an RC8 reports (6 arm joints and 2 extra axes).
pub const AXES: usize = 8;

/// How the emulated controller is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// TCP port on 127.0.0.1; 0 for an ephemeral one.
    pub port: u16,
    /// Also serve UDP on the TCP port's number.
    pub udp: bool,
    /// The slave-mode cycle.
    pub cycle: Duration,
    /// In slave mode, a gap between two slvMove longer than this ends slave mode (the missed
    /// deadline). The real RC8 is stricter; the default is loose because tests share 2 cores.
    pub slave_deadline: Duration,
    /// What Controller_GetRobotNames returns; GetRobot accepts these names.
    pub robot_names: Vec<String>,
    /// The joints at start, degrees.
    pub initial_joints: [f64; AXES],
    /// Robot_Move speed, degrees per second on the axis that moves most.
    pub move_speed: f64,
    /// S_EXECUTING is sent this often while a Robot_Move runs.
    pub executing_interval: Duration,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        Self {
            port: crate::protocol::DEFAULT_PORT,
            udp: false,
            cycle: Duration::from_millis(8),
            slave_deadline: Duration::from_millis(250),
            robot_names: vec!["Arm".into()],
            initial_joints: [0.0, 0.0, 90.0, 0.0, 90.0, 0.0, 0.0, 0.0],
            move_speed: 360.0,
            executing_interval: Duration::from_millis(20),
        }
    }
}

impl EmulatorConfig {
    /// An ephemeral TCP port: what tests use.
    pub fn ephemeral() -> Self {
        Self {
            port: 0,
            ..Self::default()
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HandleKind {
    Controller,
    Robot,
}

/// One request as seen: (serial, reserve, function id).
pub type SeenRequest = (u16, u16, i32);

#[derive(Debug)]
struct State {
    joints: [f64; AXES],
    commanded: [f64; AXES],
    follow: bool,
    handles: HashMap<u32, HandleKind>,
    next_handle: u32,
    motor_on: bool,
    refuse_motor: bool,
    arm_taken: bool,
    mode: i32,
    recv_format: i32,
    ext_speed: Vec<f64>,
    slave_epoch: Instant,
    last_slv_move: Instant,
    slv_moves: u64,
    calls: Vec<String>,
    seen: VecDeque<SeenRequest>,
    connections: u64,
    // Fault switches (one-shot unless said otherwise).
    miss_deadline: bool,
    executing_storm: u32,
    delay_next: Option<Duration>,
    wrong_serial_next: bool,
    break_framing_next: bool,
    reset_next: bool,
    expire_wdt: bool,
    fail_slv_move: Option<u32>,
    drop_udp: u32,
}

impl State {
    fn see(&mut self, req: &Packet) {
        if self.seen.len() >= 256 {
            self.seen.pop_front();
        }
        self.seen.push_back((req.serial, req.reserve, req.id));
    }
}

struct Shared {
    state: Mutex<State>,
    stop: AtomicBool,
    config: EmulatorConfig,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panicking test thread must not take the emulator down with a poisoned lock.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// What a connection does with one request.
enum Out {
    Send(Packet),
    Raw(Vec<u8>),
    Sleep(Duration),
    SetJoints([f64; AXES]),
}

/// The emulated RC8. Dropping it stops its threads.
pub struct Rc8Emulator {
    addr: SocketAddr,
    udp_addr: Option<SocketAddr>,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    connections: Arc<Mutex<Vec<JoinHandle<()>>>>,
}

impl std::fmt::Debug for Rc8Emulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rc8Emulator")
            .field("addr", &self.addr)
            .finish()
    }
}

impl Rc8Emulator {
    /// Binds 127.0.0.1:`config.port` and serves until dropped.
    pub fn start(config: EmulatorConfig) -> std::io::Result<Self> {
        let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, config.port))?;
        let addr = listener.local_addr()?;
        listener.set_nonblocking(true)?;
        let udp = if config.udp {
            let s = UdpSocket::bind((Ipv4Addr::LOCALHOST, addr.port()))?;
            s.set_read_timeout(Some(Duration::from_millis(20)))?;
            Some(s)
        } else {
            None
        };
        let udp_addr = udp.as_ref().map(|s| s.local_addr()).transpose()?;
        let now = Instant::now();
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                joints: config.initial_joints,
                commanded: config.initial_joints,
                follow: true,
                handles: HashMap::new(),
                next_handle: 0x1000,
                motor_on: false,
                refuse_motor: false,
                arm_taken: false,
                mode: 0,
                recv_format: 2,
                ext_speed: vec![],
                slave_epoch: now,
                last_slv_move: now,
                slv_moves: 0,
                calls: vec![],
                seen: VecDeque::new(),
                connections: 0,
                miss_deadline: false,
                executing_storm: 0,
                delay_next: None,
                wrong_serial_next: false,
                break_framing_next: false,
                reset_next: false,
                expire_wdt: false,
                fail_slv_move: None,
                drop_udp: 0,
            }),
            stop: AtomicBool::new(false),
            config,
        });
        let connections = Arc::new(Mutex::new(Vec::new()));
        let mut threads = Vec::new();
        {
            let shared = shared.clone();
            let connections = connections.clone();
            threads.push(std::thread::spawn(move || {
                accept_loop(listener, shared, connections)
            }));
        }
        if let Some(socket) = udp {
            let shared = shared.clone();
            threads.push(std::thread::spawn(move || udp_loop(socket, shared)));
        }
        Ok(Self {
            addr,
            udp_addr,
            shared,
            threads,
            connections,
        })
    }

    /// The TCP address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The UDP address served, if UDP is on.
    pub fn udp_addr(&self) -> Option<SocketAddr> {
        self.udp_addr
    }

    pub fn port(&self) -> u16 {
        self.addr.port()
    }

    /// The joints the arm holds, degrees (8 axes).
    pub fn joints(&self) -> [f64; AXES] {
        self.shared.lock().joints
    }

    /// Sets the joints the arm holds, degrees (a simulator bridge, or a test's disturbance).
    pub fn set_joints(&self, deg: [f64; AXES]) {
        self.shared.lock().joints = deg;
    }

    /// The last slvMove target, degrees.
    pub fn commanded(&self) -> [f64; AXES] {
        self.shared.lock().commanded
    }

    /// Whether slvMove moves the joints to its target (default). Off, the joints change only
    /// through [`Self::set_joints`] (a bridge drives them).
    pub fn set_follow(&self, follow: bool) {
        self.shared.lock().follow = follow;
    }

    /// The slave mode (0 = none).
    pub fn mode(&self) -> i32 {
        self.shared.lock().mode
    }

    pub fn motor_on(&self) -> bool {
        self.shared.lock().motor_on
    }

    pub fn arm_taken(&self) -> bool {
        self.shared.lock().arm_taken
    }

    /// The last ExtSpeed parameters.
    pub fn ext_speed(&self) -> Vec<f64> {
        self.shared.lock().ext_speed.clone()
    }

    /// slvMove calls served.
    pub fn slv_moves(&self) -> u64 {
        self.shared.lock().slv_moves
    }

    /// Every call but slvMove, in order ("Robot_Execute TakeArm", "Robot_Release", …), plus
    /// events ("WDT expired", "slave deadline missed", "connection closed").
    pub fn calls(&self) -> Vec<String> {
        self.shared.lock().calls.clone()
    }

    /// The last 256 requests as (serial, reserve, function id).
    pub fn seen(&self) -> Vec<SeenRequest> {
        self.shared.lock().seen.iter().copied().collect()
    }

    /// TCP connections accepted so far.
    pub fn connections(&self) -> u64 {
        self.shared.lock().connections
    }

    // Fault switches.

    /// Forgets every handle issued: later calls with them get E_HANDLE.
    pub fn invalidate_handles(&self) {
        self.shared.lock().handles.clear();
    }

    /// Turns the motor off (an e-stop or a controller error): slvMove and Robot_Move fail
    /// with E_FAIL and slave mode ends.
    pub fn motor_off(&self) {
        let mut s = self.shared.lock();
        s.motor_on = false;
        s.mode = 0;
        s.calls.push("motor off".into());
    }

    /// Refuse (E_FAIL) Motor on requests while set.
    pub fn refuse_motor(&self, refuse: bool) {
        self.shared.lock().refuse_motor = refuse;
    }

    /// The next slvMove finds its deadline missed: slave mode ends, it gets 0x83500121.
    pub fn miss_deadline(&self) {
        self.shared.lock().miss_deadline = true;
    }

    /// The next reply is preceded by `n` S_EXECUTING replies.
    pub fn executing_storm(&self, n: u32) {
        self.shared.lock().executing_storm = n;
    }

    /// The next reply is sent `d` late.
    pub fn delay_next_reply(&self, d: Duration) {
        self.shared.lock().delay_next = Some(d);
    }

    /// The next reply is preceded by a decoy with another serial.
    pub fn wrong_serial_next(&self) {
        self.shared.lock().wrong_serial_next = true;
    }

    /// The next reply ends in a wrong EOT byte.
    pub fn break_framing_next(&self) {
        self.shared.lock().break_framing_next = true;
    }

    /// The next request is answered by a TCP reset.
    pub fn reset_next(&self) {
        self.shared.lock().reset_next = true;
    }

    /// Acts as if the WDT expired now: the connection closes, slave mode ends, the arm is
    /// given back.
    pub fn expire_wdt(&self) {
        self.shared.lock().expire_wdt = true;
    }

    /// The next slvMove is answered with the error `code` (a controller error in the middle of
    /// a move: a servo or limit error), and slave mode ends as it does on an RC8 error.
    pub fn fail_next_slv_move(&self, code: u32) {
        self.shared.lock().fail_slv_move = Some(code);
    }

    /// UDP: the next `n` requests are dropped unanswered (the client must retry).
    pub fn drop_udp_requests(&self, n: u32) {
        self.shared.lock().drop_udp = n;
    }
}

impl Drop for Rc8Emulator {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        let conns =
            std::mem::take(&mut *self.connections.lock().unwrap_or_else(|p| p.into_inner()));
        for t in conns {
            let _ = t.join();
        }
    }
}

fn accept_loop(
    listener: TcpListener,
    shared: Arc<Shared>,
    connections: Arc<Mutex<Vec<JoinHandle<()>>>>,
) {
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                shared.lock().connections += 1;
                let shared = shared.clone();
                let t = std::thread::spawn(move || serve_tcp(stream, shared));
                connections
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(t);
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

/// The controller's reaction to losing its client: slave mode ends and the arm is given back.
fn lose_client(shared: &Shared, why: &str) {
    let mut s = shared.lock();
    s.mode = 0;
    s.arm_taken = false;
    s.calls.push(why.into());
}

fn serve_tcp(mut stream: TcpStream, shared: Arc<Shared>) {
    let _ = stream.set_nodelay(true);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(10)));
    let mut buf: Vec<u8> = Vec::new();
    let mut chunk = [0u8; 1024];
    let mut wdt: Option<Duration> = None;
    let mut last_packet = Instant::now();
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return;
        }
        {
            let mut s = shared.lock();
            if std::mem::take(&mut s.expire_wdt) {
                drop(s);
                lose_client(&shared, "WDT expired");
                let _ = stream.shutdown(std::net::Shutdown::Both);
                return;
            }
        }
        if wdt.is_some_and(|w| last_packet.elapsed() > w) {
            lose_client(&shared, "WDT expired");
            let _ = stream.shutdown(std::net::Shutdown::Both);
            return;
        }
        if buf.is_empty() && std::mem::take(&mut shared.lock().reset_next) {
            // Closing with unread data makes the kernel send RST: wait until the next request
            // is in the socket's buffer (unread), then close.
            let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
            let mut one = [0u8; 1];
            let _ = stream.peek(&mut one);
            lose_client(&shared, "connection reset");
            return;
        }
        let packet = match frame_len(&buf) {
            Err(_) => {
                lose_client(&shared, "bad frame from client");
                return;
            }
            Ok(Some(n)) if buf.len() >= n => {
                let rest = buf.split_off(n);
                let frame = std::mem::replace(&mut buf, rest);
                match Packet::decode(&frame) {
                    Ok(p) => Some(p),
                    Err(_) => {
                        lose_client(&shared, "bad frame from client");
                        return;
                    }
                }
            }
            _ => None,
        };
        let Some(req) = packet else {
            match stream.read(&mut chunk) {
                Ok(0) => {
                    lose_client(&shared, "connection closed");
                    return;
                }
                Ok(n) => buf.extend_from_slice(&chunk[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(_) => {
                    lose_client(&shared, "connection closed");
                    return;
                }
            }
            continue;
        };
        last_packet = Instant::now();
        shared.lock().see(&req);
        if req.id == func::SERVICE_START {
            wdt = req
                .args
                .first()
                .and_then(Variant::as_str)
                .and_then(parse_wdt);
        }
        for out in respond(&shared, &req) {
            match out {
                Out::Send(p) => {
                    if let Ok(b) = p.encode()
                        && stream.write_all(&b).is_err()
                    {
                        lose_client(&shared, "connection closed");
                        return;
                    }
                }
                Out::Raw(b) => {
                    let _ = stream.write_all(&b);
                }
                Out::Sleep(d) => std::thread::sleep(d),
                Out::SetJoints(j) => shared.lock().joints = j,
            }
        }
        if req.id == func::SERVICE_STOP {
            wdt = None;
        }
    }
}

fn udp_loop(socket: UdpSocket, shared: Arc<Shared>) {
    let mut buf = vec![0u8; 65536];
    while !shared.stop.load(Ordering::SeqCst) {
        let (n, from) = match socket.recv_from(&mut buf) {
            Ok(x) => x,
            Err(_) => continue,
        };
        let Ok(req) = Packet::decode(&buf[..n]) else {
            continue;
        };
        {
            let mut s = shared.lock();
            s.see(&req);
            if s.drop_udp > 0 {
                s.drop_udp -= 1;
                continue;
            }
        }
        for out in respond(&shared, &req) {
            match out {
                Out::Send(p) => {
                    if let Ok(b) = p.encode() {
                        let _ = socket.send_to(&b, from);
                    }
                }
                Out::Raw(b) => {
                    let _ = socket.send_to(&b, from);
                }
                Out::Sleep(d) => std::thread::sleep(d),
                Out::SetJoints(j) => shared.lock().joints = j,
            }
        }
    }
}

/// `",WDT=400,InvokeTimeout=180000"` → 400 ms; absent or 0 → no watchdog.
fn parse_wdt(option: &str) -> Option<Duration> {
    option.split(',').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        if !k.trim().eq_ignore_ascii_case("WDT") {
            return None;
        }
        let ms: u64 = v.trim().parse().ok()?;
        (ms > 0).then(|| Duration::from_millis(ms))
    })
}

/// The replies (and pauses) for one request, with the one-shot faults applied.
fn respond(shared: &Shared, req: &Packet) -> Vec<Out> {
    // A slvMove in a 0x2xx mode waits for the next tick, outside the lock.
    let is_slv_move = req.id == func::ROBOT_EXECUTE
        && req.args.get(1).and_then(Variant::as_str) == Some("slvMove");
    if is_slv_move {
        let wait = {
            let s = shared.lock();
            if s.mode & 0x200 != 0 {
                let cycle = shared.config.cycle.as_nanos().max(1);
                let since = s.slave_epoch.elapsed().as_nanos();
                let next = (since / cycle + 1) * cycle;
                Some(Duration::from_nanos((next - since) as u64))
            } else {
                None
            }
        };
        if let Some(w) = wait {
            std::thread::sleep(w);
        }
    }
    let mut s = shared.lock();
    let (code, ret, mut extra) = handle(&mut s, &shared.config, req);
    let reply = Packet::reply(req.serial, req.reserve, code, ret.into_iter().collect());
    let mut outs = Vec::new();
    outs.append(&mut extra.pre);
    for _ in 0..std::mem::take(&mut s.executing_storm) {
        outs.push(Out::Send(Packet::reply(
            req.serial,
            req.reserve,
            hresult::S_EXECUTING,
            vec![],
        )));
        outs.push(Out::Sleep(Duration::from_millis(2)));
    }
    if let Some(d) = s.delay_next.take() {
        outs.push(Out::Sleep(d));
    }
    if std::mem::take(&mut s.wrong_serial_next) {
        let decoy = Packet::reply(
            req.serial.wrapping_add(0x1000).max(1),
            req.reserve,
            hresult::S_OK,
            vec![Variant::I4(-1)],
        );
        outs.push(Out::Send(decoy));
    }
    if let Some(j) = extra.set_joints {
        outs.push(Out::SetJoints(j));
    }
    if std::mem::take(&mut s.break_framing_next) {
        let mut b = reply.encode().unwrap_or_default();
        if let Some(last) = b.last_mut() {
            *last = 0xFF;
        }
        outs.push(Out::Raw(b));
    } else {
        outs.push(Out::Send(reply));
    }
    outs
}

#[derive(Default)]
struct Extra {
    pre: Vec<Out>,
    set_joints: Option<[f64; AXES]>,
}

type Handled = (u32, Option<Variant>, Extra);

fn ok(v: Option<Variant>) -> Handled {
    (hresult::S_OK, v, Extra::default())
}

fn err(code: u32) -> Handled {
    (code, None, Extra::default())
}

fn handle(s: &mut State, config: &EmulatorConfig, req: &Packet) -> Handled {
    use hresult::*;
    let args = &req.args;
    let handle_is = |s: &State, i: usize, kind: HandleKind| {
        args.get(i)
            .and_then(Variant::as_handle)
            .is_some_and(|h| s.handles.get(&h) == Some(&kind))
    };
    match req.id {
        func::SERVICE_START => {
            s.calls.push("Service_Start".into());
            ok(None)
        }
        func::SERVICE_STOP => {
            s.calls.push("Service_Stop".into());
            ok(None)
        }
        func::CONTROLLER_CONNECT => {
            s.calls.push("Controller_Connect".into());
            let provider = args.get(1).and_then(Variant::as_str).unwrap_or("");
            if !provider.starts_with("CaoProv.DENSO.VRC") {
                return err(E_INVALIDARG);
            }
            let h = s.next_handle;
            s.next_handle += 1;
            s.handles.insert(h, HandleKind::Controller);
            ok(Some(Variant::I4(h as i32)))
        }
        func::CONTROLLER_DISCONNECT => {
            s.calls.push("Controller_Disconnect".into());
            if !handle_is(s, 0, HandleKind::Controller) {
                return err(E_HANDLE);
            }
            if let Some(h) = args[0].as_handle() {
                s.handles.remove(&h);
            }
            ok(None)
        }
        func::CONTROLLER_GET_ROBOT => {
            s.calls.push("Controller_GetRobot".into());
            if !handle_is(s, 0, HandleKind::Controller) {
                return err(E_HANDLE);
            }
            let name = args.get(1).and_then(Variant::as_str).unwrap_or("");
            if !config.robot_names.iter().any(|n| n == name) {
                return err(E_INVALIDARG);
            }
            let h = s.next_handle;
            s.next_handle += 1;
            s.handles.insert(h, HandleKind::Robot);
            ok(Some(Variant::I4(h as i32)))
        }
        func::CONTROLLER_GET_ROBOT_NAMES => {
            s.calls.push("Controller_GetRobotNames".into());
            if !handle_is(s, 0, HandleKind::Controller) {
                return err(E_HANDLE);
            }
            ok(Some(Variant::Array(Array::Bstr(
                config.robot_names.clone(),
            ))))
        }
        func::CONTROLLER_EXECUTE => {
            let cmd = args.get(1).and_then(Variant::as_str).unwrap_or("");
            s.calls.push(format!("Controller_Execute {cmd}"));
            if !handle_is(s, 0, HandleKind::Controller) {
                return err(E_HANDLE);
            }
            match cmd {
                "ClearError" => ok(None),
                _ => err(E_NOTIMPL),
            }
        }
        func::ROBOT_RELEASE => {
            s.calls.push("Robot_Release".into());
            if !handle_is(s, 0, HandleKind::Robot) {
                return err(E_HANDLE);
            }
            if let Some(h) = args[0].as_handle() {
                s.handles.remove(&h);
            }
            ok(None)
        }
        func::ROBOT_HALT => {
            s.calls.push("Robot_Halt".into());
            if !handle_is(s, 0, HandleKind::Robot) {
                return err(E_HANDLE);
            }
            ok(None)
        }
        func::ROBOT_MOVE => {
            s.calls.push("Robot_Move".into());
            if !handle_is(s, 0, HandleKind::Robot) {
                return err(E_HANDLE);
            }
            if s.mode != 0 {
                return err(E_NOT_IN_SLAVE_MODE);
            }
            if !s.motor_on || !s.arm_taken {
                return err(E_FAIL);
            }
            let Some(target) = args.get(2).and_then(parse_joint_pose) else {
                // P and T poses need kinematics the emulator does not have.
                return err(E_NOTIMPL);
            };
            let dist = target
                .iter()
                .zip(&s.joints)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let duration = Duration::from_secs_f64(dist / config.move_speed.max(1e-6));
            let mut extra = Extra::default();
            let mut t = Duration::ZERO;
            while t < duration {
                extra.pre.push(Out::Send(Packet::reply(
                    req.serial,
                    req.reserve,
                    S_EXECUTING,
                    vec![],
                )));
                extra.pre.push(Out::Sleep(config.executing_interval));
                t += config.executing_interval;
            }
            extra.set_joints = Some(target);
            (S_OK, None, extra)
        }
        func::ROBOT_EXECUTE => {
            let cmd = args
                .get(1)
                .and_then(Variant::as_str)
                .unwrap_or("")
                .to_string();
            if cmd != "slvMove" {
                let detail = match (cmd.as_str(), args.get(2)) {
                    ("slvChangeMode", Some(v)) => {
                        format!(" {:#x}", v.as_i64().unwrap_or(-1))
                    }
                    _ => String::new(),
                };
                s.calls.push(format!("Robot_Execute {cmd}{detail}"));
            }
            if !handle_is(s, 0, HandleKind::Robot) {
                return err(E_HANDLE);
            }
            robot_execute(s, config, &cmd, args.get(2))
        }
        _ => {
            s.calls.push(format!("function {}", req.id));
            err(E_NOTIMPL)
        }
    }
}

fn robot_execute(
    s: &mut State,
    config: &EmulatorConfig,
    cmd: &str,
    param: Option<&Variant>,
) -> Handled {
    use hresult::*;
    let first_int = |p: Option<&Variant>| -> Option<i64> {
        match p? {
            Variant::Array(Array::I4(v)) => v.first().map(|&x| x.into()),
            Variant::Array(Array::I2(v)) => v.first().map(|&x| x.into()),
            Variant::Bstr(s) => s.trim().parse().ok(),
            other => other.as_i64(),
        }
    };
    match cmd {
        "TakeArm" => {
            s.arm_taken = true;
            ok(None)
        }
        "GiveArm" => {
            if s.mode != 0 {
                return err(E_NOT_IN_SLAVE_MODE);
            }
            s.arm_taken = false;
            ok(None)
        }
        "Motor" => match first_int(param) {
            Some(1) | Some(-1) => {
                if s.refuse_motor {
                    return err(E_FAIL);
                }
                s.motor_on = true;
                ok(None)
            }
            Some(0) => {
                s.motor_on = false;
                s.mode = 0;
                ok(None)
            }
            _ => err(E_INVALIDARG),
        },
        "ExtSpeed" => {
            let v = param
                .and_then(|p| p.as_f64_vec().or_else(|| p.as_f64().map(|x| vec![x])))
                .unwrap_or_default();
            if v.is_empty() || v.iter().any(|x| !(0.0..=100.0).contains(x)) {
                return err(E_INVALIDARG);
            }
            s.ext_speed = v;
            ok(None)
        }
        "CurJnt" => ok(Some(Variant::r8_array(s.joints.to_vec()))),
        "HighCurJntEx" => {
            let mut v = vec![s.slave_epoch.elapsed().as_secs_f64() * 1000.0];
            v.extend_from_slice(&s.joints);
            ok(Some(Variant::r8_array(v)))
        }
        "slvSendFormat" => ok(None),
        "slvRecvFormat" => match first_int(param) {
            Some(f @ (2 | 0x12)) => {
                s.recv_format = f as i32;
                ok(None)
            }
            _ => err(E_INVALIDARG),
        },
        "slvGetMode" => ok(Some(Variant::I4(s.mode))),
        "slvChangeMode" => {
            let Some(mode) = first_int(param) else {
                return err(E_INVALIDARG);
            };
            if mode == 0 {
                s.mode = 0;
                return ok(None);
            }
            // Only joint poses (low nibble 2) in modes 0x0xx..0x2xx.
            if mode & 0xF != 2 || mode > 0x2FF {
                return err(E_INVALIDARG);
            }
            if !s.arm_taken || !s.motor_on {
                return err(E_FAIL);
            }
            s.mode = mode as i32;
            s.slave_epoch = Instant::now();
            s.last_slv_move = s.slave_epoch;
            s.commanded = s.joints;
            ok(None)
        }
        "slvMove" => {
            if s.mode == 0 {
                return err(if s.motor_on {
                    E_SLAVE_NOT_IN_MODE
                } else {
                    E_FAIL
                });
            }
            let late = s.last_slv_move.elapsed() > config.slave_deadline;
            if let Some(code) = s.fail_slv_move.take() {
                s.mode = 0;
                s.calls.push(format!("slvMove failed with 0x{code:08X}"));
                return err(code);
            }
            if std::mem::take(&mut s.miss_deadline) || late {
                s.mode = 0;
                s.calls.push("slave deadline missed".into());
                return err(E_SLAVE_NOT_IN_MODE);
            }
            s.last_slv_move = Instant::now();
            let Some(target) = param.and_then(Variant::as_f64_vec) else {
                return err(E_INVALIDARG);
            };
            if !(6..=9).contains(&target.len()) || target.iter().any(|x| !x.is_finite()) {
                return err(E_INVALIDARG);
            }
            let mut j = s.joints;
            j[..target.len().min(AXES)].copy_from_slice(&target[..target.len().min(AXES)]);
            s.commanded = j;
            if s.follow {
                s.joints = j;
            }
            s.slv_moves += 1;
            let joints = Variant::r8_array(s.joints.to_vec());
            if s.recv_format & 0x10 != 0 {
                let ms = s.slave_epoch.elapsed().as_millis() as i32;
                ok(Some(Variant::variant_array(vec![Variant::I4(ms), joints])))
            } else {
                ok(Some(joints))
            }
        }
        _ => err(E_NOTIMPL),
    }
}

/// A joint pose of Robot_Move: `"@P J(0,0,90,0,90,0)"`, `"J(…)"`, or `[R8[], "J", "@P"]`.
fn parse_joint_pose(v: &Variant) -> Option<[f64; AXES]> {
    let values: Vec<f64> = match v {
        Variant::Bstr(s) => {
            let s = s.trim();
            let s = s
                .strip_prefix('@')
                .map_or(s, |r| r.split_once(' ').map_or(r, |x| x.1));
            let inner = s.trim().strip_prefix("J(")?.strip_suffix(')')?;
            inner
                .split(',')
                .map(|x| x.trim().parse().ok())
                .collect::<Option<_>>()?
        }
        Variant::Array(Array::Variant(parts)) => {
            if parts.get(1).and_then(Variant::as_str) != Some("J") {
                return None;
            }
            parts.first()?.as_f64_vec()?
        }
        _ => return None,
    };
    if values.is_empty() || values.len() > AXES || values.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut j = [0.0; AXES];
    j[..values.len()].copy_from_slice(&values);
    Some(j)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wdt_option_parses() {
        assert_eq!(
            parse_wdt(",WDT=400,InvokeTimeout=180000"),
            Some(Duration::from_millis(400))
        );
        assert_eq!(parse_wdt(""), None);
        assert_eq!(parse_wdt(",WDT=0"), None);
    }

    #[test]
    fn joint_poses_parse() {
        let want = [0.0, 0.0, 90.0, 0.0, 90.0, 0.0, 0.0, 0.0];
        assert_eq!(
            parse_joint_pose(&Variant::bstr("@P J(0,0,90,0,90,0)")),
            Some(want)
        );
        assert_eq!(
            parse_joint_pose(&Variant::bstr("J(0, 0, 90, 0, 90, 0)")),
            Some(want)
        );
        let arr = Variant::variant_array(vec![
            Variant::r8_array(want[..6].to_vec()),
            Variant::bstr("J"),
            Variant::bstr("@E"),
        ]);
        assert_eq!(parse_joint_pose(&arr), Some(want));
        assert_eq!(parse_joint_pose(&Variant::bstr("@P P1")), None);
    }
}
