//! A 2F-85 on the far end of a [`Transport`]: a Modbus RTU slave with the gripper's register map
//! and fingers that move on the emulator's own clock.
//!
//! It answers FC16 (action request at 0x03E8), FC04 and FC03 (the same status block at 0x07D0)
//! and FC23 with correct CRCs, and exceptions as the gripper does (01 for an unknown function,
//! 02 for an address outside the blocks); it ignores frames for other slaves and frames with a
//! bad CRC (a Modbus slave stays silent). Activation (rACT 0 → 1) takes `activation_time`, then
//! gSTA = 3 with the fingers open. A go-to (rACT = rGTO = 1) moves the fingers at rSP's speed
//! towards rPR (limited to the calibrated counts); closing onto a scripted object stops there
//! with gOBJ = 2, opening onto a scripted obstacle with gOBJ = 1, arriving gives gOBJ = 3. rGTO = 0
//! stops the fingers. A go-to before activation completes reports gFLT 0x05 and runs once it
//! does; rGTO = 1 with rACT = 0 reports 0x07. A scripted gFLT halts the fingers; codes 0x0A–0x0F
//! clear on a rising edge of rACT, as on the gripper, others when the test clears them. A test can
//! also make it silent or corrupt its next replies.
//!
//! Pacing uses `std::time::Instant`: the emulator plays a device with its own clock, it is not a
//! driver.
//!
//! ```
//! use driver_api::{Gripper, ObjectDetection, WallClock};
//! use driver_robotiq::{duplex, emulator::GripperEmulator, RobotiqConfig, RobotiqGripper};
//! use std::{sync::Arc, time::Duration};
//!
//! let (driver_end, gripper_end) = duplex();
//! let emu = GripperEmulator::start(gripper_end);
//! emu.set_object_width(Some(0.030)); // a 30 mm part between the fingers
//!
//! let mut gripper =
//!     RobotiqGripper::connect(driver_end, RobotiqConfig::default(), Arc::new(WallClock::new()))?;
//! gripper.activate()?;
//! let id = gripper.move_to(0.0, 0.15, 40.0)?; // close
//! assert!(gripper.wait_for_command(id, Duration::from_secs(3)).is_done());
//! let state = gripper.state()?;
//! assert_eq!(state.object, ObjectDetection::ContactWhileClosing);
//! assert!((state.width - 0.030).abs() < 0.0005);
//! # Ok::<(), driver_api::DeviceError>(())
//! ```

use crate::protocol::{
    self, ExceptionCode, FrameError, Request, Response, encode_exception, function,
};
use crate::registers::{ActionRequest, ActivationStatus, Calibration, GripperStatus};
use crate::transport::Transport;
use driver_api::ObjectDetection;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the emulated gripper is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    pub slave_id: u8,
    pub output_base: u16,
    pub input_base: u16,
    /// Its encoder range and speed scale (the driver's default calibration by default).
    pub calibration: Calibration,
    /// From rACT's rising edge to gSTA = 3.
    pub activation_time: Duration,
    /// Delay before each reply.
    pub reply_delay: Duration,
}

impl Default for EmulatorConfig {
    /// Slave 9, the standard blocks, the default calibration, 50 ms activation, no reply delay.
    fn default() -> Self {
        Self {
            slave_id: protocol::SLAVE_ID,
            output_base: protocol::OUTPUT_BASE,
            input_base: protocol::INPUT_BASE,
            calibration: Calibration::default(),
            activation_time: Duration::from_millis(50),
            reply_delay: Duration::ZERO,
        }
    }
}

#[derive(Debug)]
struct EmuState {
    outputs: [u16; 3],
    activated: bool,
    activation: ActivationStatus,
    activation_started: Option<Instant>,
    /// gPO as a real number of counts.
    position: f64,
    moving: bool,
    object: ObjectDetection,
    /// gFLT the gripper raised itself (0x05, 0x07).
    own_fault: u8,
    scripted_fault: Option<u8>,
    object_count: Option<f64>,
    obstacle_count: Option<f64>,
    silent: bool,
    corrupt_replies: u32,
    corrupt_write_replies: u32,
    requests: Vec<Request>,
    bad_crc_requests: u64,
    replies: u64,
    last_step: Instant,
    /// The fingers are moved from outside ([`GripperEmulator::set_external_fingers`]).
    external: bool,
    /// Writes to the output block so far.
    outputs_written: u64,
}

impl EmuState {
    fn request(&self) -> ActionRequest {
        ActionRequest::from_registers(self.outputs)
    }

    fn status(&self) -> GripperStatus {
        let req = self.request();
        let force = f64::from(req.force) / 255.0;
        let current = if self.moving {
            20
        } else if self.object.is_contact() {
            (10.0 + 50.0 * force).round() as u8
        } else {
            0
        };
        GripperStatus {
            activated: self.activated,
            go_to: req.go_to,
            activation: self.activation,
            object: self.object,
            fault: self.scripted_fault.unwrap_or(self.own_fault),
            controller_fault: 0,
            position_echo: req.position,
            position: self.position.round().clamp(0.0, 255.0) as u8,
            current,
        }
    }

    fn start_motion(&mut self) {
        self.moving = true;
        self.object = ObjectDetection::Moving;
    }

    fn step(&mut self, now: Instant, cal: &Calibration, activation_time: Duration) {
        let dt = now.saturating_duration_since(self.last_step).as_secs_f64();
        self.last_step = now;
        if self.activation == ActivationStatus::Activating
            && self
                .activation_started
                .is_some_and(|t| now.saturating_duration_since(t) >= activation_time)
        {
            self.activation = ActivationStatus::Activated;
            self.position = f64::from(cal.open_count);
            self.object = ObjectDetection::Moving;
            if self.own_fault == 0x05 {
                self.own_fault = 0;
            }
            if self.request().go_to {
                self.start_motion();
            }
        }
        if !self.moving || self.external {
            return;
        }
        if self.scripted_fault.is_some() {
            self.moving = false;
            return;
        }
        let req = self.request();
        let target =
            f64::from(req.position).clamp(f64::from(cal.open_count), f64::from(cal.closed_count));
        let step = cal.counts_per_second(req.speed) * dt;
        let pos = self.position;
        if target > pos {
            let next = (pos + step).min(target);
            match self.object_count {
                Some(c) if c >= pos && c <= target && next >= c => {
                    self.stop_at(c, ObjectDetection::ContactWhileClosing)
                }
                _ if next >= target => self.stop_at(target, ObjectDetection::AtTargetNoObject),
                _ => self.position = next,
            }
        } else {
            let next = (pos - step).max(target);
            match self.obstacle_count {
                Some(c) if c <= pos && c >= target && next <= c => {
                    self.stop_at(c, ObjectDetection::ContactWhileOpening)
                }
                _ if next <= target => self.stop_at(target, ObjectDetection::AtTargetNoObject),
                _ => self.position = next,
            }
        }
    }

    fn stop_at(&mut self, position: f64, object: ObjectDetection) {
        self.position = position;
        self.moving = false;
        self.object = object;
    }

    /// Applies a write to the output block.
    fn write_outputs(&mut self, offset: usize, values: &[u16], now: Instant) {
        let before = self.request();
        self.outputs_written += 1;
        for (i, v) in values.iter().enumerate() {
            self.outputs[offset + i] = *v;
        }
        let req = self.request();
        if !req.activate {
            self.activated = false;
            self.activation = ActivationStatus::Reset;
            self.activation_started = None;
            self.moving = false;
            self.object = ObjectDetection::Moving;
            self.own_fault = if req.go_to { 0x07 } else { 0 };
            return;
        }
        if !before.activate {
            // Rising edge of rACT: activation starts, latched faults clear.
            self.activated = true;
            self.activation = ActivationStatus::Activating;
            self.activation_started = Some(now);
            self.own_fault = 0;
            if self.scripted_fault.is_some_and(|f| f >= 0x0A) {
                self.scripted_fault = None;
            }
        }
        if !req.go_to {
            self.moving = false;
        } else if self.activation == ActivationStatus::Activated {
            self.start_motion();
        } else {
            self.own_fault = 0x05;
        }
    }
}

struct EmuShared {
    state: Mutex<EmuState>,
    config: EmulatorConfig,
    stop: AtomicBool,
}

fn lock(m: &Mutex<EmuState>) -> MutexGuard<'_, EmuState> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// An emulated 2F-85, serving one transport end on its own thread until dropped.
pub struct GripperEmulator {
    shared: Arc<EmuShared>,
    thread: Option<JoinHandle<()>>,
}

impl GripperEmulator {
    /// A gripper with the default configuration, in reset (not activated), fingers open.
    pub fn start<T: Transport>(transport: T) -> Self {
        Self::with_config(transport, EmulatorConfig::default())
    }

    pub fn with_config<T: Transport>(mut transport: T, config: EmulatorConfig) -> Self {
        let now = Instant::now();
        let shared = Arc::new(EmuShared {
            state: Mutex::new(EmuState {
                outputs: [0; 3],
                activated: false,
                activation: ActivationStatus::Reset,
                activation_started: None,
                position: f64::from(config.calibration.open_count),
                moving: false,
                object: ObjectDetection::Moving,
                own_fault: 0,
                scripted_fault: None,
                object_count: None,
                obstacle_count: None,
                silent: false,
                corrupt_replies: 0,
                corrupt_write_replies: 0,
                requests: Vec::new(),
                bad_crc_requests: 0,
                replies: 0,
                last_step: now,
                external: false,
                outputs_written: 0,
            }),
            config,
            stop: AtomicBool::new(false),
        });
        let thread = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("robotiq-emulator".into())
                .spawn(move || serve(&shared, &mut transport))
                .ok()
        };
        Self { shared, thread }
    }

    fn state(&self) -> MutexGuard<'_, EmuState> {
        let mut s = lock(&self.shared.state);
        let cfg = &self.shared.config;
        s.step(Instant::now(), &cfg.calibration, cfg.activation_time);
        s
    }

    /// The status block as the gripper would report it now.
    pub fn status(&self) -> GripperStatus {
        self.state().status()
    }

    /// The action request last written.
    pub fn action_request(&self) -> ActionRequest {
        self.state().request()
    }

    /// The finger gap now, m (through the emulator's calibration).
    pub fn width(&self) -> f64 {
        let p = self.state().position;
        self.shared
            .config
            .calibration
            .count_to_width(p.round().clamp(0.0, 255.0) as u8)
    }

    /// A part of this width between the fingers (`None`: nothing): closing stops on it.
    pub fn set_object_width(&self, width_m: Option<f64>) {
        let cal = self.shared.config.calibration;
        self.state().object_count = width_m.map(|w| f64::from(cal.width_to_count(w)));
    }

    /// An obstacle at this width outside the fingers: opening stops on it.
    pub fn set_opening_obstacle(&self, width_m: Option<f64>) {
        let cal = self.shared.config.calibration;
        self.state().obstacle_count = width_m.map(|w| f64::from(cal.width_to_count(w)));
    }

    /// Reports gFLT `code` (and halts the fingers); `None` clears it.
    pub fn set_fault(&self, code: Option<u8>) {
        self.state().scripted_fault = code.map(|c| c & 0x0F);
    }

    /// A silent gripper reads nothing and answers nothing (a cut cable, a powered-off gripper).
    pub fn set_silent(&self, silent: bool) {
        self.state().silent = silent;
    }

    /// The next `n` replies go out with a wrong CRC.
    pub fn corrupt_next_replies(&self, n: u32) {
        self.state().corrupt_replies = n;
    }

    /// The replies to the next `n` writes (FC16) go out with a wrong CRC; status reads are
    /// answered well (to test a master's write retries, not its polling).
    pub fn corrupt_next_write_replies(&self, n: u32) {
        self.state().corrupt_write_replies = n;
    }

    /// Every request received (decoded, CRC good, for this slave), in order.
    pub fn requests(&self) -> Vec<Request> {
        self.state().requests.clone()
    }

    /// The action requests written (FC16 and FC23 writes to the output block), in order.
    pub fn writes(&self) -> Vec<ActionRequest> {
        let base = self.shared.config.output_base;
        self.state()
            .requests
            .iter()
            .filter_map(|r| match r {
                Request::WriteMultiple { address, values }
                | Request::ReadWriteMultiple {
                    write_address: address,
                    values,
                    ..
                } if *address == base && values.len() == 3 => {
                    Some(ActionRequest::from_registers([
                        values[0], values[1], values[2],
                    ]))
                }
                _ => None,
            })
            .collect()
    }

    /// Hands the fingers to an outside model (a simulator): while on, the emulator still runs
    /// the register map, activation and faults, but never moves the fingers itself; the model
    /// reads the action requests ([`Self::action_request`], [`Self::outputs_written`]) and
    /// reports the fingers with [`Self::set_fingers`]. Off by default.
    pub fn set_external_fingers(&self, external: bool) {
        self.state().external = external;
    }

    /// Writes to the action-request block so far (FC16 and FC23), including repeats of the
    /// same request: a new count is a new command even when the registers did not change.
    pub fn outputs_written(&self) -> u64 {
        self.state().outputs_written
    }

    /// With external fingers: the finger gap (m, through the emulator's calibration), whether
    /// they are moving, and what the gripper reports about an object (gOBJ). Ignored until
    /// activation completes (the fingers of a gripper in reset report what activation left).
    pub fn set_fingers(&self, width_m: f64, moving: bool, object: ObjectDetection) {
        let cal = self.shared.config.calibration;
        let mut s = self.state();
        if s.activation != ActivationStatus::Activated {
            return;
        }
        s.position = f64::from(cal.width_to_count(width_m));
        s.moving = moving;
        s.object = object;
    }

    /// The emulator's calibration (counts, speeds and forces of the register map).
    pub fn calibration(&self) -> Calibration {
        self.shared.config.calibration
    }

    /// Requests dropped for a bad CRC.
    pub fn bad_crc_requests(&self) -> u64 {
        self.state().bad_crc_requests
    }

    /// Replies sent.
    pub fn replies(&self) -> u64 {
        self.state().replies
    }
}

impl Drop for GripperEmulator {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A partial frame idle this long is dropped (the inter-frame gap, generously).
const FRAME_GAP: Duration = Duration::from_millis(20);

fn serve<T: Transport>(shared: &EmuShared, t: &mut T) {
    let mut buf = Vec::new();
    let mut last_byte = Instant::now();
    let mut chunk = [0u8; protocol::MAX_FRAME];
    while !shared.stop.load(Ordering::SeqCst) {
        let n = match t.recv(&mut chunk, Duration::from_millis(2)) {
            Ok(n) => n,
            Err(_) => return, // the other end is gone
        };
        let now = Instant::now();
        if n > 0 {
            buf.extend_from_slice(&chunk[..n]);
            last_byte = now;
        } else if !buf.is_empty() && now.duration_since(last_byte) > FRAME_GAP {
            buf.clear();
        }
        {
            let mut s = lock(&shared.state);
            s.step(
                now,
                &shared.config.calibration,
                shared.config.activation_time,
            );
            if s.silent {
                buf.clear();
                continue;
            }
        }
        loop {
            match protocol::request_len(&buf) {
                Ok(Some(len)) if buf.len() >= len => {
                    let frame: Vec<u8> = buf.drain(..len).collect();
                    if let Some(reply) = handle(shared, &frame) {
                        send_reply(shared, t, reply);
                    }
                }
                Ok(_) => break,
                Err(FrameError::UnsupportedFunction(fc)) => {
                    // The length is unknown: drop what arrived, answer "illegal function".
                    let slave = buf[0];
                    buf.clear();
                    if slave == shared.config.slave_id {
                        send_reply(
                            shared,
                            t,
                            encode_exception(slave, fc, ExceptionCode::IllegalFunction),
                        );
                    }
                    break;
                }
                Err(_) => {
                    buf.clear();
                    break;
                }
            }
        }
    }
}

fn send_reply<T: Transport>(shared: &EmuShared, t: &mut T, mut reply: Vec<u8>) {
    if !shared.config.reply_delay.is_zero() {
        std::thread::sleep(shared.config.reply_delay);
    }
    {
        let mut s = lock(&shared.state);
        // FC16's reply is the write's echo: [id][0x10]...
        let write_reply = reply.get(1) == Some(&0x10);
        if write_reply && s.corrupt_write_replies > 0 {
            s.corrupt_write_replies -= 1;
            if let Some(last) = reply.last_mut() {
                *last ^= 0xFF;
            }
        } else if s.corrupt_replies > 0 {
            s.corrupt_replies -= 1;
            if let Some(last) = reply.last_mut() {
                *last ^= 0xFF;
            }
        }
        s.replies += 1;
    }
    let _ = t.send(&reply);
}

/// The reply to one complete frame (`None`: stay silent).
fn handle(shared: &EmuShared, frame: &[u8]) -> Option<Vec<u8>> {
    let cfg = &shared.config;
    let (slave, req) = match Request::decode(frame) {
        Ok(r) => r,
        Err(FrameError::BadCrc { .. }) => {
            lock(&shared.state).bad_crc_requests += 1;
            return None;
        }
        Err(_) => {
            let fc = frame.get(1).copied().unwrap_or(0);
            return (frame.first() == Some(&cfg.slave_id))
                .then(|| encode_exception(cfg.slave_id, fc, ExceptionCode::IllegalValue));
        }
    };
    if slave != cfg.slave_id {
        return None;
    }
    let mut s = lock(&shared.state);
    let now = Instant::now();
    s.step(now, &cfg.calibration, cfg.activation_time);
    s.requests.push(req.clone());
    let fc = req.function();
    let exception = |code| Some(encode_exception(slave, fc, code));
    let in_block = |base: u16, address: u16, count: usize| {
        let off = usize::from(address.wrapping_sub(base));
        (address >= base && count >= 1 && off + count <= 3).then_some(off)
    };
    let read = |s: &EmuState, address: u16, count: u16| {
        in_block(cfg.input_base, address, usize::from(count))
            .map(|off| s.status().to_registers()[off..off + usize::from(count)].to_vec())
    };
    let reply = match &req {
        Request::ReadHolding { address, count } | Request::ReadInput { address, count } => {
            match read(&s, *address, *count) {
                Some(values) => Response::Registers {
                    function: fc,
                    values,
                },
                None => return exception(ExceptionCode::IllegalAddress),
            }
        }
        Request::WriteMultiple { address, values } => {
            match in_block(cfg.output_base, *address, values.len()) {
                Some(off) => {
                    s.write_outputs(off, values, now);
                    Response::Written {
                        address: *address,
                        count: values.len() as u16,
                    }
                }
                None => return exception(ExceptionCode::IllegalAddress),
            }
        }
        Request::ReadWriteMultiple {
            read_address,
            read_count,
            write_address,
            values,
        } => {
            let Some(off) = in_block(cfg.output_base, *write_address, values.len()) else {
                return exception(ExceptionCode::IllegalAddress);
            };
            if read(&s, *read_address, *read_count).is_none() {
                return exception(ExceptionCode::IllegalAddress);
            }
            s.write_outputs(off, values, now);
            Response::Registers {
                function: function::READ_WRITE_MULTIPLE,
                values: read(&s, *read_address, *read_count).unwrap_or_default(),
            }
        }
    };
    Some(reply.encode(slave))
}
