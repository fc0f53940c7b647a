//! `RobotiqGripper`: the `Gripper` trait over Modbus RTU, with a background status poll.

use crate::protocol::{self, FrameError, Request, Response};
use crate::registers::{ActionRequest, Calibration, GripperStatus};
use crate::transport::{Transport, read_frame};
use driver_api::{
    CommandId, CommandStatus, DeviceError, Gripper, GripperFault, GripperLimits, GripperState,
    ObjectDetection, SharedClock, Timestamp,
};
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Which function code reads the status block (the gripper answers both).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusRead {
    /// FC04, read input registers: the current 2F-85 manual (the default).
    InputRegisters,
    /// FC03, read holding registers: the older manuals and the ROS driver.
    HoldingRegisters,
}

/// How to talk to the gripper. Every field is public; [`RobotiqConfig::default`] is the 2F-85 on
/// its factory settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotiqConfig {
    /// Modbus slave id (9).
    pub slave_id: u8,
    /// First action-request register (0x03E8).
    pub output_base: u16,
    /// First status register (0x07D0).
    pub input_base: u16,
    pub status_read: StatusRead,
    /// Pause between status polls (wall time): 10 ms, about 100 Hz including the exchange.
    pub poll_interval: Duration,
    /// Bound on one request/reply exchange (wall time).
    pub reply_timeout: Duration,
    /// An action-request write whose reply is lost or corrupt (no reply, a bad CRC, a short
    /// frame: line noise) is sent again this many times before the command fails. The write is
    /// idempotent. Status polls are not retried: the next poll is 10 ms later, and the
    /// staleness bound covers a run of lost ones.
    pub write_retries: u32,
    /// The cached status is stale (and a running command fails with `Timeout`) when no good
    /// status arrived for this long, on the injected clock.
    pub stale_after: Duration,
    /// Bound on `activate()` (wall time); a real 2F-85 takes a few seconds.
    pub activation_timeout: Duration,
    /// Bound on `connect()` waiting for the first status (wall time).
    pub connect_timeout: Duration,
    /// The declared limits; commands outside them are refused with `OutOfLimits`.
    pub limits: GripperLimits,
    /// 0–255 units ↔ SI.
    pub calibration: Calibration,
}

impl Default for RobotiqConfig {
    fn default() -> Self {
        Self {
            slave_id: protocol::SLAVE_ID,
            output_base: protocol::OUTPUT_BASE,
            input_base: protocol::INPUT_BASE,
            status_read: StatusRead::InputRegisters,
            poll_interval: Duration::from_millis(10),
            reply_timeout: Duration::from_millis(100),
            write_retries: 2,
            stale_after: Duration::from_millis(250),
            activation_timeout: Duration::from_secs(10),
            connect_timeout: Duration::from_secs(1),
            limits: GripperLimits::robotiq_2f85(),
            calibration: Calibration::default(),
        }
    }
}

/// Why one exchange with the gripper failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// No reply (or only part of one) within `reply_timeout`.
    #[error("no reply within {waited:?}")]
    Timeout { waited: Duration, partial: usize },
    /// The reply could not be decoded (bad CRC, short, wrong slave or function, exception).
    #[error("{0}")]
    Frame(FrameError),
    /// The transport failed.
    #[error("transport: {kind:?}: {message}")]
    Io {
        kind: io::ErrorKind,
        message: String,
    },
    /// Every attempt of a retried exchange failed; the last one's error.
    #[error("{attempts} attempts failed, the last with: {last}")]
    Retried { attempts: u32, last: Box<LinkError> },
}

impl From<LinkError> for DeviceError {
    fn from(e: LinkError) -> Self {
        match e {
            LinkError::Timeout { waited, .. } => DeviceError::Timeout { waited },
            LinkError::Frame(f) => DeviceError::Protocol(format!("Robotiq Modbus RTU: {f}")),
            LinkError::Io {
                kind:
                    io::ErrorKind::BrokenPipe
                    | io::ErrorKind::NotConnected
                    | io::ErrorKind::ConnectionReset
                    | io::ErrorKind::UnexpectedEof,
                ..
            } => DeviceError::NotConnected,
            LinkError::Io { kind, message } => {
                DeviceError::Protocol(format!("Robotiq transport: {kind:?}: {message}"))
            }
            e @ LinkError::Retried { .. } => {
                DeviceError::Protocol(format!("Robotiq Modbus RTU: {e}"))
            }
        }
    }
}

/// Counters of the exchanges since connect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RobotiqStats {
    /// Status reads sent.
    pub polls: u64,
    /// Action-request writes sent.
    pub writes: u64,
    /// Good replies.
    pub replies: u64,
    pub timeouts: u64,
    pub crc_errors: u64,
    pub exceptions: u64,
    /// Short, malformed, wrong-slave or wrong-function replies, and transport errors.
    pub other_errors: u64,
}

struct Link<T> {
    transport: T,
    slave: u8,
    reply_timeout: Duration,
}

impl<T: Transport> Link<T> {
    fn transact(&mut self, req: &Request) -> Result<Response, LinkError> {
        let io = |e: io::Error| LinkError::Io {
            kind: e.kind(),
            message: e.to_string(),
        };
        // A late reply to an earlier, timed-out request must not be read as this one's.
        self.transport.discard_input().map_err(io)?;
        self.transport.send(&req.encode(self.slave)).map_err(io)?;
        let frame = match read_frame(&mut self.transport, self.reply_timeout, |p| {
            protocol::response_len(p)
        })
        .map_err(io)?
        {
            None => {
                return Err(LinkError::Timeout {
                    waited: self.reply_timeout,
                    partial: 0,
                });
            }
            Some(Err(e)) => return Err(LinkError::Frame(e)),
            Some(Ok(frame)) => frame,
        };
        let complete = matches!(protocol::response_len(&frame), Ok(Some(n)) if frame.len() >= n);
        if !complete {
            return Err(LinkError::Timeout {
                waited: self.reply_timeout,
                partial: frame.len(),
            });
        }
        Response::decode(&frame, self.slave, req.function()).map_err(LinkError::Frame)
    }
}

#[derive(Debug, Clone, Copy)]
struct Active {
    id: CommandId,
    request: ActionRequest,
    /// `status_seq` when the write's reply arrived: only later statuses count.
    issued_seq: u64,
}

#[derive(Debug, Default)]
struct Cache {
    status: Option<(GripperStatus, Timestamp)>,
    /// Good statuses received so far.
    status_seq: u64,
    last_error: Option<(Timestamp, LinkError)>,
    stats: RobotiqStats,
    /// Status of command `id`, at index `id - 1`.
    commands: Vec<CommandStatus>,
    active: Option<Active>,
    last_request: Option<ActionRequest>,
}

impl Cache {
    fn record(&mut self, now: Timestamp, result: &Result<Response, LinkError>) {
        match result {
            Ok(_) => self.stats.replies += 1,
            Err(e) => {
                match e {
                    LinkError::Timeout { .. } => self.stats.timeouts += 1,
                    LinkError::Frame(FrameError::BadCrc { .. }) => self.stats.crc_errors += 1,
                    LinkError::Frame(FrameError::Exception { .. }) => self.stats.exceptions += 1,
                    _ => self.stats.other_errors += 1,
                }
                self.last_error = Some((now, e.clone()));
            }
        }
    }

    /// Age of the newest good status, or `None` if there is none.
    fn age(&self, now: Timestamp) -> Option<Duration> {
        self.status.map(|(_, t)| now.saturating_sub(t))
    }

    /// Brings the active command's status up to date with the cache and the clock.
    fn update_active(&mut self, now: Timestamp, stale_after: Duration) {
        let Some(active) = self.active else {
            return;
        };
        let idx = (active.id.0 - 1) as usize;
        if self.commands[idx].is_finished() {
            return;
        }
        let age = self.age(now).unwrap_or(Duration::MAX);
        let next = match self.status {
            _ if age > stale_after => CommandStatus::Failed(DeviceError::Timeout { waited: age }),
            Some((s, _)) if self.status_seq > active.issued_seq => {
                if let Some(f) = s.gripper_fault() {
                    CommandStatus::Failed(DeviceError::GripperFault(f))
                } else if !s.is_activated() {
                    CommandStatus::Failed(DeviceError::GripperFault(GripperFault::NotActivated))
                } else if s.go_to
                    && s.position_echo == active.request.position
                    && s.object != ObjectDetection::Moving
                {
                    CommandStatus::Done
                } else {
                    CommandStatus::Running
                }
            }
            _ => CommandStatus::Running,
        };
        self.commands[idx] = next;
    }

    fn cancel_active(&mut self) {
        if let Some(a) = self.active.take() {
            let s = &mut self.commands[(a.id.0 - 1) as usize];
            if !s.is_finished() {
                *s = CommandStatus::Cancelled;
            }
        }
    }
}

struct Shared<T> {
    link: Mutex<Link<T>>,
    cache: Mutex<Cache>,
    updated: Condvar,
    stop: AtomicBool,
    clock: SharedClock,
    config: RobotiqConfig,
}

fn lock<X>(m: &Mutex<X>) -> MutexGuard<'_, X> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl<T: Transport> Shared<T> {
    fn status_request(&self) -> Request {
        let (address, count) = (self.config.input_base, protocol::BLOCK_LEN);
        match self.config.status_read {
            StatusRead::InputRegisters => Request::ReadInput { address, count },
            StatusRead::HoldingRegisters => Request::ReadHolding { address, count },
        }
    }

    /// One status read, cached.
    fn poll(&self) {
        let mut link = lock(&self.link);
        let result = link.transact(&self.status_request());
        let now = self.clock.now();
        let mut c = lock(&self.cache);
        c.stats.polls += 1;
        c.record(now, &result);
        match result {
            Ok(Response::Registers { values, .. }) => {
                match GripperStatus::from_registers(&values) {
                    Ok(s) => {
                        c.status = Some((s, now));
                        c.status_seq += 1;
                    }
                    Err(DeviceError::Protocol(m)) => {
                        c.stats.other_errors += 1;
                        c.last_error = Some((now, LinkError::Frame(FrameError::Malformed(m))));
                    }
                    Err(_) => c.stats.other_errors += 1,
                }
            }
            Ok(Response::Written { .. }) => c.stats.other_errors += 1,
            Err(_) => {}
        }
        c.update_active(now, self.config.stale_after);
        drop(c);
        drop(link);
        self.updated.notify_all();
    }

    /// Writes an action request. Holding the link lock across the write and the cache update
    /// orders it with the polls: statuses counted after it were read after it.
    fn write(&self, req: ActionRequest, then: impl FnOnce(&mut Cache)) -> Result<u64, DeviceError> {
        let mut link = lock(&self.link);
        let request = Request::WriteMultiple {
            address: self.config.output_base,
            values: req.to_registers().to_vec(),
        };
        let mut attempt = 0;
        let result = loop {
            let result = link.transact(&request);
            let mut c = lock(&self.cache);
            c.stats.writes += 1;
            c.record(self.clock.now(), &result);
            drop(c);
            // Only a lost or garbled reply is worth another try; an exception is the gripper's
            // answer, and a dead transport stays dead.
            let garbled = matches!(
                result,
                Err(LinkError::Timeout { .. })
                    | Err(LinkError::Frame(
                        FrameError::BadCrc { .. }
                            | FrameError::Short { .. }
                            | FrameError::Malformed(_)
                    ))
            );
            if !garbled || attempt >= self.config.write_retries {
                break result;
            }
            attempt += 1;
        };
        let mut c = lock(&self.cache);
        let result = match result {
            Err(e) if attempt > 0 => Err(LinkError::Retried {
                attempts: attempt + 1,
                last: Box::new(e),
            }),
            other => other,
        };
        match result {
            Ok(Response::Written { address, count })
                if address == self.config.output_base && count == protocol::BLOCK_LEN =>
            {
                c.last_request = Some(req);
                then(&mut c);
                Ok(c.status_seq)
            }
            Ok(other) => Err(DeviceError::Protocol(format!(
                "unexpected reply to the action-request write: {other:?}"
            ))),
            Err(e) => Err(e.into()),
        }
    }

    /// Waits (wall time) until `cond` holds on the cache, or `timeout` passes.
    fn wait_for(&self, timeout: Duration, mut cond: impl FnMut(&Cache) -> bool) -> bool {
        let deadline = Instant::now() + timeout;
        let mut c = lock(&self.cache);
        loop {
            if cond(&c) {
                return true;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            c = self
                .updated
                .wait_timeout(c, left)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

/// What can be known of a gripper over its Modbus register map ([`RobotiqGripper::info`]).
///
/// Not available: a firmware version, a serial number or the model. protocols.md §2 lists only
/// the three output registers at 0x03E8 and the three status registers at 0x07D0, and none of
/// them identifies the device, so a 2F-85 and a 2F-140 look the same here. The stroke and the
/// limits in use are the configured ones ([`RobotiqConfig::calibration`], `limits`), not read.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotiqInfo {
    /// The slave id that answered.
    pub slave_id: u8,
    /// The register blocks in use.
    pub output_base: u16,
    pub input_base: u16,
    /// The newest status, decoded: gACT, gGTO, gSTA, gOBJ, gFLT, kFLT, gPR, gPO, gCU
    /// (`None`: no good read yet).
    pub status: Option<GripperStatus>,
    /// gFLT as a fault (`None`: no fault, or no status).
    pub fault: Option<GripperFault>,
    /// The wall time the counts cover.
    pub interval: Duration,
    /// Status reads sent in the interval.
    pub polls: u64,
    /// Good status replies in the interval.
    pub statuses: u64,
    /// Failed exchanges in the interval (timeouts, CRC, exceptions, others).
    pub errors: u64,
    /// Good status replies per second: the rate `state()` is refreshed at.
    pub status_rate_hz: f64,
    /// The last failed exchange, if any (from connect on).
    pub last_error: Option<LinkError>,
}

/// A Robotiq 2F-85 on Modbus RTU over `T`.
///
/// A background thread reads the status block every `poll_interval` and caches it, stamped on
/// the injected clock; `state()` and `status(id)` read only the cache. `move_to` and `stop`
/// write the action request (one exchange, bounded by `reply_timeout`) and return.
pub struct RobotiqGripper<T: Transport> {
    shared: Arc<Shared<T>>,
    poller: Option<JoinHandle<()>>,
}

impl<T: Transport> RobotiqGripper<T> {
    /// Starts polling over `transport` and waits (up to `connect_timeout`) for a first status.
    /// Activation is a separate step: [`RobotiqGripper::activate`].
    pub fn connect(
        transport: T,
        config: RobotiqConfig,
        clock: SharedClock,
    ) -> Result<Self, DeviceError> {
        let connect_timeout = config.connect_timeout;
        let shared = Arc::new(Shared {
            link: Mutex::new(Link {
                transport,
                slave: config.slave_id,
                reply_timeout: config.reply_timeout,
            }),
            cache: Mutex::new(Cache::default()),
            updated: Condvar::new(),
            stop: AtomicBool::new(false),
            clock,
            config,
        });
        let poller = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("robotiq-poll".into())
                .spawn(move || {
                    while !shared.stop.load(Ordering::SeqCst) {
                        shared.poll();
                        std::thread::sleep(shared.config.poll_interval);
                    }
                })
                .map_err(|e| DeviceError::Fault(format!("cannot start the poll thread: {e}")))?
        };
        let gripper = Self {
            shared,
            poller: Some(poller),
        };
        if gripper
            .shared
            .wait_for(connect_timeout, |c| c.status.is_some())
        {
            Ok(gripper)
        } else {
            let c = lock(&gripper.shared.cache);
            Err(match &c.last_error {
                Some((_, LinkError::Timeout { .. })) | None => DeviceError::Timeout {
                    waited: connect_timeout,
                },
                Some((_, e)) => e.clone().into(),
            })
        }
    }

    /// Runs the activation sequence (rACT = 0, then rACT = 1) and waits, up to
    /// `activation_timeout` (wall time), for gSTA = 3. A fault reported meanwhile (other than
    /// "not activated" / "action delayed", which activation clears) ends it with `GripperFault`.
    pub fn activate(&mut self) -> Result<(), DeviceError> {
        self.shared
            .write(ActionRequest::clear(), Cache::cancel_active)?;
        let issued = self.shared.write(ActionRequest::activate(), |_| {})?;
        let mut fault = None;
        let done = self
            .shared
            .wait_for(self.shared.config.activation_timeout, |c| {
                if c.status_seq <= issued {
                    return false;
                }
                let Some((s, _)) = c.status else {
                    return false;
                };
                match s.gripper_fault() {
                    None | Some(GripperFault::NotActivated | GripperFault::ActionDelayed) => {}
                    Some(f) => {
                        fault = Some(f);
                        return true;
                    }
                }
                s.is_activated()
            });
        match (done, fault) {
            (_, Some(f)) => Err(DeviceError::GripperFault(f)),
            (true, None) => Ok(()),
            (false, None) => Err(DeviceError::Timeout {
                waited: self.shared.config.activation_timeout,
            }),
        }
    }

    /// Counts the status polls for `interval` (wall time; this call sleeps that long) and
    /// returns what the register map tells: see [`RobotiqInfo`] for what it cannot.
    pub fn info(&self, interval: Duration) -> RobotiqInfo {
        let (stats_before, seq_before) = {
            let c = lock(&self.shared.cache);
            (c.stats, c.status_seq)
        };
        let started = Instant::now();
        std::thread::sleep(interval);
        let elapsed = started.elapsed();
        let c = lock(&self.shared.cache);
        let errors = |s: &RobotiqStats| s.timeouts + s.crc_errors + s.exceptions + s.other_errors;
        let statuses = c.status_seq.saturating_sub(seq_before);
        let secs = elapsed.as_secs_f64();
        let status = c.status.map(|(s, _)| s);
        RobotiqInfo {
            slave_id: self.shared.config.slave_id,
            output_base: self.shared.config.output_base,
            input_base: self.shared.config.input_base,
            status,
            fault: status.and_then(|s| s.gripper_fault()),
            interval: elapsed,
            polls: c.stats.polls.saturating_sub(stats_before.polls),
            statuses,
            errors: errors(&c.stats).saturating_sub(errors(&stats_before)),
            status_rate_hz: if secs > 0.0 {
                statuses as f64 / secs
            } else {
                0.0
            },
            last_error: c.last_error.as_ref().map(|(_, e)| e.clone()),
        }
    }

    /// The newest raw status and its stamp (`None` before the first good read).
    pub fn raw_status(&self) -> Option<(GripperStatus, Timestamp)> {
        lock(&self.shared.cache).status
    }

    /// The last failed exchange and when it happened.
    pub fn last_error(&self) -> Option<(Timestamp, LinkError)> {
        lock(&self.shared.cache).last_error.clone()
    }

    pub fn stats(&self) -> RobotiqStats {
        lock(&self.shared.cache).stats
    }

    pub fn config(&self) -> &RobotiqConfig {
        &self.shared.config
    }

    /// The last action request written successfully.
    pub fn last_request(&self) -> Option<ActionRequest> {
        lock(&self.shared.cache).last_request
    }

    /// Blocks until `n` more good statuses have arrived, or `timeout` (wall time) passes.
    pub fn wait_for_polls(&self, n: u64, timeout: Duration) -> bool {
        let start = lock(&self.shared.cache).status_seq;
        self.shared.wait_for(timeout, |c| c.status_seq >= start + n)
    }

    /// Blocks until command `id` finishes, or `timeout` (wall time) passes; returns its status.
    pub fn wait_for_command(&self, id: CommandId, timeout: Duration) -> CommandStatus {
        self.shared.wait_for(timeout, |c| {
            (id.0 as usize)
                .checked_sub(1)
                .and_then(|k| c.commands.get(k))
                .is_none_or(CommandStatus::is_finished)
        });
        self.status(id)
    }

    /// Stops polling and joins the thread (within one poll).
    pub fn close(mut self) -> RobotiqStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        if let Some(h) = self.poller.take() {
            self.shared.stop.store(true, Ordering::SeqCst);
            let _ = h.join();
        }
    }

    /// The cached status if it is fresh; the typed error otherwise.
    fn fresh_status(&self, c: &Cache, now: Timestamp) -> Result<GripperStatus, DeviceError> {
        match (c.status, c.age(now)) {
            (Some((s, _)), Some(age)) if age <= self.shared.config.stale_after => Ok(s),
            (Some(_), Some(age)) => Err(DeviceError::StaleData { age }),
            _ => Err(DeviceError::NotConnected),
        }
    }
}

impl<T: Transport> Drop for RobotiqGripper<T> {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl<T: Transport> Gripper for RobotiqGripper<T> {
    fn limits(&self) -> GripperLimits {
        self.shared.config.limits
    }

    fn move_to(
        &mut self,
        width_m: f64,
        speed_m_s: f64,
        force_n: f64,
    ) -> Result<CommandId, DeviceError> {
        let config = &self.shared.config;
        config.limits.check(width_m, speed_m_s, force_n)?;
        {
            let c = lock(&self.shared.cache);
            let s = self.fresh_status(&c, self.shared.clock.now())?;
            if let Some(f) = s.gripper_fault() {
                return Err(DeviceError::GripperFault(f));
            }
            if !s.is_activated() {
                return Err(DeviceError::Refused(
                    "the gripper is not activated: call activate() first".into(),
                ));
            }
        }
        let cal = &config.calibration;
        let request = ActionRequest::go_to(
            cal.width_to_count(width_m),
            cal.speed_to_byte(speed_m_s),
            cal.force_to_byte(force_n),
        );
        let mut id = CommandId(0);
        self.shared.write(request, |c| {
            c.cancel_active();
            c.commands.push(CommandStatus::Running);
            id = CommandId(c.commands.len() as u64);
            c.active = Some(Active {
                id,
                request,
                issued_seq: c.status_seq,
            });
        })?;
        Ok(id)
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        let request = lock(&self.shared.cache)
            .last_request
            .unwrap_or_else(ActionRequest::activate)
            .stopped();
        self.shared.write(request, Cache::cancel_active)?;
        Ok(())
    }

    fn status(&self, id: CommandId) -> CommandStatus {
        let mut c = lock(&self.shared.cache);
        c.update_active(self.shared.clock.now(), self.shared.config.stale_after);
        match (id.0 as usize)
            .checked_sub(1)
            .and_then(|k| c.commands.get(k))
        {
            Some(s) => s.clone(),
            None => CommandStatus::Failed(DeviceError::UnknownCommand(id)),
        }
    }

    fn state(&self) -> Result<GripperState, DeviceError> {
        let c = lock(&self.shared.cache);
        let Some((_, stamp)) = c.status else {
            return Err(DeviceError::NotConnected);
        };
        let s = self.fresh_status(&c, self.shared.clock.now())?;
        let cal = &self.shared.config.calibration;
        let width = cal.count_to_width(s.position);
        let tolerance = self
            .shared
            .config
            .limits
            .width_resolution
            .max(cal.metres_per_count());
        let at_target = s.object == ObjectDetection::AtTargetNoObject
            || (s.go_to && (width - cal.count_to_width(s.position_echo)).abs() <= tolerance);
        Ok(GripperState {
            width,
            object: s.object,
            at_target,
            fault: s.gripper_fault(),
            stamp,
        })
    }
}
