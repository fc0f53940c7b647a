//! Blackboard comparisons: the condition language of guards and the `Check` leaf.
//!
//! Grammar, parsed once at load: `[!] operand [op operand]`, where an operand is `{key}`, a
//! number, `true`/`false`, a quoted string or a bare word (a string), and `op` is one of
//! `== != < <= > >=`. A lone operand must be a bool.

use crate::blackboard::{Blackboard, SlotId};
use crate::value::Value;
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmpOp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    fn as_str(self) -> &'static str {
        match self {
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

/// An operand before key resolution.
#[derive(Debug, Clone, PartialEq)]
pub enum RawOperand {
    Key(String),
    Const(Value),
}

/// A parsed, unresolved condition.
#[derive(Debug, Clone, PartialEq)]
pub struct RawCondition {
    pub negate: bool,
    pub lhs: RawOperand,
    pub rhs: Option<(CmpOp, RawOperand)>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Operand {
    Entry(SlotId),
    Const(Value),
}

/// A condition whose keys are resolved to blackboard slots.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub(crate) negate: bool,
    pub(crate) lhs: Operand,
    pub(crate) rhs: Option<(CmpOp, Operand)>,
    pub(crate) text: Box<str>,
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Why a condition text does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{message} (in `{text}`); a condition looks like `{{key}} >= 5.0`, `{{done}}` or `!{{done}}`"
)]
pub struct ParseError {
    pub message: String,
    pub text: String,
}

pub fn parse(text: &str) -> Result<RawCondition, ParseError> {
    let err = |m: &str| ParseError {
        message: m.to_string(),
        text: text.to_string(),
    };
    let mut s = text.trim();
    let negate = if let Some(rest) = s.strip_prefix('!') {
        if rest.starts_with('=') {
            return Err(err("`!=` needs a left operand"));
        }
        s = rest.trim_start();
        true
    } else {
        false
    };
    let (lhs, rest) = operand(s).map_err(|m| err(&m))?;
    let rest = rest.trim_start();
    if rest.is_empty() {
        return Ok(RawCondition {
            negate,
            lhs,
            rhs: None,
        });
    }
    if negate {
        return Err(err(
            "`!` applies to a lone operand; write `a != b` to negate a comparison",
        ));
    }
    let ops = [
        ("==", CmpOp::Eq),
        ("!=", CmpOp::Ne),
        ("<=", CmpOp::Le),
        (">=", CmpOp::Ge),
        ("<", CmpOp::Lt),
        (">", CmpOp::Gt),
    ];
    let Some((tok, op)) = ops.iter().find(|(tok, _)| rest.starts_with(tok)) else {
        return Err(err(&format!(
            "expected a comparison operator (== != < <= > >=), found `{rest}`"
        )));
    };
    let (rhs, tail) = operand(rest[tok.len()..].trim_start()).map_err(|m| err(&m))?;
    if !tail.trim().is_empty() {
        return Err(err(&format!(
            "unexpected `{}` after the comparison",
            tail.trim()
        )));
    }
    Ok(RawCondition {
        negate,
        lhs,
        rhs: Some((*op, rhs)),
    })
}

fn operand(s: &str) -> Result<(RawOperand, &str), String> {
    if s.is_empty() {
        return Err("expected an operand".into());
    }
    if let Some(rest) = s.strip_prefix('{') {
        let end = rest.find('}').ok_or("unclosed `{`")?;
        let key = rest[..end].trim();
        if !crate::ports::is_valid_key(key) || key == "=" {
            return Err(format!("`{key}` is not a valid blackboard key"));
        }
        return Ok((RawOperand::Key(key.to_string()), &rest[end + 1..]));
    }
    for q in ['\'', '"'] {
        if let Some(rest) = s.strip_prefix(q) {
            let end = rest.find(q).ok_or("unclosed quote")?;
            return Ok((
                RawOperand::Const(Value::string(&rest[..end])),
                &rest[end + 1..],
            ));
        }
    }
    let end = s
        .find(|c: char| c.is_whitespace() || "=!<>".contains(c))
        .unwrap_or(s.len());
    let word = &s[..end];
    let v = match word {
        "true" => Value::Bool(true),
        "false" => Value::Bool(false),
        _ => {
            if let Ok(i) = word.parse::<i64>() {
                Value::Int(i)
            } else if let Ok(f) = word.parse::<f64>() {
                Value::Float(f)
            } else {
                Value::string(word)
            }
        }
    };
    Ok((RawOperand::Const(v), &s[end..]))
}

impl Condition {
    pub(crate) fn evaluate(&self, bb: &Blackboard) -> Result<bool, String> {
        let get = |o: &Operand| -> Result<Value, String> {
            match o {
                Operand::Const(v) => Ok(v.clone()),
                Operand::Entry(id) => bb.read(*id).cloned().map_err(|e| e.to_string()),
            }
        };
        let lhs = get(&self.lhs)?;
        let Some((op, rhs)) = &self.rhs else {
            let b = lhs
                .as_bool()
                .ok_or_else(|| format!("`{}` is used as a bool but holds `{lhs}`", self.text))?;
            return Ok(b != self.negate);
        };
        let rhs = get(rhs)?;
        compare(&lhs, *op, &rhs).ok_or_else(|| {
            format!(
                "cannot compare `{lhs}` ({}) {} `{rhs}` ({}) in `{}`",
                lhs.value_type(),
                op.as_str(),
                rhs.value_type(),
                self.text
            )
        })
    }
}

fn compare(a: &Value, op: CmpOp, b: &Value) -> Option<bool> {
    use std::cmp::Ordering;
    let ord: Option<Ordering> = match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x.partial_cmp(&y),
        _ => match (a, b) {
            (Value::String(x), Value::String(y)) => Some(x.cmp(y)),
            (Value::Bool(x), Value::Bool(y)) if matches!(op, CmpOp::Eq | CmpOp::Ne) => {
                Some(x.cmp(y))
            }
            _ if matches!(op, CmpOp::Eq | CmpOp::Ne) && a.value_type() == b.value_type() => {
                return Some((a == b) == (op == CmpOp::Eq));
            }
            _ => None,
        },
    };
    let ord = ord?;
    Some(match op {
        CmpOp::Eq => ord == Ordering::Equal,
        CmpOp::Ne => ord != Ordering::Equal,
        CmpOp::Lt => ord == Ordering::Less,
        CmpOp::Le => ord != Ordering::Greater,
        CmpOp::Gt => ord == Ordering::Greater,
        CmpOp::Ge => ord != Ordering::Less,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_comparisons() {
        let c = parse("{force} >= 5.5").unwrap();
        assert_eq!(c.lhs, RawOperand::Key("force".into()));
        assert_eq!(
            c.rhs,
            Some((CmpOp::Ge, RawOperand::Const(Value::Float(5.5))))
        );
        let c = parse("!{done}").unwrap();
        assert!(c.negate && c.rhs.is_none());
        let c = parse("{arm} == 'left'").unwrap();
        assert_eq!(c.rhs.unwrap().1, RawOperand::Const(Value::string("left")));
    }

    #[test]
    fn rejects_garbage_with_a_hint() {
        for bad in [
            "",
            "{x} ~ 3",
            "{x} == ",
            "{x",
            "!{x} == 3",
            "{x} == 3 4",
            "{1x}",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(
                e.to_string().contains("a condition looks like"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn compares_across_int_and_float() {
        assert_eq!(
            compare(&Value::Int(3), CmpOp::Lt, &Value::Float(3.5)),
            Some(true)
        );
        assert_eq!(
            compare(&Value::string("a"), CmpOp::Lt, &Value::Int(1)),
            None
        );
        assert_eq!(
            compare(&Value::Bool(true), CmpOp::Eq, &Value::Bool(true)),
            Some(true)
        );
    }
}
