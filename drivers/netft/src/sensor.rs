//! `NetFtSensor`: the `ForceTorqueSensor` over RDT.

use crate::calibration::{Calibration, CalibrationError, read_calinfo, read_netftapi2_xml};
use crate::info::{NetFtInfo, read_info};
use crate::protocol::{
    CALIBRATION_PORT, RDT_PORT, RdtStatus, Record, Request, SequenceStep, StatusClass,
    decode_datagram, sequence_step,
};
use driver_api::{
    AxisMask, DeviceError, ForceTorqueSensor, ForceTorqueSpec, SensorStatus, SharedClock,
    Timestamp, Wrench, WrenchReading, clip_to_range, saturated_axes,
};
use nalgebra::Vector6;
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the driver learns counts-per-force and counts-per-torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationSetting {
    /// TCP READCALINFO first, `netftapi2.xml` if that fails (the default).
    Auto,
    /// TCP READCALINFO only.
    CalInfo,
    /// `GET /netftapi2.xml` only (the Net F/T manual's documented method).
    Xml,
    /// Use these factors and read nothing (e.g. from a commissioning record).
    Given(Calibration),
}

/// What to ask the box to stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamMode {
    /// Command 0x0002: one record per datagram.
    RealTime,
    /// Command 0x0003: `comrdtbsiz` records per datagram.
    Buffered,
}

/// Where the box is and how to talk to it.
#[derive(Debug, Clone, PartialEq)]
pub struct NetFtConfig {
    /// The box's address.
    pub address: IpAddr,
    /// RDT UDP port (49152).
    pub rdt_port: u16,
    /// Calibration TCP port (49151).
    pub calinfo_port: u16,
    /// HTTP port of `netftapi2.xml` (80).
    pub http_port: u16,
    pub calibration: CalibrationSetting,
    /// The local address of the UDP socket (`0.0.0.0:0`: any interface, an ephemeral port).
    pub local: SocketAddr,
    /// The declared range and resolution (the transducer's calibration sheet).
    pub spec: ForceTorqueSpec,
    /// A reading is `Stale` when no datagram arrived for this long (on the injected clock).
    pub stale_after: Duration,
    /// Bound on each step of the calibration read (connect, write, read).
    pub io_timeout: Duration,
    /// How often the start command is re-sent while no record has arrived, and how many times.
    pub start_retry_interval: Duration,
    pub start_retries: u32,
    /// Records to stream; 0 = until stopped.
    pub sample_count: u32,
    pub mode: StreamMode,
}

impl NetFtConfig {
    /// A box at `address` on the standard ports, with the Gamma SI-32-2.5's declared spec.
    pub fn new(address: IpAddr) -> Self {
        Self {
            address,
            rdt_port: RDT_PORT,
            calinfo_port: CALIBRATION_PORT,
            http_port: 80,
            calibration: CalibrationSetting::Auto,
            local: SocketAddr::new(IpAddr::V4(Ipv4Addr::UNSPECIFIED), 0),
            spec: ForceTorqueSpec::ati_gamma_si_32_2_5(),
            stale_after: Duration::from_millis(50),
            io_timeout: Duration::from_secs(1),
            start_retry_interval: Duration::from_millis(100),
            start_retries: 10,
            sample_count: 0,
            mode: StreamMode::RealTime,
        }
    }

    /// The start request this configuration sends.
    pub fn start_request(&self) -> Request {
        match self.mode {
            StreamMode::RealTime => Request::start_counted(self.sample_count),
            StreamMode::Buffered => Request::start_buffered(self.sample_count),
        }
    }

    /// Reads the calibration as configured.
    pub fn read_calibration(&self) -> Result<Calibration, CalibrationError> {
        let cal = SocketAddr::new(self.address, self.calinfo_port);
        let http = SocketAddr::new(self.address, self.http_port);
        match self.calibration {
            CalibrationSetting::Given(c) => c.validate().map(|()| c),
            CalibrationSetting::CalInfo => read_calinfo(cal, self.io_timeout),
            CalibrationSetting::Xml => read_netftapi2_xml(http, self.io_timeout),
            CalibrationSetting::Auto => read_calinfo(cal, self.io_timeout).or_else(|c| {
                read_netftapi2_xml(http, self.io_timeout).map_err(|x| CalibrationError::Both {
                    calinfo: c.to_string(),
                    xml: x.to_string(),
                })
            }),
        }
    }
}

impl NetFtConfig {
    /// Reads the box's identity and settings from `netftapi2.xml` on `http_port` (bounded by
    /// `io_timeout` per step). Needs no stream: a probe can call it before or without connecting.
    pub fn read_info(&self) -> Result<NetFtInfo, CalibrationError> {
        read_info(
            SocketAddr::new(self.address, self.http_port),
            self.io_timeout,
        )
    }
}

/// Why the driver could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetFtError {
    #[error("Net F/T calibration: {0}")]
    Calibration(#[from] CalibrationError),
    #[error("Net F/T UDP socket: {0}")]
    Socket(String),
}

impl From<NetFtError> for DeviceError {
    fn from(e: NetFtError) -> Self {
        match e {
            NetFtError::Calibration(CalibrationError::Io { .. })
            | NetFtError::Calibration(CalibrationError::Both { .. }) => {
                DeviceError::Fault(e.to_string())
            }
            NetFtError::Calibration(_) => DeviceError::Protocol(e.to_string()),
            NetFtError::Socket(_) => DeviceError::Fault(e.to_string()),
        }
    }
}

/// What arrived over one interval ([`NetFtSensor::measure_rate`], [`NetFtStats::rate_since`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamRate {
    /// The wall time the counts cover.
    pub interval: Duration,
    /// Records accepted in the interval.
    pub records: u64,
    /// Datagrams received in the interval (fewer than records in buffered mode).
    pub datagrams: u64,
    /// Records lost (sequence gaps) in the interval.
    pub dropped: u64,
    /// Records accepted per second of wall time.
    pub records_per_second: f64,
}

/// What the receiver has seen since the driver started.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NetFtStats {
    /// Valid datagrams received.
    pub datagrams: u64,
    /// Records accepted (newer than the last one).
    pub records: u64,
    /// Records lost, from gaps in rdt_sequence (with wraparound at 2³²).
    pub dropped: u64,
    /// Duplicate or out-of-order records, ignored.
    pub out_of_order: u64,
    /// Datagrams that were empty or not a whole number of 36-byte records, ignored.
    pub malformed: u64,
    /// ft_sequence stalls or backward jumps (a box reset rather than UDP loss).
    pub ft_sequence_anomalies: u64,
    /// Records with the monitor-condition warning (status 0x80010000).
    pub monitor_warnings: u64,
    /// Start commands sent (the first and the retries).
    pub starts_sent: u64,
    /// Socket errors while receiving (e.g. ICMP port unreachable), not fatal.
    pub receive_errors: u64,
}

impl NetFtStats {
    /// The rate between an earlier snapshot and this one, `interval` apart (for a caller that
    /// samples `stats()` itself rather than blocking in [`NetFtSensor::measure_rate`]).
    pub fn rate_since(&self, earlier: &NetFtStats, interval: Duration) -> StreamRate {
        let records = self.records.saturating_sub(earlier.records);
        let secs = interval.as_secs_f64();
        StreamRate {
            interval,
            records,
            datagrams: self.datagrams.saturating_sub(earlier.datagrams),
            dropped: self.dropped.saturating_sub(earlier.dropped),
            records_per_second: if secs > 0.0 {
                records as f64 / secs
            } else {
                0.0
            },
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Latest {
    record: Record,
    wrench: Wrench,
    stamp: Timestamp,
}

#[derive(Debug, Default)]
struct State {
    latest: Option<Latest>,
    last_seq: Option<u32>,
    last_ft_seq: Option<u32>,
    /// Records since the last start command was sent.
    since_start: u64,
    stats: NetFtStats,
}

struct Shared {
    state: Mutex<State>,
    arrived: Condvar,
    stop: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic in the receiver must not poison the device: the state stays usable.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// An ATI Net F/T box streaming RDT to this host.
///
/// A background thread owns the UDP socket, keeps the newest record and counts losses;
/// `read()` never blocks on the network. Readings are stamped on the injected clock when their
/// datagram arrives. Dropping the sensor (or [`NetFtSensor::close`]) sends the stop command and
/// joins the thread.
pub struct NetFtSensor {
    config: NetFtConfig,
    calibration: Calibration,
    clock: SharedClock,
    /// The same socket as the receiver's, for commands.
    commands: UdpSocket,
    shared: Arc<Shared>,
    receiver: Option<JoinHandle<()>>,
    started_at: Timestamp,
}

/// The receive timeout: how often the receiver checks for shutdown and start retries.
const POLL: Duration = Duration::from_millis(10);
/// The largest datagram the receiver accepts whole (anything larger is truncated, then odd).
const MAX_DATAGRAM: usize = 65_536;

impl NetFtSensor {
    /// Reads the calibration, opens the UDP socket, starts the receiver and sends the start
    /// command. Blocks at most for the calibration read (bounded by `io_timeout`); it does not
    /// wait for the first record (see [`NetFtSensor::wait_for_record`]).
    pub fn connect(config: NetFtConfig, clock: SharedClock) -> Result<Self, NetFtError> {
        let calibration = config.read_calibration()?;
        Self::with_calibration(config, calibration, clock)
    }

    /// As [`NetFtSensor::connect`], with the calibration already known.
    pub fn with_calibration(
        config: NetFtConfig,
        calibration: Calibration,
        clock: SharedClock,
    ) -> Result<Self, NetFtError> {
        calibration.validate()?;
        let sock_err = |e: std::io::Error| NetFtError::Socket(e.to_string());
        let remote = SocketAddr::new(config.address, config.rdt_port);
        let socket = UdpSocket::bind(config.local).map_err(sock_err)?;
        // Connected: the kernel delivers only the box's datagrams.
        socket.connect(remote).map_err(sock_err)?;
        socket.set_read_timeout(Some(POLL)).map_err(sock_err)?;
        let commands = socket.try_clone().map_err(sock_err)?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State::default()),
            arrived: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let receiver = Receiver {
            socket,
            shared: Arc::clone(&shared),
            clock: Arc::clone(&clock),
            calibration,
            start: config.start_request().encode(),
            retry_polls: (config.start_retry_interval.as_millis() / POLL.as_millis()).max(1) as u32,
            retries_left: config.start_retries,
        };
        let started_at = clock.now();
        let mut sensor = Self {
            config,
            calibration,
            clock,
            commands,
            shared,
            receiver: None,
            started_at,
        };
        sensor.send_start()?;
        let handle = std::thread::Builder::new()
            .name("netft-rdt".into())
            .spawn(move || receiver.run())
            .map_err(sock_err)?;
        sensor.receiver = Some(handle);
        Ok(sensor)
    }

    fn send_start(&mut self) -> Result<(), NetFtError> {
        {
            let mut st = self.shared.lock();
            st.last_seq = None;
            st.since_start = 0;
            st.stats.starts_sent += 1;
        }
        self.commands
            .send(&self.config.start_request().encode())
            .map(|_| ())
            .map_err(|e| NetFtError::Socket(e.to_string()))
    }

    fn send(&self, request: Request) -> Result<(), DeviceError> {
        self.commands
            .send(&request.encode())
            .map(|_| ())
            .map_err(|e| DeviceError::Fault(format!("Net F/T: cannot send {request:?}: {e}")))
    }

    /// The calibration in use.
    pub fn calibration(&self) -> Calibration {
        self.calibration
    }

    pub fn config(&self) -> &NetFtConfig {
        &self.config
    }

    /// What the receiver has counted.
    pub fn stats(&self) -> NetFtStats {
        self.shared.lock().stats.clone()
    }

    /// The newest accepted record, as received (counts, status word, sequence numbers).
    pub fn last_record(&self) -> Option<Record> {
        self.shared.lock().latest.map(|l| l.record)
    }

    /// The status word of the newest record (0x80010000 is a warning that `read()` lets pass).
    pub fn last_status(&self) -> Option<RdtStatus> {
        self.last_record().map(|r| r.status)
    }

    /// Blocks until at least `n` records have been accepted in total, or `timeout` passes
    /// (wall time; for start-up and tests). Returns whether they arrived.
    pub fn wait_for_records(&self, n: u64, timeout: Duration) -> bool {
        let st = self.shared.lock();
        let (st, _) = self
            .shared
            .arrived
            .wait_timeout_while(st, timeout, |s| s.stats.records < n)
            .unwrap_or_else(|p| p.into_inner());
        st.stats.records >= n
    }

    /// Blocks until a first record arrives, or `timeout` passes (wall time).
    pub fn wait_for_record(&self, timeout: Duration) -> Result<WrenchReading, DeviceError> {
        if self.wait_for_records(1, timeout) {
            self.read()
        } else {
            Err(DeviceError::Timeout { waited: timeout })
        }
    }

    /// Counts what arrives for `interval` (wall time; this call sleeps that long) and returns
    /// the rate. The box's set rate is `comrdtrate` ([`NetFtConfig::read_info`]); this is what
    /// reaches this host. Call it after a first record (e.g. [`NetFtSensor::wait_for_record`])
    /// so start-up is not counted as silence.
    pub fn measure_rate(&self, interval: Duration) -> StreamRate {
        let before = self.stats();
        let start = Instant::now();
        std::thread::sleep(interval);
        let elapsed = start.elapsed();
        self.stats().rate_since(&before, elapsed)
    }

    /// Sends start again (e.g. after a counted stream ended, or another client took the
    /// stream over); sequence tracking restarts.
    pub fn restart_stream(&mut self) -> Result<(), DeviceError> {
        self.send_start().map_err(DeviceError::from)
    }

    /// Command 0x0041: resets the box's threshold (monitor condition) latch.
    pub fn reset_threshold_latch(&mut self) -> Result<(), DeviceError> {
        self.send(Request::reset_threshold_latch())
    }

    /// Stops streaming, joins the receiver and returns the final counters.
    pub fn close(mut self) -> NetFtStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        let Some(handle) = self.receiver.take() else {
            return;
        };
        // Best effort: the box may be gone.
        let _ = self.commands.send(&Request::stop().encode());
        self.shared.stop.store(true, Ordering::SeqCst);
        let _ = handle.join();
    }
}

impl Drop for NetFtSensor {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl ForceTorqueSensor for NetFtSensor {
    fn spec(&self) -> ForceTorqueSpec {
        self.config.spec
    }

    /// The newest record as a reading.
    ///
    /// - no record yet: `Err(NotConnected)`;
    /// - a serious status word (anything but 0, the monitor-condition warning and saturation):
    ///   `Err(Fault)` naming the bits, until a healthy record arrives;
    /// - no datagram for `stale_after`: the last reading with `SensorStatus::Stale`;
    /// - the saturation bit, or an axis at or beyond the declared range: `Saturated(axes)`
    ///   with those axes clipped (all axes if the box flags saturation within range).
    fn read(&self) -> Result<WrenchReading, DeviceError> {
        let latest = self.shared.lock().latest;
        let now = self.clock.now();
        let Some(latest) = latest else {
            return Err(DeviceError::NotConnected);
        };
        let class = latest.record.status.classify();
        if let StatusClass::Fault(_) = class {
            return Err(DeviceError::Fault(format!(
                "Net F/T status {}",
                latest.record.status
            )));
        }
        let range = self.config.spec.range;
        let mut wrench = latest.wrench;
        let status = if now.saturating_sub(latest.stamp) > self.config.stale_after {
            SensorStatus::Stale
        } else {
            let mut axes = saturated_axes(&wrench, &range);
            if class == StatusClass::Saturated && axes.is_empty() {
                axes = AxisMask::ALL;
            }
            if axes.is_empty() {
                SensorStatus::Ok
            } else {
                wrench = clip_to_range(&wrench, &range);
                SensorStatus::Saturated(axes)
            }
        };
        Ok(WrenchReading {
            wrench,
            stamp: latest.stamp,
            status,
        })
    }

    /// Command 0x0042: the box biases itself on its current reading.
    fn bias(&mut self) -> Result<(), DeviceError> {
        self.send(Request::bias())
    }

    /// RDT has no command that clears the box's software bias.
    fn clear_bias(&mut self) -> Result<(), DeviceError> {
        Err(DeviceError::Unsupported(
            "Net F/T: RDT has no command to clear the software bias (power-cycle the box, or \
             bias the host's compensation instead)"
                .into(),
        ))
    }
}

impl std::fmt::Debug for NetFtSensor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NetFtSensor")
            .field("address", &self.config.address)
            .field("rdt_port", &self.config.rdt_port)
            .field("calibration", &self.calibration)
            .field("started_at", &self.started_at)
            .finish_non_exhaustive()
    }
}

struct Receiver {
    socket: UdpSocket,
    shared: Arc<Shared>,
    clock: SharedClock,
    calibration: Calibration,
    start: Vec<u8>,
    retry_polls: u32,
    retries_left: u32,
}

impl Receiver {
    fn run(mut self) {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        let mut idle_polls = 0u32;
        while !self.shared.stop.load(Ordering::SeqCst) {
            match self.socket.recv(&mut buf) {
                Ok(n) => {
                    idle_polls = 0;
                    self.handle(&buf[..n]);
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    idle_polls += 1;
                    self.maybe_retry_start(&mut idle_polls);
                }
                Err(_) => {
                    // ICMP port unreachable and the like: count, wait a poll, go on.
                    self.shared.lock().stats.receive_errors += 1;
                    std::thread::sleep(POLL);
                    idle_polls += 1;
                    self.maybe_retry_start(&mut idle_polls);
                }
            }
        }
    }

    /// Re-sends start while the current stream has produced nothing (an ignored start).
    fn maybe_retry_start(&mut self, idle_polls: &mut u32) {
        if *idle_polls < self.retry_polls || self.retries_left == 0 {
            return;
        }
        *idle_polls = 0;
        let mut st = self.shared.lock();
        if st.since_start > 0 {
            return;
        }
        self.retries_left -= 1;
        st.stats.starts_sent += 1;
        drop(st);
        let _ = self.socket.send(&self.start);
    }

    fn handle(&self, datagram: &[u8]) {
        let records = decode_datagram(datagram);
        let stamp = self.clock.now();
        let mut st = self.shared.lock();
        let Ok(records) = records else {
            st.stats.malformed += 1;
            return;
        };
        st.stats.datagrams += 1;
        let mut accepted = false;
        for record in records {
            match st.last_seq {
                None => {
                    // rdt_sequence is 1-based in each stream: a first record of 3 lost 1 and 2.
                    st.stats.dropped += u64::from(record.rdt_sequence.saturating_sub(1));
                }
                Some(last) => match sequence_step(last, record.rdt_sequence) {
                    SequenceStep::Stale => {
                        st.stats.out_of_order += 1;
                        continue;
                    }
                    SequenceStep::Gap(n) => st.stats.dropped += u64::from(n),
                },
            }
            if let Some(last_ft) = st.last_ft_seq
                && (record.ft_sequence.wrapping_sub(last_ft) as i32) < 1
            {
                st.stats.ft_sequence_anomalies += 1;
            }
            if record.status.classify() == StatusClass::MonitorCondition {
                st.stats.monitor_warnings += 1;
            }
            st.last_seq = Some(record.rdt_sequence);
            st.last_ft_seq = Some(record.ft_sequence);
            st.since_start += 1;
            st.stats.records += 1;
            let si = self.calibration.to_si(&record.counts);
            st.latest = Some(Latest {
                record,
                wrench: Wrench::from_vector6(&Vector6::from_column_slice(&si)),
                stamp,
            });
            accepted = true;
        }
        drop(st);
        if accepted {
            self.shared.arrived.notify_all();
        }
    }
}
