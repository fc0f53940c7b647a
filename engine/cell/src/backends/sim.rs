//! The `sim` backend: the deterministic simulated cell (`driver-sim`) as a host cell.

use bt_host::{Cell, Workspace};
use driver_api::Pose;
use driver_sim::{Side, SimCell};
use force_control::Payload;
use nalgebra::Vector3;

/// The world-frame box of the simulator as an axis-aligned box in an arm's base frame.
pub(crate) fn workspace_in_base(base: &Pose, min: [f64; 3], max: [f64; 3]) -> Workspace {
    let (min, max) = driver_sim::box_in_frame(base, min, max);
    Workspace { min, max }
}

/// The paper's bimanual cell on a [`SimCell`]: roles `left` and `right`, the tracker, the
/// simulator's workspace box, and each force controller told the tool stack and the
/// end-effector's mass, so that gravity is compensated as on the real cell.
pub fn cell_from_sim(sim: &SimCell) -> Cell {
    let cfg = sim.config();
    let mut c = Cell::new(sim.shared_clock());
    for (role, side) in [("left", Side::Left), ("right", Side::Right)] {
        let base = sim.base_pose(side);
        c.add_ft(role, sim.boxed_ft(side));
        c.add_arm(
            role,
            sim.boxed_arm(side),
            base,
            workspace_in_base(&base, cfg.workspace.min, cfg.workspace.max),
        );
        c.add_gripper(role, sim.boxed_gripper(side));
        let tcp_in_sensor = sim.tcp_in_sensor();
        let com = Vector3::from(cfg.ft.end_effector_com);
        let mass = cfg.ft.end_effector_mass;
        let i = cfg.ft.end_effector_inertia;
        // The configuration is the simulator's own: valid by construction.
        let _ = c.configure_force(role, |fc| {
            fc.tcp_in_sensor = tcp_in_sensor;
            fc.compensator.payload = Payload {
                mass,
                com_in_sensor: com,
                inertia: Payload::inertia_from_components(&i),
            };
        });
    }
    c.set_tracker(sim.boxed_tracker());
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use driver_api::World;
    use std::time::Duration;

    #[test]
    fn workspace_box_moves_into_the_base_frame() {
        let base = driver_api::pose_from_xyz_rpy([0.0, 0.5, 0.0], [0.0; 3]);
        let ws = workspace_in_base(&base, [-1.0, -1.0, 0.0], [1.0, 1.0, 1.0]);
        assert!((ws.min - Vector3::new(-1.0, -1.5, 0.0)).norm() < 1e-12);
        assert!((ws.max - Vector3::new(1.0, 0.5, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_tare_removes_the_offset_but_not_the_weight_twice() {
        let mut sim = SimCell::paper(5);
        let mut cell = cell_from_sim(&sim);
        World::advance(&mut sim, Duration::from_millis(50));
        cell.ft_bias("left").expect("tare");
        World::advance(&mut sim, Duration::from_millis(20));
        let s = cell.signals("left").expect("signals");
        // Free space: only noise remains (before the fix, the weight was removed twice: ~8.8 N).
        assert!(s.force.norm() < 0.2, "{:?}", s.force);
        assert!(!s.in_contact && !s.force_control);
    }

    #[test]
    fn sim_cell_has_both_arms_and_steps() {
        let mut sim = SimCell::paper(3);
        let cell = cell_from_sim(&sim);
        assert_eq!(cell.roles(), vec!["left".to_string(), "right".to_string()]);
        let t0 = World::now(&sim);
        World::advance(&mut sim, Duration::from_millis(5));
        assert_eq!(World::now(&sim), t0 + Duration::from_millis(5));
    }
}
