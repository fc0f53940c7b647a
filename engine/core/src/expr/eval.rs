//! Evaluation: a walk of the resolved tree over the blackboard. Numbers, bools, vec3s and
//! poses are plain values (no allocation); a string is shared, and only `..` and string `+`
//! allocate. Every failure is an `Err` message naming the sub-expression, never a panic.

use super::Span;
use super::parse::{BinOp, CmpOp, Expr, ExprKind, Func, Stmt, UnOp};
use crate::blackboard::Blackboard;
use crate::value::Value;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// `msg in `the sub-expression``.
fn at(text: &str, span: Span, msg: &str) -> String {
    match text.get(span.range()) {
        Some(s) if !s.is_empty() => format!("{msg} in `{s}`"),
        _ => msg.to_string(),
    }
}

pub(crate) fn exec(s: &Stmt, bb: &mut Blackboard, text: &str) -> Result<(), String> {
    let (target, op, value) = match s {
        Stmt::Expr(e) => return eval(e, bb, text).map(|_| ()),
        Stmt::Assign { target, op, value } => (target, op, value),
    };
    let Some(slot) = target.slot else {
        return Err(at(
            text,
            target.span,
            "the assignment's key was never resolved",
        ));
    };
    let v = eval(value, bb, text)?;
    let v = match op.binop() {
        Some(b) => {
            let old = bb.read(slot).map_err(|e| e.to_string())?.clone();
            binary(b, old, v).map_err(|m| at(text, target.span.to(value.span), &m))?
        }
        None => v,
    };
    bb.write(slot, v)
        .map_err(|e| at(text, target.span, &e.to_string()))
}

pub(crate) fn eval(e: &Expr, bb: &Blackboard, text: &str) -> Result<Value, String> {
    let here = |m: &str| at(text, e.span, m);
    match &e.kind {
        ExprKind::Lit(v) => Ok(v.clone()),
        ExprKind::Slot(s) => bb.read(*s).cloned().map_err(|err| err.to_string()),
        ExprKind::Name(_) => Err(here("a name was never resolved")),
        ExprKind::Unary(op, a) => {
            let v = eval(a, bb, text)?;
            match (op, &v) {
                (UnOp::Neg, Value::Int(i)) => i
                    .checked_neg()
                    .map(Value::Int)
                    .ok_or_else(|| here("integer overflow")),
                (UnOp::Neg, Value::Float(x)) => Ok(Value::Float(-x)),
                (UnOp::Neg, Value::Vec3(x)) => Ok(Value::Vec3(-x)),
                (UnOp::Not, Value::Bool(b)) => Ok(Value::Bool(!b)),
                (UnOp::BitNot, Value::Int(i)) => Ok(Value::Int(!i)),
                _ => Err(here(&format!(
                    "`{}` cannot apply to {} `{v}`",
                    match op {
                        UnOp::Neg => "-",
                        UnOp::Not => "!",
                        UnOp::BitNot => "~",
                    },
                    v.value_type()
                ))),
            }
        }
        ExprKind::Binary(op @ (BinOp::And | BinOp::Or), a, b) => {
            // Short-circuit: the right side is not evaluated when the left decides.
            let l = truth(eval(a, bb, text)?, a.span, text, op.as_str())?;
            if l == (*op == BinOp::Or) {
                return Ok(Value::Bool(l));
            }
            truth(eval(b, bb, text)?, b.span, text, op.as_str()).map(Value::Bool)
        }
        ExprKind::Binary(op, a, b) => {
            let (l, r) = (eval(a, bb, text)?, eval(b, bb, text)?);
            binary(*op, l, r).map_err(|m| here(&m))
        }
        ExprKind::Compare(first, rest) => {
            let mut l = eval(first, bb, text)?;
            for (op, b) in rest {
                let r = eval(b, bb, text)?;
                match compare(&l, *op, &r) {
                    Some(true) => {}
                    Some(false) => return Ok(Value::Bool(false)),
                    None => {
                        return Err(here(&format!(
                            "cannot compare `{l}` ({}) {} `{r}` ({})",
                            l.value_type(),
                            op.as_str(),
                            r.value_type()
                        )));
                    }
                }
                l = r;
            }
            Ok(Value::Bool(true))
        }
        ExprKind::Ternary(c, a, b) => {
            if truth(eval(c, bb, text)?, c.span, text, "?:")? {
                eval(a, bb, text)
            } else {
                eval(b, bb, text)
            }
        }
        ExprKind::Call(f, args) => {
            let mut xs = [0.0; 6];
            for (x, a) in xs.iter_mut().zip(args) {
                let v = eval(a, bb, text)?;
                *x = match v.as_f64() {
                    Some(x) if x.is_finite() => x,
                    _ => {
                        return Err(at(
                            text,
                            a.span,
                            &format!("`{}` takes finite numbers, found `{v}`", f.name()),
                        ));
                    }
                };
            }
            Ok(match f {
                Func::Vec3 => Value::Vec3(Vector3::new(xs[0], xs[1], xs[2])),
                Func::Pose => Value::Pose(Isometry3::from_parts(
                    Translation3::new(xs[0], xs[1], xs[2]),
                    UnitQuaternion::from_euler_angles(xs[3], xs[4], xs[5]),
                )),
            })
        }
        ExprKind::Member(a, axis) => {
            let v = eval(a, bb, text)?;
            let i = (*axis as usize).min(2);
            match &v {
                Value::Vec3(x) => Ok(Value::Float(x[i])),
                Value::Pose(p) => Ok(Value::Float(p.translation.vector[i])),
                _ => Err(here(&format!(
                    "`.x .y .z` read a vec3 or a pose, not {} `{v}`",
                    v.value_type()
                ))),
            }
        }
    }
}

fn truth(v: Value, span: Span, text: &str, op: &str) -> Result<bool, String> {
    v.as_bool().ok_or_else(|| {
        at(
            text,
            span,
            &format!("`{op}` needs a bool, found {} `{v}`", v.value_type()),
        )
    })
}

fn finite(x: f64) -> Result<Value, String> {
    if x.is_finite() {
        Ok(Value::Float(x))
    } else {
        Err("the result is not a finite number".into())
    }
}

/// A binary operator on two values; the error says what went wrong, the caller where.
pub(crate) fn binary(op: BinOp, l: Value, r: Value) -> Result<Value, String> {
    use Value as V;
    let overflow = || "integer overflow".to_string();
    let zero = || "division by zero".to_string();
    match (op, &l, &r) {
        (BinOp::Add, V::Int(a), V::Int(b)) => a.checked_add(*b).map(V::Int).ok_or_else(overflow),
        (BinOp::Sub, V::Int(a), V::Int(b)) => a.checked_sub(*b).map(V::Int).ok_or_else(overflow),
        (BinOp::Mul, V::Int(a), V::Int(b)) => a.checked_mul(*b).map(V::Int).ok_or_else(overflow),
        (BinOp::BitAnd, V::Int(a), V::Int(b)) => Ok(V::Int(a & b)),
        (BinOp::BitOr, V::Int(a), V::Int(b)) => Ok(V::Int(a | b)),
        (BinOp::BitXor, V::Int(a), V::Int(b)) => Ok(V::Int(a ^ b)),
        (BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div, _, _)
            if l.as_f64().is_some() && r.as_f64().is_some() =>
        {
            let (a, b) = (l.as_f64().unwrap_or(0.0), r.as_f64().unwrap_or(0.0));
            match op {
                BinOp::Add => finite(a + b),
                BinOp::Sub => finite(a - b),
                BinOp::Mul => finite(a * b),
                _ if b == 0.0 => Err(zero()),
                _ => finite(a / b),
            }
        }
        (BinOp::Add, V::String(a), V::String(b)) => Ok(V::String(format!("{a}{b}").into())),
        (BinOp::Add, V::Vec3(a), V::Vec3(b)) => Ok(V::Vec3(a + b)),
        (BinOp::Sub, V::Vec3(a), V::Vec3(b)) => Ok(V::Vec3(a - b)),
        (BinOp::Mul, V::Vec3(v), s) | (BinOp::Mul, s, V::Vec3(v)) if s.as_f64().is_some() => {
            vec3(v * s.as_f64().unwrap_or(0.0))
        }
        (BinOp::Div, V::Vec3(v), s) if s.as_f64().is_some() => match s.as_f64() {
            Some(d) if d != 0.0 => vec3(v / d),
            _ => Err(zero()),
        },
        (BinOp::Concat, _, _) if concatenable(&l) && concatenable(&r) => {
            Ok(V::String(format!("{l}{r}").into()))
        }
        _ => Err(format!(
            "`{}` cannot apply to {} `{l}` and {} `{r}`",
            op.as_str(),
            l.value_type(),
            r.value_type()
        )),
    }
}

fn vec3(v: Vector3<f64>) -> Result<Value, String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Value::Vec3(v))
    } else {
        Err("the result is not a finite vector".into())
    }
}

fn concatenable(v: &Value) -> bool {
    matches!(
        v,
        Value::String(_) | Value::Int(_) | Value::Float(_) | Value::Bool(_)
    )
}

/// Comparison as the older conditions did it: numbers by value across int and float (exactly,
/// without BT.CPP's epsilon), strings in byte order, bools and other values equal or not.
pub(crate) fn compare(a: &Value, op: CmpOp, b: &Value) -> Option<bool> {
    use std::cmp::Ordering;
    let ord: Option<Ordering> = match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x.partial_cmp(&y),
        _ => match (a, b) {
            (Value::String(x), Value::String(y)) => Some(x.cmp(y)),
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
