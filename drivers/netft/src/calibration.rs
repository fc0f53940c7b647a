//! Counts-per-force and counts-per-torque: how raw RDT counts become newtons and newton-metres.
//!
//! Two sources, both read from the box at connect time (the factors are never hard-coded: they
//! differ per transducer and calibration):
//! - TCP 49151 READCALINFO: a 20-byte request (`01` and 19 zeros), a 24-byte big-endian reply
//!   `u16 0x1234, u8 forceUnits, u8 torqueUnits, u32 countsPerForce, u32 countsPerTorque,
//!   u16 scaleFactors[6]`. ATI documents it for the Ethernet Axia / NETrs / Ethernet DAQ;
//!   netft_utils uses it against Net F/T boxes.
//! - `GET /netftapi2.xml` (Net F/T manual §10.3): `cfgcpf`, `cfgcpt` and the unit strings
//!   `scfgfu`, `scfgtu` (or the unit codes `cfgfu`, `cfgtu`).

use crate::protocol::HEADER;
use std::fmt;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// READCALINFO command byte.
pub const READCALINFO: u8 = 1;
/// Length of a calibration-interface request.
pub const CALINFO_REQUEST_LEN: usize = 20;
/// Length of the READCALINFO reply.
pub const CALINFO_REPLY_LEN: usize = 24;

/// A force unit code of the calibration interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceUnit {
    Lbf,
    Newton,
    Klbf,
    KiloNewton,
    /// Kilogram-force.
    Kgf,
    /// Gram-force.
    Gf,
}

/// A torque unit code of the calibration interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueUnit {
    LbfIn,
    LbfFt,
    NewtonMetre,
    NewtonMillimetre,
    KgfCm,
    KiloNewtonMetre,
}

const LBF_N: f64 = 4.448_221_615_260_5;
const G0: f64 = 9.806_65;
const INCH_M: f64 = 0.0254;
const FOOT_M: f64 = 0.3048;

impl ForceUnit {
    /// The unit of READCALINFO code `c` (1 lbf, 2 N, 3 klbf, 4 kN, 5 kg, 6 g).
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => ForceUnit::Lbf,
            2 => ForceUnit::Newton,
            3 => ForceUnit::Klbf,
            4 => ForceUnit::KiloNewton,
            5 => ForceUnit::Kgf,
            6 => ForceUnit::Gf,
            _ => return None,
        })
    }

    pub fn code(self) -> u8 {
        match self {
            ForceUnit::Lbf => 1,
            ForceUnit::Newton => 2,
            ForceUnit::Klbf => 3,
            ForceUnit::KiloNewton => 4,
            ForceUnit::Kgf => 5,
            ForceUnit::Gf => 6,
        }
    }

    /// Newtons in one unit.
    pub fn to_newton(self) -> f64 {
        match self {
            ForceUnit::Lbf => LBF_N,
            ForceUnit::Newton => 1.0,
            ForceUnit::Klbf => 1000.0 * LBF_N,
            ForceUnit::KiloNewton => 1000.0,
            ForceUnit::Kgf => G0,
            ForceUnit::Gf => G0 / 1000.0,
        }
    }

    /// The unit of an XML unit string (`N`, `lbf`, `klbf`, `kN`, `kg`/`kgf`, `g`/`gf`), any case.
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match normalise(s).as_str() {
            "lbf" | "lb" | "lbs" => ForceUnit::Lbf,
            "n" => ForceUnit::Newton,
            "klbf" | "klb" => ForceUnit::Klbf,
            "kn" => ForceUnit::KiloNewton,
            "kg" | "kgf" => ForceUnit::Kgf,
            "g" | "gf" => ForceUnit::Gf,
            _ => return None,
        })
    }
}

impl TorqueUnit {
    /// The unit of READCALINFO code `c` (1 lbf-in, 2 lbf-ft, 3 N·m, 4 N·mm, 5 kgf-cm, 6 kN·m).
    pub fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => TorqueUnit::LbfIn,
            2 => TorqueUnit::LbfFt,
            3 => TorqueUnit::NewtonMetre,
            4 => TorqueUnit::NewtonMillimetre,
            5 => TorqueUnit::KgfCm,
            6 => TorqueUnit::KiloNewtonMetre,
            _ => return None,
        })
    }

    pub fn code(self) -> u8 {
        match self {
            TorqueUnit::LbfIn => 1,
            TorqueUnit::LbfFt => 2,
            TorqueUnit::NewtonMetre => 3,
            TorqueUnit::NewtonMillimetre => 4,
            TorqueUnit::KgfCm => 5,
            TorqueUnit::KiloNewtonMetre => 6,
        }
    }

    /// Newton-metres in one unit.
    pub fn to_newton_metre(self) -> f64 {
        match self {
            TorqueUnit::LbfIn => LBF_N * INCH_M,
            TorqueUnit::LbfFt => LBF_N * FOOT_M,
            TorqueUnit::NewtonMetre => 1.0,
            TorqueUnit::NewtonMillimetre => 0.001,
            TorqueUnit::KgfCm => G0 * 0.01,
            TorqueUnit::KiloNewtonMetre => 1000.0,
        }
    }

    /// The unit of an XML unit string (`Nm`, `N-m`, `Nmm`, `lbf-in`, `lbf-ft`, `kgf-cm`, `kNm`).
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match normalise(s).as_str() {
            "lbfin" | "lbin" | "inlb" | "inlbf" => TorqueUnit::LbfIn,
            "lbfft" | "lbft" | "ftlb" | "ftlbf" => TorqueUnit::LbfFt,
            "nm" => TorqueUnit::NewtonMetre,
            "nmm" => TorqueUnit::NewtonMillimetre,
            "kgfcm" | "kgcm" => TorqueUnit::KgfCm,
            "knm" => TorqueUnit::KiloNewtonMetre,
            _ => return None,
        })
    }
}

/// Lower case, without separators (`-`, `·`, `.`, `*`, spaces).
fn normalise(s: &str) -> String {
    s.chars()
        .filter(|c| !matches!(c, '-' | '·' | '.' | '*' | ' ' | '_' | '⋅'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// Where a calibration came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationSource {
    /// TCP 49151 READCALINFO.
    CalInfo,
    /// HTTP `/netftapi2.xml`.
    Xml,
    /// Given by the caller (e.g. read from a file written at commissioning).
    Given,
}

/// The active calibration's conversion from counts to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Counts per one `force_unit`.
    pub counts_per_force: u32,
    /// Counts per one `torque_unit`.
    pub counts_per_torque: u32,
    pub force_unit: ForceUnit,
    pub torque_unit: TorqueUnit,
    pub source: CalibrationSource,
}

impl Calibration {
    /// A calibration in N and N·m.
    pub fn si(counts_per_force: u32, counts_per_torque: u32) -> Self {
        Self {
            counts_per_force,
            counts_per_torque,
            force_unit: ForceUnit::Newton,
            torque_unit: TorqueUnit::NewtonMetre,
            source: CalibrationSource::Given,
        }
    }

    /// Checks that the factors can divide.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        if self.counts_per_force == 0 || self.counts_per_torque == 0 {
            return Err(CalibrationError::ZeroFactor);
        }
        Ok(())
    }

    /// Newtons per count.
    pub fn newton_per_count(&self) -> f64 {
        self.force_unit.to_newton() / f64::from(self.counts_per_force)
    }

    /// Newton-metres per count.
    pub fn newton_metre_per_count(&self) -> f64 {
        self.torque_unit.to_newton_metre() / f64::from(self.counts_per_torque)
    }

    /// Counts → SI, in the order fx fy fz tx ty tz.
    pub fn to_si(&self, counts: &[i32; 6]) -> [f64; 6] {
        let (f, t) = (self.newton_per_count(), self.newton_metre_per_count());
        std::array::from_fn(|i| f64::from(counts[i]) * if i < 3 { f } else { t })
    }

    /// SI → counts (rounded, saturating at the i32 range), the inverse of [`Self::to_si`].
    pub fn to_counts(&self, si: &[f64; 6]) -> [i32; 6] {
        let (f, t) = (self.newton_per_count(), self.newton_metre_per_count());
        std::array::from_fn(|i| (si[i] / if i < 3 { f } else { t }).round() as i32)
    }

    /// Encodes a READCALINFO reply (scale factors all 1), as the emulator sends it.
    pub fn encode_calinfo(&self) -> [u8; CALINFO_REPLY_LEN] {
        let mut out = [0u8; CALINFO_REPLY_LEN];
        out[0..2].copy_from_slice(&HEADER.to_be_bytes());
        out[2] = self.force_unit.code();
        out[3] = self.torque_unit.code();
        out[4..8].copy_from_slice(&self.counts_per_force.to_be_bytes());
        out[8..12].copy_from_slice(&self.counts_per_torque.to_be_bytes());
        for i in 0..6 {
            out[12 + 2 * i..14 + 2 * i].copy_from_slice(&1u16.to_be_bytes());
        }
        out
    }

    /// Decodes a READCALINFO reply.
    pub fn decode_calinfo(b: &[u8]) -> Result<Self, CalibrationError> {
        if b.len() != CALINFO_REPLY_LEN {
            return Err(CalibrationError::Reply(format!(
                "READCALINFO reply of {} bytes (expected {CALINFO_REPLY_LEN})",
                b.len()
            )));
        }
        let header = u16::from_be_bytes([b[0], b[1]]);
        if header != HEADER {
            return Err(CalibrationError::Reply(format!(
                "READCALINFO reply header {header:#06x} (expected 0x1234)"
            )));
        }
        let cal = Self {
            force_unit: ForceUnit::from_code(b[2])
                .ok_or(CalibrationError::UnknownForceUnit(b[2].to_string()))?,
            torque_unit: TorqueUnit::from_code(b[3])
                .ok_or(CalibrationError::UnknownTorqueUnit(b[3].to_string()))?,
            counts_per_force: crate::protocol::be_u32(b, 4),
            counts_per_torque: crate::protocol::be_u32(b, 8),
            source: CalibrationSource::CalInfo,
        };
        cal.validate()?;
        Ok(cal)
    }

    /// Reads the calibration from the text of `netftapi2.xml`.
    pub fn from_netftapi2_xml(xml: &str) -> Result<Self, CalibrationError> {
        let number = |tag: &'static str| -> Result<u32, CalibrationError> {
            let text = xml_element(xml, tag).ok_or(CalibrationError::MissingElement(tag))?;
            text.parse::<u32>()
                .or_else(|_| text.parse::<f64>().map(|v| v.round() as u32))
                .map_err(|_| CalibrationError::BadNumber {
                    element: tag,
                    text: text.to_string(),
                })
        };
        let force_unit = match xml_element(xml, "scfgfu") {
            Some(s) => {
                ForceUnit::from_name(s).ok_or(CalibrationError::UnknownForceUnit(s.to_string()))?
            }
            None => {
                let code =
                    xml_element(xml, "cfgfu").ok_or(CalibrationError::MissingElement("scfgfu"))?;
                code.parse()
                    .ok()
                    .and_then(ForceUnit::from_code)
                    .ok_or(CalibrationError::UnknownForceUnit(code.to_string()))?
            }
        };
        let torque_unit = match xml_element(xml, "scfgtu") {
            Some(s) => TorqueUnit::from_name(s)
                .ok_or(CalibrationError::UnknownTorqueUnit(s.to_string()))?,
            None => {
                let code =
                    xml_element(xml, "cfgtu").ok_or(CalibrationError::MissingElement("scfgtu"))?;
                code.parse()
                    .ok()
                    .and_then(TorqueUnit::from_code)
                    .ok_or(CalibrationError::UnknownTorqueUnit(code.to_string()))?
            }
        };
        let cal = Self {
            counts_per_force: number("cfgcpf")?,
            counts_per_torque: number("cfgcpt")?,
            force_unit,
            torque_unit,
            source: CalibrationSource::Xml,
        };
        cal.validate()?;
        Ok(cal)
    }

    /// A `netftapi2.xml` document with this calibration (what the emulator serves).
    pub fn to_netftapi2_xml(&self, rdt_rate_hz: u32, rdt_buffer_size: u32) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\r\n<netft>\r\n\
             <cfgcalsel>0</cfgcalsel>\r\n<cfgfu>{}</cfgfu>\r\n<cfgtu>{}</cfgtu>\r\n\
             <scfgfu>{}</scfgfu>\r\n<scfgtu>{}</scfgtu>\r\n\
             <cfgcpf>{}</cfgcpf>\r\n<cfgcpt>{}</cfgcpt>\r\n\
             <comrdtrate>{rdt_rate_hz}</comrdtrate>\r\n<comrdtbsiz>{rdt_buffer_size}</comrdtbsiz>\r\n\
             </netft>\r\n",
            self.force_unit.code(),
            self.torque_unit.code(),
            self.force_unit,
            self.torque_unit,
            self.counts_per_force,
            self.counts_per_torque,
        )
    }
}

impl fmt::Display for ForceUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ForceUnit::Lbf => "lbf",
            ForceUnit::Newton => "N",
            ForceUnit::Klbf => "klbf",
            ForceUnit::KiloNewton => "kN",
            ForceUnit::Kgf => "kgf",
            ForceUnit::Gf => "gf",
        })
    }
}

impl fmt::Display for TorqueUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TorqueUnit::LbfIn => "lbf-in",
            TorqueUnit::LbfFt => "lbf-ft",
            TorqueUnit::NewtonMetre => "Nm",
            TorqueUnit::NewtonMillimetre => "Nmm",
            TorqueUnit::KgfCm => "kgf-cm",
            TorqueUnit::KiloNewtonMetre => "kNm",
        })
    }
}

/// The trimmed text of the first `<tag>…</tag>` element (attributes allowed, no nesting).
///
/// A tolerant scanner rather than an XML parser: the document is flat, the values are numbers
/// and unit names, and an ill-formed neighbour element must not hide the ones we need.
pub fn xml_element<'a>(xml: &'a str, tag: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(at) = xml[from..].find('<') {
        let start = from + at + 1;
        let rest = &xml[start..];
        from = start;
        let Some(after) = rest.strip_prefix(tag) else {
            continue;
        };
        // `<tag>` or `<tag attr=..>`, not `<tagx>`.
        let first = after.chars().next()?;
        if first != '>' && !first.is_whitespace() {
            continue;
        }
        let open_end = after.find('>')?;
        if after[..open_end].ends_with('/') {
            return Some("");
        }
        let body = &after[open_end + 1..];
        let close = body.find(&format!("</{tag}"))?;
        return Some(body[..close].trim());
    }
    None
}

/// Why the calibration could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CalibrationError {
    #[error("cannot reach {what} at {addr}: {err}")]
    Io {
        what: &'static str,
        addr: SocketAddr,
        err: String,
    },
    #[error("{0}")]
    Reply(String),
    #[error("unknown force unit `{0}`")]
    UnknownForceUnit(String),
    #[error("unknown torque unit `{0}`")]
    UnknownTorqueUnit(String),
    #[error("netftapi2.xml has no <{0}> element")]
    MissingElement(&'static str),
    #[error("netftapi2.xml <{element}> is not a number: `{text}`")]
    BadNumber { element: &'static str, text: String },
    #[error("a counts-per-unit factor is zero")]
    ZeroFactor,
    #[error("HTTP {0}")]
    Http(String),
    #[error("READCALINFO failed ({calinfo}); netftapi2.xml failed ({xml})")]
    Both { calinfo: String, xml: String },
}

/// Reads the calibration over TCP 49151 READCALINFO (every step bounded by `timeout`).
pub fn read_calinfo(addr: SocketAddr, timeout: Duration) -> Result<Calibration, CalibrationError> {
    let io = |err: std::io::Error| CalibrationError::Io {
        what: "READCALINFO",
        addr,
        err: err.to_string(),
    };
    let mut stream = TcpStream::connect_timeout(&addr, timeout).map_err(io)?;
    stream.set_read_timeout(Some(timeout)).map_err(io)?;
    stream.set_write_timeout(Some(timeout)).map_err(io)?;
    let mut request = [0u8; CALINFO_REQUEST_LEN];
    request[0] = READCALINFO;
    stream.write_all(&request).map_err(io)?;
    let mut reply = [0u8; CALINFO_REPLY_LEN];
    stream.read_exact(&mut reply).map_err(io)?;
    Calibration::decode_calinfo(&reply)
}

/// Fetches `path` over HTTP/1.0 (every step bounded by `timeout`) and returns the body.
pub fn http_get(
    addr: SocketAddr,
    path: &str,
    timeout: Duration,
) -> Result<String, CalibrationError> {
    let io = |err: std::io::Error| CalibrationError::Io {
        what: "HTTP",
        addr,
        err: err.to_string(),
    };
    let mut stream = TcpStream::connect_timeout(&addr, timeout).map_err(io)?;
    stream.set_read_timeout(Some(timeout)).map_err(io)?;
    stream.set_write_timeout(Some(timeout)).map_err(io)?;
    write!(
        stream,
        "GET {path} HTTP/1.0\r\nHost: {}\r\nConnection: close\r\n\r\n",
        addr.ip()
    )
    .map_err(io)?;
    let mut raw = Vec::new();
    // HTTP/1.0 with `Connection: close`: the body ends when the server closes. Bounded in size.
    stream.take(1 << 20).read_to_end(&mut raw).map_err(io)?;
    let text = String::from_utf8_lossy(&raw);
    let (head, body) = text
        .split_once("\r\n\r\n")
        .or_else(|| text.split_once("\n\n"))
        .ok_or_else(|| CalibrationError::Http("reply without a header/body separator".into()))?;
    let status_line = head.lines().next().unwrap_or_default();
    let code = status_line.split_whitespace().nth(1).unwrap_or_default();
    if code != "200" {
        return Err(CalibrationError::Http(format!(
            "GET {path}: `{status_line}`"
        )));
    }
    Ok(body.to_string())
}

/// Reads the calibration from `GET /netftapi2.xml` at `addr` (normally port 80).
pub fn read_netftapi2_xml(
    addr: SocketAddr,
    timeout: Duration,
) -> Result<Calibration, CalibrationError> {
    Calibration::from_netftapi2_xml(&http_get(addr, "/netftapi2.xml", timeout)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calinfo_reply_round_trips() {
        let cal = Calibration {
            counts_per_force: 1_000_000,
            counts_per_torque: 1_000_000,
            force_unit: ForceUnit::Newton,
            torque_unit: TorqueUnit::NewtonMetre,
            source: CalibrationSource::CalInfo,
        };
        let bytes = cal.encode_calinfo();
        assert_eq!(
            &bytes[..12],
            &[
                0x12, 0x34, 2, 3, 0x00, 0x0F, 0x42, 0x40, 0x00, 0x0F, 0x42, 0x40
            ]
        );
        assert_eq!(Calibration::decode_calinfo(&bytes), Ok(cal));
        assert!(Calibration::decode_calinfo(&bytes[..20]).is_err());
        let mut bad = bytes;
        bad[2] = 9;
        assert_eq!(
            Calibration::decode_calinfo(&bad),
            Err(CalibrationError::UnknownForceUnit("9".into()))
        );
        let mut zero = bytes;
        zero[4..8].copy_from_slice(&[0; 4]);
        assert_eq!(
            Calibration::decode_calinfo(&zero),
            Err(CalibrationError::ZeroFactor)
        );
    }

    #[test]
    fn units_convert_to_si() {
        let cal = Calibration {
            counts_per_force: 1_000,
            counts_per_torque: 100,
            force_unit: ForceUnit::Lbf,
            torque_unit: TorqueUnit::LbfIn,
            source: CalibrationSource::Given,
        };
        let si = cal.to_si(&[1_000, -2_000, 0, 100, 0, -50]);
        assert!((si[0] - 4.448_221_615_260_5).abs() < 1e-12);
        assert!((si[1] + 2.0 * 4.448_221_615_260_5).abs() < 1e-12);
        assert!((si[3] - 0.112_984_829_027_616_7).abs() < 1e-12);
        assert!((si[5] + 0.5 * 0.112_984_829_027_616_7).abs() < 1e-12);
        assert_eq!(cal.to_counts(&si), [1_000, -2_000, 0, 100, 0, -50]);
        assert!((TorqueUnit::NewtonMillimetre.to_newton_metre() - 1e-3).abs() < 1e-15);
        assert!((TorqueUnit::KgfCm.to_newton_metre() - 0.098_066_5).abs() < 1e-12);
        assert!((ForceUnit::Kgf.to_newton() - 9.806_65).abs() < 1e-12);
        for c in 1..=6 {
            assert_eq!(ForceUnit::from_code(c).unwrap().code(), c);
            assert_eq!(TorqueUnit::from_code(c).unwrap().code(), c);
            let f = ForceUnit::from_code(c).unwrap();
            assert_eq!(ForceUnit::from_name(&f.to_string()), Some(f));
            let t = TorqueUnit::from_code(c).unwrap();
            assert_eq!(TorqueUnit::from_name(&t.to_string()), Some(t));
        }
        assert_eq!(TorqueUnit::from_name("N-m"), Some(TorqueUnit::NewtonMetre));
        assert_eq!(TorqueUnit::from_name("N·m"), Some(TorqueUnit::NewtonMetre));
        assert_eq!(ForceUnit::from_code(0), None);
    }

    #[test]
    fn netftapi2_xml_is_read() {
        let xml = "<?xml version=\"1.0\"?><netft><cfgcalsel>0</cfgcalsel>\
                   <scfgfu>lbf</scfgfu><scfgtu>lbf-in</scfgtu>\
                   <cfgcpfx>7</cfgcpfx><cfgcpf> 1000000 </cfgcpf><cfgcpt>1000</cfgcpt></netft>";
        let cal = Calibration::from_netftapi2_xml(xml).unwrap();
        assert_eq!(cal.counts_per_force, 1_000_000);
        assert_eq!(cal.counts_per_torque, 1_000);
        assert_eq!(cal.force_unit, ForceUnit::Lbf);
        assert_eq!(cal.torque_unit, TorqueUnit::LbfIn);
        assert_eq!(cal.source, CalibrationSource::Xml);

        // The unit codes when the strings are missing; the emulator's document round-trips.
        let served = Calibration::si(1_000_000, 2_000_000).to_netftapi2_xml(1000, 1);
        let back = Calibration::from_netftapi2_xml(&served).unwrap();
        assert_eq!(
            (back.counts_per_force, back.counts_per_torque),
            (1_000_000, 2_000_000)
        );
        let codes =
            "<netft><cfgfu>4</cfgfu><cfgtu>6</cfgtu><cfgcpf>10</cfgcpf><cfgcpt>10</cfgcpt></netft>";
        let c = Calibration::from_netftapi2_xml(codes).unwrap();
        assert_eq!(
            (c.force_unit, c.torque_unit),
            (ForceUnit::KiloNewton, TorqueUnit::KiloNewtonMetre)
        );

        assert_eq!(
            Calibration::from_netftapi2_xml("<netft><scfgfu>N</scfgfu></netft>"),
            Err(CalibrationError::MissingElement("scfgtu"))
        );
        assert_eq!(
            Calibration::from_netftapi2_xml(
                "<netft><scfgfu>N</scfgfu><scfgtu>Nm</scfgtu><cfgcpf>x</cfgcpf><cfgcpt>1</cfgcpt></netft>"
            ),
            Err(CalibrationError::BadNumber {
                element: "cfgcpf",
                text: "x".into()
            })
        );
        assert_eq!(
            Calibration::from_netftapi2_xml(
                "<netft><scfgfu>furlong</scfgfu><scfgtu>Nm</scfgtu></netft>"
            ),
            Err(CalibrationError::UnknownForceUnit("furlong".into()))
        );
    }
}
