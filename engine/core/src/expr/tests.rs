//! The parser, the resolution and the evaluator against a small blackboard.

use super::*;
use crate::blackboard::SlotId;
use crate::value::{Value, ValueType};
use std::collections::HashMap;

/// A scope of named, typed keys and enums, as the builder provides.
#[derive(Default)]
struct Env {
    bb: Blackboard,
    keys: HashMap<String, SlotId>,
    enums: HashMap<String, i64>,
}

impl Env {
    fn with(keys: &[(&str, ValueType, Option<Value>)]) -> Env {
        let mut e = Env::default();
        for (k, ty, v) in keys {
            let id = e.bb.add(k.to_string(), *ty, Some(k));
            if let Some(v) = v {
                e.bb.write(id, v.clone()).unwrap();
            }
            e.keys.insert(k.to_string(), id);
        }
        e.enums.insert("RED".into(), 1);
        e.enums.insert("BLUE".into(), 3);
        e
    }
    fn get(&self, k: &str) -> Option<&Value> {
        self.bb.get(self.keys[k])
    }
}

impl Resolve for Env {
    fn enum_value(&self, name: &str) -> Option<i64> {
        self.enums.get(name).copied()
    }
    fn known(&mut self, key: &str) -> Option<SlotId> {
        self.keys.get(key).copied()
    }
    fn key(&mut self, key: &str) -> SlotId {
        if let Some(&id) = self.keys.get(key) {
            return id;
        }
        let id = self.bb.add(key.to_string(), ValueType::Any, Some(key));
        self.keys.insert(key.to_string(), id);
        id
    }
    fn root_key(&mut self, key: &str) -> SlotId {
        self.key(key)
    }
    fn known_root(&mut self, key: &str) -> Option<SlotId> {
        self.known(key)
    }
    fn candidates(&self) -> Vec<String> {
        self.keys.keys().chain(self.enums.keys()).cloned().collect()
    }
    fn slot_type(&self, slot: SlotId) -> ValueType {
        self.bb.entry_type(slot)
    }
    fn slot_name(&self, slot: SlotId) -> String {
        self.bb.entry_name(slot).to_string()
    }
    fn assign_type(&mut self, slot: SlotId, ty: ValueType) -> Result<(), String> {
        self.bb.set_type(slot, ty);
        Ok(())
    }
}

/// Parses, binds and resolves; the errors as located messages.
fn compile(env: &mut Env, text: &str, mode: Mode) -> Result<Program, Vec<String>> {
    let mut p = parse(text, mode).map_err(|e| vec![e.located_message(text)])?;
    p.bind_keys(env);
    p.resolve(env).map_err(|es| {
        es.iter()
            .map(|e| e.located_message(text))
            .collect::<Vec<_>>()
    })?;
    Ok(p)
}

fn eval_in(env: &mut Env, text: &str) -> Result<Value, String> {
    let p = compile(env, text, Mode::Script).map_err(|e| e.join("; "))?;
    let Some(Stmt::Expr(e)) = p.stmts.first() else {
        return Err("not an expression".into());
    };
    eval::eval(e, &env.bb, text)
}

fn value(text: &str) -> Value {
    eval_in(&mut Env::with(&[]), text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn run(env: &mut Env, text: &str) -> Result<(), String> {
    let p = compile(env, text, Mode::Script).map_err(|e| e.join("; "))?;
    p.into_script().run(&mut env.bb)
}

fn load_error(env: &mut Env, text: &str, mode: Mode) -> String {
    match compile(env, text, mode) {
        Ok(_) => panic!("`{text}` compiled"),
        Err(e) => e.join("; "),
    }
}

/// The load errors of `text` with their help, as the diagnostics show them.
fn load_error_help(env: &mut Env, text: &str, mode: Mode) -> String {
    let mut p = parse(text, mode).expect("parses");
    p.bind_keys(env);
    let errors = p.resolve(env).expect_err(text);
    errors
        .iter()
        .map(|e| format!("{} ({})", e.message, e.help.as_deref().unwrap_or("")))
        .collect::<Vec<_>>()
        .join("; ")
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(value("1 + 2 * 3"), Value::Int(7));
    assert_eq!(value("(1 + 2) * 3"), Value::Int(9));
    assert_eq!(value("10 - 4 - 3"), Value::Int(3)); // left
    assert_eq!(value("8 / 4 / 2"), Value::Float(1.0)); // left
    assert_eq!(value("2 * 3 / 4"), Value::Float(1.5));
    assert_eq!(value("-2 * 3"), Value::Int(-6));
    assert_eq!(value("- (2 + 3)"), Value::Int(-5));
    assert_eq!(value("1 + 2 == 3"), Value::Bool(true));
}

#[test]
fn comparisons_chain_like_btcpp() {
    assert_eq!(value("1 < 2 < 3"), Value::Bool(true));
    assert_eq!(value("3 > 2 > 2"), Value::Bool(false));
    assert_eq!(value("1 <= 1 >= 0"), Value::Bool(true));
    assert_eq!(value("2 == 2.0"), Value::Bool(true));
    assert_eq!(value("1 != 2"), Value::Bool(true));
    assert_eq!(value("'abc' < 'abd'"), Value::Bool(true));
    assert_eq!(value("true == false"), Value::Bool(false));
}

#[test]
fn every_operator() {
    assert_eq!(value("7 + 2"), Value::Int(9));
    assert_eq!(value("7 - 2.5"), Value::Float(4.5));
    assert_eq!(value("7 * 2"), Value::Int(14));
    assert_eq!(value("7 / 2"), Value::Float(3.5)); // as BT.CPP: `/` is real division
    assert_eq!(value("'a' .. 1 .. true .. 0.5"), Value::string("a1true0.5"));
    assert_eq!(value("'a' + 'b'"), Value::string("ab"));
    assert_eq!(value("6 & 3"), Value::Int(2));
    assert_eq!(value("6 | 3"), Value::Int(7));
    assert_eq!(value("6 ^ 3"), Value::Int(5));
    assert_eq!(value("6 ^ 3 | 8"), Value::Int(13)); // one level, left to right
    assert_eq!(value("1 | 6 & 3"), Value::Int(3)); // `&` binds tighter
    assert_eq!(value("~5"), Value::Int(-6));
    assert_eq!(value("!true"), Value::Bool(false));
    assert_eq!(value("true && false"), Value::Bool(false));
    assert_eq!(value("false || true"), Value::Bool(true));
    assert_eq!(value("true && true && false"), Value::Bool(false));
    assert_eq!(value("0x1F"), Value::Int(31));
    assert_eq!(value("1.5e3"), Value::Float(1500.0));
    assert_eq!(value(".5"), Value::Float(0.5));
}

#[test]
fn ternary_is_right_associative() {
    assert_eq!(value("true ? 1 : 2"), Value::Int(1));
    assert_eq!(value("false ? 1 : true ? 2 : 3"), Value::Int(2));
    assert_eq!(value("1 > 2 ? 'a' : 'b'"), Value::string("b"));
    assert_eq!(value("true ? 1 : 2.5"), Value::Int(1));
}

#[test]
fn mixing_needs_parentheses_as_in_btcpp() {
    let mut env = Env::with(&[]);
    let e = load_error(&mut env, "true && false || true", Mode::Script);
    assert!(e.contains("`&&` and `||` mixed"), "{e}");
    let e = load_error(&mut env, "1 + 2 & 3", Mode::Script);
    assert!(e.contains("mixes arithmetic and bitwise"), "{e}");
    assert_eq!(value("(true && false) || true"), Value::Bool(true));
    assert_eq!(value("(1 + 2) & 3"), Value::Int(3));
}

#[test]
fn vec3_pose_and_members() {
    assert_eq!(value("vec3(1, 2, 3).y"), Value::Float(2.0));
    assert_eq!(value("pose(0.1, 0.2, 0.3, 0, 0, 0).z"), Value::Float(0.3));
    assert_eq!(
        value("(vec3(1, 0, 0) * 2 + vec3(0, 1, 0)).x"),
        Value::Float(2.0)
    );
    assert_eq!(value("(2 * vec3(1, 2, 3) / 4).z"), Value::Float(1.5));
    let mut env = Env::with(&[("err", ValueType::FLOAT, Some(Value::Float(0.001)))]);
    run(
        &mut env,
        "window := 2 * {err} + 0.003; start := pose(-({err} + 0.0015), 0, 0, 0, 0, 0)",
    )
    .unwrap();
    assert_eq!(env.get("window"), Some(&Value::Float(2.0 * 0.001 + 0.003)));
    let Some(Value::Pose(p)) = env.get("start") else {
        panic!("{:?}", env.get("start"));
    };
    assert!((p.translation.vector.x + 0.0025).abs() < 1e-12);
    assert_eq!(env.bb.entry_type(env.keys["start"]), ValueType::POSE);
}

#[test]
fn assignment_forms() {
    let mut env = Env::with(&[
        ("n", ValueType::INT, Some(Value::Int(10))),
        ("f", ValueType::FLOAT, Some(Value::Float(1.0))),
        ("s", ValueType::STRING, Some(Value::string("a"))),
    ]);
    run(
        &mut env,
        "n += 5; n -= 3; n *= 2; f /= 4; f = n; s += 'b'; m := {n} .. 'x'",
    )
    .unwrap();
    assert_eq!(env.get("n"), Some(&Value::Int(24)));
    assert_eq!(env.get("f"), Some(&Value::Float(24.0))); // an int widens into a float entry
    assert_eq!(env.get("s"), Some(&Value::string("ab")));
    assert_eq!(env.get("m"), Some(&Value::string("24x")));
    run(&mut env, "{n} = 1; @n := {n} + 1;;").unwrap();
    assert_eq!(env.get("n"), Some(&Value::Int(2)));
}

#[test]
fn assigning_to_a_missing_key_with_eq_is_a_load_error() {
    let mut env = Env::with(&[("count", ValueType::INT, None)]);
    let e = load_error(&mut env, "cuont = 1", Mode::Script);
    assert!(e.contains("nothing in the tree uses `cuont`"), "{e}");
    let e = load_error(&mut env, "total += 1", Mode::Script);
    assert!(e.contains("`+=` assigns to an existing entry"), "{e}");
    // Whatever the notation.
    let e = load_error(&mut env, "{total} = 1", Mode::Script);
    assert!(e.contains("nothing in the tree uses `total`"), "{e}");
    let e = load_error(&mut env, "@total = 1", Mode::Script);
    assert!(e.contains("nothing in the tree uses `total`"), "{e}");
    // `:=` creates it.
    run(&mut env, "cuont := 1").unwrap();
}

#[test]
fn type_errors_at_load_are_located() {
    let mut env = Env::with(&[
        ("flag", ValueType::BOOL, None),
        ("n", ValueType::INT, None),
        ("name", ValueType::STRING, None),
    ]);
    let e = load_error(&mut env, "x := {flag} + 1", Mode::Script);
    assert!(e.contains("`+` takes numbers"), "{e}");
    assert!(e.contains("at `{flag} + 1`, column 6"), "{e}");
    let e = load_error(&mut env, "n = 1.5", Mode::Script);
    assert!(e.contains("`{n}` holds int, but `=` assigns float"), "{e}");
    let e = load_error(&mut env, "n /= 2", Mode::Script);
    assert!(e.contains("holds int"), "{e}");
    let e = load_error(&mut env, "{name} < 3", Mode::Condition);
    assert!(e.contains("cannot compare string with int"), "{e}");
    let e = load_error(&mut env, "{n} + 1", Mode::Condition);
    assert!(e.contains("a condition must be a bool"), "{e}");
    let e = load_error(&mut env, "{n} ? 1 : 2", Mode::Script);
    assert!(e.contains("condition of `?:` must be a bool"), "{e}");
    let e = load_error(&mut env, "!{n}", Mode::Script);
    assert!(e.contains("`!` takes a bool"), "{e}");
    let e = load_error(&mut env, "1.5 & 1", Mode::Script);
    assert!(e.contains("`&` takes ints"), "{e}");
    let e = load_error(&mut env, "{flag}.x", Mode::Script);
    assert!(e.contains("read a vec3 or a pose"), "{e}");
    let e = load_error(&mut env, "x := 1", Mode::Condition);
    assert!(e.contains("a condition cannot assign"), "{e}");
}

#[test]
fn runtime_errors_are_messages_not_panics() {
    let mut env = Env::with(&[
        ("zero", ValueType::INT, Some(Value::Int(0))),
        ("big", ValueType::INT, Some(Value::Int(i64::MAX))),
        ("unset", ValueType::INT, None),
        ("huge", ValueType::FLOAT, Some(Value::Float(1e308))),
    ]);
    let e = eval_in(&mut env, "1 / {zero}").unwrap_err();
    assert_eq!(e, "division by zero in `1 / {zero}`");
    let e = eval_in(&mut env, "vec3(1, 1, 1) / {zero}").unwrap_err();
    assert!(e.contains("division by zero"), "{e}");
    let e = eval_in(&mut env, "{big} + 1").unwrap_err();
    assert_eq!(e, "integer overflow in `{big} + 1`");
    let e = eval_in(&mut env, "{big} * -2").unwrap_err();
    assert!(e.contains("integer overflow"), "{e}");
    let e = eval_in(&mut env, "{huge} * 10").unwrap_err();
    assert!(e.contains("not a finite number"), "{e}");
    let e = eval_in(&mut env, "{unset} + 1").unwrap_err();
    assert!(e.contains("read before anything set it"), "{e}");
    // `any` at load: checked when it runs.
    let mut env = Env::with(&[]);
    let p = compile(&mut env, "{text} - 1", Mode::Script).expect("`any` passes the load");
    env.bb.write(env.keys["text"], Value::string("a")).unwrap();
    let e = p.into_script().run(&mut env.bb).unwrap_err();
    assert!(
        e.contains("`-` cannot apply to string `a` and int `1`"),
        "{e}"
    );
    // Short-circuit: the unset right side is never read.
    assert_eq!(
        eval_in(&mut env, "false && {nothing}"),
        Ok(Value::Bool(false))
    );
    assert_eq!(
        eval_in(&mut env, "true || {nothing}"),
        Ok(Value::Bool(true))
    );
}

#[test]
fn a_failing_script_keeps_the_assignments_before_the_error() {
    let mut env = Env::with(&[("z", ValueType::INT, Some(Value::Int(0)))]);
    let e = run(&mut env, "a := 1; b := 1 / {z}; c := 3").unwrap_err();
    assert!(e.contains("division by zero"), "{e}");
    assert_eq!(env.get("a"), Some(&Value::Int(1)));
    assert_eq!(env.get("c"), None);
}

#[test]
fn bare_names_are_enums_then_known_keys_else_located_errors() {
    let mut env = Env::with(&[("color", ValueType::INT, Some(Value::Int(3)))]);
    assert_eq!(eval_in(&mut env, "color == BLUE"), Ok(Value::Bool(true)));
    assert_eq!(eval_in(&mut env, "color + RED"), Ok(Value::Int(4)));
    let e = load_error_help(&mut env, "colr == 0", Mode::Condition);
    assert!(
        e.contains("`colr` is not a blackboard key of this tree"),
        "{e}"
    );
    assert!(e.contains("did you mean `color`?"), "{e}");
    let e = load_error_help(&mut env, "x == 0", Mode::Condition);
    assert!(e.contains("write `{x} == 0`"), "{e}");
}

#[test]
fn a_bare_word_compared_with_a_key_stays_a_string_unless_it_is_a_key() {
    let mut env = Env::with(&[
        ("mode", ValueType::STRING, Some(Value::string("insert"))),
        ("other", ValueType::STRING, None),
    ]);
    assert_eq!(eval_in(&mut env, "{mode} == insert"), Ok(Value::Bool(true)));
    // Compared with a quoted string, a bare name is BT.CPP's: the entry.
    assert_eq!(eval_in(&mut env, "mode == 'insert'"), Ok(Value::Bool(true)));
    assert!(eval_in(&mut env, "'insert' == insert").is_err());
    assert_eq!(eval_in(&mut env, "{mode} != fast"), Ok(Value::Bool(true)));
    let e = load_error_help(&mut env, "{mode} == other", Mode::Condition);
    assert!(e.contains("`other` is ambiguous"), "{e}");
    assert!(
        e.contains("write `{other}` for the entry or `'other'`"),
        "{e}"
    );
    assert_eq!(
        legacy_bare_words("{mode} == insert && x == 1")
            .into_iter()
            .map(|(w, _)| w)
            .collect::<Vec<_>>(),
        ["insert"]
    );
    assert_eq!(
        quote_legacy_bare_words("{mode} == insert"),
        "{mode} == 'insert'"
    );
    assert_eq!(quote_legacy_bare_words("x == 0"), "x == 0");
}

#[test]
fn the_older_condition_forms_still_parse_the_same() {
    let mut env = Env::with(&[
        ("force", ValueType::FLOAT, Some(Value::Float(6.0))),
        ("done", ValueType::BOOL, Some(Value::Bool(false))),
        ("arm", ValueType::STRING, Some(Value::string("left"))),
    ]);
    for (text, want) in [
        ("{force} >= 5.0", true),
        ("{done}", false),
        ("!{done}", true),
        ("{done} == false", true),
        ("{arm} == 'left'", true),
        ("{arm} == \"left\"", true),
        ("{arm} == left", true),
        ("true == true", true),
        ("{force} < -1", false),
    ] {
        let p = compile(&mut env, text, Mode::Condition).unwrap_or_else(|e| panic!("{e:?}"));
        assert_eq!(p.into_condition().evaluate(&env.bb), Ok(want), "{text}");
    }
}

#[test]
fn syntax_errors_are_located_with_help() {
    for (bad, want) in [
        ("", "the script is empty"),
        ("{x} ~ 3", "unexpected `~`"),
        ("{x} == ", "expected an operand"),
        ("{x", "unclosed `{`"),
        ("'abc", "unclosed quote"),
        ("{1x}", "not a valid blackboard key"),
        ("x = = 1", "expected an operand"),
        ("1 2", "unexpected number `2`"),
        ("foo(1)", "there is no function `foo`"),
        ("vec3(1, 2)", "takes 3 arguments"),
        ("a.w", "expected `x`, `y` or `z`"),
        ("(1 + 2", "expected `)`"),
        ("true ? 1", "expected `:`"),
        ("99999999999999999999", "does not fit a 64-bit int"),
        ("1e999", "not a finite number"),
        ("#", "unexpected character `#`"),
        ("@", "`@` must be followed by a key name"),
        ("true := 1", "cannot assign to `true`"),
    ] {
        let e = parse(bad, Mode::Script).expect_err(bad);
        assert!(e.message.contains(want), "`{bad}`: {e:?}");
    }
    let deep = format!("{}1{}", "(".repeat(200), ")".repeat(200));
    let e = parse(&deep, Mode::Script).unwrap_err();
    assert!(e.message.contains("nests deeper"), "{e:?}");
    let e = parse(&"-".repeat(500), Mode::Script).unwrap_err();
    assert!(e.message.contains("nests deeper"), "{e:?}");
}

/// A few hundred malformed scripts, generated deterministically from fragments of the
/// grammar: none panics, and every refusal has a message.
#[test]
fn malformed_scripts_never_panic() {
    const FRAGMENTS: &[&str] = &[
        "{x}",
        "{",
        "}",
        "x",
        "@x",
        "@",
        "1",
        "0x",
        "1.5",
        "1e",
        "'s",
        "'s'",
        "\"",
        "(",
        ")",
        "+",
        "-",
        "*",
        "/",
        "..",
        ".",
        ".x",
        "&",
        "&&",
        "|",
        "||",
        "^",
        "~",
        "!",
        "==",
        "!=",
        "<",
        ">=",
        "?",
        ":",
        ":=",
        "=",
        "+=",
        "/=",
        ";",
        ",",
        "vec3(",
        "pose(",
        "true",
        "RED",
        "é",
        " ",
        "\t",
        "{x}.y",
        "9223372036854775807",
        "-9223372036854775808",
    ];
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let (mut refused, mut ran) = (0, 0);
    for _ in 0..600 {
        let n = 1 + (next() % 9) as usize;
        let text: String = (0..n)
            .map(|_| FRAGMENTS[(next() % FRAGMENTS.len() as u64) as usize])
            .collect::<Vec<_>>()
            .join(if next() % 2 == 0 { " " } else { "" });
        let mut env = Env::with(&[(
            "x",
            ValueType::VEC3,
            Some(Value::Vec3([1.0, 2.0, 3.0].into())),
        )]);
        for mode in [Mode::Condition, Mode::Script] {
            match compile(&mut env, &text, mode) {
                Err(errors) => {
                    refused += 1;
                    assert!(errors.iter().all(|e| !e.is_empty()), "`{text}`: {errors:?}");
                }
                Ok(p) => {
                    ran += 1;
                    let _ = p.into_script().run(&mut env.bb);
                }
            }
        }
    }
    assert!(refused > 900, "only {refused} refused ({ran} ran)");
}
