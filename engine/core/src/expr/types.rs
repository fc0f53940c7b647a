//! Name resolution and static types: what the build knows at load.
//!
//! Bare names are resolved once the whole tree is built, so that a key used anywhere in the
//! tree's scope counts as known. Types come from the entries' types (`any` = unknown until
//! run time): a mismatch between known types is a load error; an unknown one is checked at
//! run time.

use super::parse::{AssignOp, BinOp, CmpOp, Expr, ExprKind, Name, Stmt, UnOp};
use super::{Mode, Program, ScriptError, Span};
use crate::blackboard::SlotId;
use crate::value::{Value, ValueType};

/// How a script's names meet the tree: implemented by the builder for one node's scope.
pub trait Resolve {
    /// A registered enum (BT.CPP's `registerScriptingEnum`).
    fn enum_value(&self, name: &str) -> Option<i64>;
    /// The slot of a key the tree already uses in this scope (bare names, `=` targets).
    fn known(&mut self, key: &str) -> Option<SlotId>;
    /// The slot of a key, created on first use (`{key}`, `:=` targets).
    fn key(&mut self, key: &str) -> SlotId;
    /// The slot of a root-scope key (`@key`), created on first use.
    fn root_key(&mut self, key: &str) -> SlotId;
    /// The slot of a root-scope key the tree already uses.
    fn known_root(&mut self, key: &str) -> Option<SlotId>;
    /// Keys and enums worth suggesting for a misspelt name.
    fn candidates(&self) -> Vec<String>;
    fn slot_type(&self, slot: SlotId) -> ValueType;
    fn slot_name(&self, slot: SlotId) -> String;
    /// Fixes the type of an `any` entry that an assignment writes; `Err` names the conflict.
    fn assign_type(&mut self, slot: SlotId, ty: ValueType) -> Result<(), String>;
}

/// Calls `f` on every expression node, parents first.
pub(crate) fn visit<'e>(e: &'e Expr, f: &mut impl FnMut(&'e Expr)) {
    f(e);
    match &e.kind {
        ExprKind::Lit(_) | ExprKind::Name(_) | ExprKind::Slot(_) => {}
        ExprKind::Unary(_, a) | ExprKind::Member(a, _) => visit(a, f),
        ExprKind::Binary(_, a, b) => {
            visit(a, f);
            visit(b, f);
        }
        ExprKind::Compare(a, rest) => {
            visit(a, f);
            rest.iter().for_each(|(_, b)| visit(b, f));
        }
        ExprKind::Ternary(a, b, c) => {
            visit(a, f);
            visit(b, f);
            visit(c, f);
        }
        ExprKind::Call(_, args) => args.iter().for_each(|a| visit(a, f)),
    }
}

fn visit_mut(e: &mut Expr, f: &mut impl FnMut(&mut Expr)) {
    f(e);
    match &mut e.kind {
        ExprKind::Lit(_) | ExprKind::Name(_) | ExprKind::Slot(_) => {}
        ExprKind::Unary(_, a) | ExprKind::Member(a, _) => visit_mut(a, f),
        ExprKind::Binary(_, a, b) => {
            visit_mut(a, f);
            visit_mut(b, f);
        }
        ExprKind::Compare(a, rest) => {
            visit_mut(a, f);
            rest.iter_mut().for_each(|(_, b)| visit_mut(b, f));
        }
        ExprKind::Ternary(a, b, c) => {
            visit_mut(a, f);
            visit_mut(b, f);
            visit_mut(c, f);
        }
        ExprKind::Call(_, args) => args.iter_mut().for_each(|a| visit_mut(a, f)),
    }
}

/// `{mode} == insert`: a bare name compared (one comparison) with a `{key}`, the one form in
/// which this engine's older conditions read a bare word as a string. Syntactic: call it on
/// the parsed tree, before [`Program::bind_keys`] turns `{key}`s into slots.
pub(crate) fn legacy_bare(e: &Expr) -> Option<(&str, Span)> {
    let ExprKind::Compare(a, rest) = &e.kind else {
        return None;
    };
    let [(_, b)] = rest.as_slice() else {
        return None;
    };
    let braced = |e: &Expr| matches!(e.kind, ExprKind::Name(Name::Braced(_)));
    match (super::is_bare(a), super::is_bare(b)) {
        (Some(w), None) if braced(b) => Some((w, a.span)),
        (None, Some(w)) if braced(a) => Some((w, b.span)),
        _ => None,
    }
}

fn exprs_mut(stmts: &mut [Stmt]) -> impl Iterator<Item = &mut Expr> {
    stmts.iter_mut().map(|s| match s {
        Stmt::Expr(e) | Stmt::Assign { value: e, .. } => e,
    })
}

impl Program {
    /// Binds what names a key whatever the tree holds: `{key}`, `@key` and `:=` targets.
    pub fn bind_keys(&mut self, r: &mut dyn Resolve) {
        for e in exprs_mut(&mut self.stmts) {
            visit(e, &mut |e| {
                if let Some((_, span)) = legacy_bare(e) {
                    self.legacy.push(span);
                }
            });
        }
        for s in self.stmts.iter_mut() {
            if let Stmt::Assign { target, op, .. } = s {
                target.slot = match (&target.name, op) {
                    (Name::Braced(k) | Name::Bare(k), AssignOp::Create) => Some(r.key(k)),
                    (Name::Root(k), AssignOp::Create) => Some(r.root_key(k)),
                    // `=` and the compound forms need an existing entry: resolved with the
                    // bare names, once every key of the tree is known.
                    _ => None,
                };
            }
        }
        for e in exprs_mut(&mut self.stmts) {
            visit_mut(e, &mut |e| match &e.kind {
                ExprKind::Name(Name::Braced(k)) => e.kind = ExprKind::Slot(r.key(k)),
                ExprKind::Name(Name::Root(k)) => e.kind = ExprKind::Slot(r.root_key(k)),
                _ => {}
            });
        }
    }

    /// Resolves the bare names and checks the types. Call once every key of the tree is
    /// bound; on success the program is ready for [`Program::into_condition`] or
    /// [`Program::into_script`].
    pub fn resolve(&mut self, r: &mut dyn Resolve) -> Result<(), Vec<ScriptError>> {
        let text = self.text.clone();
        let legacy = std::mem::take(&mut self.legacy);
        let mut errors = Vec::new();
        for s in self.stmts.iter_mut() {
            if let Stmt::Assign { target, op, .. } = s
                && target.slot.is_none()
            {
                let (found, k) = match &target.name {
                    Name::Bare(k) | Name::Braced(k) => (r.known(k), k),
                    Name::Root(k) => (r.known_root(k), k),
                };
                match found {
                    Some(slot) => target.slot = Some(slot),
                    None => errors.push(
                        ScriptError::new(
                            format!("`{}` assigns to an existing entry, and nothing in the tree uses `{k}`", op.as_str()),
                            target.span,
                        )
                        .help(match did_you_mean(k, r) {
                            Some(s) => format!("did you mean `{s}`? `{k} := …` creates an entry"),
                            None => format!("`{k} := …` creates it (BT.CPP's `=` also needs an existing entry)"),
                        }),
                    ),
                }
            }
        }
        for e in exprs_mut(&mut self.stmts) {
            // The legacy strings first: their meaning depends on the position.
            visit_mut(e, &mut |e| {
                let ExprKind::Name(Name::Bare(w)) = &e.kind else {
                    return;
                };
                if !legacy.contains(&e.span) {
                    return;
                }
                let (w, span) = (w.clone(), e.span);
                if let Some(v) = r.enum_value(&w) {
                    e.kind = ExprKind::Lit(Value::Int(v));
                } else if r.known(&w).is_some() {
                    errors.push(
                        ScriptError::new(format!("`{w}` is ambiguous: a key of this tree, or the string '{w}'"), span)
                            .help(format!("write `{{{w}}}` for the entry or `'{w}'` for the string (older conditions here read a bare word compared with a `{{key}}` as a string; BT.CPP reads it as the entry)")),
                    );
                    e.kind = ExprKind::Lit(Value::string(&w));
                } else {
                    e.kind = ExprKind::Lit(Value::string(&w));
                }
            });
            visit_mut(e, &mut |e| {
                let ExprKind::Name(Name::Bare(w)) = &e.kind else {
                    return;
                };
                if let Some(v) = r.enum_value(w) {
                    e.kind = ExprKind::Lit(Value::Int(v));
                } else if let Some(slot) = r.known(w) {
                    e.kind = ExprKind::Slot(slot);
                } else {
                    let fixed = replace_span(&text, e.span, &format!("{{{w}}}"));
                    let help = match did_you_mean(w, r) {
                        Some(s) => format!(
                            "did you mean `{s}`? For an entry set only at run time write `{fixed}`; for a string, `'{w}'`"
                        ),
                        None => format!(
                            "for an entry set only at run time (`--set`) write `{fixed}`; for a string, `'{w}'`"
                        ),
                    };
                    errors.push(
                        ScriptError::new(
                            format!("`{w}` is not a blackboard key of this tree or an enum"),
                            e.span,
                        )
                        .help(help),
                    );
                }
            });
        }
        for s in self.stmts.iter() {
            let res = match s {
                Stmt::Expr(e) => ty(e, r).and_then(|t| match self.mode {
                    Mode::Condition if t != ValueType::Any && t != ValueType::BOOL => {
                        Err(ScriptError::new(
                            format!("a condition must be a bool, but this is {t}"),
                            e.span,
                        )
                        .help("compare it: `{x} > 0`, `{name} == 'left'`"))
                    }
                    _ => Ok(()),
                }),
                Stmt::Assign { target, op, value } => {
                    assign_types(target.slot, *op, value, target.span, r)
                }
            };
            if let Err(e) = res {
                errors.push(e);
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}

fn did_you_mean(w: &str, r: &dyn Resolve) -> Option<String> {
    let c = r.candidates();
    crate::build::did_you_mean(w, c.iter().map(String::as_str))
}

fn replace_span(text: &str, span: Span, with: &str) -> String {
    let mut s = text.to_string();
    if text.get(span.range()).is_some() {
        s.replace_range(span.range(), with);
    }
    s
}

fn assign_types(
    slot: Option<SlotId>,
    op: AssignOp,
    value: &Expr,
    span: Span,
    r: &mut dyn Resolve,
) -> Result<(), ScriptError> {
    let t = ty(value, r)?;
    let Some(slot) = slot else {
        return Ok(()); // reported by the resolution
    };
    let held = r.slot_type(slot);
    let t = match op.binop() {
        Some(b) => binary_type(b, held, t, span)?,
        None => t,
    };
    let name = r.slot_name(slot);
    if t == ValueType::Any {
        return Ok(());
    }
    if held == ValueType::Any {
        return r
            .assign_type(slot, t)
            .map_err(|m| ScriptError::new(m, span));
    }
    if held == t || (held == ValueType::FLOAT && t == ValueType::INT) {
        return Ok(());
    }
    Err(ScriptError::new(
        format!(
            "`{{{name}}}` holds {held}, but `{}` assigns {t}",
            op.as_str()
        ),
        span,
    )
    .help(if held == ValueType::INT && t == ValueType::FLOAT {
        "an int entry takes an int; `/` always gives a float".to_string()
    } else {
        "one key holds one type; use another key".to_string()
    }))
}

fn numeric(t: ValueType) -> bool {
    t == ValueType::INT || t == ValueType::FLOAT
}

/// The static type of an expression; `any` when it depends on entries not typed at load.
pub(crate) fn ty(e: &Expr, r: &dyn Resolve) -> Result<ValueType, ScriptError> {
    use ValueType as T;
    let any = T::Any;
    Ok(match &e.kind {
        ExprKind::Lit(v) => v.value_type(),
        ExprKind::Slot(s) => r.slot_type(*s),
        ExprKind::Name(_) => any,
        ExprKind::Unary(op, a) => {
            let t = ty(a, r)?;
            let (ok, out, what) = match op {
                UnOp::Neg => (
                    numeric(t) || t == T::VEC3,
                    t,
                    "`-` takes a number or a vec3",
                ),
                UnOp::Not => (t == T::BOOL, T::BOOL, "`!` takes a bool"),
                UnOp::BitNot => (t == T::INT, T::INT, "`~` takes an int"),
            };
            if t != any && !ok {
                return Err(ScriptError::new(format!("{what}, found {t}"), e.span));
            }
            if t == any && *op == UnOp::Neg {
                any
            } else {
                out
            }
        }
        ExprKind::Binary(op, a, b) => {
            let (ta, tb) = (ty(a, r)?, ty(b, r)?);
            binary_type(*op, ta, tb, e.span)?
        }
        ExprKind::Compare(first, rest) => {
            let mut lt = ty(first, r)?;
            for (op, b) in rest {
                let rt = ty(b, r)?;
                let ordered = !matches!(op, CmpOp::Eq | CmpOp::Ne);
                let ok = lt == any
                    || rt == any
                    || (numeric(lt) && numeric(rt))
                    || (lt == rt && (!ordered || lt == T::STRING));
                if !ok {
                    return Err(ScriptError::new(
                        format!("`{}` cannot compare {lt} with {rt}", op.as_str()),
                        e.span,
                    ));
                }
                lt = rt;
            }
            T::BOOL
        }
        ExprKind::Ternary(c, a, b) => {
            let tc = ty(c, r)?;
            if tc != any && tc != T::BOOL {
                return Err(ScriptError::new(
                    format!("the condition of `?:` must be a bool, found {tc}"),
                    c.span,
                ));
            }
            let (ta, tb) = (ty(a, r)?, ty(b, r)?);
            if ta == tb {
                ta
            } else if ta == any || tb == any {
                any
            } else if numeric(ta) && numeric(tb) {
                T::FLOAT
            } else {
                return Err(ScriptError::new(
                    format!("the branches of `?:` give {ta} and {tb}"),
                    e.span,
                ));
            }
        }
        ExprKind::Call(f, args) => {
            for a in args {
                let t = ty(a, r)?;
                if t != any && !numeric(t) {
                    return Err(ScriptError::new(
                        format!("`{}` takes numbers, found {t}", f.name()),
                        a.span,
                    ));
                }
            }
            match f {
                super::parse::Func::Vec3 => T::VEC3,
                super::parse::Func::Pose => T::POSE,
            }
        }
        ExprKind::Member(a, _) => {
            let t = ty(a, r)?;
            if t != any && t != T::VEC3 && t != T::POSE {
                return Err(ScriptError::new(
                    format!("`.x .y .z` read a vec3 or a pose, found {t}"),
                    e.span,
                ));
            }
            T::FLOAT
        }
    })
}

/// The result type of a binary operator, or the located reason it does not apply.
pub(crate) fn binary_type(
    op: BinOp,
    a: ValueType,
    b: ValueType,
    span: Span,
) -> Result<ValueType, ScriptError> {
    use ValueType as T;
    let any = T::Any;
    let err = |what: &str| {
        Err(ScriptError::new(
            format!("`{}` {what}, found {a} and {b}", op.as_str()),
            span,
        ))
    };
    let num = |t: T| numeric(t) || t == any;
    match op {
        BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div => {
            let vec = |t: T| t == T::VEC3;
            let out = match (a, b) {
                (T::INT, T::INT) if op == BinOp::Div => T::FLOAT,
                (T::INT, T::INT) => T::INT,
                (x, y) if numeric(x) && numeric(y) => T::FLOAT,
                (T::STRING, T::STRING) if op == BinOp::Add => T::STRING,
                (x, y) if vec(x) && vec(y) && matches!(op, BinOp::Add | BinOp::Sub) => T::VEC3,
                (x, y) if vec(x) && num(y) && matches!(op, BinOp::Mul | BinOp::Div) => T::VEC3,
                (x, y) if num(x) && vec(y) && op == BinOp::Mul => T::VEC3,
                (x, y) if x == any && (num(y) || vec(y) || y == T::STRING) => any,
                (x, y) if y == any && (num(x) || vec(x) || x == T::STRING) => any,
                _ => {
                    return err(match op {
                        BinOp::Add => "takes numbers, vec3s or strings",
                        BinOp::Sub => "takes numbers or vec3s",
                        _ => "takes numbers (or a vec3 and a number)",
                    });
                }
            };
            Ok(out)
        }
        BinOp::Concat => {
            let ok = |t: T| matches!(t, T::Any) || t == T::STRING || t == T::BOOL || numeric(t);
            if ok(a) && ok(b) {
                Ok(T::STRING)
            } else {
                err("joins strings, numbers and bools")
            }
        }
        BinOp::BitAnd | BinOp::BitOr | BinOp::BitXor => {
            if (a == T::INT || a == any) && (b == T::INT || b == any) {
                Ok(T::INT)
            } else {
                err("takes ints")
            }
        }
        BinOp::And | BinOp::Or => {
            if (a == T::BOOL || a == any) && (b == T::BOOL || b == any) {
                Ok(T::BOOL)
            } else {
                err("takes bools")
            }
        }
    }
}
