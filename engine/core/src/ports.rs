//! Port declarations (per node kind) and port bindings (per node instance).

use crate::blackboard::SlotId;
use crate::value::{Literal, Value, ValueType};

/// Which way data flows through a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortDirection {
    Input,
    Output,
    InOut,
}

impl PortDirection {
    pub fn as_str(self) -> &'static str {
        match self {
            PortDirection::Input => "in",
            PortDirection::Output => "out",
            PortDirection::InOut => "inout",
        }
    }

    pub fn parse(s: &str) -> Option<PortDirection> {
        match s {
            "in" | "input" => Some(PortDirection::Input),
            "out" | "output" => Some(PortDirection::Output),
            "inout" => Some(PortDirection::InOut),
            _ => None,
        }
    }

    pub fn reads(self) -> bool {
        !matches!(self, PortDirection::Output)
    }

    pub fn writes(self) -> bool {
        !matches!(self, PortDirection::Input)
    }
}

/// What a port takes when the tree does not set it.
#[derive(Debug, Clone, PartialEq)]
pub enum PortDefault {
    /// The tree must set it (inputs only).
    Required,
    /// Left unset; the node copes (outputs default to this: their writes are dropped).
    Optional,
    /// A literal, converted to the port type when the kind is registered.
    Literal(Literal),
    /// A blackboard key, as if the tree had written `{key}`.
    Key(String),
}

/// One port of a node kind: name, type, direction, default and a doc line.
#[derive(Debug, Clone, PartialEq)]
pub struct PortSpec {
    pub name: String,
    pub ty: ValueType,
    pub direction: PortDirection,
    pub default: PortDefault,
    pub doc: String,
    /// The value is always a literal: a `{...}` string is text (a condition), not a key.
    pub literal_only: bool,
    /// What values the port accepts beyond its type: checked at load for literals and
    /// defaults, and when the leaf reads a blackboard entry through the port.
    pub constraints: PortConstraints,
}

impl PortSpec {
    pub fn input(name: &str, ty: ValueType) -> Self {
        Self {
            name: name.into(),
            ty,
            direction: PortDirection::Input,
            default: PortDefault::Required,
            doc: String::new(),
            literal_only: false,
            constraints: PortConstraints::NONE,
        }
    }

    pub fn output(name: &str, ty: ValueType) -> Self {
        Self {
            name: name.into(),
            ty,
            direction: PortDirection::Output,
            default: PortDefault::Optional,
            doc: String::new(),
            literal_only: false,
            constraints: PortConstraints::NONE,
        }
    }

    pub fn inout(name: &str, ty: ValueType) -> Self {
        Self {
            direction: PortDirection::InOut,
            ..Self::input(name, ty)
        }
    }

    pub fn default(mut self, lit: Literal) -> Self {
        self.default = PortDefault::Literal(lit);
        self
    }

    pub fn default_key(mut self, key: &str) -> Self {
        self.default = PortDefault::Key(key.into());
        self
    }

    pub fn optional(mut self) -> Self {
        self.default = PortDefault::Optional;
        self
    }

    /// Marks the port as taking only literals (see [`PortSpec::literal_only`]).
    pub fn literal(mut self) -> Self {
        self.literal_only = true;
        self
    }

    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.into();
        self
    }

    pub fn is_required(&self) -> bool {
        matches!(self.default, PortDefault::Required)
    }

    /// Sets the port's constraints (see [`PortConstraints`]).
    pub fn constraints(mut self, c: PortConstraints) -> Self {
        self.constraints = c;
        self
    }

    /// Checks a value against the port's constraints; the message names the port.
    pub fn check(&self, v: &Value) -> Result<(), String> {
        self.constraints
            .check(v)
            .map_err(|m| format!("port `{}` {m}", self.name))
    }
}

/// One end of a numeric range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub value: f64,
    /// `true`: the bound itself is not allowed (`>` / `<` rather than `>=` / `<=`).
    pub exclusive: bool,
}

/// What a port accepts beyond its type. Data, not code: the loader checks literals and defaults
/// with them (a located load error), the leaf context checks blackboard values as the leaf reads
/// them, the schema says them to editors, and plugins declare them in their manifests.
///
/// - `min`/`max`: a range for `int` and `float` ports (and each element of their lists); a
///   non-finite float is outside every range.
/// - `one_of`: the allowed strings of a `string` port.
/// - `non_zero`: a `vec3` that is finite and not (near) zero; `unit`: a `vec3` of length 1
///   (within 1e-6).
/// - `names_arm`: not a check but metadata: this `string` input's value is the role of the arm
///   the leaf drives (Table II's arm, `NodeInfo::arm`). At most one port of a kind has it.
///
/// A constraint that does not apply to the port's type is refused when the kind is registered.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PortConstraints {
    pub min: Option<Bound>,
    pub max: Option<Bound>,
    pub one_of: Vec<String>,
    pub non_zero: bool,
    pub unit: bool,
    pub names_arm: bool,
}

/// A number for messages: `1e308` rather than its 309 digits.
fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Below this length a vector counts as zero.
pub const ZERO_VECTOR_EPS: f64 = 1e-9;
/// How far from 1 a unit vector's length may be.
pub const UNIT_VECTOR_EPS: f64 = 1e-6;

impl PortConstraints {
    pub const NONE: PortConstraints = PortConstraints {
        min: None,
        max: None,
        one_of: Vec::new(),
        non_zero: false,
        unit: false,
        names_arm: false,
    };

    pub fn is_empty(&self) -> bool {
        self.min.is_none()
            && self.max.is_none()
            && self.one_of.is_empty()
            && !self.non_zero
            && !self.unit
            && !self.names_arm
    }

    /// `>= v`.
    pub fn min(mut self, v: f64) -> Self {
        self.min = Some(Bound {
            value: v,
            exclusive: false,
        });
        self
    }

    /// `> v`.
    pub fn min_exclusive(mut self, v: f64) -> Self {
        self.min = Some(Bound {
            value: v,
            exclusive: true,
        });
        self
    }

    /// `<= v`.
    pub fn max(mut self, v: f64) -> Self {
        self.max = Some(Bound {
            value: v,
            exclusive: false,
        });
        self
    }

    /// `< v`.
    pub fn max_exclusive(mut self, v: f64) -> Self {
        self.max = Some(Bound {
            value: v,
            exclusive: true,
        });
        self
    }

    /// `> 0`.
    pub fn positive(self) -> Self {
        self.min_exclusive(0.0)
    }

    /// `>= 0`.
    pub fn non_negative(self) -> Self {
        self.min(0.0)
    }

    pub fn one_of(mut self, allowed: &[&str]) -> Self {
        self.one_of = allowed.iter().map(|s| s.to_string()).collect();
        self
    }

    pub fn non_zero(mut self) -> Self {
        self.non_zero = true;
        self
    }

    pub fn unit(mut self) -> Self {
        self.unit = true;
        self
    }

    /// The port's value names the arm the leaf drives.
    pub fn names_arm(mut self) -> Self {
        self.names_arm = true;
        self
    }

    /// The range as text: `in (0, 0.01]`, `>= 0`, `< 1`.
    pub fn range_text(&self) -> Option<String> {
        let lo = |b: &Bound| format!("{}{}", if b.exclusive { "(" } else { "[" }, num(b.value));
        let hi = |b: &Bound| format!("{}{}", num(b.value), if b.exclusive { ")" } else { "]" });
        match (&self.min, &self.max) {
            (Some(a), Some(b)) => Some(format!("in {}, {}", lo(a), hi(b))),
            (Some(a), None) => Some(format!(
                "{} {}",
                if a.exclusive { ">" } else { ">=" },
                num(a.value)
            )),
            (None, Some(b)) => Some(format!(
                "{} {}",
                if b.exclusive { "<" } else { "<=" },
                num(b.value)
            )),
            (None, None) => None,
        }
    }

    /// Every constraint on values as text, `; `-separated (for docs and listings); empty if none.
    /// `names_arm` is not one: it says what the value means, not which values are accepted.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(r) = self.range_text() {
            parts.push(r);
        }
        if !self.one_of.is_empty() {
            parts.push(format!("one of {}", self.one_of.join(", ")));
        }
        if self.unit {
            parts.push("unit vector".to_string());
        } else if self.non_zero {
            parts.push("non-zero".to_string());
        }
        parts.join("; ")
    }

    /// Whether the constraints make sense for a port of type `ty` (checked at registration).
    pub fn applies_to(&self, ty: ValueType) -> Result<(), String> {
        use crate::value::ScalarType as S;
        let scalar = match ty {
            ValueType::Scalar(s) | ValueType::List(s) => Some(s),
            ValueType::Any => None,
        };
        let numeric = matches!(scalar, Some(S::Int | S::Float));
        if (self.min.is_some() || self.max.is_some()) && !numeric {
            return Err(format!("a range applies to int and float ports, not {ty}"));
        }
        for b in self.min.iter().chain(self.max.iter()) {
            if b.value.is_nan() {
                return Err("a range bound is NaN".into());
            }
        }
        if let (Some(a), Some(b)) = (&self.min, &self.max)
            && (a.value > b.value || (a.value == b.value && (a.exclusive || b.exclusive)))
        {
            return Err(format!(
                "the range {} is empty",
                self.range_text().unwrap_or_default()
            ));
        }
        if !self.one_of.is_empty() && scalar != Some(S::String) {
            return Err(format!("`one_of` applies to string ports, not {ty}"));
        }
        if (self.non_zero || self.unit) && scalar != Some(S::Vec3) {
            return Err(format!("non-zero and unit apply to vec3 ports, not {ty}"));
        }
        if self.names_arm && ty != ValueType::STRING {
            return Err(format!("only a string port can name the arm, not {ty}"));
        }
        Ok(())
    }

    /// Checks a value; the message is the predicate, to follow a port's name: "must be in
    /// (0, 0.01], found 1e308".
    pub fn check(&self, v: &Value) -> Result<(), String> {
        if self.is_empty() {
            return Ok(());
        }
        match v {
            Value::Int(_) | Value::Float(_) => {
                let x = v.as_f64().unwrap_or(f64::NAN);
                let below = self
                    .min
                    .is_some_and(|b| !(x > b.value || (!b.exclusive && x == b.value)));
                let above = self
                    .max
                    .is_some_and(|b| !(x < b.value || (!b.exclusive && x == b.value)));
                if below || above || x.is_nan() && (self.min.is_some() || self.max.is_some()) {
                    let found = match v {
                        Value::Float(f) => num(*f),
                        _ => v.to_string(),
                    };
                    return Err(format!(
                        "must be {}, found {found}",
                        self.range_text().unwrap_or_default()
                    ));
                }
            }
            Value::String(s)
                if !self.one_of.is_empty() && !self.one_of.iter().any(|o| o.as_str() == &**s) =>
            {
                let help = crate::build::did_you_mean(s, self.one_of.iter().map(String::as_str))
                    .map(|m| format!(" (did you mean `{m}`?)"))
                    .unwrap_or_default();
                return Err(format!(
                    "must be one of {}, found `{s}`{help}",
                    self.one_of
                        .iter()
                        .map(|o| format!("`{o}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            Value::Vec3(x) => {
                let n = x.norm();
                if (self.non_zero || self.unit)
                    && !(x.iter().all(|c| c.is_finite()) && n > ZERO_VECTOR_EPS)
                {
                    return Err(format!(
                        "must be a non-zero{} vector, found [{}, {}, {}]",
                        if self.unit { " unit" } else { "" },
                        x.x,
                        x.y,
                        x.z
                    ));
                }
                if self.unit && (n - 1.0).abs() > UNIT_VECTOR_EPS {
                    return Err(format!(
                        "must be a unit vector, found [{}, {}, {}] of length {n}",
                        x.x, x.y, x.z
                    ));
                }
            }
            Value::List(items) => {
                for (i, item) in items.iter().enumerate() {
                    self.check(item).map_err(|m| format!("element {i} {m}"))?;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// How a node instance's port is connected, resolved at load.
#[derive(Debug, Clone, PartialEq)]
pub enum PortBinding {
    /// A literal, already converted to the port's type.
    Literal(Value),
    /// A blackboard entry.
    Entry(SlotId),
    /// Not connected (optional ports only).
    Unset,
}

/// If `s` is a blackboard reference `{key}`, returns `key` (trimmed).
pub fn parse_key_ref(s: &str) -> Option<&str> {
    let inner = s.trim().strip_prefix('{')?.strip_suffix('}')?.trim();
    (!inner.is_empty()).then_some(inner)
}

/// Whether `key` is a valid blackboard key: `[A-Za-z_][A-Za-z0-9_.]*`, or `=` (same as the port).
pub fn is_valid_key(key: &str) -> bool {
    if key == "=" {
        return true;
    }
    let mut chars = key.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constraints_check_ranges_strings_and_vectors() {
        let speed = PortConstraints::default().positive().max(0.01);
        assert!(speed.check(&Value::Float(0.002)).is_ok());
        assert!(speed.check(&Value::Float(0.01)).is_ok());
        let e = speed.check(&Value::Float(1e308)).unwrap_err();
        assert_eq!(e, "must be in (0, 0.01], found 1e308");
        assert!(speed.check(&Value::Float(0.0)).is_err());
        assert!(speed.check(&Value::Float(f64::NAN)).is_err());
        assert!(speed.check(&Value::Int(1)).is_err());
        let tol = PortConstraints::default().min_exclusive(0.0);
        assert_eq!(
            tol.check(&Value::Float(-0.001)).unwrap_err(),
            "must be > 0, found -0.001"
        );
        let arm = PortConstraints::default().one_of(&["left", "right"]);
        assert!(arm.check(&Value::string("right")).is_ok());
        let e = arm.check(&Value::string("middle")).unwrap_err();
        assert!(
            e.starts_with("must be one of `left`, `right`, found `middle`"),
            "{e}"
        );
        let axis = PortConstraints::default().non_zero();
        assert!(
            axis.check(&Value::Vec3(nalgebra::Vector3::new(0.0, 0.0, -2.0)))
                .is_ok()
        );
        let e = axis
            .check(&Value::Vec3(nalgebra::Vector3::zeros()))
            .unwrap_err();
        assert_eq!(e, "must be a non-zero vector, found [0, 0, 0]");
        let unit = PortConstraints::default().unit();
        assert!(
            unit.check(&Value::Vec3(nalgebra::Vector3::new(0.0, 2.0, 0.0)))
                .is_err()
        );
        assert!(
            unit.check(&Value::Vec3(nalgebra::Vector3::new(0.0, 1.0, 0.0)))
                .is_ok()
        );
        let list = PortConstraints::default().non_negative();
        let e = list
            .check(&Value::List(vec![Value::Int(1), Value::Int(-1)].into()))
            .unwrap_err();
        assert_eq!(e, "element 1 must be >= 0, found -1");
    }

    #[test]
    fn constraints_must_fit_the_type() {
        let r = PortConstraints::default().min(0.0);
        assert!(r.applies_to(ValueType::FLOAT).is_ok());
        assert!(
            r.applies_to(ValueType::List(crate::value::ScalarType::Int))
                .is_ok()
        );
        assert!(r.applies_to(ValueType::STRING).is_err());
        assert!(
            PortConstraints::default()
                .one_of(&["a"])
                .applies_to(ValueType::INT)
                .is_err()
        );
        assert!(
            PortConstraints::default()
                .non_zero()
                .applies_to(ValueType::FLOAT)
                .is_err()
        );
        let empty = PortConstraints::default().min(1.0).max_exclusive(1.0);
        assert!(empty.applies_to(ValueType::FLOAT).is_err());
    }

    #[test]
    fn key_refs() {
        assert_eq!(parse_key_ref("{pin_pose}"), Some("pin_pose"));
        assert_eq!(parse_key_ref(" { a } "), Some("a"));
        assert_eq!(parse_key_ref("{}"), None);
        assert_eq!(parse_key_ref("pin"), None);
        assert!(is_valid_key("a.b_1"));
        assert!(!is_valid_key("1a"));
        assert!(!is_valid_key("a b"));
    }
}
