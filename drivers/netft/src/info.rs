//! What a Net F/T box says about itself in `netftapi2.xml`: serial number, firmware, the active
//! configuration and calibration, the RDT settings.
//!
//! The element names come from a trimmed `netftapi2.xml` of a live box (Gamma SI-330-30,
//! firmware 2.2.59) kept in a public test suite, and from ATI's Net F/T demo (`setcfgsel`,
//! `cfgnam`, `cfgcalsel`, `cfgmr`); protocols.md §1 lists only the calibration elements. They are
//! not checked against the Net F/T manual's table, so every field is optional: an element a
//! firmware does not serve reads as `None`.
//!
//! The document is untrusted input: nothing here panics on a missing, empty, truncated or
//! ill-formed element, and a value that does not parse reads as `None`.

use crate::calibration::{Calibration, CalibrationError, http_get, xml_element};
use crate::protocol::RdtStatus;
use std::net::SocketAddr;
use std::time::Duration;

/// The longest text kept from one element: a hostile box cannot make us hold megabytes per field.
const MAX_TEXT: usize = 256;

/// The identity and settings of a Net F/T box, from `GET /netftapi2.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct NetFtInfo {
    /// Serial number of the box's digital board (`mfgdigsn`, e.g. `LOT2821`).
    pub serial_number: Option<String>,
    /// Firmware version (`mfgdigver`, e.g. `2.2.59`).
    pub firmware_version: Option<String>,
    /// The active configuration's index (`setcfgsel`, 0–15).
    pub configuration_index: Option<u32>,
    /// The active configuration's name (`cfgnam`; the box says `empty` for an unnamed one).
    pub configuration_name: Option<String>,
    /// The calibration the active configuration uses (`cfgcalsel`).
    pub calibration_index: Option<u32>,
    /// The transducer's calibration serial number (`cfgcalsn`, e.g. `FT27462`).
    pub calibration_serial: Option<String>,
    /// Counts-per-unit and units (`cfgcpf`, `cfgcpt`, `scfgfu`/`cfgfu`, `scfgtu`/`cfgtu`), or why
    /// they could not be read.
    pub calibration: Result<Calibration, CalibrationError>,
    /// The rated range per axis, Fx Fy Fz Tx Ty Tz in the calibration's units (`cfgmr`).
    pub rated_range: Option<[f64; 6]>,
    /// The RDT output rate set on the box, Hz (`comrdtrate`).
    pub rdt_rate_hz: Option<u32>,
    /// Records per datagram in buffered mode (`comrdtbsiz`).
    pub rdt_buffer_size: Option<u32>,
    /// Whether RDT is enabled (`comrdte`: `Enabled`/`Disabled`, or 1/0).
    pub rdt_enabled: Option<bool>,
    /// The internal sample rate, Hz (`runrate`, 7000 on a Net F/T).
    pub internal_rate_hz: Option<u32>,
    /// The system status word (`runstat`, hex), with the same bits as the RDT status.
    pub status: Option<RdtStatus>,
    /// The low-pass filter setting code (`setuserfilter`; 0 = none).
    pub filter_code: Option<u32>,
    /// The Ethernet hardware address (`nethwaddr`).
    pub mac_address: Option<String>,
}

impl NetFtInfo {
    /// Reads what the document carries. Never fails: each missing or unparsable element is `None`
    /// (the calibration carries its own error).
    pub fn from_netftapi2_xml(xml: &str) -> Self {
        Self {
            serial_number: text(xml, "mfgdigsn"),
            firmware_version: text(xml, "mfgdigver"),
            configuration_index: number(xml, "setcfgsel"),
            configuration_name: text(xml, "cfgnam"),
            calibration_index: number(xml, "cfgcalsel"),
            calibration_serial: text(xml, "cfgcalsn"),
            calibration: Calibration::from_netftapi2_xml(xml),
            rated_range: six_numbers(xml, "cfgmr"),
            rdt_rate_hz: number(xml, "comrdtrate"),
            rdt_buffer_size: number(xml, "comrdtbsiz"),
            rdt_enabled: text(xml, "comrdte").and_then(|t| flag(&t)),
            internal_rate_hz: number(xml, "runrate"),
            status: text(xml, "runstat")
                .and_then(|t| hex_u32(&t))
                .map(RdtStatus),
            filter_code: number(xml, "setuserfilter"),
            mac_address: text(xml, "nethwaddr"),
        }
    }
}

/// Fetches `/netftapi2.xml` from `http` (the box's address, normally port 80; every step bounded
/// by `timeout`) and reads it. Fails only when the document cannot be fetched (connect, timeout,
/// a non-200 reply); a document missing elements gives `None`s.
pub fn read_info(http: SocketAddr, timeout: Duration) -> Result<NetFtInfo, CalibrationError> {
    let xml = http_get(http, "/netftapi2.xml", timeout)?;
    Ok(NetFtInfo::from_netftapi2_xml(&xml))
}

/// The element's trimmed text, `None` when missing or empty, cut to `MAX_TEXT` characters.
fn text(xml: &str, tag: &str) -> Option<String> {
    let t = xml_element(xml, tag)?;
    (!t.is_empty()).then(|| t.chars().take(MAX_TEXT).collect())
}

fn number(xml: &str, tag: &str) -> Option<u32> {
    xml_element(xml, tag)?.parse().ok()
}

/// `a;b;c;d;e;f` as six numbers; anything else (five values, a word) is `None`.
fn six_numbers(xml: &str, tag: &str) -> Option<[f64; 6]> {
    let t = xml_element(xml, tag)?;
    let values: Vec<f64> = t
        .split(';')
        .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()?;
    values.try_into().ok()
}

fn flag(t: &str) -> Option<bool> {
    match t.to_ascii_lowercase().as_str() {
        "enabled" | "1" | "true" => Some(true),
        "disabled" | "0" | "false" => Some(false),
        _ => None,
    }
}

/// `0x80010000` or `80010000`.
fn hex_u32(t: &str) -> Option<u32> {
    let digits = t
        .strip_prefix("0x")
        .or_else(|| t.strip_prefix("0X"))
        .unwrap_or(t);
    u32::from_str_radix(digits, 16).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{ForceUnit, TorqueUnit};

    /// Shaped like the trimmed live document the element names come from.
    const LIVE: &str = "<?xml version=\"1.0\"?><netft>\
        <runstat>0x00000000</runstat><runrate>7000</runrate>\
        <cfgnam>empty</cfgnam><cfgcalsel>0</cfgcalsel><cfgcalsn>FT27462</cfgcalsn>\
        <scfgfu>N</scfgfu><scfgtu>Nm</scfgtu>\
        <cfgcpf>1000000</cfgcpf><cfgcpt>1000000</cfgcpt>\
        <cfgmr>330;330;990;30;30;30</cfgmr><setcfgsel>0</setcfgsel>\
        <setuserfilter>0</setuserfilter><nethwaddr>00:16:BD:00:23:56</nethwaddr>\
        <comrdte>Enabled</comrdte><comrdtrate>100</comrdtrate><comrdtbsiz>1</comrdtbsiz>\
        <mfgdigsn>LOT2821</mfgdigsn><mfgdigver>2.2.59</mfgdigver></netft>";

    #[test]
    fn a_live_document_is_read_whole() {
        let info = NetFtInfo::from_netftapi2_xml(LIVE);
        assert_eq!(info.serial_number.as_deref(), Some("LOT2821"));
        assert_eq!(info.firmware_version.as_deref(), Some("2.2.59"));
        assert_eq!(info.configuration_index, Some(0));
        assert_eq!(info.configuration_name.as_deref(), Some("empty"));
        assert_eq!(info.calibration_index, Some(0));
        assert_eq!(info.calibration_serial.as_deref(), Some("FT27462"));
        let cal = info.calibration.as_ref().expect("calibration");
        assert_eq!(
            (cal.counts_per_force, cal.counts_per_torque),
            (1_000_000, 1_000_000)
        );
        assert_eq!(
            (cal.force_unit, cal.torque_unit),
            (ForceUnit::Newton, TorqueUnit::NewtonMetre)
        );
        assert_eq!(
            info.rated_range,
            Some([330.0, 330.0, 990.0, 30.0, 30.0, 30.0])
        );
        assert_eq!(info.rdt_rate_hz, Some(100));
        assert_eq!(info.rdt_buffer_size, Some(1));
        assert_eq!(info.rdt_enabled, Some(true));
        assert_eq!(info.internal_rate_hz, Some(7000));
        assert_eq!(info.status, Some(RdtStatus(0)));
        assert_eq!(info.filter_code, Some(0));
        assert_eq!(info.mac_address.as_deref(), Some("00:16:BD:00:23:56"));
    }

    #[test]
    fn bad_documents_give_nones_not_panics() {
        let empty = NetFtInfo::from_netftapi2_xml("");
        assert_eq!(empty.serial_number, None);
        assert_eq!(empty.rdt_rate_hz, None);
        assert!(empty.calibration.is_err());

        // Cut at every byte: whatever survives parses, nothing panics.
        for cut in 0..=LIVE.len() {
            if LIVE.is_char_boundary(cut) {
                let _ = NetFtInfo::from_netftapi2_xml(&LIVE[..cut]);
            }
        }
        let cut = &LIVE[..LIVE.find("<mfgdigver>").unwrap() + "<mfgdigver>2.2".len()];
        let info = NetFtInfo::from_netftapi2_xml(cut);
        assert_eq!(info.serial_number.as_deref(), Some("LOT2821"));
        assert_eq!(info.firmware_version, None, "unclosed element");

        let garbage = "<netft><comrdtrate>fast</comrdtrate><cfgmr>1;2;x;4;5;6</cfgmr>\
                       <cfgmr2>1</cfgmr2><runstat>0xZZ</runstat><comrdte>maybe</comrdte>\
                       <mfgdigsn></mfgdigsn><setcfgsel>-1</setcfgsel><comrdtbsiz>99999999999\
                       </comrdtbsiz><cfgnam/><mfgdigver  attr='1'>9.9</mfgdigver><<<>>></netft";
        let g = NetFtInfo::from_netftapi2_xml(garbage);
        assert_eq!(g.rdt_rate_hz, None);
        assert_eq!(g.rated_range, None);
        assert_eq!(g.status, None);
        assert_eq!(g.rdt_enabled, None);
        assert_eq!(g.serial_number, None);
        assert_eq!(g.configuration_index, None);
        assert_eq!(g.rdt_buffer_size, None);
        assert_eq!(g.configuration_name, None);
        assert_eq!(g.firmware_version.as_deref(), Some("9.9"));

        let huge = format!("<mfgdigsn>{}</mfgdigsn>", "x".repeat(100_000));
        assert_eq!(
            NetFtInfo::from_netftapi2_xml(&huge)
                .serial_number
                .map(|s| s.len()),
            Some(MAX_TEXT)
        );
        let multibyte = "<mfgdigsn>µ</mfgdigsn><cfgmr>1;2;3;4;5</cfgmr><runstat>80010000</runstat>";
        let m = NetFtInfo::from_netftapi2_xml(multibyte);
        assert_eq!(m.serial_number.as_deref(), Some("µ"));
        assert_eq!(m.rated_range, None, "five values");
        assert_eq!(m.status, Some(RdtStatus(0x8001_0000)));
    }
}
