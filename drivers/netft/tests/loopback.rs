//! The driver against the loopback emulator. Everything is on 127.0.0.1 ephemeral ports; every
//! wait is bounded (a few seconds at most) and every test stops its sensor and emulator.

use driver_api::{
    AxisMask, DeviceError, ForceTorqueSensor, SensorStatus, SharedClock, SimClock, WallClock,
    Wrench,
};
use driver_netft::emulator::{EmulatorBind, EmulatorConfig, EmulatorIdentity, NetFtEmulator};
use driver_netft::{
    Calibration, CalibrationError, CalibrationSetting, CalibrationSource, Command, ForceUnit,
    NetFtConfig, NetFtInfo, NetFtSensor, NetFtStats, RdtStatus, Request, StreamMode, TorqueUnit,
    read_info,
};
use nalgebra::Vector3;
use std::sync::Arc;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(3);

fn wall() -> SharedClock {
    Arc::new(WallClock::new())
}

/// Polls `cond` every millisecond until it holds or `WAIT` passes.
fn eventually(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < WAIT, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn w(f: [f64; 3], t: [f64; 3]) -> Wrench {
    Wrench::new(Vector3::from(f), Vector3::from(t))
}

/// A calibration in imperial units, so a wrong conversion cannot pass by accident.
fn imperial() -> Calibration {
    Calibration {
        counts_per_force: 1_000_000,
        counts_per_torque: 1_000_000,
        force_unit: ForceUnit::Lbf,
        torque_unit: TorqueUnit::LbfIn,
        source: CalibrationSource::Given,
    }
}

fn emulator(cal: Calibration) -> NetFtEmulator {
    NetFtEmulator::with_config(EmulatorConfig {
        calibration: cal,
        ..EmulatorConfig::default()
    })
    .expect("emulator on 127.0.0.1")
}

fn connect(emu: &NetFtEmulator) -> NetFtSensor {
    // Generous staleness where staleness is not under test: a loaded CI machine may pause us.
    let config = NetFtConfig {
        stale_after: Duration::from_millis(500),
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).expect("connect");
    ft.wait_for_record(WAIT).expect("first record");
    ft
}

#[test]
fn calibration_is_read_over_calinfo_with_the_xml_as_fallback() {
    let emu = emulator(imperial());
    let mut config = emu.sensor_config();

    config.calibration = CalibrationSetting::CalInfo;
    let cal = config.read_calibration().unwrap();
    assert_eq!(cal.source, CalibrationSource::CalInfo);
    assert_eq!(
        (cal.counts_per_force, cal.counts_per_torque),
        (1_000_000, 1_000_000)
    );
    assert_eq!(
        (cal.force_unit, cal.torque_unit),
        (ForceUnit::Lbf, TorqueUnit::LbfIn)
    );

    config.calibration = CalibrationSetting::Xml;
    let cal = config.read_calibration().unwrap();
    assert_eq!(cal.source, CalibrationSource::Xml);
    assert_eq!(
        (cal.force_unit, cal.torque_unit),
        (ForceUnit::Lbf, TorqueUnit::LbfIn)
    );
    assert_eq!(emu.tcp_requests(), (1, 1));

    // A box that does not answer READCALINFO: Auto falls back to the XML.
    let quiet = NetFtEmulator::with_config(EmulatorConfig {
        calibration: Calibration::si(2_000_000, 5_000_000),
        serve_calinfo: false,
        ..EmulatorConfig::default()
    })
    .unwrap();
    let cal = quiet.sensor_config().read_calibration().unwrap();
    assert_eq!(cal.source, CalibrationSource::Xml);
    assert_eq!(
        (cal.counts_per_force, cal.counts_per_torque),
        (2_000_000, 5_000_000)
    );

    // Neither: a typed error naming both failures, and `connect` refuses.
    let neither = NetFtEmulator::with_config(EmulatorConfig {
        serve_calinfo: false,
        serve_xml: false,
        ..EmulatorConfig::default()
    })
    .unwrap();
    let err = neither.sensor_config().read_calibration().unwrap_err();
    assert!(matches!(err, CalibrationError::Both { .. }), "{err}");
    assert!(err.to_string().contains("404"), "{err}");
    let err = NetFtSensor::connect(neither.sensor_config(), wall()).unwrap_err();
    assert!(matches!(DeviceError::from(err), DeviceError::Fault(_)));
}

#[test]
fn a_scripted_wrench_arrives_in_newtons() {
    let emu = emulator(imperial());
    let script = w([1.5, -2.0, 10.0], [0.1, -0.2, 0.05]);
    emu.set_wrench(&script);
    // 10 N is 2.248 lbf: 2 248 089 counts at 1e6 counts/lbf.
    assert_eq!(emu.record(1).counts[2], 2_248_089);

    let ft = connect(&emu);
    assert_eq!(ft.calibration().force_unit, ForceUnit::Lbf);
    assert_eq!(
        emu.requests()[0].encode(),
        [0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0],
        "start real-time, infinite"
    );
    let r = ft.read().unwrap();
    assert_eq!(r.status, SensorStatus::Ok);
    let err = (r.wrench.to_vector6() - script.to_vector6()).abs().max();
    assert!(err < 1e-5, "{:?} vs {script:?}", r.wrench);

    // The next script arrives too, and the stamp moves on.
    emu.set_wrench(&w([0.0, 0.0, -20.0], [0.0; 3]));
    eventually("the new wrench", || {
        (ft.read().unwrap().wrench.force.z + 20.0).abs() < 1e-5
    });
    assert!(ft.read().unwrap().stamp > r.stamp);
    let stats = ft.close();
    assert_eq!(
        (stats.malformed, stats.dropped, stats.out_of_order),
        (0, 0, 0)
    );
}

#[test]
fn bias_sends_the_software_bias_command() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.set_wrench(&w([3.0, 0.0, -5.0], [0.0, 0.2, 0.0]));
    let mut ft = connect(&emu);
    assert!((ft.read().unwrap().wrench.force.z + 5.0).abs() < 1e-6);

    ft.bias().unwrap();
    eventually("the biased reading", || {
        ft.read().unwrap().wrench.to_vector6().abs().max() < 1e-6
    });
    assert!(emu.requests().contains(&Request::bias()));
    assert_eq!(emu.bias_counts(), [3_000_000, 0, -5_000_000, 0, 200_000, 0]);

    // Readings are relative to the bias from then on.
    emu.set_wrench(&w([3.0, 0.0, -6.0], [0.0, 0.2, 0.0]));
    eventually("the change", || {
        (ft.read().unwrap().wrench.force.z + 1.0).abs() < 1e-6
    });
    assert!(matches!(ft.clear_bias(), Err(DeviceError::Unsupported(_))));
}

#[test]
fn a_counted_stream_stops_by_itself() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let config = NetFtConfig {
        sample_count: 5,
        stale_after: Duration::from_millis(30),
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).unwrap();
    assert!(ft.wait_for_records(5, WAIT));
    eventually("the stream to end", || !emu.streaming());
    assert_eq!(emu.requests()[0], Request::start_counted(5));
    assert_eq!(emu.sent(), (5, 5));
    eventually("staleness", || {
        ft.read().unwrap().status == SensorStatus::Stale
    });
    let stats = ft.stats();
    assert_eq!((stats.records, stats.dropped), (5, 0));
    assert_eq!(ft.last_record().unwrap().rdt_sequence, 5);
}

#[test]
fn the_saturation_bit_reads_saturated() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.set_wrench(&w([1.0, 0.0, 0.0], [0.0; 3]));
    let ft = connect(&emu);
    assert_eq!(ft.read().unwrap().status, SensorStatus::Ok);

    // The box flags saturation (0x80020000): within the declared range, every axis is suspect.
    emu.set_status(RdtStatus::SATURATED);
    eventually("Saturated", || {
        ft.read().unwrap().status == SensorStatus::Saturated(AxisMask::ALL)
    });
    let r = ft.read().unwrap();
    assert_eq!(
        r.checked(r.stamp, Duration::from_secs(1)),
        Err(DeviceError::Saturated {
            axes: AxisMask::ALL
        })
    );

    // Beyond the declared range (Fz ±100 N) without the bit: that axis, clipped.
    emu.set_status(RdtStatus::HEALTHY);
    emu.set_wrench(&w([1.0, 0.0, -120.0], [0.0; 3]));
    eventually("Saturated(fz)", || {
        ft.read().unwrap().status == SensorStatus::Saturated(AxisMask::FZ)
    });
    assert_eq!(ft.read().unwrap().wrench.force.z, -100.0);

    // The monitor-condition warning is not a fault: the data passes, the word is visible.
    emu.set_wrench(&w([1.0, 0.0, 0.0], [0.0; 3]));
    emu.set_status(RdtStatus::MONITOR_WARNING);
    eventually("the warning", || {
        ft.last_status() == Some(RdtStatus::MONITOR_WARNING)
    });
    assert_eq!(ft.read().unwrap().status, SensorStatus::Ok);
    assert!(ft.stats().monitor_warnings > 0);
}

#[test]
fn a_serious_status_bit_is_a_fault_until_healthy_again() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let ft = connect(&emu);
    emu.set_status(RdtStatus(0x9000_0000)); // error summary + analog board
    eventually("the fault", || ft.read().is_err());
    match ft.read() {
        Err(DeviceError::Fault(msg)) => {
            assert!(msg.contains("0x90000000"), "{msg}");
            assert!(msg.contains("analog board"), "{msg}");
        }
        other => panic!("expected a fault, got {other:?}"),
    }
    emu.set_status(RdtStatus::HEALTHY);
    eventually("recovery", || {
        ft.read().is_ok_and(|r| r.status == SensorStatus::Ok)
    });
}

#[test]
fn malformed_datagrams_are_counted_and_ignored() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.set_wrench(&w([0.0, 0.0, 7.0], [0.0; 3]));
    let ft = connect(&emu);
    emu.send_raw(vec![0xAB; 35]);
    emu.send_raw(vec![0xAB; 37]);
    emu.send_raw(Vec::new());
    emu.send_raw(vec![0xFF; 71]);
    eventually("four malformed datagrams", || ft.stats().malformed == 4);
    let before = ft.stats().records;
    eventually("records after them", || ft.stats().records > before + 10);
    let r = ft.read().unwrap();
    assert_eq!(r.status, SensorStatus::Ok);
    assert!((r.wrench.force.z - 7.0).abs() < 1e-6);
}

#[test]
fn sequence_gaps_are_counted_across_the_wrap() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    // The stream starts three short of 2³² and crosses the wrap: no false losses.
    emu.set_first_sequence(u32::MAX - 2);
    let ft = connect(&emu);
    eventually("the wrap", || {
        ft.last_record()
            .is_some_and(|r| (1..1000).contains(&r.rdt_sequence))
    });
    let s = ft.stats();
    // The first record's number says records 1..2³²−3 of this stream were never seen.
    assert_eq!(s.dropped, u64::from(u32::MAX - 3));
    assert_eq!(s.out_of_order, 0);

    let base = s.dropped;
    emu.drop_datagrams(3);
    eventually("three lost", || ft.stats().dropped == base + 3);
    std::thread::sleep(Duration::from_millis(20));
    let s = ft.stats();
    assert_eq!(
        (s.dropped, s.out_of_order, s.ft_sequence_anomalies),
        (base + 3, 0, 0)
    );
}

#[test]
fn gaps_from_a_fresh_stream() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let ft = connect(&emu);
    emu.drop_datagrams(2);
    eventually("two lost", || ft.stats().dropped == 2);
    emu.drop_datagrams(5);
    eventually("seven lost", || ft.stats().dropped == 7);
}

#[test]
fn buffered_mode_decodes_every_record() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.set_wrench(&w([0.5, 0.0, 0.0], [0.0; 3]));
    let config = NetFtConfig {
        mode: StreamMode::Buffered,
        sample_count: 40,
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).unwrap();
    assert!(ft.wait_for_records(40, WAIT));
    eventually("the stream to end", || !emu.streaming());
    assert_eq!(emu.sent(), (10, 40), "4 records per datagram");
    assert_eq!(emu.requests()[0].command, Command::StartBuffered);
    let s = ft.stats();
    assert_eq!((s.datagrams, s.records, s.dropped), (10, 40, 0));
    assert!((ft.read().unwrap().wrench.force.x - 0.5).abs() < 1e-6);
}

#[test]
fn the_reading_goes_stale_when_the_box_is_silent() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    // The injected clock decides staleness: a simulated clock makes it exact.
    let clock = SimClock::new();
    let config = NetFtConfig {
        stale_after: Duration::from_millis(20),
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, clock.shared()).unwrap();
    ft.wait_for_record(WAIT).unwrap();
    assert_eq!(ft.read().unwrap().status, SensorStatus::Ok);

    emu.set_silent(true);
    std::thread::sleep(Duration::from_millis(50)); // let the last datagrams land
    let stamp = ft.read().unwrap().stamp;
    clock.advance(Duration::from_millis(21));
    let r = ft.read().unwrap();
    assert_eq!(r.status, SensorStatus::Stale);
    assert_eq!(r.stamp, stamp, "the last reading, with its own stamp");

    emu.set_silent(false);
    eventually("fresh data", || {
        ft.read().is_ok_and(|r| r.status == SensorStatus::Ok)
    });
}

#[test]
fn stale_on_the_wall_clock_too() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let config = NetFtConfig {
        stale_after: Duration::from_millis(25),
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).unwrap();
    ft.wait_for_record(WAIT).unwrap();
    emu.set_silent(true);
    eventually("Stale", || ft.read().unwrap().status == SensorStatus::Stale);
}

#[test]
fn an_ignored_start_is_retried() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.ignore_starts(2);
    let config = NetFtConfig {
        start_retry_interval: Duration::from_millis(20),
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).unwrap();
    ft.wait_for_record(WAIT).unwrap();
    assert!(ft.stats().starts_sent >= 3);
    let starts = emu
        .requests()
        .iter()
        .filter(|r| r.command == Command::StartRealTime)
        .count();
    assert!(starts >= 3, "{starts}");
}

#[test]
fn no_record_yet_is_not_connected() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    emu.ignore_starts(u32::MAX);
    let config = NetFtConfig {
        start_retries: 0,
        ..emu.sensor_config()
    };
    let ft = NetFtSensor::connect(config, wall()).unwrap();
    assert_eq!(ft.read(), Err(DeviceError::NotConnected));
    assert_eq!(
        ft.wait_for_record(Duration::from_millis(50)),
        Err(DeviceError::Timeout {
            waited: Duration::from_millis(50)
        })
    );
}

#[test]
fn a_second_client_takes_the_stream_over() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let config = NetFtConfig {
        stale_after: Duration::from_millis(25),
        ..emu.sensor_config()
    };
    let first = NetFtSensor::connect(config.clone(), wall()).unwrap();
    first.wait_for_record(WAIT).unwrap();
    let second = NetFtSensor::connect(config, wall()).unwrap();
    second.wait_for_record(WAIT).unwrap();
    eventually("the first to go stale", || {
        first.read().unwrap().status == SensorStatus::Stale
    });
    // Only the second one receives now.
    let (a, b) = (first.stats().records, second.stats().records);
    eventually("the second to go on", || second.stats().records > b + 10);
    assert_eq!(first.stats().records, a);
    eventually("the second to read Ok", || {
        second.read().unwrap().status == SensorStatus::Ok
    });
}

#[test]
fn dropping_the_sensor_stops_the_stream() {
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let ft = connect(&emu);
    assert!(emu.streaming());
    let t = Instant::now();
    drop(ft);
    assert!(
        t.elapsed() < Duration::from_secs(1),
        "the receiver is joined promptly"
    );
    eventually("the stream to stop", || !emu.streaming());
    assert_eq!(emu.requests().last(), Some(&Request::stop()));
    let (datagrams, _) = emu.sent();
    std::thread::sleep(Duration::from_millis(20));
    assert_eq!(emu.sent().0, datagrams, "nothing is sent after the stop");
}

#[test]
fn the_emulator_honours_the_extended_request() {
    use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
    let emu = emulator(Calibration::si(1_000_000, 1_000_000));
    let commander = UdpSocket::bind("127.0.0.1:0").unwrap();
    let listener = UdpSocket::bind("127.0.0.1:0").unwrap();
    listener
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    let SocketAddr::V4(dest) = listener.local_addr().unwrap() else {
        unreachable!("bound to IPv4")
    };
    let start = Request::start_counted(3).to(SocketAddrV4::new(*dest.ip(), dest.port()));
    assert_eq!(start.encode().len(), 14);
    commander.send_to(&start.encode(), emu.rdt_addr()).unwrap();
    let mut buf = [0u8; 64];
    for seq in 1..=3 {
        let (n, from) = listener.recv_from(&mut buf).unwrap();
        assert_eq!(from, emu.rdt_addr());
        let records = driver_netft::protocol::decode_datagram(&buf[..n]).unwrap();
        assert_eq!(records[0].rdt_sequence, seq);
    }
    eventually("the counted stream to end", || !emu.streaming());
    assert_eq!(emu.requests(), vec![start]);
}

/// Binds the emulator on ports chosen here (not by the kernel at bind time), retrying if another
/// process takes a port between the probe and the bind.
fn emulator_on_fixed_ports() -> (NetFtEmulator, EmulatorBind) {
    use std::net::{Ipv4Addr, TcpListener, UdpSocket};
    for _ in 0..20 {
        let free_udp = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).and_then(|s| s.local_addr());
        let free_tcp = || TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).and_then(|s| s.local_addr());
        let (Ok(rdt), Ok(cal), Ok(http)) = (free_udp, free_tcp(), free_tcp()) else {
            continue;
        };
        let at = EmulatorBind {
            rdt_port: rdt.port(),
            calinfo_port: cal.port(),
            http_port: http.port(),
            ..EmulatorBind::default()
        };
        if let Ok(emu) = NetFtEmulator::bind(at, EmulatorConfig::default()) {
            return (emu, at);
        }
    }
    panic!("no free loopback ports in 20 tries");
}

#[test]
fn the_emulator_serves_the_ports_it_is_given() {
    let (emu, at) = emulator_on_fixed_ports();
    assert_eq!(emu.rdt_addr().port(), at.rdt_port);
    assert_eq!(emu.calinfo_addr().port(), at.calinfo_port);
    assert_eq!(emu.http_addr().port(), at.http_port);
    assert!(emu.rdt_addr().ip().is_loopback());

    // A driver configured by hand from those ports (as a cell file would) streams.
    let config = NetFtConfig {
        rdt_port: at.rdt_port,
        calinfo_port: at.calinfo_port,
        http_port: at.http_port,
        local: "127.0.0.1:0".parse().unwrap(),
        stale_after: Duration::from_millis(500),
        ..NetFtConfig::new("127.0.0.1".parse().unwrap())
    };
    let ft = NetFtSensor::connect(config, wall()).expect("connect on the fixed ports");
    ft.wait_for_record(WAIT).expect("a record");

    // A second emulator on the same ports is refused, not silently moved.
    let clash = NetFtEmulator::bind(at, EmulatorConfig::default());
    assert!(clash.is_err());
    drop(ft);
    drop(emu);
}

#[test]
fn identity_is_read_from_the_emulator() {
    let emu = NetFtEmulator::with_config(EmulatorConfig {
        calibration: imperial(),
        rate_hz: 500.0,
        buffer_size: 2,
        identity: EmulatorIdentity {
            serial_number: "LOT9".into(),
            firmware_version: "2.2.59".into(),
            configuration_name: "wrist <left>".into(),
            calibration_serial: "FT1234".into(),
        },
        ..EmulatorConfig::default()
    })
    .unwrap();
    let info: NetFtInfo = emu.sensor_config().read_info().expect("info");
    assert_eq!(info.serial_number.as_deref(), Some("LOT9"));
    assert_eq!(info.firmware_version.as_deref(), Some("2.2.59"));
    assert_eq!(info.configuration_name.as_deref(), Some("wrist left"));
    assert_eq!(info.calibration_serial.as_deref(), Some("FT1234"));
    assert_eq!(info.configuration_index, Some(0));
    assert_eq!(info.calibration_index, Some(0));
    assert_eq!(info.rdt_rate_hz, Some(500));
    assert_eq!(info.rdt_buffer_size, Some(2));
    assert_eq!(info.rdt_enabled, Some(true));
    assert_eq!(info.status, Some(RdtStatus(0)));
    let cal = info.calibration.expect("calibration");
    assert_eq!(
        (cal.force_unit, cal.torque_unit),
        (ForceUnit::Lbf, TorqueUnit::LbfIn)
    );
    assert_eq!(cal.source, CalibrationSource::Xml);

    // No XML served: an error, not a panic or an empty info.
    let quiet = NetFtEmulator::with_config(EmulatorConfig {
        serve_xml: false,
        ..EmulatorConfig::default()
    })
    .unwrap();
    assert!(matches!(
        quiet.sensor_config().read_info(),
        Err(CalibrationError::Http(_))
    ));
    // Nothing listening: an I/O error within the timeout.
    let http = quiet.http_addr();
    drop(quiet);
    let started = Instant::now();
    assert!(matches!(
        read_info(http, Duration::from_millis(300)),
        Err(CalibrationError::Io { .. })
    ));
    assert!(started.elapsed() < WAIT);
}

#[test]
fn the_stream_rate_is_measured_over_an_interval() {
    let emu = NetFtEmulator::with_config(EmulatorConfig {
        rate_hz: 500.0,
        ..EmulatorConfig::default()
    })
    .unwrap();
    let ft = connect(&emu);
    let rate = ft.measure_rate(Duration::from_millis(400));
    assert!(rate.interval >= Duration::from_millis(400));
    assert_eq!(
        rate.datagrams, rate.records,
        "real-time: one record per datagram"
    );
    // 500 Hz nominal; a loaded machine may lose pace, so only a loose bound.
    assert!(
        (150.0..=650.0).contains(&rate.records_per_second),
        "{rate:?}"
    );

    let before = ft.stats();
    let later = NetFtStats {
        records: before.records + 10,
        ..before.clone()
    };
    let r = later.rate_since(&before, Duration::from_millis(100));
    assert_eq!(r.records, 10);
    assert!((r.records_per_second - 100.0).abs() < 1e-9);
    assert_eq!(
        before.rate_since(&later, Duration::ZERO).records_per_second,
        0.0
    );
}
