//! The runtime's safety behaviour that no tree can switch off: a tracker pose that went stale is
//! an error, and a force loop that keeps missing its deadlines latches a protective stop.

use bt_core::{NodeDef, Recorder, Registry, Status, TreeDef, TreeLibrary};
use bt_host::{NoHooks, RunConfig, SharedCell, lock_cell};
use cell_assembly::cell_from_mock;
use driver_api::{Clock, DeviceError, World, pose_from_xyz_rpy};
use driver_mock::{MockCell, TrackerFault, Trigger};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[test]
fn a_stale_tracker_pose_is_an_error_never_a_fresh_reading() {
    let mut mock = MockCell::new();
    mock.tracker()
        .set_body("pin", pose_from_xyz_rpy([0.5, 0.0, 0.02], [0.0; 3]));
    let t = mock.now() + Duration::from_millis(100);
    mock.tracker()
        .inject(Trigger::At(t), TrackerFault::Stale { body: None });
    let mut cell = cell_from_mock(&mock);
    World::advance(&mut mock, Duration::from_millis(90));
    cell.tracker_pose("pin").expect("a fresh pose");
    // The stream stopped at 100 ms; the pose read at 90 ms repeats. At 150 ms it is 60 ms old,
    // within the 100 ms limit; at 210 ms it is too old.
    World::advance(&mut mock, Duration::from_millis(60));
    cell.tracker_pose("pin").expect("old, but within the limit");
    World::advance(&mut mock, Duration::from_millis(60));
    let e = cell.tracker_pose("pin").unwrap_err();
    assert!(
        matches!(
            &e,
            bt_host::SafetyError::Device {
                source: DeviceError::StaleData { .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("tracker body `pin`"), "{e}");
}

/// Mock devices on the wall clock that take 3 ms to step: every 1 ms force-loop cycle is late.
struct SlowWorld(MockCell, driver_api::SharedClock);

impl World for SlowWorld {
    fn now(&self) -> Duration {
        self.1.now()
    }
    fn advance(&mut self, _dt: Duration) {
        std::thread::sleep(Duration::from_millis(3));
        self.0.advance_to(self.1.now());
    }
}

#[test]
fn consecutive_missed_deadlines_latch_a_protective_stop_on_every_arm() {
    let mock = MockCell::new();
    // The cell on the wall clock, as a real cell is.
    let wall: driver_api::SharedClock = Arc::new(driver_api::WallClock::new());
    let mut cell = bt_host::Cell::new(wall.clone());
    for (role, side) in [
        ("left", driver_mock::Side::Left),
        ("right", driver_mock::Side::Right),
    ] {
        cell.add_ft(role, mock.boxed_ft(side));
        cell.add_arm(
            role,
            mock.boxed_arm(side),
            MockCell::base_pose(side),
            bt_host::Workspace::vs060_default(),
        );
    }
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let lib = TreeLibrary {
        trees: vec![TreeDef {
            name: "main".into(),
            ports: None,
            root: NodeDef::new("Sleep").port("msec", bt_core::Literal::Int(300)),
            source: Default::default(),
        }],
        main: "main".into(),
        enums: Vec::new(),
    };
    let mut tree = bt_core::build(&Registry::with_builtins(), &lib)
        .expect("builds")
        .tree;
    let cfg = RunConfig {
        max_time: Some(Duration::from_secs(5)),
        ..RunConfig::default()
    };
    let mut world = SlowWorld(mock, wall);
    let out = bt_host::run_realtime(
        &mut tree,
        &shared,
        &mut world,
        &cfg,
        &mut Recorder::default(),
        &mut NoHooks,
    );
    assert_eq!(out.status, Status::Success);
    let stats = out.force_loop.expect("force loop stats");
    assert!(
        stats.missed > cfg.max_consecutive_misses,
        "{}",
        stats.summary()
    );
    let stops = lock_cell(&shared).protective_stops();
    assert_eq!(stops.len(), 2, "{stops:?}");
    assert!(
        stops
            .iter()
            .all(|(_, why)| why.contains("consecutive deadlines")),
        "{stops:?}"
    );
    assert_eq!(lock_cell(&shared).deadline_misses(), stats.missed);
}
