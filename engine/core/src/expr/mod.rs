//! The script language: BT.CPP's scripting grammar over the typed blackboard, shared by the
//! `Script` and `ScriptCondition` nodes, the `Check` leaf and the guards (`skip_if`, …).
//!
//! A text is parsed once, at load, into a syntax tree ([`parse`]); the build then binds its
//! `{key}`s and `:=` targets to slots ([`Program::bind_keys`]), and once every key of the tree
//! is known resolves bare names (enums, keys) and checks the types ([`Program::resolve`]). The
//! tick only evaluates ([`eval`]): numbers and bools never allocate; a runtime error is a
//! message for the node's Failure, never a panic. The language is documented in
//! `docs/semantics.md` ("The script language").
//!
//! - `lex.rs`: tokens with byte spans.
//! - `parse.rs`: the syntax tree and the precedence-climbing parser.
//! - `types.rs`: name resolution (bare names, the legacy bare strings) and the static types.
//! - `eval.rs`: evaluation and assignment.

mod eval;
mod lex;
mod parse;
mod types;

#[cfg(test)]
mod tests;

pub use lex::MAX_SCRIPT_LEN;
pub use parse::{AssignOp, CmpOp, MAX_DEPTH};
pub use types::Resolve;

use crate::blackboard::Blackboard;
use parse::{Expr, ExprKind, Name, Stmt};
use std::fmt;
use std::sync::Arc;

/// A byte range in a script's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub(crate) fn new(start: usize, end: usize) -> Span {
        Span {
            start: start.min(u32::MAX as usize) as u32,
            end: end.min(u32::MAX as usize) as u32,
        }
    }
    pub(crate) fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// A mistake in a script, located in its text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ScriptError {
    pub message: String,
    pub span: Span,
    pub help: Option<String>,
}

impl ScriptError {
    pub(crate) fn new(message: impl Into<String>, span: Span) -> Self {
        ScriptError {
            message: message.into(),
            span,
            help: None,
        }
    }
    pub(crate) fn help(mut self, h: impl Into<String>) -> Self {
        self.help = Some(h.into());
        self
    }
    /// The message with the part of `text` it is about: "…: at `{x} + 1` (column 5)".
    pub fn located_message(&self, text: &str) -> String {
        let r = self.span.range();
        match text.get(r.clone()) {
            Some(s) if !s.is_empty() && s.len() < text.len() => format!(
                "{} (at `{s}`, column {} of `{text}`)",
                self.message,
                text[..r.start].chars().count() + 1
            ),
            _ => format!("{} (in `{text}`)", self.message),
        }
    }
}

/// What a text is parsed as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// One expression that must be a bool: guards, `Check`, `ScriptCondition`.
    Condition,
    /// `;`-separated statements: `Script`.
    Script,
}

/// A parsed script, before and during the build's resolution.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub(crate) stmts: Vec<Stmt>,
    pub(crate) text: Arc<str>,
    pub mode: Mode,
    /// The spans of the legacy bare words (found before the keys are bound).
    pub(crate) legacy: Vec<Span>,
}

/// Parses a condition or a script. Syntax errors only; names and types come later.
pub fn parse(text: &str, mode: Mode) -> Result<Program, ScriptError> {
    let stmts = parse::parse_statements(text)?;
    if mode == Mode::Condition {
        if let Some(Stmt::Assign { target, op, .. }) = stmts.first() {
            return Err(ScriptError::new(
                format!("a condition cannot assign (`{}`)", op.as_str()),
                target.span,
            )
            .help("a condition only reads the blackboard; assign in a `Script` node"));
        }
        if stmts.len() > 1 {
            return Err(ScriptError::new(
                "a condition is one expression; `;` separates the statements of a `Script`",
                Span::new(0, text.len()),
            ));
        }
    }
    Ok(Program {
        stmts,
        text: text.into(),
        mode,
        legacy: Vec::new(),
    })
}

impl Program {
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The finished condition (after [`Program::resolve`] succeeded).
    pub fn into_condition(self) -> Condition {
        let expr = match self.stmts.into_iter().next() {
            Some(Stmt::Expr(e)) => e,
            // Unreachable after `parse` in condition mode; a constant keeps it panic-free.
            _ => Expr {
                kind: ExprKind::Lit(crate::value::Value::Bool(false)),
                span: Span::default(),
            },
        };
        Condition {
            expr: Arc::new(expr),
            text: self.text,
        }
    }

    pub fn into_script(self) -> Script {
        Script {
            stmts: self.stmts.into(),
            text: self.text,
        }
    }
}

/// A resolved, type-checked condition: guards, `Check`, `ScriptCondition`.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub(crate) expr: Arc<Expr>,
    pub(crate) text: Arc<str>,
}

impl Condition {
    /// `true`: the placeholder of a node whose condition failed to build.
    pub(crate) fn always_true() -> Condition {
        Condition {
            expr: Arc::new(Expr {
                kind: ExprKind::Lit(crate::value::Value::Bool(true)),
                span: Span::default(),
            }),
            text: "true".into(),
        }
    }

    pub(crate) fn evaluate(&self, bb: &Blackboard) -> Result<bool, String> {
        let v = eval::eval(&self.expr, bb, &self.text)?;
        v.as_bool()
            .ok_or_else(|| format!("`{}` is used as a bool but holds `{v}`", self.text))
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A resolved, type-checked script: the `Script` node's statements.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    pub(crate) stmts: Arc<[Stmt]>,
    pub(crate) text: Arc<str>,
}

impl Script {
    pub(crate) fn empty() -> Script {
        Script {
            stmts: Arc::from(Vec::new()),
            text: "".into(),
        }
    }

    /// Runs the statements in order; the first error stops the script (earlier assignments
    /// stay, as in BT.CPP).
    pub(crate) fn run(&self, bb: &mut Blackboard) -> Result<(), String> {
        for s in self.stmts.iter() {
            eval::exec(s, bb, &self.text)?;
        }
        Ok(())
    }
}

impl fmt::Display for Script {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// The bare words of `text` that this engine reads as strings for compatibility with its older
/// conditions (`{mode} == insert`): a bare name compared with a `{key}`. The
/// build reads them as strings only when no key or enum has that name. Syntactic: no tree
/// needed, so the XML front end can quote them (BT.CPP would read them as keys).
pub fn legacy_bare_words(text: &str) -> Vec<(String, Span)> {
    let Ok(p) = parse(text, Mode::Script) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for s in &p.stmts {
        let e = match s {
            Stmt::Expr(e) | Stmt::Assign { value: e, .. } => e,
        };
        types::visit(e, &mut |e| {
            if let Some((w, span)) = types::legacy_bare(e) {
                out.push((w.to_string(), span));
            }
        });
    }
    out
}

/// `text` with its legacy bare words quoted (`{mode} == insert` → `{mode} == 'insert'`): the
/// same condition, in a form BT.CPP reads the same way.
pub fn quote_legacy_bare_words(text: &str) -> String {
    let mut words = legacy_bare_words(text);
    words.sort_by_key(|(_, s)| std::cmp::Reverse(s.start));
    let mut out = text.to_string();
    for (w, span) in words {
        let q = if w.contains('\'') { '"' } else { '\'' };
        out.replace_range(span.range(), &format!("{q}{w}{q}"));
    }
    out
}

/// How a name is written in a script's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Written {
    /// `{key}`: this engine's notation for an entry.
    Braced,
    /// `key`: BT.CPP's notation (an entry, an enum, or a legacy bare word).
    Bare,
}

/// The names of `text` as written, in order, each with its span: every `{key}` and every bare
/// identifier except `true`/`false`, a call's function (`vec3(`) and a member (`.x`). `@key`
/// is not listed (both notations write it so). Lexical, so the XML front end can rewrite one
/// notation into the other without a tree.
pub fn written_names(text: &str) -> Result<Vec<(Written, String, Span)>, ScriptError> {
    let toks = lex::lex(text)?;
    let mut out = Vec::new();
    for (i, (tok, span)) in toks.iter().enumerate() {
        let op_at = |j: usize| match toks.get(j) {
            Some((lex::Tok::Op(o), _)) => Some(*o),
            _ => None,
        };
        match tok {
            lex::Tok::Key(k) => out.push((Written::Braced, k.clone(), *span)),
            lex::Tok::Ident(w)
                if !matches!(w.as_str(), "true" | "false")
                    && op_at(i + 1) != Some("(")
                    && (i == 0 || op_at(i - 1) != Some(".")) =>
            {
                out.push((Written::Bare, w.clone(), *span));
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Whether a name is a bare `Name` in the tree (used by the resolution step).
pub(crate) fn is_bare(e: &Expr) -> Option<&str> {
    match &e.kind {
        ExprKind::Name(Name::Bare(w)) => Some(w),
        _ => None,
    }
}
