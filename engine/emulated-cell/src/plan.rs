//! What the emulated cell serves, and where: one entry per device, read from a cell file's
//! real-device backends (`bcap`, `netft`, `robotiq`, `natnet`) or the fixed port plan of
//! `trees/cells/paper_emulated.yaml` ([`ServePlan::paper_emulated`]).
//!
//! The reader is deliberately narrow: it reads the `devices` section's backend names, their
//! addresses, ports and the few settings an emulator must honour (a given calibration, the slave
//! id), and the `sim` section; everything else in the file is left to `cell-assembly`, whose
//! `CellFile` the caller also parses. It stays separate because it reports every device an
//! emulator cannot serve at once, under the emulators' own rules (loopback only, 127.0.0.1
//! exactly for b-CAP and NatNet), where `CellFile` stops at the first error. Every address must
//! be loopback: anything else is refused before a socket is opened.

use driver_sim::SimConfig;
use serde_yaml_ng::Value;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

/// Defaults of the real devices' protocols: the drivers' own.
pub const BCAP_DEFAULT_PORT: u16 = driver_bcap::protocol::DEFAULT_PORT;
pub const NETFT_DEFAULT_RDT_PORT: u16 = driver_netft::protocol::RDT_PORT;
pub const NETFT_DEFAULT_CALINFO_PORT: u16 = driver_netft::protocol::CALIBRATION_PORT;
pub const NETFT_DEFAULT_HTTP_PORT: u16 = 80;
pub const ROBOTIQ_DEFAULT_SLAVE_ID: u8 = driver_robotiq::protocol::SLAVE_ID;
pub const ROBOTIQ_DEFAULT_BAUD: u32 = driver_robotiq::serial::ROBOTIQ_BAUD;
pub const NATNET_DEFAULT_COMMAND_PORT: u16 = driver_natnet::wire::COMMAND_PORT;
pub const NATNET_DEFAULT_DATA_PORT: u16 = driver_natnet::wire::DATA_PORT;

/// An RC8 over b-CAP/TCP on 127.0.0.1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BcapPlan {
    pub port: u16,
}

/// A Net F/T box: RDT/UDP, READCALINFO/TCP and `netftapi2.xml`/HTTP.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetFtPlan {
    pub ip: IpAddr,
    pub rdt_port: u16,
    pub calinfo_port: u16,
    pub http_port: u16,
    /// Counts per N and per N·m when the cell file gives them (`calibration: given`): the
    /// driver will not ask, so the emulator must count with them. `None`: the emulator's own
    /// (served over READCALINFO and the XML).
    pub given_counts: Option<(u32, u32)>,
}

/// Where a 2F-85 is served.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GripperLink {
    /// RTU frames over TCP (a serial-device server).
    Tcp(SocketAddr),
    /// A new pseudo-terminal (the file's `serial:` path cannot be served; the one to use is
    /// printed).
    Pty { serial: PathBuf, baud: u32 },
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GripperPlan {
    pub link: GripperLink,
    pub slave_id: u8,
}

/// OptiTrack Motive over NatNet/UDP, unicast, on 127.0.0.1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NatNetPlan {
    pub command_port: u16,
    /// Written in the file for the multicast case; in unicast (what is served) frames go out
    /// from the command port and SERVERINFO advertises that.
    pub data_port: u16,
}

/// One arm's devices to serve (`None`: not served; the simulated device still exists).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SidePlan {
    pub arm: Option<BcapPlan>,
    pub ft: Option<NetFtPlan>,
    pub gripper: Option<GripperPlan>,
}

/// Every device the emulated cell serves.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ServePlan {
    pub left: SidePlan,
    pub right: SidePlan,
    pub tracker: Option<NatNetPlan>,
}

/// The port plan of `trees/cells/paper_emulated.yaml` (the two must agree; a test checks it).
/// Below the Linux ephemeral range (32768–60999), so an outgoing connection never holds one.
pub mod ports {
    pub const LEFT_ARM: u16 = 28007;
    pub const RIGHT_ARM: u16 = 28017;
    pub const LEFT_FT_RDT: u16 = 28152;
    pub const LEFT_FT_CALINFO: u16 = 28151;
    pub const LEFT_FT_HTTP: u16 = 28180;
    pub const RIGHT_FT_RDT: u16 = 28252;
    pub const RIGHT_FT_CALINFO: u16 = 28251;
    pub const RIGHT_FT_HTTP: u16 = 28280;
    pub const LEFT_GRIPPER: u16 = 28502;
    pub const RIGHT_GRIPPER: u16 = 28503;
    pub const TRACKER_COMMAND: u16 = 28510;
    pub const TRACKER_DATA: u16 = 28511;
}

const LOCALHOST: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

impl ServePlan {
    /// All nine devices on the fixed ports of `trees/cells/paper_emulated.yaml`.
    pub fn paper_emulated() -> Self {
        use ports::*;
        let side = |arm, rdt, cal, http, gripper| SidePlan {
            arm: Some(BcapPlan { port: arm }),
            ft: Some(NetFtPlan {
                ip: LOCALHOST,
                rdt_port: rdt,
                calinfo_port: cal,
                http_port: http,
                given_counts: None,
            }),
            gripper: Some(GripperPlan {
                link: GripperLink::Tcp(SocketAddr::new(LOCALHOST, gripper)),
                slave_id: ROBOTIQ_DEFAULT_SLAVE_ID,
            }),
        };
        Self {
            left: side(
                LEFT_ARM,
                LEFT_FT_RDT,
                LEFT_FT_CALINFO,
                LEFT_FT_HTTP,
                LEFT_GRIPPER,
            ),
            right: side(
                RIGHT_ARM,
                RIGHT_FT_RDT,
                RIGHT_FT_CALINFO,
                RIGHT_FT_HTTP,
                RIGHT_GRIPPER,
            ),
            tracker: Some(NatNetPlan {
                command_port: TRACKER_COMMAND,
                data_port: TRACKER_DATA,
            }),
        }
    }

    /// The same devices on ephemeral ports (port 0 everywhere): what tests use, so two tests
    /// never fight over a port. The served ports are in [`crate::EmulatedCell::endpoints`].
    pub fn ephemeral() -> Self {
        let mut p = Self::paper_emulated();
        for s in [&mut p.left, &mut p.right] {
            if let Some(a) = &mut s.arm {
                a.port = 0;
            }
            if let Some(f) = &mut s.ft {
                (f.rdt_port, f.calinfo_port, f.http_port) = (0, 0, 0);
            }
            if let Some(g) = &mut s.gripper {
                g.link = GripperLink::Tcp(SocketAddr::new(LOCALHOST, 0));
            }
        }
        if let Some(t) = &mut p.tracker {
            (t.command_port, t.data_port) = (0, 0);
        }
        p
    }

    /// Whether nothing is to be served.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Every gripper served on a pty instead of its `tcp:`/`serial:` setting (`--pty`).
    pub fn with_ptys(mut self) -> Self {
        for s in [&mut self.left, &mut self.right] {
            if let Some(g) = &mut s.gripper
                && let GripperLink::Tcp(_) = g.link
            {
                g.link = GripperLink::Pty {
                    serial: PathBuf::new(),
                    baud: ROBOTIQ_DEFAULT_BAUD,
                };
            }
        }
        self
    }
}

/// What a cell file asks the emulated cell to serve, and its `sim` section.
#[derive(Debug, Clone)]
pub struct FilePlan {
    pub plan: ServePlan,
    /// The file's `sim` section, if it has one.
    pub sim: Option<SimConfig>,
}

/// Reads the real-device backends of a cell file (see the module docs). `pty`: serve a
/// `serial:` gripper on a new pseudo-terminal (else it is an error). Every problem is returned
/// at once, each prefixed with the device's path in the file.
pub fn read_cell_file(text: &str, pty: bool) -> Result<FilePlan, Vec<String>> {
    let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| vec![format!("{e}")])?;
    let mut errors = Vec::new();
    let mut plan = ServePlan::default();
    let devices = doc.get("devices");
    for (role, side) in [("left", &mut plan.left), ("right", &mut plan.right)] {
        let Some(d) = devices.and_then(|d| d.get(role)) else {
            continue;
        };
        let take = |kind: &str, errors: &mut Vec<String>| -> Option<(String, Value)> {
            let path = format!("devices.{role}.{kind}");
            match backend(d.get(kind)) {
                Ok(None) => None,
                Ok(Some((name, settings))) => Some((name, settings)),
                Err(e) => {
                    errors.push(format!("{path}: {e}"));
                    None
                }
            }
        };
        let at = |kind: &str| format!("devices.{role}.{kind}");
        if let Some((name, s)) = take("arm", &mut errors) {
            match name.as_str() {
                "bcap" => match read_bcap(&s) {
                    Ok(p) => side.arm = Some(p),
                    Err(e) => errors.push(format!("{}: {e}", at("arm"))),
                },
                other => errors.push(format!("{}: {}", at("arm"), not_served(other, "bcap"))),
            }
        }
        if let Some((name, s)) = take("ft", &mut errors) {
            match name.as_str() {
                "netft" => match read_netft(&s) {
                    Ok(p) => side.ft = Some(p),
                    Err(e) => errors.push(format!("{}: {e}", at("ft"))),
                },
                other => errors.push(format!("{}: {}", at("ft"), not_served(other, "netft"))),
            }
        }
        if let Some((name, s)) = take("gripper", &mut errors) {
            match name.as_str() {
                "robotiq" => match read_robotiq(&s, pty) {
                    Ok(p) => side.gripper = Some(p),
                    Err(e) => errors.push(format!("{}: {e}", at("gripper"))),
                },
                other => errors.push(format!(
                    "{}: {}",
                    at("gripper"),
                    not_served(other, "robotiq")
                )),
            }
        }
    }
    match backend(devices.and_then(|d| d.get("tracker"))) {
        Ok(None) => {}
        Ok(Some((name, s))) if name == "natnet" => match read_natnet(&s) {
            Ok(p) => plan.tracker = Some(p),
            Err(e) => errors.push(format!("devices.tracker: {e}")),
        },
        Ok(Some((other, _))) => {
            errors.push(format!("devices.tracker: {}", not_served(&other, "natnet")))
        }
        Err(e) => errors.push(format!("devices.tracker: {e}")),
    }
    let sim = match doc.get("sim") {
        None | Some(Value::Null) => None,
        Some(v) => match serde_yaml_ng::from_value::<SimConfig>(v.clone()) {
            Ok(c) => Some(c),
            Err(e) => {
                errors.push(format!("sim: {e}"));
                None
            }
        },
    };
    if errors.is_empty() {
        Ok(FilePlan { plan, sim })
    } else {
        Err(errors)
    }
}

fn not_served(name: &str, expected: &str) -> String {
    format!(
        "the emulated cell cannot serve a `{name}` backend here (it serves `{expected}`, and leaves `sim` and `mock` devices alone)"
    )
}

/// `None` for a device that is not served (absent, `sim`, `mock`); else the backend's name and
/// settings.
fn backend(v: Option<&Value>) -> Result<Option<(String, Value)>, String> {
    match v {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) if s == "sim" || s == "mock" => Ok(None),
        Some(Value::String(s)) => Err(format!("the `{s}` backend needs its settings")),
        Some(Value::Mapping(m)) if m.len() == 1 => {
            let (k, v) = m.iter().next().expect("one entry");
            match k.as_str() {
                Some("sim" | "mock") => Ok(None),
                Some(name) => Ok(Some((name.to_string(), v.clone()))),
                None => Err("a backend's name must be a string".into()),
            }
        }
        Some(Value::Mapping(_)) => Err("a device has one backend".into()),
        Some(_) => Err("expected a backend name or `{name: {settings}}`".into()),
    }
}

const LOOPBACK_ONLY: &str = "the emulated cell serves only loopback addresses";

fn ip(s: &Value, key: &str) -> Result<IpAddr, String> {
    let v = s.get(key).ok_or_else(|| format!("`{key}` is required"))?;
    let text = match v {
        Value::String(t) => t.clone(),
        other => serde_yaml_ng::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_string(),
    };
    let a: IpAddr = if text.eq_ignore_ascii_case("localhost") {
        LOCALHOST
    } else {
        text.parse()
            .map_err(|_| format!("{key}: `{text}` is not an IP address"))?
    };
    if !a.is_loopback() {
        return Err(format!(
            "{key}: {a} is not loopback: {LOOPBACK_ONLY}; put 127.0.0.1 in the cell file"
        ));
    }
    Ok(a)
}

/// The b-CAP and NatNet emulators bind 127.0.0.1 exactly.
fn localhost_only(a: IpAddr, key: &str) -> Result<(), String> {
    if a == LOCALHOST {
        Ok(())
    } else {
        Err(format!(
            "{key}: {a}: this emulator binds 127.0.0.1 only; put 127.0.0.1 in the cell file"
        ))
    }
}

fn port(s: &Value, key: &str, default: u16) -> Result<u16, String> {
    match s.get(key) {
        None => Ok(default),
        Some(v) => v
            .as_u64()
            .and_then(|p| u16::try_from(p).ok())
            .filter(|p| *p != 0)
            .ok_or_else(|| format!("{key}: expected a port in 1..=65535")),
    }
}

fn read_bcap(s: &Value) -> Result<BcapPlan, String> {
    localhost_only(ip(s, "address")?, "address")?;
    Ok(BcapPlan {
        port: port(s, "port", BCAP_DEFAULT_PORT)?,
    })
}

fn read_netft(s: &Value) -> Result<NetFtPlan, String> {
    let given = s.get("calibration").and_then(Value::as_str) == Some("given");
    let count = |key: &str| {
        s.get(key)
            .and_then(Value::as_f64)
            .filter(|c| *c >= 1.0 && *c <= f64::from(u32::MAX))
            .map(|c| c.round() as u32)
            .ok_or_else(|| format!("{key}: with `calibration: given`, a count >= 1 is required"))
    };
    Ok(NetFtPlan {
        ip: ip(s, "address")?,
        rdt_port: port(s, "rdt_port", NETFT_DEFAULT_RDT_PORT)?,
        calinfo_port: port(s, "calinfo_port", NETFT_DEFAULT_CALINFO_PORT)?,
        http_port: port(s, "http_port", NETFT_DEFAULT_HTTP_PORT)?,
        given_counts: if given {
            Some((count("counts_per_force")?, count("counts_per_torque")?))
        } else {
            None
        },
    })
}

fn read_robotiq(s: &Value, pty: bool) -> Result<GripperPlan, String> {
    let slave_id = match s.get("slave_id") {
        None => ROBOTIQ_DEFAULT_SLAVE_ID,
        Some(v) => v
            .as_u64()
            .and_then(|i| u8::try_from(i).ok())
            .filter(|i| (1..=247).contains(i))
            .ok_or("slave_id: expected 1..=247")?,
    };
    let baud = match s.get("baud") {
        None => ROBOTIQ_DEFAULT_BAUD,
        Some(v) => v
            .as_u64()
            .and_then(|b| u32::try_from(b).ok())
            .filter(|b| *b > 0)
            .ok_or("baud: expected a positive number")?,
    };
    let link = match (
        s.get("serial").and_then(Value::as_str),
        s.get("tcp").and_then(Value::as_str),
    ) {
        (_, Some(_)) if pty => GripperLink::Pty {
            serial: PathBuf::new(),
            baud,
        },
        (_, Some(tcp)) => GripperLink::Tcp(loopback_socket(tcp)?),
        (Some(serial), None) if pty => GripperLink::Pty {
            serial: serial.into(),
            baud,
        },
        (Some(serial), None) => {
            return Err(format!(
                "`serial: {serial}` cannot be served at a fixed path; run with --pty and put the \
                 path it prints in the cell file"
            ));
        }
        (None, None) => return Err("neither `serial` nor `tcp` is given".into()),
    };
    Ok(GripperPlan { link, slave_id })
}

fn read_natnet(s: &Value) -> Result<NatNetPlan, String> {
    localhost_only(ip(s, "server")?, "server")?;
    if let Some(t) = s.get("transport").and_then(Value::as_str)
        && t != "unicast"
    {
        return Err(format!(
            "transport: `{t}`: the emulated Motive streams unicast only"
        ));
    }
    Ok(NatNetPlan {
        command_port: port(s, "command_port", NATNET_DEFAULT_COMMAND_PORT)?,
        data_port: port(s, "data_port", NATNET_DEFAULT_DATA_PORT)?,
    })
}

/// `127.0.0.1:PORT`, `[::1]:PORT` or `localhost:PORT`; no name is looked up.
pub fn loopback_socket(a: &str) -> Result<SocketAddr, String> {
    let refuse = || {
        format!(
            "`{a}` is not a loopback address: {LOOPBACK_ONLY}; names other than localhost are not looked up"
        )
    };
    if let Ok(sa) = a.parse::<SocketAddr>() {
        return if sa.ip().is_loopback() && sa.port() != 0 {
            Ok(sa)
        } else if sa.port() == 0 {
            Err(format!("`{a}`: expected a port in 1..=65535"))
        } else {
            Err(refuse())
        };
    }
    match a.rsplit_once(':') {
        Some((host, port)) if host.eq_ignore_ascii_case("localhost") => port
            .parse::<u16>()
            .ok()
            .filter(|p| *p != 0)
            .map(|p| SocketAddr::new(LOCALHOST, p))
            .ok_or_else(|| format!("`{a}`: expected a port in 1..=65535")),
        _ => Err(refuse()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_EMULATED: &str = include_str!("../../../trees/cells/paper_emulated.yaml");

    #[test]
    fn paper_emulated_yaml_is_the_fixed_port_plan() {
        let f = read_cell_file(PAPER_EMULATED, false).expect("reads");
        assert_eq!(f.plan, ServePlan::paper_emulated());
        assert!(f.sim.is_none());
    }

    #[test]
    fn the_fixed_ports_are_distinct_and_outside_the_ephemeral_range() {
        use ports::*;
        let all = [
            LEFT_ARM,
            RIGHT_ARM,
            LEFT_FT_RDT,
            LEFT_FT_CALINFO,
            LEFT_FT_HTTP,
            RIGHT_FT_RDT,
            RIGHT_FT_CALINFO,
            RIGHT_FT_HTTP,
            LEFT_GRIPPER,
            RIGHT_GRIPPER,
            TRACKER_COMMAND,
            TRACKER_DATA,
        ];
        let mut v = all.to_vec();
        v.sort_unstable();
        v.dedup();
        assert_eq!(v.len(), all.len());
        assert!(all.iter().all(|p| (1024..32768).contains(p)));
    }

    #[test]
    fn a_simulated_file_serves_nothing_and_mock_devices_are_left_alone() {
        let f = read_cell_file(
            "name: t\ndevices:\n  left: {arm: sim, gripper: sim, ft: sim}\n  right: {arm: {mock: {}}, ft: mock, gripper: mock}\n  tracker: sim\nsim: {control_period: 0.001}\n",
            false,
        );
        // A partial sim section is an error of the sim section (SimConfig wants every key) or
        // is read: either way the devices serve nothing.
        match f {
            Ok(f) => assert!(f.plan.is_empty()),
            Err(e) => assert!(e.iter().all(|m| m.starts_with("sim:")), "{e:?}"),
        }
        let f = read_cell_file("name: t\n", false).expect("reads");
        assert!(f.plan.is_empty());
    }

    #[test]
    fn addresses_that_are_not_loopback_are_refused_all_at_once() {
        let text = "name: t\ndevices:\n  left:\n    arm: {bcap: {address: 192.168.0.1}}\n    ft: {netft: {address: 10.0.0.1}}\n    gripper: {robotiq: {tcp: \"gripper.lab:1\"}}\n  right:\n    arm: {bcap: {address: 127.0.0.2, port: 5}}\n    ft: netft\n    gripper: {robotiq: {serial: /dev/ttyUSB0}}\n  tracker: {natnet: {server: 192.168.0.10}}\n";
        let e = read_cell_file(text, false).unwrap_err();
        assert_eq!(e.len(), 7, "{e:#?}");
        assert!(e[0].starts_with("devices.left.arm: address: 192.168.0.1 is not loopback"));
        assert!(e[1].starts_with("devices.left.ft: address: 10.0.0.1"));
        assert!(e[2].contains("not looked up"));
        assert!(e[3].contains("binds 127.0.0.1 only"));
        assert!(e[4].contains("needs its settings"));
        assert!(e[5].contains("--pty"));
        assert!(e[6].starts_with("devices.tracker: server: 192.168.0.10"));
    }

    #[test]
    fn defaults_given_counts_and_ptys() {
        let text = "name: t\ndevices:\n  left:\n    arm: {bcap: {address: 127.0.0.1}}\n    ft: {netft: {address: 127.0.0.1, calibration: given, counts_per_force: 10, counts_per_torque: 20}}\n    gripper: {robotiq: {serial: /dev/ttyUSB0, slave_id: 3}}\n  tracker: {natnet: {server: 127.0.0.1}}\n";
        let f = read_cell_file(text, true).expect("reads");
        assert_eq!(f.plan.left.arm, Some(BcapPlan { port: 5007 }));
        let ft = f.plan.left.ft.expect("ft");
        assert_eq!(
            (ft.rdt_port, ft.calinfo_port, ft.http_port),
            (49152, 49151, 80)
        );
        assert_eq!(ft.given_counts, Some((10, 20)));
        let g = f.plan.left.gripper.expect("gripper");
        assert_eq!(g.slave_id, 3);
        assert!(matches!(g.link, GripperLink::Pty { baud: 115_200, .. }));
        assert_eq!(
            f.plan.tracker,
            Some(NatNetPlan {
                command_port: 1510,
                data_port: 1511
            })
        );
        assert_eq!(f.plan.right, SidePlan::default());
    }

    #[test]
    fn loopback_socket_parses_only_loopback() {
        assert!(loopback_socket("127.0.0.1:5").is_ok());
        assert!(loopback_socket("[::1]:5").is_ok());
        assert!(loopback_socket("LOCALHOST:5").is_ok());
        assert!(loopback_socket("127.0.0.1:0").is_err());
        assert!(loopback_socket("0.0.0.0:5").is_err());
        assert!(loopback_socket("192.168.1.1:5").is_err());
        assert!(loopback_socket("example.com:5").is_err());
    }
}
