//! `cell-assembly`: cell files (`bt-run --cell FILE`) and the host cell built from them.
//!
//! A cell file names, per device and role, the driver backend that serves it (`sim`, `mock`,
//! `netft`, `robotiq`) with that driver's own typed settings. Parsing validates every setting
//! and reports it at `file:line:col`; building connects to the devices.
//!
//! - [`CellFile`]: parse, validate, build ([`CellFile::build`] → [`BuiltCell`]).
//! - [`backends`]: one module per backend (settings, validation, connection).
//! - [`testing::TestHost`]: primitives tested in-process against `driver-mock`.
//!
//! See `docs/cells.md`.

mod assemble;
pub mod backends;
pub mod file;
pub mod guard;
pub mod mock_scene;
pub mod payload;
pub mod testing;
mod wall;

pub use assemble::BuiltCell;
pub use backends::mock::cell_from_mock;
pub use backends::sim::cell_from_sim;
pub use file::*;
pub use mock_scene::{MockScene, MockSideScene};
pub use payload::{PayloadConfig, load_payload_file, parse_payload_file};
pub use wall::WallWorld;

use bt_yaml::Seg;
use std::path::Path;

/// A cell file that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
pub struct CellFileError {
    pub file: String,
    pub location: Option<(usize, usize)>,
    pub message: String,
}

impl CellFile {
    /// The paper's simulated cell, used when no `--cell` is given.
    pub fn paper() -> Self {
        Self {
            name: "paper bimanual cell (simulated)".into(),
            devices: Devices::default(),
            sim: None,
            mock: None,
            limits: None,
            perception: None,
            collision: None,
            runtime: RuntimeConfig::default(),
            path: None,
        }
    }

    pub fn load(path: &Path) -> Result<Self, CellFileError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| CellFileError {
            file: file.clone(),
            location: None,
            message: format!("cannot read the cell file: {e}"),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let before = &e.as_bytes()[..at];
            let line = before.iter().filter(|b| **b == b'\n').count() + 1;
            let col = at
                - before
                    .iter()
                    .rposition(|b| *b == b'\n')
                    .map_or(0, |p| p + 1)
                + 1;
            CellFileError {
                file: file.clone(),
                location: Some((line, col)),
                message: "the cell file is not UTF-8".into(),
            }
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and validates a cell file's text. Nothing is connected.
    pub fn parse(text: &str, file: &str) -> Result<Self, CellFileError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut cell: CellFile = serde_yaml_ng::from_str(text).map_err(|e| {
            let message = without_position(&e.to_string());
            CellFileError {
                file: file.to_string(),
                location: unknown_field_location(text, &message)
                    .or(e.location().map(|l| (l.line(), l.column()))),
                message,
            }
        })?;
        cell.validate().map_err(|(path, message)| CellFileError {
            file: file.to_string(),
            location: bt_yaml::locate(text, &path),
            message,
        })?;
        cell.path = Some(file.to_string());
        Ok(cell)
    }

    /// What serde cannot check: numbers in range, one simulator for all or none. The error
    /// carries the document path of the offending value, for locating it.
    fn validate(&self) -> Result<(), (Vec<Seg>, String)> {
        let key = |parts: &[&str]| parts.iter().map(|p| Seg::Key(p.to_string())).collect();
        let pretty = |path: &Vec<Seg>| {
            path.iter()
                .map(|s| s.to_string())
                .collect::<String>()
                .trim_start_matches('.')
                .to_string()
        };
        if let Some(c) = &self.collision {
            c.validate().map_err(|(field, why)| {
                let mut p: Vec<Seg> = vec![Seg::Key("collision".into())];
                for part in field.split('.') {
                    match part.split_once('[') {
                        Some((k, i)) => {
                            p.push(Seg::Key(k.into()));
                            p.push(Seg::Index(i.trim_end_matches(']').parse().unwrap_or(0)));
                        }
                        None => p.push(Seg::Key(part.into())),
                    }
                }
                (p, format!("collision.{field}: {why}"))
            })?;
        }
        for (role, a) in [("left", &self.devices.left), ("right", &self.devices.right)] {
            if let GripperBackend::Robotiq(s) = &a.gripper {
                s.validate().map_err(|e| {
                    let p = key(&["devices", role, "gripper", "robotiq", e.field]);
                    let msg = format!("{}: {}", pretty(&p), e.reason);
                    (p, msg)
                })?;
            }
            if let ArmBackend::Bcap(s) = &a.arm {
                s.validate().map_err(|e| {
                    let p = key(&["devices", role, "arm", "bcap", e.field]);
                    let msg = format!("{}: {}", pretty(&p), e.reason);
                    (p, msg)
                })?;
            }
            if let FtBackend::Netft(s) = &a.ft {
                s.validate().map_err(|e| {
                    let p = key(&["devices", role, "ft", "netft", e.field]);
                    let msg = format!("{}: {}", pretty(&p), e.reason);
                    (p, msg)
                })?;
            }
            if let Some(t) = &a.tool {
                let finite = t
                    .tcp_in_sensor
                    .xyz
                    .iter()
                    .chain(&t.tcp_in_sensor.rpy)
                    .chain(&t.com)
                    .all(|v| v.is_finite());
                if !(finite && t.mass.is_finite() && t.mass >= 0.0 && t.mass < 100.0) {
                    let p = key(&["devices", role, "tool"]);
                    return Err((
                        p,
                        format!(
                            "devices.{role}.tool: the pose and centre of mass must be finite and the mass in [0, 100) kg"
                        ),
                    ));
                }
            }
            if let Some(p) = &a.payload {
                p.validate().map_err(|(field, why)| {
                    let p = key(&["devices", role, "payload", field]);
                    let msg = format!("{}: {why}", pretty(&p));
                    (p, msg)
                })?;
            }
            if let Some(b) = &a.base
                && !b
                    .xyz
                    .iter()
                    .chain(&b.rpy)
                    .all(|v| v.is_finite() && v.abs() < 100.0)
            {
                let p = key(&["devices", role, "base"]);
                return Err((
                    p,
                    format!("devices.{role}.base: must be finite, within 100 m and 100 rad"),
                ));
            }
            if let Some(w) = &a.workspace
                && !(0..3)
                    .all(|k| w.min[k].is_finite() && w.max[k].is_finite() && w.min[k] < w.max[k])
            {
                let p = key(&["devices", role, "workspace"]);
                return Err((
                    p,
                    format!(
                        "devices.{role}.workspace: min must be below max on every axis, and both finite"
                    ),
                ));
            }
        }
        if let TrackerBackend::Natnet(s) = &self.devices.tracker {
            s.validate().map_err(|e| {
                let p = key(&["devices", "tracker", "natnet", e.field]);
                let msg = format!("{}: {}", pretty(&p), e.reason);
                (p, msg)
            })?;
        }
        let all = self.devices.all();
        let sims: Vec<&String> = all
            .iter()
            .filter(|(_, _, f)| *f == Family::Sim)
            .map(|(p, _, _)| p)
            .collect();
        if !sims.is_empty() && sims.len() != all.len() {
            let other = all
                .iter()
                .find(|(_, _, f)| *f != Family::Sim)
                .map(|(p, b, _)| format!("{p} is `{b}`"))
                .unwrap_or_default();
            let first = sims[0].clone();
            let p: Vec<Seg> = first.split('.').map(|s| Seg::Key(s.into())).collect();
            return Err((
                p,
                format!(
                    "{first} is `sim` but {other}: the simulator couples its devices through physics, so it serves all of them or none; use `mock` for the others"
                ),
            ));
        }
        if let Some(m) = &self.mock {
            m.validate().map_err(|(rest, why)| {
                let mut p = vec![Seg::Key("mock".into())];
                p.extend(rest.iter().map(|k| Seg::Key(k.clone())));
                let msg = format!("{}: {why}", pretty(&p));
                (p, msg)
            })?;
        }
        if let Some(sim) = &self.sim {
            sim.validate().map_err(|e| {
                let mut path = vec![Seg::Key("sim".into())];
                for part in e.field().iter().flat_map(|f| f.split('.')) {
                    path.push(match part.parse::<usize>() {
                        Ok(i) => Seg::Index(i),
                        Err(_) => Seg::Key(part.into()),
                    });
                }
                // The error's text starts with its field (`table.top_z: ...`).
                let message = match e.field() {
                    Some(f) if e.to_string().starts_with(&f) => format!("sim.{e}"),
                    _ => format!("sim: {e}"),
                };
                (path, message)
            })?;
        }
        let r = &self.runtime;
        let n = 1000.0 / r.control_rate_hz;
        let rt = |field: &str, msg: String| {
            (
                vec![Seg::Key("runtime".into()), Seg::Key(field.into())],
                format!("runtime.{field}: {msg}"),
            )
        };
        if !(r.control_rate_hz.is_finite()
            && r.control_rate_hz > 0.0
            && r.control_rate_hz <= 1000.0
            && (n - n.round()).abs() < 1e-9
            && n.round() <= 1000.0)
        {
            return Err(rt(
                "control_rate_hz",
                format!(
                    "must be 1000/N Hz for a whole N in 1..=1000 (1000, 500, 250, ...), got {}",
                    r.control_rate_hz
                ),
            ));
        }
        if let Some(p) = r.force_loop_priority
            && !(1..=99).contains(&p)
        {
            return Err(rt(
                "force_loop_priority",
                format!("SCHED_FIFO priorities are 1..=99, got {p}"),
            ));
        }
        for (field, v, max) in [
            ("deadline_tolerance_us", r.deadline_tolerance_us, 1e6),
            ("ft_stale_ms", r.ft_stale_ms, 1e4),
            ("gripper_stale_ms", r.gripper_stale_ms, 1e5),
            ("arm_stale_ms", r.arm_stale_ms, 1e4),
            ("tracker_stale_ms", r.tracker_stale_ms, 1e4),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(rt(field, format!("must be in (0, {max}], got {v}")));
            }
        }
        if let Some(p) = self.perception
            && !(p.position_error >= 0.0
                && p.position_error <= 0.1
                && p.orientation_error >= 0.0
                && p.orientation_error <= 1.0)
        {
            return Err((
                vec![Seg::Key("perception".into())],
                "perception: position_error must be in [0, 0.1] m and orientation_error in [0, 1] rad".into(),
            ));
        }
        if let Some(l) = self.limits
            && !(l.max_force > 0.0
                && l.max_force.is_finite()
                && l.max_torque > 0.0
                && l.max_torque.is_finite())
        {
            return Err((
                vec![Seg::Key("limits".into())],
                "limits: max_force and max_torque must be positive and finite".into(),
            ));
        }
        Ok(())
    }

    /// The perception error the cell declares: its `perception:` section, or else a simulated
    /// tracker's error bounds (the paper's when the file has no `sim:`); `None` for another
    /// tracker without the section.
    pub fn declared_perception(&self) -> Option<PerceptionConfig> {
        if let Some(p) = self.perception {
            return Some(p);
        }
        if !matches!(self.devices.tracker, crate::file::TrackerBackend::Sim) {
            return None;
        }
        let tracker = match &self.sim {
            Some(sim) => sim.tracker,
            None => driver_sim::SimConfig::paper().tracker,
        };
        Some(PerceptionConfig {
            position_error: tracker.position_error_max,
            orientation_error: tracker.orientation_error_max,
        })
    }

    /// Whether any device is real hardware: the run is then paced by the wall clock.
    pub fn has_hardware(&self) -> bool {
        self.devices
            .all()
            .iter()
            .any(|(_, _, f)| *f == Family::Real)
    }

    /// Whether every device is simulated (deterministic per seed).
    pub fn is_simulated(&self) -> bool {
        self.devices.all().iter().all(|(_, _, f)| *f == Family::Sim)
    }
}

/// serde_yaml_ng places an unknown field at its mapping; the message names the mapping's path
/// (`sim.tracker: unknown field `rate_hx``), so the field itself can be found.
fn unknown_field_location(text: &str, message: &str) -> Option<(usize, usize)> {
    let (path, rest) = message.split_once(": unknown field `")?;
    let (field, _) = rest.split_once('`')?;
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (name, indices) = part.split_once('[').unwrap_or((part, ""));
        segs.push(Seg::Key(name.to_string()));
        for index in indices.split('[') {
            if let Ok(i) = index.trim_end_matches(']').parse() {
                segs.push(Seg::Index(i));
            }
        }
    }
    segs.push(Seg::Key(field.to_string()));
    bt_yaml::locate(text, &segs)
}

/// serde_yaml_ng appends " at line L column C"; the location is shown before the message already.
fn without_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => message[..i].to_string(),
        _ => message.to_string(),
    }
}

/// The JSON Schema (draft-07) of cell files.
pub fn cell_schema_text() -> String {
    let generator = schemars::generate::SchemaSettings::draft07().into_generator();
    let schema = generator.into_root_schema_for::<CellFile>();
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use driver_sim::SimConfig;

    #[test]
    fn paper_cell_builds_on_the_simulator() {
        let b = CellFile::paper().build(7).expect("builds");
        assert!(b.label.contains("seed 7"));
        assert_eq!(bt_host::lock_cell(&b.shared).roles(), vec!["left", "right"]);
        assert!(!b.wall_clock);
    }

    fn err(text: &str) -> CellFileError {
        CellFile::parse(text, "c.yaml").unwrap_err()
    }

    #[test]
    fn errors_say_where_and_why() {
        let e = err("name: x\ndevices: {left: {arm: sim, grip: sim}}\n");
        assert_eq!(e.location.map(|l| l.0), Some(2), "{e}");
        assert!(e.message.contains("unknown field `grip`"), "{e}");
        let e = err("name: x\ndevices:\n  right:\n    arm: denso_bcap\n");
        assert_eq!(e.location, Some((4, 10)), "{e}");
        assert!(e.message.contains("unknown variant `denso_bcap`"), "{e}");
        let e = err("name: x\ndevices: {tracker: mock}\n");
        assert!(e.message.contains("serves all of them or none"), "{e}");
        let e = err("name: x\nlimits: {max_force: -1, max_torque: 1}\n");
        assert!(e.message.contains("positive"), "{e}");
        assert_eq!(e.location, Some((2, 9)), "{e}");
    }

    #[test]
    fn a_mock_scene_is_validated_and_located() {
        let devices = "devices:\n  left: {arm: mock, gripper: mock, ft: mock}\n  right: {arm: mock, gripper: mock, ft: mock}\n  tracker: mock\n";
        let e = err(&format!(
            "name: x\n{devices}mock:\n  left: {{object_width: .nan}}\n"
        ));
        assert!(
            e.message
                .contains("mock.left.object_width: must be in [0, 0.2] m"),
            "{e}"
        );
        assert_eq!(e.location.map(|l| l.0), Some(7), "{e}");
        let e = err(&format!(
            "name: x\n{devices}mock:\n  bodies: {{pin: {{xyz: [1e9, 0, 0]}}}}\n"
        ));
        assert!(e.message.contains("mock.bodies.pin"), "{e}");
        let e = err(&format!("name: x\n{devices}mock:\n  lefft: {{}}\n"));
        assert!(e.message.contains("unknown field `lefft`"), "{e}");
        // A valid scene scripts the mocks: the tracker knows the body.
        let f = CellFile::parse(
            &format!("name: x\n{devices}mock:\n  bodies: {{pin: {{xyz: [0.4, 0.5, 0.004]}}}}\n"),
            "c.yaml",
        )
        .expect("valid");
        let b = f.build(1).expect("builds");
        let p = bt_host::lock_cell(&b.shared)
            .tracker_pose("pin")
            .expect("the scripted body");
        assert!((p.pose.translation.vector.x - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_misspelt_backend_is_located_and_lists_the_valid_ones() {
        let e = err(
            "name: x\ndevices:\n  left:\n    arm: mock\n    ft: {netf: {address: 10.0.0.1}}\n    gripper: mock\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n",
        );
        assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
        assert!(e.message.contains("unknown variant `netf`"), "{e}");
        assert!(e.message.contains("netft"), "{e}");
    }

    #[test]
    fn a_bad_address_or_setting_is_located() {
        let mock_rest = "    arm: mock\n    gripper: mock\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n";
        let e = err(&format!(
            "name: x\ndevices:\n  left:\n    ft: {{netft: {{address: 192.168.1.300}}}}\n{mock_rest}"
        ));
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        assert!(e.message.contains("invalid IP address"), "{e}");
        let e = err(&format!(
            "name: x\ndevices:\n  left:\n    ft:\n      netft:\n        address: 10.0.0.2\n        stale_after_ms: -5\n{mock_rest}"
        ));
        assert_eq!(e.location, Some((7, 25)), "{e}");
        assert!(e.message.contains("stale_after_ms"), "{e}");
        let e = err(
            "name: x\ndevices:\n  left:\n    ft: mock\n    gripper:\n      robotiq: {serial: /dev/ttyUSB0, slave_id: 0}\n    arm: mock\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n",
        );
        assert_eq!(e.location.map(|l| l.0), Some(6), "{e}");
        assert!(e.message.contains("1..=247"), "{e}");
    }

    #[test]
    fn mixed_mock_and_real_devices_parse() {
        let c = CellFile::parse(
            "name: bench\ndevices:\n  left:\n    arm: mock\n    ft: {netft: {address: 127.0.0.1, rdt_port: 49152}}\n    gripper: {robotiq: {serial: /dev/ttyUSB0}}\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n",
            "c.yaml",
        )
        .expect("parses");
        assert!(c.has_hardware() && !c.is_simulated());
    }

    #[test]
    fn the_paper_scene_round_trips_through_a_cell_file() {
        let yaml = format!(
            "name: x\nsim: {}\n",
            serde_json::to_string(&SimConfig::paper()).unwrap()
        );
        let c = CellFile::parse(&yaml, "c.yaml").expect("parses");
        assert_eq!(c.sim, Some(SimConfig::paper()));
    }

    #[test]
    fn bad_sim_figures_are_refused_at_the_field() {
        let paper = serde_yaml_ng::to_string(&SimConfig::paper()).unwrap();
        let indented: String = paper.lines().map(|l| format!("  {l}\n")).collect();
        let file = format!("name: x\nsim:\n{indented}");
        CellFile::parse(&file, "c.yaml").expect("the paper's scene parses");
        for (needle, replacement, field) in [
            ("top_z: ", "top_z: .nan #", "sim.table.top_z"),
            (
                "advance_peak: ",
                "advance_peak: .nan #",
                "sim.gripper.advance_peak",
            ),
            (
                "sensor_offset: ",
                "sensor_offset: .nan #",
                "sim.ft.sensor_offset",
            ),
        ] {
            let i = file.find(needle).expect(needle);
            let bad = format!("{}{replacement}{}", &file[..i], &file[i + needle.len()..]);
            let e = CellFile::parse(&bad, "c.yaml").unwrap_err();
            assert!(e.message.starts_with(field), "{e}");
            let line = bad[..i].matches('\n').count() + 1;
            assert_eq!(e.location.map(|l| l.0), Some(line), "{e}");
        }
        let mut s = SimConfig::paper();
        s.table.extent = [1.0, -1.0, -1.0, 1.0];
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("xmin < xmax")
        );
        let mut s = SimConfig::paper();
        s.ft.end_effector_com[1] = f64::NAN;
        assert_eq!(
            s.validate().unwrap_err().field().as_deref(),
            Some("ft.end_effector_com")
        );
        let mut s = SimConfig::paper();
        s.tool.segments[0].origin.xyz[2] = 1e308;
        assert_eq!(
            s.validate().unwrap_err().field().as_deref(),
            Some("tool.segments")
        );
        let mut s = SimConfig::paper();
        s.pin.pose.xyz[0] = 1e308;
        assert_eq!(
            s.validate().unwrap_err().field().as_deref(),
            Some("pin.pose")
        );
    }

    #[test]
    fn bcap_and_natnet_settings_are_checked_and_located() {
        let rest = "  right: {arm: mock, ft: mock, gripper: mock}\n";
        let c = CellFile::parse(
            &format!("name: x\ndevices:\n  left:\n    arm: {{bcap: {{address: 127.0.0.1}}}}\n    ft: mock\n    gripper: mock\n{rest}  tracker: {{natnet: {{server: 127.0.0.1}}}}\n"),
            "c.yaml",
        )
        .expect("parses");
        assert!(c.has_hardware());
        let e = err(&format!(
            "name: x\ndevices:\n  left:\n    arm:\n      bcap:\n        address: 127.0.0.1\n        wdt_ms: -3\n    ft: mock\n    gripper: mock\n{rest}  tracker: mock\n"
        ));
        assert_eq!(e.location, Some((7, 17)), "{e}");
        assert!(e.message.starts_with("devices.left.arm.bcap.wdt_ms"), "{e}");
        let e = err(&format!(
            "name: x\ndevices:\n  left: {{arm: mock, ft: mock, gripper: mock}}\n{rest}  tracker:\n    natnet: {{server: 127.0.0.1, multicast: 10.0.0.1}}\n"
        ));
        assert!(e.message.contains("not a multicast group"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(6), "{e}");
        let e = err("name: x\ndevices:\n  tracker: {natnet: {server: motive.local}}\n");
        assert!(e.message.contains("invalid"), "an address, not a name: {e}");
    }

    fn cell_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../trees/cells")
    }

    /// The map keys of a document, recursively (lists: their first element's).
    fn keys(v: &serde_yaml_ng::Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            serde_yaml_ng::Value::Mapping(m) => {
                for (k, v) in m {
                    let path = format!("{prefix}.{}", k.as_str().unwrap_or("?"));
                    out.push(path.clone());
                    keys(v, &path, out);
                }
            }
            serde_yaml_ng::Value::Sequence(s) => {
                if let Some(first) = s.first() {
                    keys(first, &format!("{prefix}[]"), out);
                }
            }
            _ => {}
        }
    }

    #[test]
    fn the_complete_example_is_the_paper_scene_and_names_every_field() {
        let path = cell_dir().join("paper_sim_full.yaml");
        let full = CellFile::load(&path).expect("loads");
        assert_eq!(full.sim, Some(SimConfig::paper()));
        let text = std::fs::read_to_string(&path).expect("read");
        let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).expect("YAML");
        let (mut written, mut all) = (Vec::new(), Vec::new());
        keys(&doc["sim"], "sim", &mut written);
        let paper = serde_yaml_ng::to_value(SimConfig::paper()).expect("serialises");
        keys(&paper, "sim", &mut all);
        written.sort();
        all.sort();
        assert_eq!(
            written, all,
            "paper_sim_full.yaml must write out every sim field"
        );
        full.build(1).expect("builds");
        let varied = CellFile::load(&cell_dir().join("paper_varied.yaml")).expect("loads");
        assert_eq!(varied.sim, Some(SimConfig::paper_varied()));
        let built = varied.build(1).expect("builds");
        let scene = built.sim.expect("simulated").scene();
        assert_ne!(scene.pin_grasp, driver_sim::GraspOffset::default());
    }

    #[test]
    fn a_partial_sim_section_is_merged_over_the_paper_scene() {
        let c = CellFile::parse(
            "name: x\nsim:\n  control_period: 0.002\n  pin: {pose: {xyz: [0.39, 0.52, 0.004]}}\n  tracker: {position_error_max: 0.008}\n",
            "c.yaml",
        )
        .expect("parses");
        let mut want = SimConfig::paper();
        want.control_period = 0.002;
        // The pose's rpy is the paper's (the pin lies along x), not 0.
        want.pin.pose.xyz = [0.39, 0.52, 0.004];
        want.tracker.position_error_max = 0.008;
        assert_eq!(c.sim, Some(want));
        for empty in [
            "sim: {}\n",
            "sim:\n  tracker:\n",
            "sim: {pin: {}, stick: ~}\n",
        ] {
            let c = CellFile::parse(&format!("name: x\n{empty}"), "c.yaml").expect(empty);
            assert_eq!(c.sim, Some(SimConfig::paper()), "{empty}");
        }
        let c = CellFile::parse(
            "name: x\nsim:\n  tolerances:\n    pin: {grasp_tilt: 0.05}\n",
            "c.yaml",
        )
        .expect("parses");
        let mut want = SimConfig::paper();
        want.tolerances.pin.grasp_tilt = 0.05;
        assert_eq!(c.sim, Some(want), "the other tolerances stay 0");
        // A list is replaced whole.
        let c = CellFile::parse(
            "name: x\nsim: {stick: {holes: [{x: 0.0, y: 0.0}]}}\n",
            "c.yaml",
        )
        .expect("parses");
        assert_eq!(c.sim.expect("sim").stick.holes.len(), 1);
    }

    #[test]
    fn a_misspelt_or_mistyped_sim_field_is_located() {
        let e = err("name: x\nsim:\n  tracker:\n    rate_hx: 50.0\n");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        assert!(
            e.message
                .contains("unknown field `rate_hx` (did you mean `rate_hz`?)"),
            "{e}"
        );
        assert!(
            e.message.contains("`position_jitter`"),
            "lists the fields: {e}"
        );
        let e = err("name: x\nsim:\n  tolerances:\n    pin: {grasp_tlit: 0.05}\n");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        assert!(
            e.message
                .contains("unknown field `grasp_tlit` (did you mean `grasp_tilt`?)"),
            "{e}"
        );
        let e = err("name: x\nsim:\n  gripper:\n    pad_width: 0.02\n  control_perod: 0.001\n");
        assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
        assert!(e.message.contains("did you mean `control_period`"), "{e}");
        let e = err("name: x\nsim:\n  table: {holes: 3}\n");
        assert_eq!(e.location.map(|l| l.0), Some(3), "{e}");
        assert!(e.message.contains("unknown field `holes`"), "{e}");
        let e = err("name: x\nsim:\n  pin:\n    radius: fast\n");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        assert!(e.message.contains("invalid type"), "{e}");
        let e = err("name: x\nsim:\n  pin: {radius: 0.004, radius: 0.005}\n");
        assert!(e.message.contains("duplicate field `radius`"), "{e}");
        let e = err("name: x\nsim:\n  pin: 3\n");
        assert!(e.message.contains("the pin"), "{e}");
    }

    #[test]
    fn bad_tolerances_are_refused_at_the_field() {
        for (text, field, line) in [
            (
                "    holes: {along: -0.001}\n",
                "sim.tolerances.holes.along",
                4,
            ),
            (
                "    pin:\n      grasp_tilt: .nan\n",
                "sim.tolerances.pin.grasp_tilt",
                5,
            ),
            (
                "    stick: {placement_yaw: 2.0}\n",
                "sim.tolerances.stick.placement_yaw",
                4,
            ),
            // The worst case: a pin ⌀8.05 mm in a hole ⌀7.95 mm.
            (
                "    holes: {diameter: 0.00015}\n    pin: {radius: 0.000025}\n",
                "sim.tolerances.holes.diameter",
                4,
            ),
            (
                "    holes: {along: 0.02}\n",
                "sim.tolerances.holes.along",
                4,
            ),
        ] {
            let e = err(&format!("name: x\nsim:\n  tolerances:\n{text}"));
            assert!(e.message.starts_with(field), "{e}");
            assert_eq!(e.location.map(|l| l.0), Some(line), "{e}");
        }
        // A hole 0.75 mm from the stick's end is fine, until a seed may move it 1 mm.
        let near_end = "name: x\nsim:\n  stick: {holes: [{x: 0.1300, y: 0.0}]}\n";
        CellFile::parse(near_end, "c.yaml").expect("fits");
        let e = err(&format!(
            "{near_end}  tolerances: {{holes: {{along: 0.001}}}}\n"
        ));
        assert!(e.message.contains("off the stick's end"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
    }

    #[test]
    fn a_bom_is_accepted() {
        CellFile::parse("\u{feff}name: x\n", "c.yaml").expect("parses");
    }
}
