//! The RDT (Raw Data Transfer) wire format of the ATI Net F/T: requests, records and status words.
//!
//! Everything is big-endian. Requests are 8 bytes (`header 0x1234, command, sample_count`), or
//! 14 bytes in the extended form (the command's high bit set, followed by a destination IPv4
//! address and UDP port). Replies are datagrams of one or more 36-byte records.
//!
//! Source: Net F/T manual 9620-05-NET FT-11 §10.1–10.2, as summarised in the project's
//! `protocols.md` §1.

use std::fmt;
use std::net::{Ipv4Addr, SocketAddrV4};

/// The UDP port of the RDT interface.
pub const RDT_PORT: u16 = 49152;
/// The TCP port of the calibration interface (READCALINFO).
pub const CALIBRATION_PORT: u16 = 49151;
/// The first two bytes of every request and of the READCALINFO reply.
pub const HEADER: u16 = 0x1234;
/// Length of one RDT record.
pub const RECORD_LEN: usize = 36;
/// Length of a plain request.
pub const REQUEST_LEN: usize = 8;
/// Length of an extended request (with a destination address).
pub const EXTENDED_REQUEST_LEN: usize = 14;
/// The bit that marks an extended command.
const EXTENDED_BIT: u16 = 0x8000;

/// An RDT command code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Command {
    /// 0x0000: stop streaming. No reply.
    Stop,
    /// 0x0002: start high-speed real-time streaming, one record per datagram.
    StartRealTime,
    /// 0x0003: start high-speed buffered streaming, several records per datagram.
    StartBuffered,
    /// 0x0004: start multi-unit (synchronised) streaming.
    StartMultiUnit,
    /// 0x0041: reset the threshold latch. No reply.
    ResetThresholdLatch,
    /// 0x0042: set the software bias to the current reading. No reply.
    SetSoftwareBias,
    /// Any other code, kept as sent.
    Other(u16),
}

impl Command {
    /// The 15-bit command code (without the extended bit).
    pub const fn code(self) -> u16 {
        match self {
            Command::Stop => 0x0000,
            Command::StartRealTime => 0x0002,
            Command::StartBuffered => 0x0003,
            Command::StartMultiUnit => 0x0004,
            Command::ResetThresholdLatch => 0x0041,
            Command::SetSoftwareBias => 0x0042,
            Command::Other(c) => c & !EXTENDED_BIT,
        }
    }

    /// The command of a 15-bit code.
    pub const fn from_code(code: u16) -> Self {
        match code & !EXTENDED_BIT {
            0x0000 => Command::Stop,
            0x0002 => Command::StartRealTime,
            0x0003 => Command::StartBuffered,
            0x0004 => Command::StartMultiUnit,
            0x0041 => Command::ResetThresholdLatch,
            0x0042 => Command::SetSoftwareBias,
            c => Command::Other(c),
        }
    }

    /// Whether the box answers this command with records.
    pub const fn starts_stream(self) -> bool {
        matches!(
            self,
            Command::StartRealTime | Command::StartBuffered | Command::StartMultiUnit
        )
    }
}

/// One RDT request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    pub command: Command,
    /// Number of samples to stream; 0 = until stopped. Ignored by commands that do not stream.
    pub sample_count: u32,
    /// The extended form: stream to this IPv4 address and port instead of the sender.
    pub destination: Option<SocketAddrV4>,
}

impl Request {
    /// A plain request.
    pub const fn new(command: Command, sample_count: u32) -> Self {
        Self {
            command,
            sample_count,
            destination: None,
        }
    }

    /// Start real-time streaming until stopped.
    pub const fn start_infinite() -> Self {
        Self::new(Command::StartRealTime, 0)
    }

    /// Start real-time streaming of `n` records (0 = until stopped).
    pub const fn start_counted(n: u32) -> Self {
        Self::new(Command::StartRealTime, n)
    }

    /// Start buffered streaming of `n` records (0 = until stopped).
    pub const fn start_buffered(n: u32) -> Self {
        Self::new(Command::StartBuffered, n)
    }

    pub const fn stop() -> Self {
        Self::new(Command::Stop, 0)
    }

    pub const fn bias() -> Self {
        Self::new(Command::SetSoftwareBias, 0)
    }

    pub const fn reset_threshold_latch() -> Self {
        Self::new(Command::ResetThresholdLatch, 0)
    }

    /// The extended form of this request: the stream goes to `destination`.
    pub const fn to(self, destination: SocketAddrV4) -> Self {
        Self {
            destination: Some(destination),
            ..self
        }
    }

    /// The 8 or 14 bytes on the wire.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(EXTENDED_REQUEST_LEN);
        out.extend_from_slice(&HEADER.to_be_bytes());
        let mut code = self.command.code();
        if self.destination.is_some() {
            code |= EXTENDED_BIT;
        }
        out.extend_from_slice(&code.to_be_bytes());
        // The full 32-bit count (ROS 1 `netft_rdt_driver` wrote the low 16 bits twice).
        out.extend_from_slice(&self.sample_count.to_be_bytes());
        if let Some(dest) = self.destination {
            out.extend_from_slice(&dest.ip().octets());
            out.extend_from_slice(&dest.port().to_be_bytes());
        }
        out
    }

    /// Parses an 8- or 14-byte request (what the box, or the emulator, receives).
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        if bytes.len() != REQUEST_LEN && bytes.len() != EXTENDED_REQUEST_LEN {
            return Err(DecodeError::RequestLength(bytes.len()));
        }
        let header = be_u16(bytes, 0);
        if header != HEADER {
            return Err(DecodeError::BadHeader(header));
        }
        let code = be_u16(bytes, 2);
        let extended = code & EXTENDED_BIT != 0;
        if extended != (bytes.len() == EXTENDED_REQUEST_LEN) {
            return Err(DecodeError::ExtendedMismatch {
                code,
                len: bytes.len(),
            });
        }
        let destination = extended.then(|| {
            SocketAddrV4::new(
                Ipv4Addr::new(bytes[8], bytes[9], bytes[10], bytes[11]),
                be_u16(bytes, 12),
            )
        });
        Ok(Self {
            command: Command::from_code(code),
            sample_count: be_u32(bytes, 4),
            destination,
        })
    }
}

/// A datagram or request that cannot be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("empty datagram")]
    Empty,
    #[error("datagram of {len} bytes is shorter than one {RECORD_LEN}-byte record")]
    Short { len: usize },
    #[error("datagram of {len} bytes is not a whole number of {RECORD_LEN}-byte records")]
    Odd { len: usize },
    #[error("request of {0} bytes (expected {REQUEST_LEN} or {EXTENDED_REQUEST_LEN})")]
    RequestLength(usize),
    #[error("bad header {0:#06x} (expected 0x1234)")]
    BadHeader(u16),
    #[error(
        "command {code:#06x} in a request of {len} bytes: the extended bit and the length disagree"
    )]
    ExtendedMismatch { code: u16, len: usize },
}

/// One RDT record: sequence numbers, status word and the six gauge values in counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Record {
    /// 1-based position within the current request's stream; wraps at 2³².
    pub rdt_sequence: u32,
    /// The box's internal sample counter since power-up; not reset by a request.
    pub ft_sequence: u32,
    pub status: RdtStatus,
    /// Fx Fy Fz Tx Ty Tz, in counts.
    pub counts: [i32; 6],
}

impl Record {
    /// The 36 bytes on the wire.
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut out = [0u8; RECORD_LEN];
        out[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        out[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        out[8..12].copy_from_slice(&self.status.0.to_be_bytes());
        for (i, c) in self.counts.iter().enumerate() {
            out[12 + 4 * i..16 + 4 * i].copy_from_slice(&c.to_be_bytes());
        }
        out
    }

    /// Decodes exactly one 36-byte record.
    pub fn decode(bytes: &[u8; RECORD_LEN]) -> Self {
        let mut counts = [0i32; 6];
        for (i, c) in counts.iter_mut().enumerate() {
            *c = be_u32(bytes, 12 + 4 * i) as i32;
        }
        Self {
            rdt_sequence: be_u32(bytes, 0),
            ft_sequence: be_u32(bytes, 4),
            status: RdtStatus(be_u32(bytes, 8)),
            counts,
        }
    }
}

/// Decodes a datagram of one record (real-time mode) or N concatenated records (buffered mode).
///
/// A datagram that is empty, shorter than one record or not a whole number of records is an
/// error, and none of its bytes are trusted.
pub fn decode_datagram(bytes: &[u8]) -> Result<Vec<Record>, DecodeError> {
    match bytes.len() {
        0 => Err(DecodeError::Empty),
        len if len < RECORD_LEN => Err(DecodeError::Short { len }),
        len if len % RECORD_LEN != 0 => Err(DecodeError::Odd { len }),
        _ => Ok(bytes
            .chunks_exact(RECORD_LEN)
            .map(|c| Record::decode(c.try_into().expect("chunks_exact gives RECORD_LEN bytes")))
            .collect()),
    }
}

/// The record's 32-bit status word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct RdtStatus(pub u32);

/// The status word's meaning, as the driver acts on it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StatusClass {
    /// 0: healthy.
    Healthy,
    /// Only the monitor-condition bit (16), with or without the summary bit (31), e.g.
    /// 0x80010000: a user-configured threshold tripped. A warning: the data is good.
    MonitorCondition,
    /// Transducer saturation / A/D (bit 17), with no other serious bit: the values are clipped.
    Saturated,
    /// Any other nonzero word: the box reports a fault; the names of every set bit.
    Fault(Vec<&'static str>),
}

impl RdtStatus {
    pub const HEALTHY: RdtStatus = RdtStatus(0);
    /// Bit 31: error summary.
    pub const ERROR_SUMMARY: u32 = 1 << 31;
    /// Bit 17: transducer saturation or A/D error.
    pub const SATURATION: u32 = 1 << 17;
    /// Bit 16: monitor condition latched.
    pub const MONITOR_CONDITION: u32 = 1 << 16;
    /// The monitor-condition warning as the box sends it.
    pub const MONITOR_WARNING: RdtStatus = RdtStatus(0x8001_0000);
    /// Saturation as the box sends it.
    pub const SATURATED: RdtStatus = RdtStatus(0x8002_0000);

    /// The name of status bit `bit` (0..32).
    pub fn bit_name(bit: u32) -> &'static str {
        match bit {
            31 => "error summary",
            30 => "CPU/RAM",
            29 => "digital board",
            28 => "analog board",
            27 => "serial link",
            26 => "program memory",
            25 => "halted (config)",
            24 => "settings validation",
            23 => "config incompatible with calibration",
            22 => "network",
            21 => "CAN",
            20 => "RDT communication",
            19 => "EtherNet/IP",
            18 => "DeviceNet",
            17 => "transducer saturation / A/D",
            16 => "monitor condition latched",
            15 => "bit 15",
            14 => "watchdog",
            13 => "stack",
            12 => "EEPROM I2C",
            11 => "flash SPI",
            10 => "analog watchdog",
            9 => "gage excitation current high",
            8 => "gage excitation current low",
            7 => "artificial ground",
            6 => "analog supply high",
            5 => "analog supply low",
            4 => "serial data unavailable",
            3 => "reference voltage",
            2 => "temperature",
            1 => "HTTP",
            0 => "bit 0",
            _ => "out of range",
        }
    }

    /// The names of the set bits, most significant first.
    pub fn bit_names(self) -> Vec<&'static str> {
        (0..32)
            .rev()
            .filter(|b| self.0 & (1 << b) != 0)
            .map(Self::bit_name)
            .collect()
    }

    /// What the word means for the reading.
    pub fn classify(self) -> StatusClass {
        let serious = self.0 & !(Self::ERROR_SUMMARY | Self::SATURATION | Self::MONITOR_CONDITION);
        if self.0 == 0 {
            StatusClass::Healthy
        } else if serious != 0 || self.0 == Self::ERROR_SUMMARY {
            StatusClass::Fault(self.bit_names())
        } else if self.0 & Self::SATURATION != 0 {
            StatusClass::Saturated
        } else {
            StatusClass::MonitorCondition
        }
    }
}

impl fmt::Display for RdtStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0 == 0 {
            return write!(f, "0x00000000 (healthy)");
        }
        write!(f, "{:#010x} ({})", self.0, self.bit_names().join(", "))
    }
}

fn be_u16(b: &[u8], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}

pub(crate) fn be_u32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Counts the records lost between two rdt_sequence numbers, with wraparound at 2³².
///
/// `Gap(n)` for `n` missing records (0 = consecutive); `Stale` for a duplicate or an
/// out-of-order record (the difference, as a signed 32-bit number, is below 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceStep {
    Gap(u32),
    Stale,
}

/// The step from `last` to `next` (ROS `netft_rdt_driver`'s rule, with wraparound).
pub fn sequence_step(last: u32, next: u32) -> SequenceStep {
    let diff = next.wrapping_sub(last) as i32;
    if diff < 1 {
        SequenceStep::Stale
    } else {
        SequenceStep::Gap(diff as u32 - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    #[test]
    fn requests_match_the_manual_examples() {
        assert_eq!(
            Request::start_infinite().encode(),
            hex("12 34 00 02 00 00 00 00")
        );
        assert_eq!(Request::bias().encode(), hex("12 34 00 42 00 00 00 00"));
        assert_eq!(Request::stop().encode(), hex("12 34 00 00 00 00 00 00"));
        assert_eq!(
            Request::reset_threshold_latch().encode(),
            hex("12 34 00 41 00 00 00 00")
        );
        let ext =
            Request::start_infinite().to(SocketAddrV4::new(Ipv4Addr::new(224, 0, 5, 128), 28250));
        assert_eq!(
            ext.encode(),
            hex("12 34 80 02 00 00 00 00 E0 00 05 80 6E 5A")
        );
        assert_eq!(Request::decode(&ext.encode()), Ok(ext));
    }

    #[test]
    fn counted_requests_carry_the_full_32_bit_count() {
        // Not the ROS 1 bug (0x00010001 for a count of 1).
        assert_eq!(
            Request::start_counted(1).encode(),
            hex("12 34 00 02 00 00 00 01")
        );
        assert_eq!(
            Request::start_counted(0x0001_0002).encode(),
            hex("12 34 00 02 00 01 00 02")
        );
        assert_eq!(
            Request::start_buffered(10).encode(),
            hex("12 34 00 03 00 00 00 0A")
        );
        for r in [
            Request::start_counted(70_000),
            Request::stop(),
            Request::bias(),
            Request::new(Command::Other(0x0077), 3),
        ] {
            assert_eq!(Request::decode(&r.encode()), Ok(r));
        }
    }

    #[test]
    fn bad_requests_are_typed_errors() {
        assert_eq!(
            Request::decode(&[0x12, 0x34]),
            Err(DecodeError::RequestLength(2))
        );
        assert_eq!(
            Request::decode(&hex("43 21 00 02 00 00 00 00")),
            Err(DecodeError::BadHeader(0x4321))
        );
        assert!(matches!(
            Request::decode(&hex("12 34 80 02 00 00 00 00")),
            Err(DecodeError::ExtendedMismatch { .. })
        ));
    }

    #[test]
    fn records_are_big_endian() {
        let bytes = hex("00 00 00 01  00 01 E2 40  80 01 00 00  \
             00 0F 42 40  FF F0 BD C0  00 00 00 00  00 00 00 7B  FF FF FF 85  7F FF FF FF");
        let r = decode_datagram(&bytes).unwrap();
        assert_eq!(
            r,
            vec![Record {
                rdt_sequence: 1,
                ft_sequence: 123_456,
                status: RdtStatus::MONITOR_WARNING,
                counts: [1_000_000, -1_000_000, 0, 123, -123, i32::MAX],
            }]
        );
        assert_eq!(r[0].encode().to_vec(), bytes);
    }

    #[test]
    fn buffered_datagrams_hold_n_records() {
        let recs: Vec<Record> = (1..=3)
            .map(|i| Record {
                rdt_sequence: i,
                ft_sequence: 100 + i,
                status: RdtStatus::HEALTHY,
                counts: [i as i32; 6],
            })
            .collect();
        let bytes: Vec<u8> = recs.iter().flat_map(|r| r.encode()).collect();
        assert_eq!(bytes.len(), 108);
        assert_eq!(decode_datagram(&bytes).unwrap(), recs);
    }

    #[test]
    fn short_and_odd_datagrams_are_typed_errors() {
        assert_eq!(decode_datagram(&[]), Err(DecodeError::Empty));
        assert_eq!(
            decode_datagram(&[0; 35]),
            Err(DecodeError::Short { len: 35 })
        );
        assert_eq!(decode_datagram(&[0; 37]), Err(DecodeError::Odd { len: 37 }));
        assert_eq!(decode_datagram(&[0; 71]), Err(DecodeError::Odd { len: 71 }));
    }

    #[test]
    fn status_words_are_classified() {
        assert_eq!(RdtStatus(0).classify(), StatusClass::Healthy);
        assert_eq!(
            RdtStatus(0x8001_0000).classify(),
            StatusClass::MonitorCondition
        );
        assert_eq!(
            RdtStatus(0x0001_0000).classify(),
            StatusClass::MonitorCondition
        );
        assert_eq!(RdtStatus(0x8002_0000).classify(), StatusClass::Saturated);
        assert_eq!(RdtStatus(0x8003_0000).classify(), StatusClass::Saturated);
        assert_eq!(
            RdtStatus(0x9000_0000).classify(),
            StatusClass::Fault(vec!["error summary", "analog board"])
        );
        assert_eq!(
            RdtStatus(0x8002_0004).classify(),
            StatusClass::Fault(vec![
                "error summary",
                "transducer saturation / A/D",
                "temperature"
            ])
        );
        assert_eq!(
            RdtStatus(0x8000_0000).classify(),
            StatusClass::Fault(vec!["error summary"])
        );
        assert_eq!(
            RdtStatus(0x9000_0000).to_string(),
            "0x90000000 (error summary, analog board)"
        );
    }

    #[test]
    fn sequence_steps_wrap_at_2_pow_32() {
        assert_eq!(sequence_step(1, 2), SequenceStep::Gap(0));
        assert_eq!(sequence_step(1, 5), SequenceStep::Gap(3));
        assert_eq!(sequence_step(u32::MAX, 0), SequenceStep::Gap(0));
        assert_eq!(sequence_step(u32::MAX - 1, 1), SequenceStep::Gap(2));
        assert_eq!(sequence_step(7, 7), SequenceStep::Stale);
        assert_eq!(sequence_step(7, 6), SequenceStep::Stale);
        assert_eq!(sequence_step(0, u32::MAX), SequenceStep::Stale);
    }
}
