//! Tokens of the script language, each with its byte span in the source text.

use super::{ScriptError, Span};

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Tok {
    Int(i64),
    Float(f64),
    Str(String),
    /// A bare identifier: `x`, `true`, `vec3`.
    Ident(String),
    /// `{key}`: always a blackboard key (this engine's notation).
    Key(String),
    /// `@key`: a key of the root blackboard (BT.CPP).
    RootKey(String),
    /// Operators and punctuation, as written.
    Op(&'static str),
}

/// Longest first, so that `:=` wins over `:` and `..` over `.`.
const OPS: &[&str] = &[
    ":=", "+=", "-=", "*=", "/=", "==", "!=", "<=", ">=", "&&", "||", "..", "+", "-", "*", "/",
    "&", "|", "^", "~", "!", "<", ">", "=", "?", ":", "(", ")", ",", ";", ".",
];

/// A script longer than this is refused: one node's code, not a program.
pub const MAX_SCRIPT_LEN: usize = 16 * 1024;

pub(crate) fn lex(text: &str) -> Result<Vec<(Tok, Span)>, ScriptError> {
    if text.len() > MAX_SCRIPT_LEN {
        return Err(ScriptError::new(
            format!(
                "the script is {} bytes long; the limit is {MAX_SCRIPT_LEN}",
                text.len()
            ),
            Span::new(0, 0),
        ));
    }
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let (tok, end) = number(text, i)?;
            out.push((tok, Span::new(start, end)));
            i = end;
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let end = ident_end(b, i);
            out.push((Tok::Ident(text[i..end].to_string()), Span::new(start, end)));
            i = end;
            continue;
        }
        match c {
            b'\'' | b'"' => {
                let Some(len) = text[i + 1..].find(c as char) else {
                    return Err(ScriptError::new("unclosed quote", Span::new(i, b.len()))
                        .help("close the string with the same quote it opens with"));
                };
                let end = i + 1 + len + 1;
                out.push((
                    Tok::Str(text[i + 1..end - 1].to_string()),
                    Span::new(start, end),
                ));
                i = end;
            }
            b'{' => {
                let Some(len) = text[i + 1..].find('}') else {
                    return Err(ScriptError::new("unclosed `{`", Span::new(i, b.len()))
                        .help("a blackboard key is written `{key}`"));
                };
                let end = i + 1 + len + 1;
                let key = text[i + 1..end - 1].trim();
                if !crate::ports::is_valid_key(key) || key == "=" {
                    return Err(ScriptError::new(
                        format!("`{key}` is not a valid blackboard key"),
                        Span::new(start, end),
                    )
                    .help("keys are letters, digits, `_` and `.`, starting with a letter"));
                }
                out.push((Tok::Key(key.to_string()), Span::new(start, end)));
                i = end;
            }
            b'@' => {
                let end = ident_end(b, i + 1);
                if end == i + 1 {
                    return Err(ScriptError::new(
                        "`@` must be followed by a key name",
                        Span::new(i, i + 1),
                    )
                    .help("`@key` is the root blackboard's entry `key`"));
                }
                out.push((
                    Tok::RootKey(text[i + 1..end].to_string()),
                    Span::new(start, end),
                ));
                i = end;
            }
            _ => {
                let rest = &text[i..];
                let Some(op) = OPS.iter().find(|op| rest.starts_with(**op)) else {
                    let ch = rest.chars().next().unwrap_or('?');
                    return Err(ScriptError::new(
                        format!("unexpected character `{ch}`"),
                        Span::new(i, i + ch.len_utf8()),
                    ));
                };
                out.push((Tok::Op(op), Span::new(start, i + op.len())));
                i += op.len();
            }
        }
    }
    Ok(out)
}

fn ident_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
        i += 1;
    }
    i
}

/// A decimal int, a hexadecimal int (`0x1F`) or a float (`1.5`, `.5`, `2e-3`). A `.` followed
/// by `.` or a letter ends the number: `1..2` is a concatenation.
fn number(text: &str, start: usize) -> Result<(Tok, usize), ScriptError> {
    let b = text.as_bytes();
    let mut i = start;
    if b[i] == b'0' && matches!(b.get(i + 1), Some(b'x' | b'X')) {
        i += 2;
        while i < b.len() && b[i].is_ascii_hexdigit() {
            i += 1;
        }
        return i64::from_str_radix(&text[start + 2..i], 16)
            .map(|v| (Tok::Int(v), i))
            .map_err(|_| ScriptError::new("not a hexadecimal int", Span::new(start, i)));
    }
    let mut float = false;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    if i < b.len() && b[i] == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit) {
        float = true;
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < b.len() && matches!(b[i], b'e' | b'E') {
        let mut j = i + 1;
        if j < b.len() && matches!(b[j], b'+' | b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            float = true;
            i = j;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
    }
    if i < b.len() && (b[i].is_ascii_alphabetic() || b[i] == b'_') {
        let end = ident_end(b, i);
        return Err(ScriptError::new(
            format!("`{}` is not a number", &text[start..end]),
            Span::new(start, end),
        ));
    }
    let s = &text[start..i];
    let span = Span::new(start, i);
    if float {
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok((Tok::Float(x), i)),
            _ => Err(ScriptError::new(
                format!("`{s}` is not a finite number"),
                span,
            )),
        }
    } else {
        s.parse::<i64>().map(|v| (Tok::Int(v), i)).map_err(|_| {
            ScriptError::new(format!("`{s}` does not fit a 64-bit int"), span)
                .help("write it as a float (`1e20`) if you mean a float")
        })
    }
}
