//! The paper's task over the four real protocols (b-CAP, RDT, Modbus RTU over TCP, NatNet),
//! against the simulated cell served on loopback (`engine/emulated-cell`), on the wall clock;
//! then the fault drills: each device fault injected on the wire at a named point of the task.
//!
//! The verdict is the simulator's, not the tree's: the pin must be in a hole and released.
//! Every run here takes real time (the task is ~30 s), so the tests take turns.

use bt_core::{Event, EventKind, EventSink, Recorder, Registry, Status};
use bt_host::{RunConfig, RunOutcome, SharedCell, lock_cell};
use cell_assembly::CellFile;
use driver_api::{Arm, JointVector};
use driver_sim::{Side, SimCell};
use emulated_cell::{EmulatedCell, Fault, ServePlan};
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use workspace_tests::event_line;

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE: Mutex<()> = Mutex::new(());
    ONE.lock().unwrap_or_else(|p| p.into_inner())
}

fn registry(cell: &SharedCell) -> Registry {
    workspace_tests::standard_registry(cell)
}

/// Records every event; when a node whose path ends in `at` is first entered, injects `fault`.
struct Drill<'a> {
    rec: Recorder,
    cell: &'a EmulatedCell,
    trigger: Option<(&'static str, Fault)>,
    fired_at: Option<Duration>,
}

impl EventSink for Drill<'_> {
    fn on_event(&mut self, e: &Event<'_>) {
        if let EventKind::Enter = e.kind
            && let Some((at, _)) = &self.trigger
            && e.path.ends_with(at)
            && let Some((_, fault)) = self.trigger.take()
        {
            self.cell
                .inject(&fault)
                .expect("the faulted device is served");
            self.fired_at = Some(e.time);
        }
        self.rec.on_event(e);
    }
}

struct Ran {
    out: RunOutcome,
    log: Vec<String>,
    fired_at: Option<Duration>,
    protective_stops: Vec<(String, String)>,
}

impl Ran {
    fn errors(&self) -> Vec<&String> {
        self.log.iter().filter(|l| l.contains(" error: ")).collect()
    }
}

/// Serves the simulated cell (seed 1) on ephemeral loopback ports, builds the real drivers
/// from the cell file that names them, and runs `trees/pin_insertion.yaml` on the wall clock,
/// with `trigger`'s fault injected when its node starts.
fn run_pin_insertion(trigger: Option<(&'static str, Fault)>) -> (EmulatedCell, Ran) {
    let emulated = EmulatedCell::start(SimCell::paper(1), &ServePlan::ephemeral())
        .expect("the emulators bind");
    // These tests are about the protocols and the drills, not deadlines: a shared 2-core test
    // machine deschedules a thread for 20-130 ms now and then (docs/results.md), which would
    // end a slvMove stream (16 ms) or trip a staleness watchdog (50 ms) in a healthy run. So
    // every bound is set above such a stall; the drills' faults are permanent and still trip
    // them. engine/cell/tests/runtime.rs and tests/real_drivers.rs test the tight bounds.
    let text = emulated
        .cell_file()
        .replace(
            "arm: {bcap: {",
            "arm: {bcap: {slave_call_timeout_ms: 250, stale_after_ms: 500, ",
        )
        .replace("ft: {netft: {", "ft: {netft: {stale_after_ms: 300, ")
        .replace(
            "gripper: {robotiq: {",
            "gripper: {robotiq: {stale_after_ms: 1000, ",
        )
        .replace(
            "tracker: {natnet: {",
            "tracker: {natnet: {stale_after_ms: 500, ",
        )
        + "runtime: {ft_stale_ms: 300, arm_stale_ms: 500, gripper_stale_ms: 1000, tracker_stale_ms: 500}\n";
    let file = CellFile::parse(&text, "emulated.yaml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(file.has_hardware(), "every device is a real driver");
    let mut built = file.build(1).unwrap_or_else(|e| panic!("{e}"));
    assert!(built.wall_clock);
    let registry = registry(&built.shared);
    let tree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../trees/pin_insertion.yaml");
    let mut loaded =
        bt_yaml::load_file(&tree, &registry).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let config = RunConfig {
        max_time: Some(Duration::from_secs(90)),
        // A shared 2-core VM, without real-time priority, misses runs of 1 ms deadlines that a
        // controller PC would not; this is a protocol test (engine/cell/tests/runtime.rs tests
        // the latch).
        max_consecutive_misses: 500,
        ..RunConfig::default()
    };
    let mut sink = Drill {
        rec: Recorder::default(),
        cell: &emulated,
        trigger,
        fired_at: None,
    };
    let out = bt_host::run_realtime(
        &mut loaded.tree,
        &built.shared,
        built.world.as_mut(),
        &config,
        &mut sink,
        &mut bt_host::NoHooks,
    );
    let protective_stops = lock_cell(&built.shared).protective_stops();
    let ran = Ran {
        out,
        log: sink.rec.events.iter().map(event_line).collect(),
        fired_at: sink.fired_at,
        protective_stops,
    };
    // Closes the drivers (the RC8 sessions end in order) before the emulators stop.
    drop(built);
    (emulated, ran)
}

fn joints(sim: &SimCell, side: Side) -> JointVector {
    sim.arm(side).joint_state().expect("sim joints").positions
}

/// Both simulated arms at rest: the last thing either was told is to stop, or it was never
/// told more (a controller that lost its client holds).
fn assert_arms_at_rest(sim: &SimCell) {
    std::thread::sleep(Duration::from_millis(300));
    let before = [joints(sim, Side::Left), joints(sim, Side::Right)];
    std::thread::sleep(Duration::from_millis(200));
    for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let moved = (joints(sim, side) - before[i]).amax();
        assert!(
            moved < 1e-6,
            "{side:?} arm still moving: {moved} rad in 200 ms"
        );
    }
}

#[test]
fn the_paper_task_completes_over_the_real_protocols() {
    let _turn = one_at_a_time();
    let started = Instant::now();
    let (emulated, ran) = run_pin_insertion(None);
    assert_eq!(
        ran.out.status,
        Status::Success,
        "{:#?}\n{:?}",
        ran.errors(),
        ran.protective_stops
    );
    // The simulator's truth, not the tree's verdict.
    let hole = emulated.sim().pin_inserted();
    assert!(
        hole.is_some(),
        "the tree says success; the simulator has no pin in a hole"
    );
    let stats = emulated.stats();
    assert_eq!(stats.arm_refused, [0, 0], "{:?}", stats.last_arm_refusal);
    // Both arms were streamed (the right one only places and holds the stick), both grippers
    // commanded.
    assert!(stats.arm_targets.iter().all(|&n| n > 100), "{stats:?}");
    assert!(stats.gripper_commands.iter().all(|&n| n >= 1), "{stats:?}");
    assert_arms_at_rest(emulated.sim());
    eprintln!(
        "task {:.1} s on the wall clock ({:.1} s with set-up), pin in hole {hole:?}, {} stalls",
        ran.out.time.as_secs_f64(),
        started.elapsed().as_secs_f64(),
        stats.stalls
    );
}

/// Runs a drill and checks what every drill must end in: the tree fails, a protective stop or
/// a device error names `reason`, no force task is left, both arms are at rest. A device
/// fault also latches a protective stop (`latches`); a lost body does not, see the tracker
/// drill.
fn drill(at: &'static str, fault: Fault, reason: &str, latches: bool) -> Ran {
    let _turn = one_at_a_time();
    let (emulated, ran) = run_pin_insertion(Some((at, fault)));
    assert!(ran.fired_at.is_some(), "the task never reached `{at}`");
    assert_eq!(ran.out.status, Status::Failure, "{:#?}", ran.errors());
    let named = ran
        .protective_stops
        .iter()
        .map(|(r, w)| format!("protective stop on `{r}`: {w}"))
        .chain(ran.errors().into_iter().cloned())
        .any(|m| m.contains(reason));
    assert!(
        named,
        "no stop or error names `{reason}`: stops {:?}, errors {:#?}",
        ran.protective_stops,
        ran.errors()
    );
    assert_eq!(
        !ran.protective_stops.is_empty(),
        latches,
        "protective stops {:?}; errors {:#?}",
        ran.protective_stops,
        ran.errors()
    );
    assert!(
        emulated.sim().pin_inserted().is_none(),
        "a drill that fails still inserted the pin?"
    );
    assert_arms_at_rest(emulated.sim());
    eprintln!(
        "drill at `{at}` (fired {:?}): stops {:?}; errors {:#?}",
        ran.fired_at,
        ran.protective_stops,
        ran.errors()
    );
    ran
}

#[test]
fn drill_the_ft_stream_cut_during_a_slide() {
    let ran = drill(
        "detect_first_edge",
        Fault::FtStreamCut { side: Side::Left },
        "protective stop on `left`: F/T sensor `left`:",
        true,
    );
    // The slide had started: the fault came mid-primitive, not before it.
    assert!(ran.fired_at.is_some_and(|t| t > Duration::from_secs(5)));
}

/// Occlusion is not a device fault: the tracker is healthy and reports the body lost (never a
/// stale pose as fresh), so the approach refuses to start and the tree fails; nothing latches,
/// because a tree may wait for the body to reappear (a retry around the approach).
#[test]
fn drill_the_tracker_losing_the_stick_before_the_approach() {
    drill(
        "grasp_and_place",
        Fault::TrackerLost {
            body: "stick".into(),
        },
        "tracker lost `stick`",
        false,
    );
}

#[test]
fn drill_a_bcap_error_reply_in_the_middle_of_a_move() {
    drill(
        "approach_pregrasp",
        Fault::ArmErrorReply {
            side: Side::Left,
            code: 0x8350_0121,
        },
        "slave mode ended: b-CAP Robot_Execute slvMove failed: 0x83500121",
        true,
    );
}

#[test]
fn drill_rc8_watchdog_expiry() {
    drill(
        "approach_pregrasp",
        Fault::ArmWatchdogExpiry { side: Side::Left },
        // The watchdog's state read, or the motion's failure, whichever sees it first (both
        // latch the stop, naming the arm).
        "device not connected",
        true,
    );
}

#[test]
fn drill_a_burst_of_crc_errors_from_a_gripper() {
    drill(
        "grasp_pin",
        Fault::GripperCrcBurst {
            side: Side::Left,
            replies: 50,
        },
        "gripper `left` move: protocol error: Robotiq Modbus RTU: 3 attempts failed, the last with: bad CRC",
        true,
    );
}

#[test]
fn drill_a_tcp_reset_on_one_arm() {
    drill(
        "approach_pregrasp",
        Fault::ArmTcpReset { side: Side::Left },
        // The motion's failure or the watchdog's next state read, whichever sees it first.
        "device not connected",
        true,
    );
}
