//! Modbus RTU as the 2F-85 speaks it: CRC-16/MODBUS, the request and reply frames of the
//! function codes it serves (FC03, FC04, FC16, FC23) and exception replies, with typed errors.
//!
//! A frame is `[slave][function][payload..][crc lo][crc hi]`. Register values are big-endian.
//! Frames are delimited by length (the master knows what it asked for, and every request and
//! reply announces its length in its first bytes: [`request_len`], [`response_len`]), not by the
//! 1.75 ms inter-frame gap, so the codec works over any byte stream.

/// The gripper's default slave id.
pub const SLAVE_ID: u8 = 9;
/// First output ("robot output", action request) register.
pub const OUTPUT_BASE: u16 = 0x03E8;
/// First input ("robot input", status) register.
pub const INPUT_BASE: u16 = 0x07D0;
/// Registers in each of the two blocks the driver uses.
pub const BLOCK_LEN: u16 = 3;
/// The longest frame Modbus RTU allows.
pub const MAX_FRAME: usize = 256;

/// CRC-16/MODBUS: init 0xFFFF, reflected polynomial 0xA001, no final xor. Sent low byte first.
pub fn crc16(data: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in data {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    crc
}

/// Appends the CRC (low byte first).
pub fn append_crc(frame: &mut Vec<u8>) {
    let crc = crc16(frame);
    frame.extend_from_slice(&crc.to_le_bytes());
}

/// Function codes.
pub mod function {
    /// Read holding registers (the older manuals' and ROS's status read).
    pub const READ_HOLDING: u8 = 0x03;
    /// Read input registers (the current manual's status read).
    pub const READ_INPUT: u8 = 0x04;
    /// Write multiple registers (the action request).
    pub const WRITE_MULTIPLE: u8 = 0x10;
    /// Read/write multiple registers (write first, then read, in one transaction).
    pub const READ_WRITE_MULTIPLE: u8 = 0x17;
}

/// A Modbus exception code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExceptionCode {
    IllegalFunction,
    IllegalAddress,
    IllegalValue,
    DeviceFailure,
    Other(u8),
}

impl ExceptionCode {
    pub fn from_byte(b: u8) -> Self {
        match b {
            1 => Self::IllegalFunction,
            2 => Self::IllegalAddress,
            3 => Self::IllegalValue,
            4 => Self::DeviceFailure,
            other => Self::Other(other),
        }
    }

    pub fn to_byte(self) -> u8 {
        match self {
            Self::IllegalFunction => 1,
            Self::IllegalAddress => 2,
            Self::IllegalValue => 3,
            Self::DeviceFailure => 4,
            Self::Other(b) => b,
        }
    }
}

impl std::fmt::Display for ExceptionCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::IllegalFunction => write!(f, "illegal function (01)"),
            Self::IllegalAddress => write!(f, "illegal data address (02)"),
            Self::IllegalValue => write!(f, "illegal data value (03)"),
            Self::DeviceFailure => write!(f, "slave device failure (04)"),
            Self::Other(b) => write!(f, "exception {b:#04x}"),
        }
    }
}

/// Why a frame could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("short frame: {got} bytes, {needed} needed")]
    Short { needed: usize, got: usize },
    #[error("bad CRC: frame carries {found:#06x}, computed {computed:#06x}")]
    BadCrc { found: u16, computed: u16 },
    #[error("reply from slave {got}, expected {expected}")]
    WrongSlave { expected: u8, got: u8 },
    #[error("reply with function {got:#04x}, expected {expected:#04x}")]
    WrongFunction { expected: u8, got: u8 },
    #[error("exception reply to function {function:#04x}: {code}")]
    Exception { function: u8, code: ExceptionCode },
    #[error("unsupported function {0:#04x}")]
    UnsupportedFunction(u8),
    #[error("malformed frame: {0}")]
    Malformed(String),
}

/// A request, as the master sends it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Request {
    /// FC03.
    ReadHolding { address: u16, count: u16 },
    /// FC04.
    ReadInput { address: u16, count: u16 },
    /// FC16.
    WriteMultiple { address: u16, values: Vec<u16> },
    /// FC23: `values` are written at `write_address`, then `read_count` registers are read.
    ReadWriteMultiple {
        read_address: u16,
        read_count: u16,
        write_address: u16,
        values: Vec<u16>,
    },
}

impl Request {
    pub fn function(&self) -> u8 {
        match self {
            Self::ReadHolding { .. } => function::READ_HOLDING,
            Self::ReadInput { .. } => function::READ_INPUT,
            Self::WriteMultiple { .. } => function::WRITE_MULTIPLE,
            Self::ReadWriteMultiple { .. } => function::READ_WRITE_MULTIPLE,
        }
    }

    /// The frame, CRC included.
    pub fn encode(&self, slave: u8) -> Vec<u8> {
        let mut f = vec![slave, self.function()];
        match self {
            Self::ReadHolding { address, count } | Self::ReadInput { address, count } => {
                f.extend_from_slice(&address.to_be_bytes());
                f.extend_from_slice(&count.to_be_bytes());
            }
            Self::WriteMultiple { address, values } => {
                f.extend_from_slice(&address.to_be_bytes());
                push_values_with_count(&mut f, values);
            }
            Self::ReadWriteMultiple {
                read_address,
                read_count,
                write_address,
                values,
            } => {
                f.extend_from_slice(&read_address.to_be_bytes());
                f.extend_from_slice(&read_count.to_be_bytes());
                f.extend_from_slice(&write_address.to_be_bytes());
                push_values_with_count(&mut f, values);
            }
        }
        append_crc(&mut f);
        f
    }

    /// Parses a whole request frame: `(slave, request)`.
    pub fn decode(frame: &[u8]) -> Result<(u8, Request), FrameError> {
        let needed = request_len(frame)?.unwrap_or(frame.len().max(4) + 1);
        let body = check_frame(frame, needed)?;
        let slave = body[0];
        let u = |i: usize| u16::from_be_bytes([body[i], body[i + 1]]);
        let req = match body[1] {
            function::READ_HOLDING => Request::ReadHolding {
                address: u(2),
                count: u(4),
            },
            function::READ_INPUT => Request::ReadInput {
                address: u(2),
                count: u(4),
            },
            function::WRITE_MULTIPLE => Request::WriteMultiple {
                address: u(2),
                values: values_with_count(&body[4..])?,
            },
            function::READ_WRITE_MULTIPLE => Request::ReadWriteMultiple {
                read_address: u(2),
                read_count: u(4),
                write_address: u(6),
                values: values_with_count(&body[8..])?,
            },
            other => return Err(FrameError::UnsupportedFunction(other)),
        };
        Ok((slave, req))
    }
}

/// A normal (non-exception) reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Response {
    /// FC03, FC04 or FC23: the registers read.
    Registers { function: u8, values: Vec<u16> },
    /// FC16: the echo of the address and count written.
    Written { address: u16, count: u16 },
}

impl Response {
    pub fn function(&self) -> u8 {
        match self {
            Self::Registers { function, .. } => *function,
            Self::Written { .. } => function::WRITE_MULTIPLE,
        }
    }

    /// The frame, CRC included.
    pub fn encode(&self, slave: u8) -> Vec<u8> {
        let mut f = vec![slave, self.function()];
        match self {
            Self::Registers { values, .. } => {
                f.push((values.len() * 2) as u8);
                for v in values {
                    f.extend_from_slice(&v.to_be_bytes());
                }
            }
            Self::Written { address, count } => {
                f.extend_from_slice(&address.to_be_bytes());
                f.extend_from_slice(&count.to_be_bytes());
            }
        }
        append_crc(&mut f);
        f
    }

    /// Parses a whole reply frame from `slave` to a request of `function`. An exception reply is
    /// `Err(FrameError::Exception)`.
    pub fn decode(frame: &[u8], slave: u8, function: u8) -> Result<Response, FrameError> {
        let needed = response_len(frame)?.unwrap_or(frame.len().max(4) + 1);
        let body = check_frame(frame, needed)?;
        if body[0] != slave {
            return Err(FrameError::WrongSlave {
                expected: slave,
                got: body[0],
            });
        }
        if body[1] == function | 0x80 {
            return Err(FrameError::Exception {
                function,
                code: ExceptionCode::from_byte(body[2]),
            });
        }
        if body[1] != function {
            return Err(FrameError::WrongFunction {
                expected: function,
                got: body[1],
            });
        }
        match function {
            function::READ_HOLDING | function::READ_INPUT | function::READ_WRITE_MULTIPLE => {
                let values = body[3..]
                    .chunks_exact(2)
                    .map(|c| u16::from_be_bytes([c[0], c[1]]))
                    .collect();
                Ok(Response::Registers { function, values })
            }
            function::WRITE_MULTIPLE => Ok(Response::Written {
                address: u16::from_be_bytes([body[2], body[3]]),
                count: u16::from_be_bytes([body[4], body[5]]),
            }),
            other => Err(FrameError::UnsupportedFunction(other)),
        }
    }
}

/// An exception reply frame: `[slave][function | 0x80][code][crc]`.
pub fn encode_exception(slave: u8, function: u8, code: ExceptionCode) -> Vec<u8> {
    let mut f = vec![slave, function | 0x80, code.to_byte()];
    append_crc(&mut f);
    f
}

/// The length of the request frame that starts with `prefix`, once enough of it is there to
/// tell (`Ok(None)`: read more). An unknown function code is an error.
pub fn request_len(prefix: &[u8]) -> Result<Option<usize>, FrameError> {
    let Some(&fc) = prefix.get(1) else {
        return Ok(None);
    };
    match fc {
        function::READ_HOLDING | function::READ_INPUT => Ok(Some(8)),
        function::WRITE_MULTIPLE => Ok(prefix.get(6).map(|&n| 9 + usize::from(n))),
        function::READ_WRITE_MULTIPLE => Ok(prefix.get(10).map(|&n| 13 + usize::from(n))),
        other => Err(FrameError::UnsupportedFunction(other)),
    }
}

/// The length of the reply frame that starts with `prefix`, once enough of it is there to tell
/// (`Ok(None)`: read more).
pub fn response_len(prefix: &[u8]) -> Result<Option<usize>, FrameError> {
    let Some(&fc) = prefix.get(1) else {
        return Ok(None);
    };
    if fc & 0x80 != 0 {
        return Ok(Some(5));
    }
    match fc {
        function::READ_HOLDING | function::READ_INPUT | function::READ_WRITE_MULTIPLE => {
            Ok(prefix.get(2).map(|&n| 5 + usize::from(n)))
        }
        function::WRITE_MULTIPLE => Ok(Some(8)),
        other => Err(FrameError::UnsupportedFunction(other)),
    }
}

/// Checks the length and the CRC; returns the frame without its CRC.
fn check_frame(frame: &[u8], needed: usize) -> Result<&[u8], FrameError> {
    if frame.len() < needed {
        return Err(FrameError::Short {
            needed,
            got: frame.len(),
        });
    }
    if frame.len() > needed {
        return Err(FrameError::Malformed(format!(
            "{} bytes, the header announces {needed}",
            frame.len()
        )));
    }
    let (body, crc) = frame.split_at(needed - 2);
    let found = u16::from_le_bytes([crc[0], crc[1]]);
    let computed = crc16(body);
    if found != computed {
        return Err(FrameError::BadCrc { found, computed });
    }
    Ok(body)
}

fn push_values_with_count(f: &mut Vec<u8>, values: &[u16]) {
    f.extend_from_slice(&(values.len() as u16).to_be_bytes());
    f.push((values.len() * 2) as u8);
    for v in values {
        f.extend_from_slice(&v.to_be_bytes());
    }
}

/// `[count hi][count lo][byte count][values..]`, checked for consistency.
fn values_with_count(b: &[u8]) -> Result<Vec<u16>, FrameError> {
    let count = usize::from(u16::from_be_bytes([b[0], b[1]]));
    let bytes = usize::from(b[2]);
    if bytes != count * 2 || b.len() != 3 + bytes {
        return Err(FrameError::Malformed(format!(
            "{count} registers announced with {bytes} data bytes"
        )));
    }
    Ok(b[3..]
        .chunks_exact(2)
        .map(|c| u16::from_be_bytes([c[0], c[1]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    fn write3(a: u16, b: u16, c: u16) -> Request {
        Request::WriteMultiple {
            address: OUTPUT_BASE,
            values: vec![a, b, c],
        }
    }

    // Every example frame of protocols.md §2, encoded by us, byte for byte.
    #[test]
    fn requests_match_the_manual() {
        let cases = [
            (
                write3(0, 0, 0),
                "09 10 03 E8 00 03 06 00 00 00 00 00 00 73 30",
            ),
            (
                write3(0x0100, 0, 0),
                "09 10 03 E8 00 03 06 01 00 00 00 00 00 72 E1",
            ),
            (
                Request::ReadInput {
                    address: INPUT_BASE,
                    count: 1,
                },
                "09 04 07 D0 00 01 30 0F",
            ),
            (
                Request::ReadHolding {
                    address: INPUT_BASE,
                    count: 1,
                },
                "09 03 07 D0 00 01 85 CF",
            ),
            (
                write3(0x0900, 0x00FF, 0xFFFF),
                "09 10 03 E8 00 03 06 09 00 00 FF FF FF 42 29",
            ),
            (
                Request::ReadInput {
                    address: INPUT_BASE,
                    count: 3,
                },
                "09 04 07 D0 00 03 B1 CE",
            ),
            (
                write3(0x0900, 0x0000, 0xFFFF),
                "09 10 03 E8 00 03 06 09 00 00 00 FF FF 72 19",
            ),
            (
                Request::ReadWriteMultiple {
                    read_address: INPUT_BASE,
                    read_count: 2,
                    write_address: 0x03E9,
                    values: vec![0x00E6, 0x3CC8],
                },
                "09 17 07 D0 00 02 03 E9 00 02 04 00 E6 3C C8 2D 0C",
            ),
        ];
        for (req, frame) in cases {
            let bytes = hex(frame);
            assert_eq!(req.encode(SLAVE_ID), bytes, "{frame}");
            assert_eq!(Request::decode(&bytes), Ok((SLAVE_ID, req)), "{frame}");
            assert_eq!(request_len(&bytes), Ok(Some(bytes.len())));
            assert_eq!(crc16(&bytes), 0, "a frame with its CRC checks to 0");
        }
    }

    #[test]
    fn replies_match_the_manual() {
        let regs = |function, values: &[u16]| Response::Registers {
            function,
            values: values.to_vec(),
        };
        let cases = [
            (
                Response::Written {
                    address: OUTPUT_BASE,
                    count: 3,
                },
                "09 10 03 E8 00 03 01 30",
            ),
            (
                regs(function::READ_INPUT, &[0x1100]),
                "09 04 02 11 00 54 A1",
            ),
            (
                regs(function::READ_INPUT, &[0x3100]),
                "09 04 02 31 00 4D 61",
            ),
            (
                regs(function::READ_INPUT, &[0xB900, 0x00FF, 0xBD00]),
                "09 04 06 B9 00 00 FF BD 00 5C 9A",
            ),
            (
                regs(function::READ_INPUT, &[0xF900, 0x0000, 0x0D00]),
                "09 04 06 F9 00 00 00 0D 00 17 AA",
            ),
            (
                regs(function::READ_WRITE_MULTIPLE, &[0x0100, 0x09E6]),
                "09 17 04 01 00 09 E6 F6 C1",
            ),
        ];
        for (resp, frame) in cases {
            let bytes = hex(frame);
            assert_eq!(resp.encode(SLAVE_ID), bytes, "{frame}");
            assert_eq!(
                Response::decode(&bytes, SLAVE_ID, resp.function()),
                Ok(resp),
                "{frame}"
            );
            assert_eq!(response_len(&bytes), Ok(Some(bytes.len())));
        }
    }

    #[test]
    fn exception_reply() {
        let bytes = hex("09 84 02 43 03");
        assert_eq!(
            encode_exception(SLAVE_ID, 0x04, ExceptionCode::IllegalAddress),
            bytes
        );
        assert_eq!(response_len(&bytes), Ok(Some(5)));
        assert_eq!(
            Response::decode(&bytes, SLAVE_ID, function::READ_INPUT),
            Err(FrameError::Exception {
                function: 0x04,
                code: ExceptionCode::IllegalAddress
            })
        );
    }

    #[test]
    fn typed_decode_errors() {
        let good = hex("09 04 02 31 00 4D 61");
        let mut bad = good.clone();
        bad[3] ^= 0x01;
        assert!(matches!(
            Response::decode(&bad, SLAVE_ID, 4),
            Err(FrameError::BadCrc { found: 0x614D, .. })
        ));
        assert_eq!(
            Response::decode(&good[..5], SLAVE_ID, 4),
            Err(FrameError::Short { needed: 7, got: 5 })
        );
        assert_eq!(
            Response::decode(&good[..1], SLAVE_ID, 4),
            Err(FrameError::Short { needed: 5, got: 1 })
        );
        assert_eq!(
            Response::decode(&good, 7, 4),
            Err(FrameError::WrongSlave {
                expected: 7,
                got: 9
            })
        );
        assert_eq!(
            Response::decode(&good, SLAVE_ID, 3),
            Err(FrameError::WrongFunction {
                expected: 3,
                got: 4
            })
        );
        let mut long = good.clone();
        long.push(0);
        assert!(matches!(
            Response::decode(&long, SLAVE_ID, 4),
            Err(FrameError::Malformed(_))
        ));
        assert_eq!(
            request_len(&[9, 0x05]),
            Err(FrameError::UnsupportedFunction(5))
        );
        // A write announcing 3 registers with 4 data bytes.
        let mut w = vec![9, 0x10, 0x03, 0xE8, 0x00, 0x03, 0x04, 0, 0, 0, 0];
        append_crc(&mut w);
        assert!(matches!(Request::decode(&w), Err(FrameError::Malformed(_))));
    }
}
