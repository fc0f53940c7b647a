use bt_core::{Recorder, Registry, Status};
use bt_host::{PluginSet, RunConfig, SafetyLimits, SharedCell, World};
use driver_sim::{Side, SimCell, SimConfig};
use std::sync::{Arc, Mutex};
use std::time::Duration;

struct Probe {
    sim: SimCell,
    from: f64,
}
impl World for Probe {
    fn now(&self) -> Duration {
        World::now(&self.sim)
    }
    fn advance(&mut self, dt: Duration) {
        World::advance(&mut self.sim, dt);
        let now = World::now(&self.sim);
        if now.as_secs_f64() >= self.from && (now.as_millis() as u64) % 200 == 0 {
            let w = self.sim.true_wrench(Side::Left);
            let p = self.sim.actual_tool_pose(Side::Left);
            let (r, pi, y) = p.rotation.euler_angles();
            let tip = self.sim.pin_tip();
            println!(
                "{:7.2} rpy {:+.4} {:+.4} {:+.4} T {:+.4} {:+.4} {:+.4} F {:+.2} {:+.2} {:+.2} tip {:.4} {:.4} {:.4}",
                now.as_secs_f64(),
                r,
                pi,
                y,
                w.torque.x,
                w.torque.y,
                w.torque.z,
                w.force.x,
                w.force.y,
                w.force.z,
                tip.x,
                tip.y,
                tip.z
            );
        }
    }
}

#[test]
fn probe() {
    let mut cfg = SimConfig::paper();
    cfg.tolerances.pin.grasp_tilt = 0.05;
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let sim = SimCell::new(cfg, seed).unwrap();
    println!("scene pin grasp {:?}", sim.scene().pin_grasp);
    let mut cell = cell_assembly::cell_from_sim(&sim);
    cell.set_limits(SafetyLimits {
        max_force: 30.0,
        max_torque: 2.0,
    });
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let mut set = PluginSet::default();
    for (t, n) in primitives_standard::tables() {
        set.add_static(t, n).unwrap();
    }
    let mut reg = Registry::with_builtins();
    set.register_into(&mut reg, Some(shared.clone())).unwrap();
    let tree = std::env::var("TREE").unwrap_or("/tmp/scratch/trees_ang/pin_insertion.yaml".into());
    let mut loaded = bt_yaml::load_file(std::path::Path::new(&tree), &reg)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = Recorder::default();
    let from = std::env::var("FROM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(27.0);
    let mut world = Probe {
        sim: sim.clone(),
        from,
    };
    let cfgr = RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: Duration::from_millis(10),
        max_ticks: Some(20_000),
        max_time: None,
        ..RunConfig::default()
    };
    let out = bt_host::run(&mut loaded.tree, &shared, &mut world, &cfgr, &mut rec);
    for e in rec
        .events
        .iter()
        .map(workspace_tests::event_line)
        .filter(|l| l.contains("insert") && (l.contains("error") || l.contains("status")))
    {
        println!("{e}");
    }
    println!("status {:?}", out.status);
    let _ = Status::Success;
}
