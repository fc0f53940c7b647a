//! Generated and mangled tree files for the no-panic runs (`tests/no_panic.rs` and the
//! `fuzz_trees` example). Case `n` of seed `s` is always the same bytes, so a failing case is
//! reproducible from its two numbers. No dependencies: a SplitMix64 generator.
//!
//! Generated: plausible trees with mistakes — every built-in kind, right and wrong child counts,
//! its ports with good and bad values, guards, declared tree ports, subtrees (missing, cyclic,
//! remapped). Mangled: the example trees and generated ones with values replaced, lines dropped,
//! repeated or re-indented, then bytes flipped, cut or inserted (NUL, Latin-1, broken UTF-8,
//! BOM), deep nesting, huge lists, duplicated keys, anchors and aliases.

#![allow(dead_code)]

use std::fmt::Write;

/// SplitMix64.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi - lo)
    }
    /// True with probability `pct` %.
    pub fn pct(&mut self, pct: u64) -> bool {
        self.next() % 100 < pct
    }
    pub fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// A YAML value before it is written out, so keys can be duplicated and styles mixed.
enum Y {
    /// Scalar text, written as is (already quoted if it needs to be).
    S(String),
    L(Vec<Y>),
    M(Vec<(String, Y)>),
}

fn s(t: &str) -> Y {
    Y::S(t.to_string())
}

// Port values: a good list, then a bad one.
const INTS: (&[&str], &[&str]) = (
    &["5", "0", "1", "3", "100"],
    &[
        "-1",
        "-7",
        "\"{n}\"",
        "1e400",
        "2.5",
        "99999999999999999999",
        "\"{key}\"",
        "x",
        "~",
        "true",
        "[1]",
        "0x10",
        ".nan",
    ],
);
const COUNTS: Values = (&["-1", "1"], &["0", "-9", "7", "x", "\"{n}\""]);
const BOOLS: (&[&str], &[&str]) = (&["true", "false"], &["yes", "1", "\"{done}\"", "~", "[]"]);
const STATUSES: (&[&str], &[&str]) = (
    &[
        "[running, success]",
        "[running*3, failure]",
        "[success]",
        "[failure]",
        "[skipped]",
        "[running]",
        "[running*2, skipped, success]",
    ],
    &[
        "[running*99999999999, success]",
        "[running*0, success]",
        "[running*-1]",
        "[]",
        "[runing]",
        "\"{st}\"",
        "success",
        "[success, 3]",
    ],
);
const EXPRS: (&[&str], &[&str]) = (
    &[
        "\"{a} >= 2\"",
        "\"{done}\"",
        "\"!{done}\"",
        "\"{done} == true\"",
        "\"{x} < 1.5\"",
        "\"{mode} == fast\"",
        "\"{a} != {b}\"",
        "\"{a} > 1 && !{done}\"",
        "\"{a} * 2 >= 3 ? true : {done}\"",
    ],
    &[
        "\"{a} ~ \"",
        "\"{}\"",
        "\"{a\"",
        "\"\"",
        "\"{a} >= 1e400\"",
        "\"{a} == .nan\"",
        "\"!!{done}\"",
        "\"{a} >=\"",
        "3",
        "\"{a} >= {a} >= 1\"",
    ],
);
const CODES: (&[&str], &[&str]) = (
    &[
        "\"n := 1\"",
        "\"{a} := {a} + 1\"",
        "\"v := vec3(1, 2, 3).y * 2; p := pose(0, 0, v, 0, 0, 0)\"",
        "\"{s} := 'a' .. 1; {done} := !{done}\"",
        "\"x := 1 / {a}\"",
    ],
    &[
        "\"n = \"",
        "\"1 +\"",
        "\"{a} := (((1)\"",
        "\"q = 1\"",
        "\"{done} := {done} + 1\"",
        "\"x := 1 && 2 || 3\"",
        "5",
    ],
);
const ANY_VALUES: (&[&str], &[&str]) = (
    &[
        "1",
        "-2",
        "2.5",
        "true",
        "hello",
        "\"{b}\"",
        "[1, 2, 3]",
        "fast",
    ],
    &[
        "[0, 0, 1, 0, 0, 0]",
        "{position: [0, 0, 1], rpy: [0, 0, 0]}",
        "~",
        "\"\"",
        "[.nan, 0, 0]",
        "!tag x",
        "\"{key}\"",
        "[[1], 2]",
    ],
);
const KEYS: (&[&str], &[&str]) = (
    &["\"{a}\"", "\"{b}\"", "\"{done}\"", "\"{mode}\"", "\"{x}\""],
    &["a", "\"{}\"", "\"{a b}\"", "\"{{a}}\"", "\"{key\"", "1"],
);
const VARIABLES: (&[&str], &[&str]) = (&["\"{mode}\""], &["\"{a}\"", "fast", "1", "~"]);
const CASES: (&[&str], &[&str]) = (
    &["[fast, slow]"],
    &["[1, 2]", "[a]", "[]", "fast", "[fast, fast]", "~"],
);
const TREE_NAMES: &[&str] = &["Main", "Sub", "Step", "A"];
const TYPES: (&[&str], &[&str]) = (
    &["int", "bool", "float", "string", "vec3", "pose", "wrench"],
    &["any", "strng", "list<int>", "[int]", "", "Int"],
);
const NAMES: (&[&str], &[&str]) = (
    &["step", "main", "wait"],
    &["\"\"", "\"a b\"", "x/y", "\"é\"", "[1]"],
);
const GUARDS: &[&str] = &["skip_if", "success_if", "failure_if", "while"];
const BAD_FIELDS: &[&str] = &[
    "bogus", "msecc", "child", "children", "name", "ports", "root",
];
const BAD_KINDS: &[&str] = &[
    "Sequnce",
    "sleep",
    "",
    "Main",
    "Log",
    "AlwaysSucess",
    "~",
    "123",
];

type Values = (&'static [&'static str], &'static [&'static str]);

/// The built-in kinds: name, (least, most) children, ports with their values.
struct Kind {
    name: &'static str,
    children: (usize, usize),
    ports: &'static [(&'static str, Values)],
}

const MANY: usize = 5;
const KINDS: &[Kind] = &[
    Kind {
        name: "Sequence",
        children: (1, MANY),
        ports: &[],
    },
    Kind {
        name: "ReactiveSequence",
        children: (1, MANY),
        ports: &[],
    },
    Kind {
        name: "SequenceWithMemory",
        children: (1, MANY),
        ports: &[],
    },
    Kind {
        name: "Fallback",
        children: (1, MANY),
        ports: &[],
    },
    Kind {
        name: "ReactiveFallback",
        children: (1, MANY),
        ports: &[],
    },
    Kind {
        name: "Parallel",
        children: (1, MANY),
        ports: &[("success_count", COUNTS), ("failure_count", COUNTS)],
    },
    Kind {
        name: "ParallelAll",
        children: (1, MANY),
        ports: &[("max_failures", COUNTS)],
    },
    Kind {
        name: "IfThenElse",
        children: (2, 3),
        ports: &[],
    },
    Kind {
        name: "WhileDoElse",
        children: (2, 3),
        ports: &[],
    },
    Kind {
        name: "Switch",
        children: (3, 3),
        ports: &[("variable", VARIABLES), ("cases", CASES)],
    },
    Kind {
        name: "TryCatch",
        children: (2, MANY),
        ports: &[("catch_on_halt", BOOLS)],
    },
    Kind {
        name: "Inverter",
        children: (1, 1),
        ports: &[],
    },
    Kind {
        name: "ForceSuccess",
        children: (1, 1),
        ports: &[],
    },
    Kind {
        name: "ForceFailure",
        children: (1, 1),
        ports: &[],
    },
    Kind {
        name: "Repeat",
        children: (1, 1),
        ports: &[("num_cycles", COUNTS)],
    },
    Kind {
        name: "RetryUntilSuccessful",
        children: (1, 1),
        ports: &[("num_attempts", COUNTS)],
    },
    Kind {
        name: "KeepRunningUntilFailure",
        children: (1, 1),
        ports: &[],
    },
    Kind {
        name: "Timeout",
        children: (1, 1),
        ports: &[("msec", INTS)],
    },
    Kind {
        name: "Delay",
        children: (1, 1),
        ports: &[("delay_msec", INTS)],
    },
    Kind {
        name: "RunOnce",
        children: (1, 1),
        ports: &[("then_skip", BOOLS)],
    },
    // `tree` is filled in by the generator (a later tree, so no cycle, unless by mistake).
    Kind {
        name: "SubTree",
        children: (0, 0),
        ports: &[("autoremap", BOOLS)],
    },
    Kind {
        name: "AlwaysSuccess",
        children: (0, 0),
        ports: &[],
    },
    Kind {
        name: "AlwaysFailure",
        children: (0, 0),
        ports: &[],
    },
    Kind {
        name: "Sleep",
        children: (0, 0),
        ports: &[("msec", INTS)],
    },
    Kind {
        name: "SetBlackboard",
        children: (0, 0),
        ports: &[("output_key", KEYS), ("value", ANY_VALUES)],
    },
    Kind {
        name: "Check",
        children: (0, 0),
        ports: &[("expr", EXPRS)],
    },
    Kind {
        name: "Script",
        children: (0, 0),
        ports: &[("code", CODES)],
    },
    Kind {
        name: "ScriptCondition",
        children: (0, 0),
        ports: &[("code", EXPRS)],
    },
    Kind {
        name: "Scripted",
        children: (0, 0),
        ports: &[("statuses", STATUSES)],
    },
];

/// A generator of one document. `mistakes`: the chance, in %, of a mistake at each choice.
struct Gen<'r> {
    rng: &'r mut Rng,
    mistakes: u64,
    nodes: usize,
    /// The trees defined after the one being generated: a SubTree may call them.
    later: Vec<String>,
}

impl Gen<'_> {
    fn oops(&mut self) -> bool {
        self.rng.pct(self.mistakes)
    }

    /// A good value, or by mistake a bad (or good) one.
    fn value(&mut self, v: Values) -> String {
        if self.oops() {
            let all = [v.0, v.1].concat();
            self.rng.pick(&all).to_string()
        } else {
            self.rng.pick(v.0).to_string()
        }
    }

    fn node(&mut self, depth: usize) -> Y {
        self.nodes += 1;
        // Leaves get likelier as the tree deepens, and past ~40 nodes.
        let leafy =
            depth == 0 || self.nodes > 40 || self.rng.pct(20 + 15 * (3 - depth.min(3)) as u64);
        let kind = loop {
            let k = self.rng.pick(KINDS);
            if k.name == "SubTree" && self.later.is_empty() && !self.oops() {
                continue;
            }
            if !leafy || k.children.1 == 0 || self.oops() {
                break k;
            }
        };
        let name = if self.oops() && self.rng.pct(50) {
            self.rng.pick(BAD_KINDS).to_string()
        } else {
            kind.name.to_string()
        };
        let mut fields: Vec<(String, Y)> = Vec::new();
        if self.rng.pct(30) {
            // Unique, unless by mistake: siblings may not share a name.
            let n = self.value(NAMES);
            let n = if self.oops() {
                n
            } else {
                format!("{n}_{}", self.nodes)
            };
            fields.push(("name".into(), Y::S(n)));
        }
        if kind.name == "SubTree" {
            let tree = if self.later.is_empty() || self.oops() {
                self.rng
                    .pick(&[TREE_NAMES, &["Nope", "~", "[Main]"]].concat())
                    .to_string()
            } else {
                let later = std::mem::take(&mut self.later);
                let t = self.rng.pick(&later).clone();
                self.later = later;
                t
            };
            if !self.oops() || self.rng.pct(50) {
                fields.push(("tree".into(), Y::S(tree)));
            }
        }
        for (port, values) in kind.ports {
            // Most ports are required; by mistake one is left out.
            if !self.oops() || self.rng.pct(50) {
                fields.push((port.to_string(), Y::S(self.value(*values))));
            }
        }
        if kind.name == "SubTree" && self.oops() {
            // Remappings of ports the subtree may not have.
            for _ in 0..self.rng.range(1, 3) {
                let p = *self.rng.pick(&["key", "who", "n", "out", "speeed"]);
                fields.push((p.to_string(), Y::S(self.value(KEYS))));
            }
        }
        if self.rng.pct(12) {
            let g = *self.rng.pick(GUARDS);
            fields.push((g.to_string(), Y::S(self.value(EXPRS))));
        }
        if self.rng.pct(8) {
            let d = if self.oops() { "[1]" } else { "\"does x\"" };
            fields.push(("description".into(), s(d)));
        }
        if self.oops() && self.rng.pct(30) {
            let f = self.rng.pick(BAD_FIELDS).to_string();
            fields.push((f, Y::S(self.value(ANY_VALUES))));
        }
        let (lo, hi) = kind.children;
        let count = if self.oops() {
            self.rng.below(4)
        } else if hi == 0 {
            0
        } else {
            self.rng.range(lo, hi.min(lo + 3) + 1)
        };
        if count > 0 || (hi > 0 && self.oops()) {
            let d = depth.saturating_sub(1);
            if hi == 1 && count == 1 && self.rng.pct(70) {
                fields.push(("child".into(), self.node(d)));
            } else {
                let cs = (0..count).map(|_| self.node(d)).collect();
                fields.push(("children".into(), Y::L(cs)));
            }
        }
        if fields.is_empty() && self.rng.pct(70) {
            Y::S(name)
        } else {
            Y::M(vec![(name, Y::M(fields))])
        }
    }

    fn tree_ports(&mut self) -> Y {
        let mut ports = Vec::new();
        let mut names = vec!["key", "who", "n", "out", "done", "count", "a"];
        for _ in 0..self.rng.range(1, 4) {
            let i = self.rng.below(names.len());
            let name = if self.oops() {
                names[i]
            } else {
                names.remove(i)
            };
            let ty = self.value(TYPES);
            let default = match ty.as_str() {
                "int" => "3",
                "bool" => "true",
                "float" => "1.5",
                "string" => "hi",
                "vec3" => "[0, 0, 1]",
                _ => "[0, 0, 0, 0, 0, 0]",
            };
            let mut decl = vec![("type".to_string(), Y::S(ty.clone()))];
            if !self.oops() || self.rng.pct(50) {
                let d = if self.oops() {
                    self.value(ANY_VALUES)
                } else {
                    default.to_string()
                };
                decl.push(("default".into(), Y::S(d)));
            }
            if self.rng.pct(20) {
                let d = if self.oops() {
                    *self.rng.pick(&["out", "inout", "sideways", "~"])
                } else {
                    "in"
                };
                decl.push(("direction".into(), s(d)));
            }
            if self.rng.pct(15) {
                decl.push(("doc".into(), s("\"what it is\"")));
            }
            ports.push((name.to_string(), Y::M(decl)));
        }
        Y::M(ports)
    }

    fn document(&mut self) -> Y {
        let mut top = Vec::new();
        let n = self.rng.range(1, 4);
        let mut names = vec!["Main".to_string()];
        while names.len() < n {
            let t = self.rng.pick(TREE_NAMES).to_string();
            if !names.contains(&t) || self.oops() {
                names.push(t);
            }
        }
        if n > 1 && !self.oops() || self.rng.pct(40) {
            let m = if self.oops() { "Nope" } else { "Main" };
            top.push(("main".to_string(), s(m)));
        }
        let mut trees = Vec::new();
        for (i, name) in names.iter().enumerate() {
            self.later = names[i + 1..].to_vec();
            let mut t = Vec::new();
            // The main tree's ports need defaults to run; others' are set by the caller.
            if self.rng.pct(20) {
                t.push(("ports".to_string(), self.tree_ports()));
            }
            if self.rng.pct(10) {
                t.push(("description".to_string(), s("\"a tree\"")));
            }
            if !self.oops() || self.rng.pct(50) {
                self.nodes = 0;
                let depth = self.rng.range(1, 5);
                t.push(("root".to_string(), self.node(depth)));
            }
            trees.push((name.clone(), Y::M(t)));
        }
        top.push(("trees".to_string(), Y::M(trees)));
        if self.oops() && self.rng.pct(20) {
            top.push((
                self.rng.pick(&["bogus", "version", "trees"]).to_string(),
                s("1"),
            ));
        }
        Y::M(top)
    }
}

/// Writes `y` in flow style.
fn flow(y: &Y, out: &mut String) {
    match y {
        Y::S(t) => out.push_str(t),
        Y::L(v) => {
            out.push('[');
            for (i, e) in v.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                flow(e, out);
            }
            out.push(']');
        }
        Y::M(v) => {
            out.push('{');
            for (i, (k, e)) in v.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                let _ = write!(out, "{k}: ");
                flow(e, out);
            }
            out.push('}');
        }
    }
}

fn small(y: &Y) -> bool {
    match y {
        Y::S(_) => true,
        Y::L(v) => v.len() <= 2 && v.iter().all(|e| matches!(e, Y::S(_))),
        Y::M(v) => v.len() <= 1 && v.iter().all(|(_, e)| small(e)),
    }
}

/// Writes `y` in block style at `indent`, switching to flow for some small values.
fn block(y: &Y, indent: usize, rng: &mut Rng, out: &mut String) {
    match y {
        Y::S(_) => unreachable!("scalars are written by their parent"),
        Y::L(v) => {
            for e in v {
                let _ = write!(out, "{:indent$}- ", "");
                item(e, indent + 2, rng, out, true);
            }
            if v.is_empty() {
                let _ = writeln!(out, "{:indent$}[]", "");
            }
        }
        Y::M(v) => {
            for (k, e) in v {
                let _ = write!(out, "{:indent$}{k}:", "");
                item(e, indent + 2, rng, out, false);
            }
            if v.is_empty() {
                let _ = writeln!(out, "{:indent$}{{}}", "");
            }
        }
    }
}

/// A value after `key:` or `- `.
fn item(e: &Y, indent: usize, rng: &mut Rng, out: &mut String, in_list: bool) {
    let sep = if in_list { "" } else { " " };
    if small(e) && rng.pct(60) || matches!(e, Y::S(_)) || rng.pct(10) {
        out.push_str(sep);
        flow(e, out);
        out.push('\n');
    } else if in_list && matches!(e, Y::M(_)) {
        // `- Kind:` with the mapping's first key on the dash line.
        let mut first = String::new();
        block(e, indent, rng, &mut first);
        out.push_str(first.trim_start());
    } else {
        out.push('\n');
        block(e, indent, rng, out);
    }
}

/// A plausible tree file with a mistake now and then (`mistakes`: % chance at each choice).
pub fn document(rng: &mut Rng, mistakes: u64) -> String {
    let y = Gen {
        rng,
        mistakes,
        nodes: 0,
        later: Vec::new(),
    }
    .document();
    let mut out = String::new();
    if rng.pct(15) {
        flow(&y, &mut out);
        out.push('\n');
    } else {
        block(&y, 0, rng, &mut out);
    }
    out
}

/// The files mutations also start from: the example trees.
pub fn seeds() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../trees/examples");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .expect("trees/examples")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| std::fs::read_to_string(p).expect("a tree file"))
        .collect();
    v.sort();
    v
}

const HOSTILE: &[&str] = &[
    "~",
    "[]",
    "{}",
    "\"\"",
    "-1",
    "1e400",
    ".nan",
    "-.inf",
    "99999999999999999999",
    "!tag 3",
    "&a 1",
    "*a",
    "*nope",
    "[1, [2, [3]]]",
    "{a: {b: {c: 1}}}",
    "\"\\u0000\"",
    "|\n  text",
    ">-",
    "? x",
    "- 1",
    "key: value: x",
    "\"{a}\"",
    "Sequence",
    "SubTree",
    "{SubTree: {tree: Main}}",
    "[running*3, success]",
    "\"{a} >= 2\"",
    "\"é\"",
    "'unterminated",
    "\"unterminated",
    "%TAG",
    "---",
    "...",
    "#",
    "@",
    "`",
    "\t1",
];

/// Line-level edits: a value replaced, a line dropped, repeated (a duplicated key) or moved.
fn edit_lines(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..rng.range(1, 4) {
        if lines.is_empty() {
            break;
        }
        let i = rng.below(lines.len());
        match rng.below(7) {
            0..=2 => {
                if let Some(colon) = lines[i].find(": ").or_else(|| lines[i].find(':')) {
                    let h = *rng.pick(HOSTILE);
                    lines[i] = format!("{}: {h}", &lines[i][..colon]);
                }
            }
            3 => {
                lines.remove(i);
            }
            4 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            5 => {
                let l = lines.remove(i);
                let j = rng.below(lines.len() + 1);
                lines.insert(j, l);
            }
            _ => {
                let indent = rng.below(9);
                let l = &mut lines[i];
                *l = format!("{}{}", " ".repeat(indent), l.trim_start());
            }
        }
    }
    let mut t = lines.join("\n");
    if rng.pct(80) {
        t.push('\n');
    }
    t
}

/// Character-level edits: YAML punctuation deleted, inserted or replaced (UTF-8 kept).
fn edit_chars(text: &str, rng: &mut Rng) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for _ in 0..rng.range(1, 5) {
        if chars.is_empty() {
            break;
        }
        let i = rng.below(chars.len());
        let c = *rng.pick(&[
            ':',
            '{',
            '}',
            '[',
            ']',
            '-',
            ' ',
            '\n',
            '"',
            '\'',
            '\t',
            ',',
            '#',
            '&',
            '*',
            '!',
            '|',
            '>',
            '?',
            '%',
            '\u{feff}',
            '\u{85}',
            '\u{2028}',
            'é',
            '\u{1F600}',
            '\r',
        ]);
        match rng.below(3) {
            0 => {
                chars.remove(i);
            }
            1 => chars.insert(i, c),
            _ => chars[i] = c,
        }
    }
    chars.into_iter().collect()
}

/// Byte-level edits: flips, cuts, NUL, Latin-1, broken UTF-8 sequences, a BOM.
fn edit_bytes(bytes: &mut Vec<u8>, rng: &mut Rng) {
    for _ in 0..rng.range(1, 4) {
        if bytes.is_empty() {
            bytes.push(0);
        }
        let i = rng.below(bytes.len());
        match rng.below(9) {
            0 => bytes[i] ^= 1 << rng.below(8),
            1 => bytes[i] = rng.next() as u8,
            2 => bytes.truncate(i),
            3 => bytes.insert(i, 0),
            4 => bytes.insert(i, *rng.pick(&[0xE9, 0xFC, 0xA0, 0xFF, 0xB0])),
            5 => {
                let bad = *rng.pick::<&[u8]>(&[
                    &[0xC0, 0xAF][..],
                    &[0xED, 0xA0, 0x80],
                    &[0xF4, 0x90, 0x80, 0x80],
                    &[0xE2, 0x82],
                    &[0x80],
                    &[0xEF, 0xBF, 0xBE],
                    &[0x1B, b'[', b'2', b'J'],
                    &[0x7F],
                    b"\r",
                ]);
                bytes.splice(i..i, bad.iter().copied());
            }
            6 => {
                let at = if rng.pct(60) { 0 } else { i };
                bytes.splice(at..at, [0xEF, 0xBB, 0xBF]);
            }
            7 => {
                // A UTF-16 BOM: the file saved in the wrong encoding.
                let bom = *rng.pick::<&[u8]>(&[&[0xFF, 0xFE][..], &[0xFE, 0xFF]]);
                bytes.splice(0..0, bom.iter().copied());
            }
            _ => {
                // Cut inside a multi-byte character, if there is one.
                if let Some(p) = bytes[i..].iter().position(|&b| b >= 0x80) {
                    bytes.truncate(i + p + 1);
                }
            }
        }
    }
}

/// Structure far too deep: flow brackets, block mappings, or nested decorators.
fn deep(rng: &mut Rng) -> String {
    // Not deeper than 1,000: unsafe_libyaml's scanner is quadratic in flow nesting (100,000
    // levels, 2 MB, take minutes; see docs/benchmarks.md), which would dominate the run.
    let depth = *rng.pick(&[40, 43, 50, 127, 128, 129, 200, 500, 1_000]);
    let mut s = String::from("trees:\n  Main:\n    root: ");
    match rng.below(4) {
        0 => {
            s.push_str(&"[".repeat(depth));
            s.push_str(&"]".repeat(depth));
        }
        1 => {
            for _ in 0..depth {
                s.push_str("{Inverter: {child: ");
            }
            s.push_str("AlwaysSuccess");
            s.push_str(&"}}".repeat(depth));
        }
        2 => {
            // Block mappings, indentation growing (kept under 1 MB).
            let depth = depth.min(300);
            s.push('\n');
            for d in 0..depth {
                let _ = writeln!(
                    s,
                    "{:w$}Inverter:\n{:w2$}child:",
                    "",
                    "",
                    w = 6 + 4 * d,
                    w2 = 8 + 4 * d
                );
            }
            let _ = writeln!(s, "{:w$}AlwaysSuccess", "", w = 6 + 4 * depth);
        }
        _ => {
            // Unclosed, as a cut file would be.
            s.push_str(&"{Sequence: {children: [".repeat(depth));
        }
    }
    s
}

/// Lists far too long: children, statuses, ports, trees.
fn huge(rng: &mut Rng) -> String {
    let n = *rng.pick(&[500, 1_000, 2_000]);
    let mut s = String::from("trees:\n  Main:\n");
    match rng.below(4) {
        0 => {
            s.push_str("    root:\n      Sequence:\n        children:\n");
            let leaf = *rng.pick(&[
                "AlwaysSuccess",
                "AlwaysSucess",
                "{Sleep: {msec: 1}}",
                "{Check: {expr: \"{a} ~\"}}",
                "Inverter",
            ]);
            for _ in 0..n {
                let _ = writeln!(s, "          - {leaf}");
            }
        }
        1 => {
            s.push_str("    root: {Scripted: {statuses: [");
            for i in 0..n * 10 {
                s.push_str(if i % 7 == 0 {
                    "running*2, "
                } else {
                    "success, "
                });
            }
            s.push_str("failure]}}\n");
        }
        2 => {
            s.push_str("    ports:\n");
            for i in 0..n {
                let _ = writeln!(s, "      p{}: {{type: int, default: {i}}}", i % (n / 2));
            }
            s.push_str("    root: AlwaysSuccess\n");
        }
        _ => {
            for i in 0..n / 2 {
                let _ = writeln!(
                    s,
                    "  T{i}:\n    root: {{SubTree: {{tree: T{}}}}}",
                    (i + 1) % (n / 2)
                );
            }
        }
    }
    s
}

/// Anchors and aliases, including a small "billion laughs".
fn aliases(rng: &mut Rng) -> String {
    match rng.below(3) {
        0 => "trees:\n  Main:\n    root: &r {Sequence: {children: [AlwaysSuccess, *r]}}\n".into(),
        1 => {
            let levels = rng.range(2, 9);
            let mut s = String::from(
                "x0: &x0 [AlwaysSuccess, AlwaysSuccess, AlwaysSuccess, AlwaysSuccess]\n",
            );
            for l in 1..=levels {
                let p = l - 1;
                let _ = writeln!(s, "x{l}: &x{l} [*x{p}, *x{p}, *x{p}, *x{p}]");
            }
            let _ = write!(
                s,
                "trees:\n  Main:\n    root: {{Sequence: {{children: *x{levels}}}}}\n"
            );
            s
        }
        _ => "trees:\n  Main:\n    root: &n Sleep\n  Sub:\n    root: {*n : {msec: 1}}\n  <<: *n\n"
            .into(),
    }
}

/// Case `n` of the stream seeded with `seed`: bytes, maybe not UTF-8.
pub fn case(seeds: &[String], seed: u64, n: u64) -> Vec<u8> {
    let mut rng = Rng::new(seed ^ n.wrapping_mul(0xD1B5_4A32_D192_ED03));
    rng.next();
    // Per mille: 300 plausible, 650 edited, 10 deep, 5 huge, 35 aliases.
    let which = rng.below(1000);
    let edited = (300..950).contains(&which);
    let text = match which {
        // Plausible trees, a mistake now and then (some come out valid).
        0..300 => {
            let mistakes = *rng.pick(&[0, 0, 1, 3, 8, 20]);
            document(&mut rng, mistakes)
        }
        // A seed file or a generated tree, then edited.
        300..950 => {
            let mut t = if rng.pct(40) {
                seeds[rng.below(seeds.len())].clone()
            } else {
                document(&mut rng, 3)
            };
            if rng.pct(60) {
                t = edit_lines(&t, &mut rng);
            }
            if rng.pct(50) {
                t = edit_chars(&t, &mut rng);
            }
            t
        }
        950..960 => deep(&mut rng),
        960..965 => huge(&mut rng),
        _ => aliases(&mut rng),
    };
    let mut bytes = text.into_bytes();
    if edited && rng.pct(35) || !edited && which >= 950 && rng.pct(15) {
        edit_bytes(&mut bytes, &mut rng);
    }
    bytes
}
