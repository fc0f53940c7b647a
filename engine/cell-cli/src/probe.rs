//! `bt-cell probe`: connect to each real device of a cell through its driver, print what it says
//! about itself and the rate it answers at. Nothing is commanded: the gripper is not activated,
//! the sensor is not biased.

use crate::devices::{Backend, devices};
use cell_assembly::backends::netft::{NetFtCalibration, NetFtMode, NetFtSettings};
use cell_assembly::backends::robotiq::RobotiqSettings;
use cell_assembly::backends::{bcap::BcapSettings, natnet::NatNetSettings};
use driver_api::{ObjectDetection, SharedClock, WallClock};
use driver_netft::{CalibrationSource, NetFtInfo, NetFtSensor};
use driver_robotiq::registers::ActivationStatus;
use driver_robotiq::serial::SerialTransport;
use driver_robotiq::{RobotiqGripper, TcpTransport, Transport};
use std::net::{IpAddr, Ipv6Addr, SocketAddr};
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

pub fn run(path: &Path, seconds: f64) -> anyhow::Result<ExitCode> {
    let cell = crate::load(path)?;
    let interval = Duration::from_secs_f64(seconds);
    out!("{}: {}", path.display(), clean(&cell.name));
    let mut real = 0usize;
    let mut failed: Vec<(String, String)> = Vec::new();
    for d in devices(&cell) {
        let p = d.path();
        let result = match d.backend {
            Backend::Sim => {
                out!("{p}: simulated (driver-sim), nothing to probe");
                continue;
            }
            Backend::Mock => {
                out!("{p}: mock (driver-mock), nothing to probe");
                continue;
            }
            Backend::Netft(s) => probe_netft(&p, s, interval),
            Backend::Robotiq(s) => probe_robotiq(&p, s, interval),
            Backend::Bcap(s) => probe_bcap(&p, s),
            Backend::Natnet(s) => probe_natnet(&p, s, interval),
        };
        real += 1;
        if let Err(e) = result {
            out!("{p}: DID NOT ANSWER: {e}");
            failed.push((p, e));
        }
    }
    if real == 0 {
        out!("no real device in this cell: nothing to probe");
        return Ok(ExitCode::SUCCESS);
    }
    if failed.is_empty() {
        out!("every real device answered ({real})");
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("{} of {real} real devices did not answer:", failed.len());
        for (p, e) in &failed {
            eprintln!("  {p}: {e}");
        }
        Ok(ExitCode::from(1))
    }
}

fn clock() -> SharedClock {
    Arc::new(WallClock::new())
}

/// Text from a device or a file, safe to print: control characters (terminal escapes) become `?`.
fn clean(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

fn or_unknown<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref()
        .map_or_else(|| "(not reported)".to_string(), |v| clean(&v.to_string()))
}

fn ms(d: Duration) -> String {
    format!("{:.0} ms", d.as_secs_f64() * 1000.0)
}

fn probe_netft(p: &str, s: &NetFtSettings, interval: Duration) -> Result<(), String> {
    let mut config = s.config();
    let ip = config.address;
    // The driver's default local socket is IPv4 (0.0.0.0:0), which cannot reach an IPv6 box.
    if ip.is_ipv6() {
        config.local = SocketAddr::new(IpAddr::V6(Ipv6Addr::UNSPECIFIED), 0);
    }
    out!(
        "{p}: ATI Net F/T at {ip} (RDT udp {}, READCALINFO tcp {}, netftapi2.xml http {})",
        config.rdt_port,
        config.calinfo_port,
        config.http_port
    );
    // The identity comes from the web page; a box that streams without it is still a box, so a
    // failure here is reported and the stream is tried all the same.
    match config.read_info() {
        Ok(info) => print_netft_info(&info),
        Err(e) => out!(
            "  identity: cannot read netftapi2.xml: {}",
            clean(&e.to_string())
        ),
    }
    let setting = match s.calibration {
        NetFtCalibration::Auto => "auto: READCALINFO, then netftapi2.xml",
        NetFtCalibration::Calinfo => "calinfo",
        NetFtCalibration::Xml => "xml",
        NetFtCalibration::Given => "given in the cell file",
    };
    let sensor = NetFtSensor::connect(config.clone(), clock()).map_err(|e| e.to_string())?;
    let cal = sensor.calibration();
    let source = match cal.source {
        CalibrationSource::CalInfo => format!("READCALINFO on tcp {}", config.calinfo_port),
        CalibrationSource::Xml => format!("netftapi2.xml on http {}", config.http_port),
        CalibrationSource::Given => "the cell file".to_string(),
    };
    out!(
        "  calibration in use: {} counts per {}, {} counts per {} (from {source}; setting: {setting})",
        cal.counts_per_force,
        cal.force_unit,
        cal.counts_per_torque,
        cal.torque_unit
    );
    let mode = match s.mode {
        NetFtMode::Realtime => "real-time, one record per datagram",
        NetFtMode::Buffered => "buffered",
    };
    if let Err(e) = sensor.wait_for_record(config.io_timeout) {
        let stats = sensor.close();
        return Err(format!(
            "no RDT record within {} of the start command (sent {} times, {} receive errors): {e}",
            ms(config.io_timeout),
            stats.starts_sent,
            stats.receive_errors
        ));
    }
    let rate = sensor.measure_rate(interval);
    let status = sensor.last_status();
    // What it reads now (the box's software bias, if any, is in it; the host's is not).
    let reading = driver_api::ForceTorqueSensor::read(&sensor);
    // `close` sends the stop command and joins the receiver: the box stops streaming to us.
    let stats = sensor.close();
    out!(
        "  stream ({mode}): {:.1} records/s measured over {:.2} s ({} records in {} datagrams, \
         {} dropped); since the start: {} out of order, {} malformed, {} monitor warnings; \
         last status {}; stream stopped",
        rate.records_per_second,
        rate.interval.as_secs_f64(),
        rate.records,
        rate.datagrams,
        rate.dropped,
        stats.out_of_order,
        stats.malformed,
        stats.monitor_warnings,
        or_unknown(&status)
    );
    match reading {
        Ok(r) => out!(
            "  reading: force [{:.3} {:.3} {:.3}] N, torque [{:.4} {:.4} {:.4}] N·m ({:?})",
            r.wrench.force.x,
            r.wrench.force.y,
            r.wrench.force.z,
            r.wrench.torque.x,
            r.wrench.torque.y,
            r.wrench.torque.z,
            r.status
        ),
        Err(e) => out!("  reading: {e}"),
    }
    if rate.records == 0 {
        return Err(format!(
            "the stream stopped: no record in {:.2} s after the first",
            rate.interval.as_secs_f64()
        ));
    }
    Ok(())
}

fn print_netft_info(i: &NetFtInfo) {
    out!(
        "  serial number {}, firmware {}",
        or_unknown(&i.serial_number),
        or_unknown(&i.firmware_version)
    );
    out!(
        "  configuration {} `{}`, calibration {} `{}`",
        or_unknown(&i.configuration_index),
        or_unknown(&i.configuration_name),
        or_unknown(&i.calibration_index),
        or_unknown(&i.calibration_serial)
    );
    match &i.calibration {
        Ok(c) => out!(
            "  netftapi2.xml calibration: {} counts per {}, {} counts per {}",
            c.counts_per_force,
            c.force_unit,
            c.counts_per_torque,
            c.torque_unit
        ),
        Err(e) => out!("  netftapi2.xml calibration: {}", clean(&e.to_string())),
    }
    if let Some(r) = i.rated_range {
        out!(
            "  rated range: Fx Fy Fz {} {} {}, Tx Ty Tz {} {} {} (calibration units)",
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5]
        );
    }
    let enabled = match i.rdt_enabled {
        Some(true) => "enabled",
        Some(false) => "DISABLED",
        None => "(not reported)",
    };
    out!(
        "  RDT configured: {} Hz, {} records per buffered datagram, {enabled}; internal rate {} Hz; system status {}",
        or_unknown(&i.rdt_rate_hz),
        or_unknown(&i.rdt_buffer_size),
        or_unknown(&i.internal_rate_hz),
        or_unknown(&i.status)
    );
}

fn probe_robotiq(p: &str, s: &RobotiqSettings, interval: Duration) -> Result<(), String> {
    let config = s.config();
    out!(
        "{p}: Robotiq 2F-85 on {} (Modbus RTU, slave id {})",
        clean(&s.endpoint()),
        s.slave_id
    );
    let transport: Box<dyn Transport> = match (&s.serial, &s.tcp) {
        (Some(path), _) => Box::new(
            SerialTransport::open(path, s.baud)
                .map_err(|e| format!("cannot open {}: {e}", path.display()))?,
        ),
        (None, Some(addr)) => Box::new(
            TcpTransport::connect_to(addr.as_str(), config.connect_timeout)
                .map_err(|e| format!("cannot connect to {addr}: {e}"))?,
        ),
        // `validate` refuses this when the file is parsed.
        (None, None) => return Err("neither `serial` nor `tcp` is given".into()),
    };
    let connect_timeout = config.connect_timeout;
    let calibration = config.calibration;
    // Connecting only reads the status block; activation (which moves the fingers) is not run.
    let gripper = RobotiqGripper::connect(transport, config, clock())
        .map_err(|e| format!("no status reply within {}: {e}", ms(connect_timeout)))?;
    let info = gripper.info(interval);
    let stats = gripper.close();
    out!(
        "  the 2F-85 reports no firmware version or serial number over Modbus (its register map has none)"
    );
    out!(
        "  slave id {} answered; registers: action request 0x{:04X}, status 0x{:04X}",
        info.slave_id,
        info.output_base,
        info.input_base
    );
    match info.status {
        Some(st) => {
            let activation = match st.activation {
                ActivationStatus::Reset => "in reset, not activated",
                ActivationStatus::Activating => "activation in progress",
                ActivationStatus::Unused => "2 (a value the 2F-85 does not use)",
                ActivationStatus::Activated => "activation complete",
            };
            let object = match st.object {
                ObjectDetection::Moving => "moving to the target, or no motion requested",
                ObjectDetection::ContactWhileOpening => "stopped on an object while opening",
                ObjectDetection::ContactWhileClosing => "stopped on an object while closing",
                ObjectDetection::AtTargetNoObject => "at the target, no object",
            };
            out!(
                "  status: gACT {} gSTA {} ({activation}); gGTO {}; gOBJ ({object}); \
                 gPR {}, gPO {} ({:.1} mm), gCU {} (~{:.0} mA)",
                u8::from(st.activated),
                st.activation.to_bits(),
                u8::from(st.go_to),
                st.position_echo,
                st.position,
                calibration.count_to_width(st.position) * 1000.0,
                st.current,
                st.current_amps() * 1000.0
            );
            match info.fault {
                None => out!(
                    "  fault: none (gFLT 0x{:02X}, kFLT 0x{:X})",
                    st.fault,
                    st.controller_fault
                ),
                Some(f) => out!(
                    "  fault: {f} (gFLT 0x{:02X}, kFLT 0x{:X})",
                    st.fault,
                    st.controller_fault
                ),
            }
            if !st.is_activated() {
                out!("  not activated: probe does not activate (activation moves the fingers)");
            }
        }
        None => out!("  status: no good status read"),
    }
    out!(
        "  status polls: {:.1}/s measured over {:.2} s ({} good of {} reads, {} failed); since connect: {} timeouts, {} CRC errors, {} exceptions{}",
        info.status_rate_hz,
        info.interval.as_secs_f64(),
        info.statuses,
        info.polls,
        info.errors,
        stats.timeouts,
        stats.crc_errors,
        stats.exceptions,
        info.last_error
            .as_ref()
            .map(|e| format!("; last error: {e}"))
            .unwrap_or_default()
    );
    if info.statuses == 0 {
        return Err(format!(
            "the gripper stopped answering: no good status in {:.2} s",
            info.interval.as_secs_f64()
        ));
    }
    Ok(())
}

/// An RC8 over b-CAP, read only: Service_Start, Controller_Connect, the robot names, then
/// Disconnect and Service_Stop. It never takes the arm or turns the motor on, so nothing moves.
fn probe_bcap(p: &str, s: &BcapSettings) -> Result<(), String> {
    let config = s.config();
    out!(
        "{p}: Denso RC8 at {}:{} (b-CAP over {:?})",
        s.address,
        s.port,
        s.transport
    );
    let client_config = driver_bcap::ClientConfig {
        transport: config.transport,
        connect_timeout: config.connect_timeout,
        call_timeout: config.call_timeout,
        executing_timeout: config.call_timeout,
        udp_retries: config.udp_retries,
    };
    let mut c = driver_bcap::BcapClient::connect(config.peer(), client_config)
        .map_err(|e| format!("cannot connect: {e}"))?;
    c.service_start("")
        .map_err(|e| format!("Service_Start: {e}"))?;
    let result = (|| {
        let h = c
            .controller_connect("", &config.provider, &config.machine, "")
            .map_err(|e| format!("Controller_Connect ({}): {e}", config.provider))?;
        let names = c.controller_get_robot_names(h);
        let _ = c.controller_disconnect(h);
        let names = names.map_err(|e| format!("GetRobotNames: {e}"))?;
        out!(
            "  provider {}, robots: {}",
            clean(&config.provider),
            clean(&names.join(", "))
        );
        if !names.iter().any(|n| n == &s.robot_name) {
            return Err(format!(
                "the controller has no robot `{}` (it has: {})",
                s.robot_name,
                names.join(", ")
            ));
        }
        out!("  read only: the arm was not taken and the motor not turned on");
        Ok(())
    })();
    let _ = c.service_stop();
    result
}

/// Motive over NatNet: the server's identity, the rigid bodies, and the frame rate measured.
fn probe_natnet(p: &str, s: &NatNetSettings, interval: Duration) -> Result<(), String> {
    out!(
        "{p}: NatNet server {} (command port {}, data port {})",
        s.server,
        s.command_port,
        s.data_port
    );
    let t =
        driver_natnet::NatNetTracker::connect(s.config(), clock()).map_err(|e| e.to_string())?;
    let start = t.stats();
    std::thread::sleep(interval);
    let info = t.info();
    let frames = t.stats().frames.saturating_sub(start.frames);
    out!(
        "  {} {:?}, NatNet {:?} (layout {:?})",
        clean(&info.app_name),
        info.app_version,
        info.natnet_version,
        info.layout
    );
    let bodies: Vec<String> = info
        .bodies
        .iter()
        .map(|(n, id)| format!("{} (id {id})", clean(n)))
        .collect();
    out!(
        "  rigid bodies: {}",
        if bodies.is_empty() {
            "none".into()
        } else {
            bodies.join(", ")
        }
    );
    out!(
        "  frames: {:.1}/s measured over {:.2} s",
        frames as f64 / interval.as_secs_f64(),
        interval.as_secs_f64()
    );
    let _ = t.close();
    if frames == 0 {
        return Err("no frames arrived".into());
    }
    Ok(())
}
