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

/// The shipped file states each arm's tool and workspace box by hand; `EmulatedCell::cell_file`
/// derives them from the simulator. They must agree, so the file cannot drift from the sim.
#[test]
fn paper_emulated_yaml_states_the_simulators_tool_and_workspace() {
    use serde_yaml_ng::Value;
    let cell = emulated_cell::EmulatedCell::start(
        SimCell::paper(1),
        &emulated_cell::ServePlan::ephemeral(),
    )
    .expect("the emulators bind");
    let derived: Value = serde_yaml_ng::from_str(&cell.cell_file()).expect("cell_file is YAML");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../trees/cells/paper_emulated.yaml");
    let shipped: Value =
        serde_yaml_ng::from_str(&std::fs::read_to_string(path).expect("the file")).expect("YAML");
    let numbers = |v: &Value| -> Vec<f64> {
        let mut out = Vec::new();
        fn walk(v: &Value, out: &mut Vec<f64>) {
            match v {
                Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
                Value::Sequence(s) => s.iter().for_each(|x| walk(x, out)),
                Value::Mapping(m) => {
                    let mut keys: Vec<_> = m.iter().collect();
                    keys.sort_by_key(|(k, _)| k.as_str().unwrap_or("").to_string());
                    keys.into_iter().for_each(|(_, x)| walk(x, out));
                }
                _ => {}
            }
        }
        walk(v, &mut out);
        out
    };
    for role in ["left", "right"] {
        for key in ["tool", "workspace"] {
            let a = numbers(&derived["devices"][role][key]);
            let b = numbers(&shipped["devices"][role][key]);
            assert_eq!(a.len(), b.len(), "devices.{role}.{key}: {a:?} vs {b:?}");
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-9, "devices.{role}.{key}: {a:?} vs {b:?}");
            }
        }
    }
}
