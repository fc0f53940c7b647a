//! Benchmark of the wall-clock runtime (`bt_host::run_realtime`) under a slow tree.
//!
//! The tree ticks at 100 Hz and its only leaf burns 5 ms of CPU on every tick (a busy loop on
//! `Instant`, not a sleep). Meanwhile the force loop runs a real force task at 1 kHz on the left
//! arm (5 N along −z against a spring surface 1 mm below the tool), so every cycle reads the
//! left F/T, runs the controller and servoes the mock arm.
//!
//! - `--ft mock` (default): the left F/T is the mock sensor on the wall clock (`WallWorld`).
//! - `--ft netft`: the left F/T is the real `NetFtSensor`, streaming RDT from a
//!   `NetFtEmulator` on 127.0.0.1 at `--rate-hz` (default 7000); the emulated gauges read the
//!   same spring against the mock arm's pose, set once per force cycle.
//! - `--ft netft-paced`: the same driver fed by the benchmark's own RDT source on 127.0.0.1,
//!   which paces every datagram on its own absolute deadline (`thread::sleep`), where the
//!   emulator sends in bursts at the granularity of its socket timeout.
//!
//! Reported: the force loop's and the tree loop's period (p50/p99/max of the gap between cycle
//! starts, from `LoopStats`), missed deadlines; the age of the reading the force loop uses at
//! each cycle (`now − reading.stamp`, recorded by a `ForceTorqueSensor` adapter around the left
//! sensor); for the Net F/T, the rate the emulator sent and the lost samples.
//!
//! ```sh
//! cargo run --release -p cell-assembly --example runtime_wall -- --seconds 60
//! cargo run --release -p cell-assembly --example runtime_wall -- --seconds 60 --ft netft
//! cargo run --release -p cell-assembly --example runtime_wall -- --seconds 60 --ft netft-paced
//! ```
//!
//! The last line of the output is `RESULT key=value ...` (times in µs), for scripts.

use bt_core::{
    KindMeta, Leaf, LeafConfig, LeafContext, LeafKindDecl, NodeCategory, NullSink, Registry, Status,
};
use bt_host::{
    Cell, ForceTaskRequest, LoopStats, RunConfig, RunHooks, SharedCell, Workspace, lock_cell,
};
use cell_assembly::WallWorld;
use driver_api::{
    Clock, DeviceError, ForceTorqueSensor, ForceTorqueSpec, Pose, SharedClock, WallClock, World,
    WrenchReading,
};
use driver_mock::{MockArm, MockCell, Side, Spring, WrenchFrame};
use driver_netft::emulator::{EmulatorConfig, NetFtEmulator};
use driver_netft::protocol::{RdtStatus, Record, Request};
use driver_netft::{Calibration, CalibrationSetting, NetFtConfig, NetFtSensor};
use nalgebra::Vector6;
use std::net::{Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq)]
enum FtKind {
    Mock,
    NetFt,
    /// The Net F/T driver fed by the benchmark's own evenly paced RDT source (see
    /// [`PacedSource`]), to separate the driver's latency from the emulator's pacing.
    NetFtPaced,
}

impl FtKind {
    fn name(self) -> &'static str {
        match self {
            FtKind::Mock => "mock",
            FtKind::NetFt => "netft",
            FtKind::NetFtPaced => "netft-paced",
        }
    }
}

#[derive(Debug, Clone)]
struct Args {
    seconds: f64,
    ft: FtKind,
    rate_hz: f64,
    burn: Duration,
    tick_hz: f64,
    /// `RunConfig::max_consecutive_misses`; `None` (the default here) never latches, so the
    /// force task runs for the whole measurement.
    latch_after: Option<u64>,
    /// `RunConfig::force_loop_priority` (SCHED_FIFO), off by default.
    priority: Option<i32>,
}

const USAGE: &str = "usage: runtime_wall [--seconds S (60)] [--ft mock|netft|netft-paced (mock)] \
[--rate-hz HZ (7000, netft)] [--burn-ms MS (5)] [--tick-hz HZ (100)] \
[--latch-after N (off; the runtime's default is 20)] [--priority P (SCHED_FIFO for the force loop; off)]";

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        seconds: 60.0,
        ft: FtKind::Mock,
        rate_hz: 7000.0,
        burn: Duration::from_millis(5),
        tick_hz: 100.0,
        latch_after: None,
        priority: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "-h" || flag == "--help" {
            println!("{USAGE}");
            std::process::exit(0);
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let num = || {
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| format!("{flag}: `{value}` is not a positive number"))
        };
        match flag.as_str() {
            "--seconds" => a.seconds = num()?,
            "--rate-hz" => a.rate_hz = num()?,
            "--tick-hz" => a.tick_hz = num()?,
            "--burn-ms" => a.burn = Duration::from_secs_f64(num()? / 1e3),
            "--latch-after" => a.latch_after = Some(num()? as u64),
            "--priority" => a.priority = Some(num()? as i32),
            "--ft" => {
                a.ft = match value.as_str() {
                    "mock" => FtKind::Mock,
                    "netft" => FtKind::NetFt,
                    "netft-paced" => FtKind::NetFtPaced,
                    _ => return Err(format!("--ft: `{value}` is not mock, netft or netft-paced")),
                }
            }
            _ => return Err(format!("unknown argument {flag}")),
        }
    }
    Ok(a)
}

// ---- the slow leaf ----

/// Burns `burn` of CPU on every tick and keeps running.
struct Burn {
    burn: Duration,
}

impl Leaf for Burn {
    fn tick(&mut self, _ctx: &mut LeafContext<'_>) -> Status {
        let start = Instant::now();
        while start.elapsed() < self.burn {
            std::hint::spin_loop();
        }
        Status::Running
    }
}

fn registry(burn: Duration) -> Registry {
    let mut r = Registry::with_builtins();
    let factory =
        move |_: &LeafConfig<'_>| -> Result<Box<dyn Leaf>, String> { Ok(Box::new(Burn { burn })) };
    r.register_leaf(
        LeafKindDecl {
            name: "Burn".into(),
            category: NodeCategory::Action,
            ports: Vec::new(),
            doc: "burns CPU for a fixed time on every tick, returns Running".into(),
            meta: KindMeta::default(),
        },
        Arc::new(factory),
    )
    .expect("register Burn");
    r
}

// ---- the age probe ----

/// What the probe counts on each `read()` of the wrapped sensor.
struct Ages {
    /// `now − reading.stamp`, in the 1 µs histogram of `LoopStats`.
    hist: LoopStats,
    reads: u64,
    /// Reads that returned the same stamp as the previous read (no new sample in between).
    repeats: u64,
    errors: u64,
    last_stamp: Option<Duration>,
}

/// A `ForceTorqueSensor` that records the age of every reading it hands out.
struct AgeProbe<S> {
    inner: Arc<S>,
    clock: SharedClock,
    ages: Arc<Mutex<Ages>>,
}

impl<S: ForceTorqueSensor + Sync> ForceTorqueSensor for AgeProbe<S> {
    fn spec(&self) -> ForceTorqueSpec {
        self.inner.spec()
    }

    fn read(&self) -> Result<WrenchReading, DeviceError> {
        let r = self.inner.read();
        let now = self.clock.now();
        let mut a = self.ages.lock().unwrap_or_else(|p| p.into_inner());
        a.reads += 1;
        match &r {
            Ok(reading) => {
                a.hist.record_gap(now.saturating_sub(reading.stamp));
                if a.last_stamp == Some(reading.stamp) {
                    a.repeats += 1;
                }
                a.last_stamp = Some(reading.stamp);
            }
            Err(_) => a.errors += 1,
        }
        r
    }

    fn bias(&mut self) -> Result<(), DeviceError> {
        Err(DeviceError::Unsupported(
            "the benchmark does not tare".into(),
        ))
    }

    fn clear_bias(&mut self) -> Result<(), DeviceError> {
        Err(DeviceError::Unsupported(
            "the benchmark does not tare".into(),
        ))
    }
}

// ---- an evenly paced RDT source ----

/// The counts per N and per N·m of the paced source (given to the driver, not read).
const PACED_CPF: u32 = 1_000_000;

/// A minimal RDT box on 127.0.0.1: waits for a start command, then sends one record per
/// datagram to its sender, each on its own absolute deadline (`t0 + k / rate`; a late sender
/// sends what is due at once, nothing is skipped). It ignores every later request.
struct PacedSource {
    addr: SocketAddr,
    counts: Arc<Mutex<[i32; 6]>>,
    sent: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl PacedSource {
    fn start(rate_hz: f64) -> std::io::Result<Self> {
        let socket = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0))?;
        let addr = socket.local_addr()?;
        let counts = Arc::new(Mutex::new([0i32; 6]));
        let sent = Arc::new(AtomicU64::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let (c, n, halt) = (counts.clone(), sent.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("paced-rdt".into())
            .spawn(move || {
                socket
                    .set_read_timeout(Some(Duration::from_millis(20)))
                    .expect("timeout");
                let mut buf = [0u8; 64];
                let client = loop {
                    if halt.load(Ordering::Relaxed) {
                        return;
                    }
                    if let Ok((len, from)) = socket.recv_from(&mut buf)
                        && Request::decode(&buf[..len]).is_ok_and(|r| r.command.starts_stream())
                    {
                        break from;
                    }
                };
                let t0 = Instant::now();
                let mut k: u64 = 0;
                while !halt.load(Ordering::Relaxed) {
                    let due = t0 + period.mul_f64(k as f64);
                    let now = Instant::now();
                    if now < due {
                        std::thread::sleep(due - now);
                        continue;
                    }
                    k += 1;
                    let record = Record {
                        rdt_sequence: k as u32,
                        ft_sequence: k as u32,
                        status: RdtStatus::HEALTHY,
                        counts: *c.lock().unwrap_or_else(|p| p.into_inner()),
                    };
                    if socket.send_to(&record.encode(), client).is_ok() {
                        n.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })?;
        Ok(Self {
            addr,
            counts,
            sent,
            stop,
            thread: Some(thread),
        })
    }

    fn sent(&self) -> u64 {
        self.sent.load(Ordering::Relaxed)
    }

    /// Stops sending and joins the thread.
    fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    fn sensor_config(&self) -> NetFtConfig {
        NetFtConfig {
            rdt_port: self.addr.port(),
            calibration: CalibrationSetting::Given(Calibration::si(PACED_CPF, PACED_CPF)),
            local: SocketAddr::new(self.addr.ip(), 0),
            ..NetFtConfig::new(self.addr.ip())
        }
    }
}

impl Drop for PacedSource {
    fn drop(&mut self) {
        self.stop();
    }
}

// ---- the world ----

/// Where the emulated gauges get the spring's reaction.
enum Gauges<'a> {
    None,
    Emulator(&'a NetFtEmulator),
    Paced(Arc<Mutex<[i32; 6]>>),
}

/// The wall-clock world of the mock devices; with a Net F/T emulator, the emulated gauges read
/// the spring at the mock arm's pose, updated once per force cycle.
struct BenchWorld<'a> {
    wall: WallWorld,
    arm: MockArm,
    spring: Spring,
    gauges: Gauges<'a>,
    /// The force loop calls `advance` once per cycle, right after reading the cycle's start
    /// time: the gaps between calls, counted by size (`LoopStats` has only quantiles).
    gaps: GapCounts,
}

#[derive(Debug, Default, Clone, Copy)]
struct GapCounts {
    last: Option<Duration>,
    /// Gaps over 1.5 ms, 2 ms and 5 ms.
    over_1_5ms: u64,
    over_2ms: u64,
    over_5ms: u64,
}

impl GapCounts {
    fn record(&mut self, now: Duration) {
        if let Some(last) = self.last {
            let gap = now.saturating_sub(last);
            self.over_1_5ms += u64::from(gap > Duration::from_micros(1500));
            self.over_2ms += u64::from(gap > Duration::from_millis(2));
            self.over_5ms += u64::from(gap > Duration::from_millis(5));
        }
        self.last = Some(now);
    }
}

impl World for BenchWorld<'_> {
    fn now(&self) -> Duration {
        self.wall.now()
    }

    fn advance(&mut self, dt: Duration) {
        self.gaps.record(self.wall.now());
        self.wall.advance(dt);
        let reaction = || self.spring.wrench_at(&self.arm.current_pose());
        match &self.gauges {
            Gauges::None => {}
            Gauges::Emulator(emu) => emu.set_wrench(&reaction()),
            Gauges::Paced(counts) => {
                let v = reaction().to_vector6();
                let si: [f64; 6] = std::array::from_fn(|i| v[i]);
                *counts.lock().unwrap_or_else(|p| p.into_inner()) =
                    Calibration::si(PACED_CPF, PACED_CPF).to_counts(&si);
            }
        }
    }
}

// ---- hooks: watch the force task, keep the mock arm's log short ----

#[derive(Default)]
struct Watch {
    arm: Option<MockArm>,
    cell: Option<SharedCell>,
    /// Samples (once per second) in which the force task was active, unstopped and in contact.
    samples: u64,
    active: u64,
    in_contact: u64,
    stopped: Option<String>,
    last_force: f64,
}

impl RunHooks for Watch {
    fn after_tick(&mut self, ticks: u64, _now: Duration) -> bool {
        if ticks.is_multiple_of(100) {
            // The mock arm logs every servo command; cleared (capacity kept) so the log's
            // growth does not put reallocations of megabytes into the force loop.
            if let Some(arm) = &self.arm {
                arm.clear_commands();
            }
            if let Some(cell) = &self.cell {
                let s = lock_cell(cell).force_state("left").expect("left arm");
                self.samples += 1;
                if s.active && s.stop.is_none() {
                    self.active += 1;
                }
                if s.state.in_contact {
                    self.in_contact += 1;
                }
                if let Some(stop) = s.stop {
                    self.stopped.get_or_insert(format!("{:?}", stop.cause));
                }
                self.last_force = s.state.contact_force;
            }
        }
        true
    }
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn loop_line(name: &str, s: &LoopStats) -> String {
    format!(
        "{name}: {} cycles at {:.0} µs: period p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; \
         {} missed deadlines (longest run {})",
        s.cycles,
        us(s.period),
        us(s.gap_quantile(0.5)),
        us(s.gap_quantile(0.99)),
        us(s.max_gap),
        s.missed,
        s.max_consecutive_missed
    )
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let cfg = RunConfig {
        tick_period: Duration::from_secs_f64(1.0 / args.tick_hz),
        max_time: Some(Duration::from_secs_f64(args.seconds)),
        max_consecutive_misses: args.latch_after.unwrap_or(u64::MAX),
        force_loop_priority: args.priority,
        ..RunConfig::default()
    };

    // The emulator first (it must outlive the world that borrows it).
    let emu = match args.ft {
        FtKind::NetFt => Some(
            NetFtEmulator::with_config(EmulatorConfig {
                rate_hz: args.rate_hz,
                ..EmulatorConfig::default()
            })
            .expect("the Net F/T emulator binds 127.0.0.1"),
        ),
        FtKind::Mock | FtKind::NetFtPaced => None,
    };
    if let Some(e) = &emu {
        assert!(e.rdt_addr().ip().is_loopback());
    }
    let mut paced = match args.ft {
        FtKind::NetFtPaced => {
            Some(PacedSource::start(args.rate_hz).expect("the paced RDT source binds 127.0.0.1"))
        }
        _ => None,
    };

    let mock = MockCell::new();
    let clock = Arc::new(WallClock::new());
    let shared_clock: SharedClock = clock.clone();
    let mut cell = Cell::new(shared_clock.clone());
    let home = MockCell::home_pose();
    // A surface 1 mm below the tool: 10 N/mm, so 5 N is half a millimetre in.
    let spring = Spring::new(home.translation.vector.z - 0.001, 1e4, WrenchFrame::Tool);
    let ages = Arc::new(Mutex::new(Ages {
        hist: LoopStats::new(cfg.control_period),
        reads: 0,
        repeats: 0,
        errors: 0,
        last_stamp: None,
    }));
    let mut netft: Option<Arc<NetFtSensor>> = None;
    let netft_config = match (&emu, &paced) {
        (Some(e), _) => {
            e.set_wrench(&spring.wrench_at(&home));
            Some(e.sensor_config())
        }
        (None, Some(p)) => Some(p.sensor_config()),
        (None, None) => None,
    };
    match netft_config {
        None => {
            let ft = mock.ft(Side::Left);
            ft.set_spring(spring);
            cell.add_ft(
                "left",
                Box::new(AgeProbe {
                    inner: Arc::new(ft),
                    clock: shared_clock.clone(),
                    ages: ages.clone(),
                }),
            );
        }
        Some(config) => {
            assert!(config.address.is_loopback() && config.local.ip().is_loopback());
            let sensor = NetFtSensor::connect(config, shared_clock.clone())
                .expect("the driver connects to the emulator");
            assert!(
                sensor.wait_for_records(10, Duration::from_secs(2)),
                "RDT streams"
            );
            let sensor = Arc::new(sensor);
            netft = Some(sensor.clone());
            cell.add_ft(
                "left",
                Box::new(AgeProbe {
                    inner: sensor,
                    clock: shared_clock.clone(),
                    ages: ages.clone(),
                }),
            );
        }
    }
    cell.add_arm(
        "left",
        mock.boxed_arm(Side::Left),
        MockCell::base_pose(Side::Left),
        Workspace::vs060_default(),
    );
    cell.add_gripper("left", mock.boxed_gripper(Side::Left));
    cell.add_ft("right", mock.boxed_ft(Side::Right));
    cell.add_arm(
        "right",
        mock.boxed_arm(Side::Right),
        MockCell::base_pose(Side::Right),
        Workspace::vs060_default(),
    );
    cell.add_gripper("right", mock.boxed_gripper(Side::Right));
    cell.set_tracker(mock.boxed_tracker());
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let mut world = BenchWorld {
        wall: WallWorld::new(clock.clone(), Some(mock.clone())),
        arm: mock.arm(Side::Left),
        spring,
        gauges: match (&emu, &paced) {
            (Some(e), _) => Gauges::Emulator(e),
            (None, Some(p)) => Gauges::Paced(p.counts.clone()),
            (None, None) => Gauges::None,
        },
        gaps: GapCounts::default(),
    };
    world.advance(Duration::ZERO);
    world.gaps = GapCounts::default();

    // The force task: 5 N along −z of the base frame, from the current pose.
    lock_cell(&shared)
        .force_start(
            "left",
            ForceTaskRequest {
                task: force_control::ForceTask::force_along_z(Pose::identity(), -5.0),
                reference_velocity: Vector6::zeros(),
            },
        )
        .expect("the force task starts");

    let registry = registry(args.burn);
    let mut loaded = bt_yaml::load_str("trees:\n  Main:\n    root: Burn\n", "bench", &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut hooks = Watch {
        arm: Some(mock.arm(Side::Left)),
        cell: Some(shared.clone()),
        ..Watch::default()
    };

    println!(
        "runtime_wall: {} s, tree at {} Hz with a {} ms busy leaf, force loop at {} µs \
         (miss tolerance {} µs, protective stop after {}), left F/T {}",
        args.seconds,
        args.tick_hz,
        args.burn.as_secs_f64() * 1e3,
        us(cfg.control_period),
        us(cfg.deadline_tolerance),
        args.latch_after
            .map_or("never".to_string(), |n| format!("{n} consecutive misses")),
        match args.ft {
            FtKind::Mock => "mock".to_string(),
            FtKind::NetFt => format!(
                "Net F/T driver <- emulator at {} Hz on 127.0.0.1",
                args.rate_hz
            ),
            FtKind::NetFtPaced => format!(
                "Net F/T driver <- paced RDT source at {} Hz on 127.0.0.1",
                args.rate_hz
            ),
        }
    );
    let sent_now = |emu: &Option<NetFtEmulator>, paced: &Option<PacedSource>| match (emu, paced) {
        (Some(e), _) => Some(e.sent().1),
        (None, Some(p)) => Some(p.sent()),
        (None, None) => None,
    };
    let sent_before = sent_now(&emu, &paced);
    let started = Instant::now();
    let out = bt_host::run_realtime(
        &mut loaded.tree,
        &shared,
        &mut world,
        &cfg,
        &mut NullSink,
        &mut hooks,
    );
    let wall = started.elapsed();
    let sent_after = sent_now(&emu, &paced);

    let force = out.force_loop.expect("the force loop ran");
    let tree = out.tree_loop.expect("the tree loop ran");
    println!(
        "ran {:.1} s: {:?}, {} ticks",
        wall.as_secs_f64(),
        out.reason,
        out.ticks
    );
    println!("{}", loop_line("force loop", &force));
    println!("{}", loop_line("tree loop ", &tree));
    let g = world.gaps;
    println!(
        "force loop gaps over 1.5 ms: {}, over 2 ms: {}, over 5 ms: {}",
        g.over_1_5ms, g.over_2ms, g.over_5ms
    );
    println!(
        "force task: active and unstopped in {}/{} one-second samples, in contact in {}, last contact force {:.2} N, stop: {}",
        hooks.active,
        hooks.samples,
        hooks.in_contact,
        hooks.last_force,
        hooks.stopped.as_deref().unwrap_or("none")
    );
    let stops = lock_cell(&shared).protective_stops();
    if !stops.is_empty() {
        println!("protective stops: {stops:?}");
    }
    let a = ages.lock().unwrap_or_else(|p| p.into_inner());
    println!(
        "reading age at the force loop's read: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs over {} reads \
         ({} repeated the previous reading's stamp, {} errors)",
        us(a.hist.gap_quantile(0.5)),
        us(a.hist.gap_quantile(0.99)),
        us(a.hist.max_gap),
        a.reads,
        a.repeats,
        a.errors
    );
    let mut result = format!(
        "RESULT ft={} seconds={:.1} force_p50={:.0} force_p99={:.0} force_max={:.0} force_missed={} \
         force_run={} force_cycles={} tree_p50={:.0} tree_p99={:.0} tree_max={:.0} tree_missed={} \
         ticks={} age_p50={:.0} age_p99={:.0} age_max={:.0} repeats={} task_ok={}/{} \
         gaps_1_5ms={} gaps_2ms={} gaps_5ms={}",
        args.ft.name(),
        wall.as_secs_f64(),
        us(force.gap_quantile(0.5)),
        us(force.gap_quantile(0.99)),
        us(force.max_gap),
        force.missed,
        force.max_consecutive_missed,
        force.cycles,
        us(tree.gap_quantile(0.5)),
        us(tree.gap_quantile(0.99)),
        us(tree.max_gap),
        tree.missed,
        out.ticks,
        us(a.hist.gap_quantile(0.5)),
        us(a.hist.gap_quantile(0.99)),
        us(a.hist.max_gap),
        a.repeats,
        hooks.active,
        hooks.samples,
        g.over_1_5ms,
        g.over_2ms,
        g.over_5ms,
    );
    drop(a);

    if let Some(sensor) = &netft {
        // Silence the source, let the datagrams in flight arrive, then compare the whole
        // stream's counts: every record sent is accepted, counted as out of order, or lost.
        if let Some(e) = &emu {
            e.set_silent(true);
        }
        if let Some(p) = paced.as_mut() {
            p.stop();
        }
        std::thread::sleep(Duration::from_millis(100));
        let sent = sent_now(&emu, &paced).unwrap_or(0);
        let st = sensor.stats();
        let lost = sent.saturating_sub(st.records + st.out_of_order);
        let during = sent_after.unwrap_or(0) - sent_before.unwrap_or(0);
        let rate = during as f64 / wall.as_secs_f64();
        println!(
            "RDT: the source sent {during} records during the run = {rate:.0} Hz (asked {} Hz, {:.1} %)",
            args.rate_hz,
            100.0 * rate / args.rate_hz
        );
        println!(
            "RDT, whole stream: {sent} records sent, {} accepted in {} datagrams, {} lost in sequence gaps, \
             {} out of order, {} malformed; sent − accepted − out of order = {lost}",
            st.records, st.datagrams, st.dropped, st.out_of_order, st.malformed
        );
        result.push_str(&format!(
            " rate_hz={rate:.0} sent={sent} accepted={} dropped={} out_of_order={} lost={lost}",
            st.records, st.dropped, st.out_of_order
        ));
    }
    println!("{result}");
}
