//! The syntax tree and its parser (precedence climbing, one function per level).
//!
//! Levels, lowest first: `?:` (right-associative) · `&&` `||` (one level, as in BT.CPP; mixing
//! them needs parentheses) · comparisons (chained: `a < b < c`) · `..` · the arithmetic group
//! `+ -` < `* /`, or the bitwise group `| ^` < `&` (mixing the groups needs parentheses, as in
//! BT.CPP) · prefix `- ! ~` · postfix `.x .y .z` · atoms.

use super::lex::{Tok, lex};
use super::{ScriptError, Span};
use crate::blackboard::SlotId;
use crate::value::Value;

/// How deep parentheses, prefixes and ternaries may nest (the parser recurses).
pub const MAX_DEPTH: usize = 64;

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Name {
    /// `{key}`.
    Braced(String),
    /// `key`: a key or an enum, decided once the tree's keys are known.
    Bare(String),
    /// `@key`.
    Root(String),
}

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
    pub fn as_str(self) -> &'static str {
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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Concat,
    BitAnd,
    BitOr,
    BitXor,
    And,
    Or,
}

impl BinOp {
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Concat => "..",
            BinOp::BitAnd => "&",
            BinOp::BitOr => "|",
            BinOp::BitXor => "^",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum UnOp {
    Neg,
    Not,
    BitNot,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Func {
    Vec3,
    Pose,
}

impl Func {
    pub(crate) fn arity(self) -> usize {
        match self {
            Func::Vec3 => 3,
            Func::Pose => 6,
        }
    }
    pub(crate) fn name(self) -> &'static str {
        match self {
            Func::Vec3 => "vec3",
            Func::Pose => "pose",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ExprKind {
    Lit(Value),
    /// A name not resolved yet (only before the build's resolution step).
    Name(Name),
    Slot(SlotId),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `a < b <= c`: every adjacent pair must hold.
    Compare(Box<Expr>, Vec<(CmpOp, Expr)>),
    Ternary(Box<Expr>, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
    /// `.x`, `.y`, `.z` (0, 1, 2) of a vec3 or a pose's position.
    Member(Box<Expr>, u8),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AssignOp {
    /// `:=` creates the entry if needed.
    Create,
    /// `=` assigns to an entry that exists.
    Set,
    Add,
    Sub,
    Mul,
    Div,
}

impl AssignOp {
    pub fn as_str(self) -> &'static str {
        match self {
            AssignOp::Create => ":=",
            AssignOp::Set => "=",
            AssignOp::Add => "+=",
            AssignOp::Sub => "-=",
            AssignOp::Mul => "*=",
            AssignOp::Div => "/=",
        }
    }
    /// The arithmetic of a compound assignment.
    pub(crate) fn binop(self) -> Option<BinOp> {
        match self {
            AssignOp::Add => Some(BinOp::Add),
            AssignOp::Sub => Some(BinOp::Sub),
            AssignOp::Mul => Some(BinOp::Mul),
            AssignOp::Div => Some(BinOp::Div),
            AssignOp::Create | AssignOp::Set => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Target {
    pub name: Name,
    pub slot: Option<SlotId>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Stmt {
    Assign {
        target: Target,
        op: AssignOp,
        value: Expr,
    },
    Expr(Expr),
}

/// Parses `;`-separated statements (empty ones allowed, e.g. a trailing `;`).
pub(crate) fn parse_statements(text: &str) -> Result<Vec<Stmt>, ScriptError> {
    let toks = lex(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        end: text.len(),
    };
    let mut stmts = Vec::new();
    loop {
        while p.eat(";") {}
        if p.pos >= p.toks.len() {
            break;
        }
        stmts.push(p.statement()?);
        if p.pos < p.toks.len() && !p.eat(";") {
            let (tok, span) = &p.toks[p.pos];
            let hint = match tok {
                Tok::Op("=") => "`=` assigns to a key (`x = 1`, `{x} = 1`); compare with `==`",
                Tok::Op("~" | "!") => {
                    "`~` and `!` go before their operand (`~x`, `!x`); the comparison operators are == != < <= > >="
                }
                _ => "expected an operator (`+`, `==`, `&&`, …) here, or `;` between statements",
            };
            return Err(
                ScriptError::new(format!("unexpected {}", describe(tok)), *span).help(hint),
            );
        }
    }
    if stmts.is_empty() {
        return Err(
            ScriptError::new("the script is empty", Span::new(0, text.len()))
                .help("write an expression like `{x} >= 5.0` or statements like `x := 1`"),
        );
    }
    Ok(stmts)
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Int(i) => format!("number `{i}`"),
        Tok::Float(x) => format!("number `{x}`"),
        Tok::Str(s) => format!("string '{s}'"),
        Tok::Ident(s) => format!("name `{s}`"),
        Tok::Key(k) => format!("`{{{k}}}`"),
        Tok::RootKey(k) => format!("`@{k}`"),
        Tok::Op(o) => format!("`{o}`"),
    }
}

struct Parser {
    toks: Vec<(Tok, Span)>,
    pos: usize,
    depth: usize,
    /// The text's length: where "end of script" errors point.
    end: usize,
}

const ASSIGN_OPS: [(&str, AssignOp); 6] = [
    (":=", AssignOp::Create),
    ("=", AssignOp::Set),
    ("+=", AssignOp::Add),
    ("-=", AssignOp::Sub),
    ("*=", AssignOp::Mul),
    ("/=", AssignOp::Div),
];

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|(t, _)| t)
    }
    fn peek_op(&self) -> Option<&'static str> {
        match self.peek() {
            Some(Tok::Op(o)) => Some(o),
            _ => None,
        }
    }
    fn span_here(&self) -> Span {
        self.toks
            .get(self.pos)
            .map_or(Span::new(self.end, self.end), |(_, s)| *s)
    }
    fn eat(&mut self, op: &str) -> bool {
        if self.peek_op() == Some(op) {
            self.pos += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, op: &str, what: &str) -> Result<Span, ScriptError> {
        let span = self.span_here();
        if self.eat(op) {
            return Ok(span);
        }
        let found = match self.peek() {
            Some(t) => describe(t),
            None => "the end of the script".into(),
        };
        Err(ScriptError::new(
            format!("expected `{op}` {what}, found {found}"),
            span,
        ))
    }
    fn enter(&mut self) -> Result<(), ScriptError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ScriptError::new(
                format!("the expression nests deeper than {MAX_DEPTH} levels"),
                self.span_here(),
            ));
        }
        Ok(())
    }

    fn statement(&mut self) -> Result<Stmt, ScriptError> {
        let is_assign = self
            .peek_op_at(self.pos + 1)
            .is_some_and(|o| ASSIGN_OPS.iter().any(|(s, _)| *s == o));
        let target = match self.peek() {
            Some(Tok::Ident(s)) if is_assign => Some(Name::Bare(s.clone())),
            Some(Tok::Key(s)) if is_assign => Some(Name::Braced(s.clone())),
            Some(Tok::RootKey(s)) if is_assign => Some(Name::Root(s.clone())),
            _ => None,
        };
        let Some(name) = target else {
            return Ok(Stmt::Expr(self.expression()?));
        };
        let span = self.toks[self.pos].1;
        let op_tok = self.peek_op_at(self.pos + 1);
        let op = ASSIGN_OPS
            .iter()
            .find(|(s, _)| Some(*s) == op_tok)
            .map(|(_, op)| *op)
            .unwrap_or(AssignOp::Set);
        if let Name::Bare(n) = &name
            && matches!(n.as_str(), "true" | "false")
        {
            return Err(ScriptError::new(format!("cannot assign to `{n}`"), span));
        }
        self.pos += 2;
        let value = self.expression()?;
        Ok(Stmt::Assign {
            target: Target {
                name,
                slot: None,
                span,
            },
            op,
            value,
        })
    }

    fn peek_op_at(&self, i: usize) -> Option<&'static str> {
        match self.toks.get(i) {
            Some((Tok::Op(o), _)) => Some(o),
            _ => None,
        }
    }

    pub(crate) fn expression(&mut self) -> Result<Expr, ScriptError> {
        self.enter()?;
        let cond = self.logical()?;
        let e = if self.eat("?") {
            let then = self.expression()?;
            self.expect(":", "between the branches of `?:`")?;
            let other = self.expression()?;
            let span = cond.span.to(other.span);
            Expr {
                kind: ExprKind::Ternary(Box::new(cond), Box::new(then), Box::new(other)),
                span,
            }
        } else {
            cond
        };
        self.depth -= 1;
        Ok(e)
    }

    fn logical(&mut self) -> Result<Expr, ScriptError> {
        let mut lhs = self.comparison()?;
        let mut seen: Option<BinOp> = None;
        loop {
            let op = match self.peek_op() {
                Some("&&") => BinOp::And,
                Some("||") => BinOp::Or,
                _ => return Ok(lhs),
            };
            if seen.is_some_and(|s| s != op) {
                return Err(ScriptError::new(
                    "`&&` and `||` mixed without parentheses",
                    self.span_here(),
                )
                .help("BT.CPP gives them one precedence (left to right), most languages bind `&&` tighter: write `(a && b) || c` or `a && (b || c)`"));
            }
            seen = Some(op);
            self.pos += 1;
            let rhs = self.comparison()?;
            lhs = binary(op, lhs, rhs);
        }
    }

    fn comparison(&mut self) -> Result<Expr, ScriptError> {
        let first = self.concat()?;
        let mut rest = Vec::new();
        loop {
            let op = match self.peek_op() {
                Some("==") => CmpOp::Eq,
                Some("!=") => CmpOp::Ne,
                Some("<") => CmpOp::Lt,
                Some("<=") => CmpOp::Le,
                Some(">") => CmpOp::Gt,
                Some(">=") => CmpOp::Ge,
                _ => break,
            };
            self.pos += 1;
            rest.push((op, self.concat()?));
        }
        if rest.is_empty() {
            return Ok(first);
        }
        let span = first
            .span
            .to(rest.last().map_or(first.span, |(_, e)| e.span));
        Ok(Expr {
            kind: ExprKind::Compare(Box::new(first), rest),
            span,
        })
    }

    fn concat(&mut self) -> Result<Expr, ScriptError> {
        let mut lhs = self.group()?;
        while self.eat("..") {
            let rhs = self.group()?;
            lhs = binary(BinOp::Concat, lhs, rhs);
        }
        Ok(lhs)
    }

    /// The arithmetic or the bitwise group, decided by the first operator after the operand.
    fn group(&mut self) -> Result<Expr, ScriptError> {
        let first = self.unary()?;
        let e = match self.peek_op() {
            Some("&" | "|" | "^") => self.bit_or(first)?,
            _ => self.sum(first)?,
        };
        if let Some(op @ ("+" | "-" | "*" | "/" | "&" | "|" | "^")) = self.peek_op() {
            return Err(ScriptError::new(
                format!("`{op}` mixes arithmetic and bitwise operators without parentheses"),
                self.span_here(),
            )
            .help("as in BT.CPP, write parentheses: `(a + b) & c`"));
        }
        Ok(e)
    }

    fn sum(&mut self, first: Expr) -> Result<Expr, ScriptError> {
        let mut lhs = self.product(first)?;
        loop {
            let op = match self.peek_op() {
                Some("+") => BinOp::Add,
                Some("-") => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.pos += 1;
            let u = self.unary()?;
            let rhs = self.product(u)?;
            lhs = binary(op, lhs, rhs);
        }
    }

    fn product(&mut self, first: Expr) -> Result<Expr, ScriptError> {
        let mut lhs = first;
        loop {
            let op = match self.peek_op() {
                Some("*") => BinOp::Mul,
                Some("/") => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = binary(op, lhs, rhs);
        }
    }

    fn bit_or(&mut self, first: Expr) -> Result<Expr, ScriptError> {
        let mut lhs = self.bit_and(first)?;
        loop {
            let op = match self.peek_op() {
                Some("|") => BinOp::BitOr,
                Some("^") => BinOp::BitXor,
                _ => return Ok(lhs),
            };
            self.pos += 1;
            let u = self.unary()?;
            let rhs = self.bit_and(u)?;
            lhs = binary(op, lhs, rhs);
        }
    }

    fn bit_and(&mut self, first: Expr) -> Result<Expr, ScriptError> {
        let mut lhs = first;
        while self.eat("&") {
            let rhs = self.unary()?;
            lhs = binary(BinOp::BitAnd, lhs, rhs);
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Expr, ScriptError> {
        let op = match self.peek_op() {
            Some("-") => UnOp::Neg,
            Some("!") => UnOp::Not,
            Some("~") => UnOp::BitNot,
            _ => return self.postfix(),
        };
        let start = self.span_here();
        self.pos += 1;
        self.enter()?;
        let operand = self.unary()?;
        self.depth -= 1;
        // `-5` is a literal, so that `-9223372036854775808`-style limits and `-0.5` stay exact.
        if op == UnOp::Neg
            && let ExprKind::Lit(v @ (Value::Int(_) | Value::Float(_))) = &operand.kind
        {
            let neg = match v {
                Value::Int(i) => i.checked_neg().map(Value::Int),
                Value::Float(x) => Some(Value::Float(-x)),
                _ => None,
            };
            if let Some(v) = neg {
                return Ok(Expr {
                    kind: ExprKind::Lit(v),
                    span: start.to(operand.span),
                });
            }
        }
        let span = start.to(operand.span);
        Ok(Expr {
            kind: ExprKind::Unary(op, Box::new(operand)),
            span,
        })
    }

    fn postfix(&mut self) -> Result<Expr, ScriptError> {
        let mut e = self.atom()?;
        while self.peek_op() == Some(".") {
            self.pos += 1;
            let span = self.span_here();
            let axis = match self.peek() {
                Some(Tok::Ident(m)) => match m.as_str() {
                    "x" => Some(0),
                    "y" => Some(1),
                    "z" => Some(2),
                    _ => None,
                },
                _ => None,
            };
            let Some(axis) = axis else {
                return Err(ScriptError::new("expected `x`, `y` or `z` after `.`", span)
                    .help("`.x .y .z` read a vec3, or a pose's position"));
            };
            self.pos += 1;
            let s = e.span.to(span);
            e = Expr {
                kind: ExprKind::Member(Box::new(e), axis),
                span: s,
            };
        }
        Ok(e)
    }

    fn atom(&mut self) -> Result<Expr, ScriptError> {
        let span = self.span_here();
        let Some((tok, _)) = self.toks.get(self.pos).cloned() else {
            return Err(ScriptError::new(
                "expected an operand, found the end of the script",
                span,
            ));
        };
        self.pos += 1;
        let kind = match tok {
            Tok::Int(i) => ExprKind::Lit(Value::Int(i)),
            Tok::Float(x) => ExprKind::Lit(Value::Float(x)),
            Tok::Str(s) => ExprKind::Lit(Value::string(&s)),
            Tok::Key(k) => ExprKind::Name(Name::Braced(k)),
            Tok::RootKey(k) => ExprKind::Name(Name::Root(k)),
            Tok::Ident(w) if w == "true" => ExprKind::Lit(Value::Bool(true)),
            Tok::Ident(w) if w == "false" => ExprKind::Lit(Value::Bool(false)),
            Tok::Ident(w) if self.peek_op() == Some("(") => return self.call(&w, span),
            Tok::Ident(w) => ExprKind::Name(Name::Bare(w)),
            Tok::Op("(") => {
                let inner = self.expression()?;
                let close = self.expect(")", "to close `(`")?;
                return Ok(Expr {
                    kind: inner.kind,
                    span: span.to(close),
                });
            }
            other => {
                return Err(ScriptError::new(
                    format!("expected an operand, found {}", describe(&other)),
                    span,
                ));
            }
        };
        Ok(Expr { kind, span })
    }

    fn call(&mut self, name: &str, span: Span) -> Result<Expr, ScriptError> {
        let func = match name {
            "vec3" => Func::Vec3,
            "pose" => Func::Pose,
            _ => {
                return Err(
                    ScriptError::new(format!("there is no function `{name}`"), span).help(
                        "the functions are `vec3(x, y, z)` and `pose(x, y, z, roll, pitch, yaw)`",
                    ),
                );
            }
        };
        self.pos += 1; // `(`
        let mut args = Vec::new();
        if !self.eat(")") {
            loop {
                args.push(self.expression()?);
                if self.eat(")") {
                    break;
                }
                self.expect(",", "between arguments")?;
            }
        }
        let end = self.toks[self.pos - 1].1;
        let span = span.to(end);
        if args.len() != func.arity() {
            return Err(ScriptError::new(
                format!(
                    "`{}` takes {} arguments, found {}",
                    func.name(),
                    func.arity(),
                    args.len()
                ),
                span,
            ));
        }
        Ok(Expr {
            kind: ExprKind::Call(func, args),
            span,
        })
    }
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.to(rhs.span);
    Expr {
        kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
        span,
    }
}
