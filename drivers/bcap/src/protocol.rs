//! The b-CAP codec: packets, VARIANT arguments and the CRC of the serial transport.
//!
//! Layout (protocols.md §3, from DENSO's `bcap_common.c` and pybcapclient), all little-endian:
//! `SOH | u32 length (SOH..EOT) | u16 serial | u16 reserve | i32 id or HRESULT | u16 argc | args | EOT`.
//! A top-level argument is `u32 len | u16 vt | u32 count | data`; elements nested in a
//! VT_VARIANT array carry no `len`. Decoding treats the bytes as untrusted: every length is
//! checked against what is left before anything is allocated, nesting is bounded, and every
//! failure is a [`DecodeError`], never a panic.

/// Start of a packet.
pub const SOH: u8 = 0x01;
/// End of a packet.
pub const EOT: u8 = 0x04;
/// The smallest packet: the header, no args, EOT.
pub const MIN_PACKET_LEN: usize = 16;
/// The largest packet this codec accepts. A reply of 8 joints is under 100 bytes; the bound
/// keeps a garbage length field from making a reader allocate without limit.
pub const MAX_PACKET_LEN: usize = 1 << 20;
/// VARIANT arrays nested deeper than this are refused (bounds recursion on garbage input).
pub const MAX_NESTING: usize = 8;
/// The b-CAP port, TCP and UDP.
pub const DEFAULT_PORT: u16 = 5007;

/// Function ids (`bcap_funcid.h`) this crate uses or emulates.
pub mod func {
    pub const SERVICE_START: i32 = 1;
    pub const SERVICE_STOP: i32 = 2;
    pub const CONTROLLER_CONNECT: i32 = 3;
    pub const CONTROLLER_DISCONNECT: i32 = 4;
    pub const CONTROLLER_GET_ROBOT: i32 = 7;
    pub const CONTROLLER_GET_VARIABLE: i32 = 9;
    pub const CONTROLLER_GET_ROBOT_NAMES: i32 = 13;
    pub const CONTROLLER_EXECUTE: i32 = 17;
    pub const ROBOT_GET_VARIABLE: i32 = 62;
    pub const ROBOT_EXECUTE: i32 = 64;
    pub const ROBOT_ACCELERATE: i32 = 65;
    pub const ROBOT_CHANGE: i32 = 66;
    pub const ROBOT_DRIVE: i32 = 68;
    pub const ROBOT_HALT: i32 = 70;
    pub const ROBOT_HOLD: i32 = 71;
    pub const ROBOT_MOVE: i32 = 72;
    pub const ROBOT_SPEED: i32 = 74;
    pub const ROBOT_RELEASE: i32 = 84;
    pub const VARIABLE_GET_VALUE: i32 = 101;
    pub const VARIABLE_PUT_VALUE: i32 = 102;
    pub const VARIABLE_RELEASE: i32 = 111;

    /// A readable name for logs and errors.
    pub fn name(id: i32) -> &'static str {
        match id {
            SERVICE_START => "Service_Start",
            SERVICE_STOP => "Service_Stop",
            CONTROLLER_CONNECT => "Controller_Connect",
            CONTROLLER_DISCONNECT => "Controller_Disconnect",
            CONTROLLER_GET_ROBOT => "Controller_GetRobot",
            CONTROLLER_GET_VARIABLE => "Controller_GetVariable",
            CONTROLLER_GET_ROBOT_NAMES => "Controller_GetRobotNames",
            CONTROLLER_EXECUTE => "Controller_Execute",
            ROBOT_GET_VARIABLE => "Robot_GetVariable",
            ROBOT_EXECUTE => "Robot_Execute",
            ROBOT_ACCELERATE => "Robot_Accelerate",
            ROBOT_CHANGE => "Robot_Change",
            ROBOT_DRIVE => "Robot_Drive",
            ROBOT_HALT => "Robot_Halt",
            ROBOT_HOLD => "Robot_Hold",
            ROBOT_MOVE => "Robot_Move",
            ROBOT_SPEED => "Robot_Speed",
            ROBOT_RELEASE => "Robot_Release",
            VARIABLE_GET_VALUE => "Variable_GetValue",
            VARIABLE_PUT_VALUE => "Variable_PutValue",
            VARIABLE_RELEASE => "Variable_Release",
            _ => "function",
        }
    }
}

/// HRESULTs of protocols.md §3.
pub mod hresult {
    pub const S_OK: u32 = 0;
    /// Interim "still running" reply; the final reply follows with the same serial.
    pub const S_EXECUTING: u32 = 0x0000_0900;
    pub const E_FAIL: u32 = 0x8000_4005;
    pub const E_INVALIDARG: u32 = 0x8007_0057;
    pub const E_HANDLE: u32 = 0x8007_0006;
    pub const E_NOTIMPL: u32 = 0x8000_4001;
    pub const E_TIMEOUT: u32 = 0x8000_0900;
    pub const E_NOT_CONNECTED: u32 = 0x8000_0902;
    pub const E_TOO_MUCH_DATA: u32 = 0x8000_0909;
    /// slvMove while not in slave mode (a real RC8, denso_robot_ros issue #42).
    pub const E_SLAVE_NOT_IN_MODE: u32 = 0x8350_0121;
    /// A command not allowed in slave mode (same source).
    pub const E_NOT_IN_SLAVE_MODE: u32 = 0x8350_1032;

    /// Failure codes have the top bit set.
    pub fn is_failure(code: u32) -> bool {
        code & 0x8000_0000 != 0
    }
}

/// VARIANT type codes.
pub mod vt {
    pub const EMPTY: u16 = 0;
    pub const I2: u16 = 2;
    pub const I4: u16 = 3;
    pub const R4: u16 = 4;
    pub const R8: u16 = 5;
    pub const CY: u16 = 6;
    pub const DATE: u16 = 7;
    pub const BSTR: u16 = 8;
    pub const ERROR: u16 = 10;
    pub const BOOL: u16 = 11;
    pub const VARIANT: u16 = 12;
    pub const UI1: u16 = 17;
    pub const UI2: u16 = 18;
    pub const UI4: u16 = 19;
    pub const I8: u16 = 20;
    pub const UI8: u16 = 21;
    pub const ARRAY: u16 = 0x2000;
}

/// A b-CAP VARIANT: a scalar, or an array (`VT_ARRAY | type`).
#[derive(Debug, Clone, PartialEq)]
pub enum Variant {
    /// VT_EMPTY: vt 0, count 1, no data.
    Empty,
    I2(i16),
    I4(i32),
    R4(f32),
    R8(f64),
    /// Currency: i64 in units of 1/10000.
    Cy(i64),
    /// OLE date: f64 days, 25569.0 = 1970-01-01.
    Date(f64),
    /// UTF-16LE on the wire, no NUL.
    Bstr(String),
    /// VT_ERROR: an HRESULT as i32.
    Error(i32),
    /// i16 on the wire, −1 for true.
    Bool(bool),
    Ui1(u8),
    Ui2(u16),
    Ui4(u32),
    I8(i64),
    Ui8(u64),
    Array(Array),
}

/// The payload of a `VT_ARRAY | type` VARIANT.
#[derive(Debug, Clone, PartialEq)]
pub enum Array {
    I2(Vec<i16>),
    I4(Vec<i32>),
    R4(Vec<f32>),
    R8(Vec<f64>),
    Cy(Vec<i64>),
    Date(Vec<f64>),
    Bstr(Vec<String>),
    Error(Vec<i32>),
    Bool(Vec<bool>),
    Ui1(Vec<u8>),
    Ui2(Vec<u16>),
    Ui4(Vec<u32>),
    I8(Vec<i64>),
    Ui8(Vec<u64>),
    /// VT_ARRAY | VT_VARIANT: each element is `vt | count | data`, and may itself be an array.
    Variant(Vec<Variant>),
}

impl Variant {
    pub fn bstr(s: impl Into<String>) -> Self {
        Variant::Bstr(s.into())
    }

    pub fn i4_array(v: impl Into<Vec<i32>>) -> Self {
        Variant::Array(Array::I4(v.into()))
    }

    pub fn r8_array(v: impl Into<Vec<f64>>) -> Self {
        Variant::Array(Array::R8(v.into()))
    }

    pub fn variant_array(v: impl Into<Vec<Variant>>) -> Self {
        Variant::Array(Array::Variant(v.into()))
    }

    /// The vt code on the wire.
    pub fn vt(&self) -> u16 {
        match self {
            Variant::Empty => vt::EMPTY,
            Variant::I2(_) => vt::I2,
            Variant::I4(_) => vt::I4,
            Variant::R4(_) => vt::R4,
            Variant::R8(_) => vt::R8,
            Variant::Cy(_) => vt::CY,
            Variant::Date(_) => vt::DATE,
            Variant::Bstr(_) => vt::BSTR,
            Variant::Error(_) => vt::ERROR,
            Variant::Bool(_) => vt::BOOL,
            Variant::Ui1(_) => vt::UI1,
            Variant::Ui2(_) => vt::UI2,
            Variant::Ui4(_) => vt::UI4,
            Variant::I8(_) => vt::I8,
            Variant::Ui8(_) => vt::UI8,
            Variant::Array(a) => vt::ARRAY | a.element_vt(),
        }
    }

    /// An integer value (I2, I4, UI1, UI2, UI4, I8, UI8, BOOL) that fits in i64.
    pub fn as_i64(&self) -> Option<i64> {
        match *self {
            Variant::I2(v) => Some(v.into()),
            Variant::I4(v) => Some(v.into()),
            Variant::Ui1(v) => Some(v.into()),
            Variant::Ui2(v) => Some(v.into()),
            Variant::Ui4(v) => Some(v.into()),
            Variant::I8(v) => Some(v),
            Variant::Ui8(v) => i64::try_from(v).ok(),
            Variant::Bool(b) => Some(if b { -1 } else { 0 }),
            _ => None,
        }
    }

    /// A handle: VT_I4 in bcap_client.c and pybcapclient, VT_UI4 in denso_robot_core. Both are
    /// accepted, as the same 32 bits.
    pub fn as_handle(&self) -> Option<u32> {
        match *self {
            Variant::I4(v) => Some(v as u32),
            Variant::Ui4(v) => Some(v),
            _ => None,
        }
    }

    /// A number as f64 (any numeric scalar).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Variant::R4(v) => Some(v.into()),
            Variant::R8(v) => Some(v),
            _ => self.as_i64().map(|v| v as f64),
        }
    }

    /// A numeric array (or a VARIANT array of numeric scalars) as f64s.
    pub fn as_f64_vec(&self) -> Option<Vec<f64>> {
        let Variant::Array(a) = self else {
            return None;
        };
        Some(match a {
            Array::R8(v) | Array::Date(v) => v.clone(),
            Array::R4(v) => v.iter().map(|&x| x.into()).collect(),
            Array::I2(v) => v.iter().map(|&x| x.into()).collect(),
            Array::I4(v) => v.iter().map(|&x| x.into()).collect(),
            Array::Ui1(v) => v.iter().map(|&x| x.into()).collect(),
            Array::Ui2(v) => v.iter().map(|&x| x.into()).collect(),
            Array::Ui4(v) => v.iter().map(|&x| x.into()).collect(),
            Array::Variant(v) => v.iter().map(Variant::as_f64).collect::<Option<_>>()?,
            _ => return None,
        })
    }

    /// A string.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Variant::Bstr(s) => Some(s),
            _ => None,
        }
    }
}

impl Array {
    /// The element type code (without VT_ARRAY).
    pub fn element_vt(&self) -> u16 {
        match self {
            Array::I2(_) => vt::I2,
            Array::I4(_) => vt::I4,
            Array::R4(_) => vt::R4,
            Array::R8(_) => vt::R8,
            Array::Cy(_) => vt::CY,
            Array::Date(_) => vt::DATE,
            Array::Bstr(_) => vt::BSTR,
            Array::Error(_) => vt::ERROR,
            Array::Bool(_) => vt::BOOL,
            Array::Ui1(_) => vt::UI1,
            Array::Ui2(_) => vt::UI2,
            Array::Ui4(_) => vt::UI4,
            Array::I8(_) => vt::I8,
            Array::Ui8(_) => vt::UI8,
            Array::Variant(_) => vt::VARIANT,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Array::I2(v) => v.len(),
            Array::I4(v) | Array::Error(v) => v.len(),
            Array::R4(v) => v.len(),
            Array::R8(v) | Array::Date(v) => v.len(),
            Array::Cy(v) | Array::I8(v) => v.len(),
            Array::Bstr(v) => v.len(),
            Array::Bool(v) => v.len(),
            Array::Ui1(v) => v.len(),
            Array::Ui2(v) => v.len(),
            Array::Ui4(v) => v.len(),
            Array::Ui8(v) => v.len(),
            Array::Variant(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A request (`id` = function id) or a reply (`id` = HRESULT as i32).
#[derive(Debug, Clone, PartialEq)]
pub struct Packet {
    pub serial: u16,
    /// "Version or retry count": 0 over TCP; over UDP the serial of the first attempt.
    pub reserve: u16,
    pub id: i32,
    pub args: Vec<Variant>,
}

impl Packet {
    pub fn request(serial: u16, function: i32, args: Vec<Variant>) -> Self {
        Self {
            serial,
            reserve: 0,
            id: function,
            args,
        }
    }

    pub fn reply(serial: u16, reserve: u16, hresult: u32, args: Vec<Variant>) -> Self {
        Self {
            serial,
            reserve,
            id: hresult as i32,
            args,
        }
    }

    /// The id field read as an HRESULT (replies).
    pub fn hresult(&self) -> u32 {
        self.id as u32
    }

    /// The packet for TCP and UDP.
    pub fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        self.encode_inner(false)
    }

    /// The packet for the serial (COM) transport: a CRC-16/CCITT before EOT.
    pub fn encode_with_crc(&self) -> Result<Vec<u8>, EncodeError> {
        self.encode_inner(true)
    }

    fn encode_inner(&self, crc: bool) -> Result<Vec<u8>, EncodeError> {
        let argc = u16::try_from(self.args.len()).map_err(|_| EncodeError::TooManyArgs)?;
        let mut out = Vec::with_capacity(64);
        out.push(SOH);
        out.extend_from_slice(&[0; 4]);
        out.extend_from_slice(&self.serial.to_le_bytes());
        out.extend_from_slice(&self.reserve.to_le_bytes());
        out.extend_from_slice(&self.id.to_le_bytes());
        out.extend_from_slice(&argc.to_le_bytes());
        for a in &self.args {
            let at = out.len();
            out.extend_from_slice(&[0; 4]);
            encode_body(a, &mut out, 0)?;
            let len = u32::try_from(out.len() - at - 4).map_err(|_| EncodeError::TooLarge)?;
            out[at..at + 4].copy_from_slice(&len.to_le_bytes());
        }
        let total = out.len() + if crc { 3 } else { 1 };
        if total > MAX_PACKET_LEN {
            return Err(EncodeError::TooLarge);
        }
        out[1..5].copy_from_slice(&(total as u32).to_le_bytes());
        if crc {
            let c = crc16_ccitt(&out[1..]);
            out.extend_from_slice(&c.to_le_bytes());
        }
        out.push(EOT);
        Ok(out)
    }

    /// Decodes exactly one packet (TCP/UDP framing) occupying all of `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Packet, DecodeError> {
        decode_inner(bytes, false)
    }

    /// Decodes one packet of the serial transport and checks its CRC.
    pub fn decode_with_crc(bytes: &[u8]) -> Result<Packet, DecodeError> {
        decode_inner(bytes, true)
    }
}

/// How many bytes the packet at the start of `buf` occupies, once its header is in: `Ok(None)`
/// until 5 bytes have arrived. Checks SOH and the length's bounds, so a stream reader can
/// refuse garbage before waiting for (or allocating) the rest.
pub fn frame_len(buf: &[u8]) -> Result<Option<usize>, DecodeError> {
    let Some(&first) = buf.first() else {
        return Ok(None);
    };
    if first != SOH {
        return Err(DecodeError::BadSoh(first));
    }
    if buf.len() < 5 {
        return Ok(None);
    }
    let len = u32::from_le_bytes([buf[1], buf[2], buf[3], buf[4]]) as usize;
    if !(MIN_PACKET_LEN..=MAX_PACKET_LEN).contains(&len) {
        return Err(DecodeError::BadLength(len));
    }
    Ok(Some(len))
}

/// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, MSB first, no final xor (the b-CAP COM CRC).
pub fn crc16_ccitt(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// Why a value could not be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    #[error("more than 65535 arguments")]
    TooManyArgs,
    #[error("packet larger than {MAX_PACKET_LEN} bytes")]
    TooLarge,
    #[error("VARIANT arrays nested deeper than {MAX_NESTING}")]
    TooDeep,
}

/// Why bytes are not a b-CAP packet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("packet starts with {0:#04x}, not SOH")]
    BadSoh(u8),
    #[error("length field {0} is outside [{MIN_PACKET_LEN}, {MAX_PACKET_LEN}]")]
    BadLength(usize),
    #[error("length field says {declared} bytes, {actual} present")]
    LengthMismatch { declared: usize, actual: usize },
    #[error("packet ends with {0:#04x}, not EOT")]
    BadEot(u8),
    #[error("CRC {found:#06x} != computed {computed:#06x}")]
    BadCrc { found: u16, computed: u16 },
    #[error("truncated at byte {0}")]
    Truncated(usize),
    #[error("argument {index}: its len says {declared} bytes, its content takes {used}")]
    ArgLength {
        index: usize,
        declared: usize,
        used: usize,
    },
    #[error("{0} bytes left over after the last argument")]
    TrailingBytes(usize),
    #[error("unsupported VARIANT type {0:#06x}")]
    UnsupportedType(u16),
    #[error("scalar VARIANT with count {0} (must be 1)")]
    BadScalarCount(u32),
    #[error("BSTR is not valid UTF-16 (or has an odd byte length)")]
    BadString,
    #[error("VARIANT arrays nested deeper than {MAX_NESTING}")]
    TooDeep,
}

fn put_u16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_bstr(out: &mut Vec<u8>, s: &str) -> Result<(), EncodeError> {
    let at = out.len();
    put_u32(out, 0);
    for u in s.encode_utf16() {
        put_u16(out, u);
    }
    let n = u32::try_from(out.len() - at - 4).map_err(|_| EncodeError::TooLarge)?;
    out[at..at + 4].copy_from_slice(&n.to_le_bytes());
    Ok(())
}

fn count_of(n: usize) -> Result<u32, EncodeError> {
    u32::try_from(n).map_err(|_| EncodeError::TooLarge)
}

/// `vt | count | data`.
fn encode_body(v: &Variant, out: &mut Vec<u8>, depth: usize) -> Result<(), EncodeError> {
    if depth > MAX_NESTING {
        return Err(EncodeError::TooDeep);
    }
    put_u16(out, v.vt());
    match v {
        Variant::Array(a) => {
            put_u32(out, count_of(a.len())?);
            macro_rules! each {
                ($v:expr, $f:expr) => {
                    for x in $v {
                        out.extend_from_slice(&$f(x));
                    }
                };
            }
            match a {
                Array::I2(v) => each!(v, |x: &i16| x.to_le_bytes()),
                Array::I4(v) | Array::Error(v) => each!(v, |x: &i32| x.to_le_bytes()),
                Array::R4(v) => each!(v, |x: &f32| x.to_le_bytes()),
                Array::R8(v) | Array::Date(v) => each!(v, |x: &f64| x.to_le_bytes()),
                Array::Cy(v) | Array::I8(v) => each!(v, |x: &i64| x.to_le_bytes()),
                Array::Bool(v) => each!(v, |x: &bool| (if *x { -1i16 } else { 0 }).to_le_bytes()),
                Array::Ui1(v) => out.extend_from_slice(v),
                Array::Ui2(v) => each!(v, |x: &u16| x.to_le_bytes()),
                Array::Ui4(v) => each!(v, |x: &u32| x.to_le_bytes()),
                Array::Ui8(v) => each!(v, |x: &u64| x.to_le_bytes()),
                Array::Bstr(v) => {
                    for s in v {
                        put_bstr(out, s)?;
                    }
                }
                Array::Variant(v) => {
                    for x in v {
                        encode_body(x, out, depth + 1)?;
                    }
                }
            }
        }
        scalar => {
            put_u32(out, 1);
            match scalar {
                Variant::Empty => {}
                Variant::I2(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::I4(x) | Variant::Error(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::R4(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::R8(x) | Variant::Date(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::Cy(x) | Variant::I8(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::Bool(b) => {
                    out.extend_from_slice(&(if *b { -1i16 } else { 0 }).to_le_bytes())
                }
                Variant::Ui1(x) => out.push(*x),
                Variant::Ui2(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::Ui4(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::Ui8(x) => out.extend_from_slice(&x.to_le_bytes()),
                Variant::Bstr(s) => put_bstr(out, s)?,
                Variant::Array(_) => unreachable!("handled above"),
            }
        }
    }
    Ok(())
}

/// A bounds-checked little-endian reader over untrusted bytes.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or(DecodeError::Truncated(self.pos))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut a = [0; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn u16(&mut self) -> Result<u16, DecodeError> {
        self.array().map(u16::from_le_bytes)
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        self.array().map(u32::from_le_bytes)
    }

    fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn bstr(&mut self) -> Result<String, DecodeError> {
        let n = self.u32()? as usize;
        if !n.is_multiple_of(2) {
            return Err(DecodeError::BadString);
        }
        let bytes = self.take(n)?;
        let units = bytes
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]));
        char::decode_utf16(units)
            .collect::<Result<String, _>>()
            .map_err(|_| DecodeError::BadString)
    }

    /// Reads `count` fixed-size elements, refusing a count the remaining bytes cannot hold
    /// before allocating for it.
    fn fixed<T, const N: usize>(
        &mut self,
        count: usize,
        f: impl Fn([u8; N]) -> T,
    ) -> Result<Vec<T>, DecodeError> {
        if count.checked_mul(N).is_none_or(|b| b > self.remaining()) {
            return Err(DecodeError::Truncated(self.pos));
        }
        (0..count).map(|_| self.array::<N>().map(&f)).collect()
    }
}

/// The smallest wire size of one element of type `t` (for the count check of BSTR and
/// VARIANT arrays, whose elements vary in size).
fn min_element_size(t: u16) -> usize {
    match t {
        vt::BSTR => 4,
        _ => 6,
    }
}

fn decode_body(r: &mut Reader<'_>, depth: usize) -> Result<Variant, DecodeError> {
    if depth > MAX_NESTING {
        return Err(DecodeError::TooDeep);
    }
    let t = r.u16()?;
    let count = r.u32()?;
    if t & vt::ARRAY != 0 {
        let et = t & !vt::ARRAY;
        let n = count as usize;
        let a = match et {
            vt::I2 => Array::I2(r.fixed(n, i16::from_le_bytes)?),
            vt::I4 => Array::I4(r.fixed(n, i32::from_le_bytes)?),
            vt::ERROR => Array::Error(r.fixed(n, i32::from_le_bytes)?),
            vt::R4 => Array::R4(r.fixed(n, f32::from_le_bytes)?),
            vt::R8 => Array::R8(r.fixed(n, f64::from_le_bytes)?),
            vt::DATE => Array::Date(r.fixed(n, f64::from_le_bytes)?),
            vt::CY => Array::Cy(r.fixed(n, i64::from_le_bytes)?),
            vt::I8 => Array::I8(r.fixed(n, i64::from_le_bytes)?),
            vt::BOOL => Array::Bool(r.fixed(n, |b: [u8; 2]| i16::from_le_bytes(b) != 0)?),
            vt::UI1 => Array::Ui1(r.fixed(n, |b: [u8; 1]| b[0])?),
            vt::UI2 => Array::Ui2(r.fixed(n, u16::from_le_bytes)?),
            vt::UI4 => Array::Ui4(r.fixed(n, u32::from_le_bytes)?),
            vt::UI8 => Array::Ui8(r.fixed(n, u64::from_le_bytes)?),
            vt::BSTR | vt::VARIANT => {
                if n.checked_mul(min_element_size(et))
                    .is_none_or(|b| b > r.remaining())
                {
                    return Err(DecodeError::Truncated(r.pos));
                }
                if et == vt::BSTR {
                    Array::Bstr((0..n).map(|_| r.bstr()).collect::<Result<_, _>>()?)
                } else {
                    Array::Variant(
                        (0..n)
                            .map(|_| decode_body(r, depth + 1))
                            .collect::<Result<_, _>>()?,
                    )
                }
            }
            _ => return Err(DecodeError::UnsupportedType(t)),
        };
        return Ok(Variant::Array(a));
    }
    if count != 1 {
        return Err(DecodeError::BadScalarCount(count));
    }
    Ok(match t {
        vt::EMPTY => Variant::Empty,
        vt::I2 => Variant::I2(i16::from_le_bytes(r.array()?)),
        vt::I4 => Variant::I4(i32::from_le_bytes(r.array()?)),
        vt::ERROR => Variant::Error(i32::from_le_bytes(r.array()?)),
        vt::R4 => Variant::R4(f32::from_le_bytes(r.array()?)),
        vt::R8 => Variant::R8(f64::from_le_bytes(r.array()?)),
        vt::DATE => Variant::Date(f64::from_le_bytes(r.array()?)),
        vt::CY => Variant::Cy(i64::from_le_bytes(r.array()?)),
        vt::I8 => Variant::I8(i64::from_le_bytes(r.array()?)),
        vt::BOOL => Variant::Bool(i16::from_le_bytes(r.array()?) != 0),
        vt::UI1 => Variant::Ui1(r.array::<1>()?[0]),
        vt::UI2 => Variant::Ui2(u16::from_le_bytes(r.array()?)),
        vt::UI4 => Variant::Ui4(u32::from_le_bytes(r.array()?)),
        vt::UI8 => Variant::Ui8(u64::from_le_bytes(r.array()?)),
        vt::BSTR => Variant::Bstr(r.bstr()?),
        _ => return Err(DecodeError::UnsupportedType(t)),
    })
}

fn decode_inner(bytes: &[u8], crc: bool) -> Result<Packet, DecodeError> {
    let declared = frame_len(bytes)?.ok_or(DecodeError::Truncated(bytes.len()))?;
    if declared != bytes.len() {
        return Err(DecodeError::LengthMismatch {
            declared,
            actual: bytes.len(),
        });
    }
    let last = bytes[bytes.len() - 1];
    if last != EOT {
        return Err(DecodeError::BadEot(last));
    }
    let mut body_end = bytes.len() - 1;
    if crc {
        if bytes.len() < MIN_PACKET_LEN + 2 {
            return Err(DecodeError::Truncated(bytes.len()));
        }
        body_end -= 2;
        let found = u16::from_le_bytes([bytes[body_end], bytes[body_end + 1]]);
        let computed = crc16_ccitt(&bytes[1..body_end]);
        if found != computed {
            return Err(DecodeError::BadCrc { found, computed });
        }
    }
    let mut r = Reader {
        buf: &bytes[..body_end],
        pos: 5,
    };
    let serial = r.u16()?;
    let reserve = r.u16()?;
    let id = i32::from_le_bytes(r.array()?);
    let argc = r.u16()? as usize;
    // Each argument takes at least 10 bytes (len, vt, count): refuse an impossible argc early.
    if argc.saturating_mul(10) > r.remaining() {
        return Err(DecodeError::Truncated(r.pos));
    }
    let mut args = Vec::with_capacity(argc);
    for index in 0..argc {
        let declared = r.u32()? as usize;
        let start = r.pos;
        let v = decode_body(&mut r, 0)?;
        let used = r.pos - start;
        if used != declared {
            return Err(DecodeError::ArgLength {
                index,
                declared,
                used,
            });
        }
        args.push(v);
    }
    if r.remaining() != 0 {
        return Err(DecodeError::TrailingBytes(r.remaining()));
    }
    Ok(Packet {
        serial,
        reserve,
        id,
        args,
    })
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
    fn service_start_example_frame_byte_for_byte() {
        let expected = hex(
            "01 1E 00 00 00 01 00 00 00 01 00 00 00 01 00 0A 00 00 00 08 00 01 00 00 00 00 00 00 00 04",
        );
        let p = Packet::request(1, func::SERVICE_START, vec![Variant::bstr("")]);
        assert_eq!(p.encode().unwrap(), expected);
        assert_eq!(Packet::decode(&expected).unwrap(), p);
    }

    #[test]
    fn empty_reply_example_frame_byte_for_byte() {
        let expected = hex("01 10 00 00 00 01 00 00 00 00 00 00 00 00 00 04");
        let p = Packet::reply(1, 0, hresult::S_OK, vec![]);
        assert_eq!(p.encode().unwrap(), expected);
        assert_eq!(Packet::decode(&expected).unwrap(), p);
    }

    #[test]
    fn handle_reply_example_frame_ends_byte_for_byte() {
        // protocols.md gives the tail: argc 1, len 10, VT_I4, count 1, 0x1234, EOT.
        let tail = hex("01 00 0A 00 00 00 03 00 01 00 00 00 34 12 00 00 04");
        let p = Packet::reply(7, 0, hresult::S_OK, vec![Variant::I4(0x1234)]);
        let bytes = p.encode().unwrap();
        assert_eq!(bytes.len(), 13 + tail.len());
        assert_eq!(&bytes[13..], &tail[..]);
        let back = Packet::decode(&bytes).unwrap();
        assert_eq!(back.args[0].as_handle(), Some(0x1234));
        assert_eq!(Variant::Ui4(0x1234).as_handle(), Some(0x1234));
    }

    #[test]
    fn bstr_is_utf16le_without_nul() {
        let p = Packet::request(2, func::CONTROLLER_CONNECT, vec![Variant::bstr("Aé")]);
        let b = p.encode().unwrap();
        // len 14 = vt 2 + count 4 + byte_len 4 + 4 bytes of UTF-16 (no NUL).
        assert_eq!(&b[15..19], &14u32.to_le_bytes());
        assert_eq!(&b[25..29], &4u32.to_le_bytes());
        assert_eq!(&b[29..33], &[0x41, 0x00, 0xE9, 0x00]);
    }

    #[test]
    fn nested_variant_arrays_carry_no_len_prefix() {
        let v = Variant::variant_array(vec![
            Variant::r8_array(vec![1.0, 2.0]),
            Variant::bstr("J"),
            Variant::bstr("@E"),
        ]);
        let p = Packet::request(3, func::ROBOT_MOVE, vec![v.clone()]);
        let b = p.encode().unwrap();
        // After the top-level len: vt 0x200C, count 3, then the first element's vt 0x2005 at once.
        assert_eq!(&b[19..21], &0x200Cu16.to_le_bytes());
        assert_eq!(&b[21..25], &3u32.to_le_bytes());
        assert_eq!(&b[25..27], &0x2005u16.to_le_bytes());
        assert_eq!(Packet::decode(&b).unwrap().args, vec![v]);
    }

    #[test]
    fn bool_is_minus_one_and_empty_has_count_one() {
        let b = Packet::request(1, 1, vec![Variant::Bool(true), Variant::Empty])
            .encode()
            .unwrap();
        assert_eq!(&b[19..21], &vt::BOOL.to_le_bytes());
        assert_eq!(&b[25..27], &[0xFF, 0xFF]);
        // VT_EMPTY: len 6, vt 0, count 1.
        assert_eq!(&b[27..37], &[6, 0, 0, 0, 0, 0, 1, 0, 0, 0]);
    }

    #[test]
    fn crc_is_ccitt_false_and_checked() {
        // The CRC-16/CCITT-FALSE check value.
        assert_eq!(crc16_ccitt(b"123456789"), 0x29B1);
        let p = Packet::request(5, func::SERVICE_STOP, vec![Variant::I4(3)]);
        let mut b = p.encode_with_crc().unwrap();
        assert_eq!(b.len(), p.encode().unwrap().len() + 2);
        assert_eq!(Packet::decode_with_crc(&b).unwrap(), p);
        b[16] ^= 1;
        assert!(matches!(
            Packet::decode_with_crc(&b),
            Err(DecodeError::BadCrc { .. })
        ));
    }

    #[test]
    fn bad_frames_are_errors() {
        let good = Packet::reply(1, 0, 0, vec![Variant::I4(1)])
            .encode()
            .unwrap();
        let mut b = good.clone();
        *b.last_mut().unwrap() = 0;
        assert_eq!(Packet::decode(&b), Err(DecodeError::BadEot(0)));
        let mut b = good.clone();
        b[0] = 2;
        assert_eq!(Packet::decode(&b), Err(DecodeError::BadSoh(2)));
        assert!(matches!(
            Packet::decode(&good[..good.len() - 1]),
            Err(DecodeError::LengthMismatch { .. })
        ));
        let mut b = good.clone();
        b[1..5].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(frame_len(&b), Err(DecodeError::BadLength(_))));
        // An array count of 2^32-1 with 8 bytes present is refused, not allocated.
        let mut b = Packet::reply(1, 0, 0, vec![Variant::r8_array(vec![0.0])])
            .encode()
            .unwrap();
        b[21..25].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(Packet::decode(&b).is_err());
    }
}
