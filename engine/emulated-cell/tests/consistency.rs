//! What `trees/cells/paper_emulated.yaml` leaves to defaults must agree with the simulated cell
//! behind it: the arms' bases (the cell files' default placement) and the tool stack.

use driver_sim::{SimCell, SimConfig};

#[test]
fn the_default_bases_and_the_tool_stack_are_the_simulations() {
    let sim = SimCell::paper(1);
    for (s, m) in [
        (driver_sim::Side::Left, driver_mock::Side::Left),
        (driver_sim::Side::Right, driver_mock::Side::Right),
    ] {
        let a = sim.base_pose(s);
        let b = driver_mock::MockCell::base_pose(m);
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
    }
    // paper_emulated.yaml: tool.tcp_in_sensor = [0, 0, 0.159]. The arm model of an RC8 behind
    // it must put the tool point at flange -> sensor (sensor_offset) -> tcp_in_sensor.
    let c = SimConfig::paper();
    let tcp = sim.tcp_in_sensor().translation.vector;
    assert!(
        (tcp - nalgebra::Vector3::new(0.0, 0.0, 0.159)).norm() < 1e-12,
        "{tcp:?}"
    );
    let flange_to_tcp = c.tool.transform().translation.vector;
    assert!(
        (flange_to_tcp - nalgebra::Vector3::new(0.0, 0.0, c.ft.sensor_offset + 0.159)).norm()
            < 1e-12,
        "{flange_to_tcp:?}"
    );
}
