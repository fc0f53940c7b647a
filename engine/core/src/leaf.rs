//! The interface of leaves that live outside the core: plugins, test leaves, user leaves.

use crate::blackboard::Blackboard;
use crate::event::{Event, EventKind, EventSink, Level};
use crate::ports::{PortBinding, PortSpec};
use crate::status::Status;
use crate::tree::NodeId;
use crate::value::{Literal, Value};
use std::time::Duration;

/// A leaf's behaviour. Ticks must return in microseconds: long actions return `Running` and poll.
pub trait Leaf: Send {
    fn tick(&mut self, ctx: &mut LeafContext<'_>) -> Status;

    /// Stops the action and leaves the device safe. Called only on a running leaf.
    fn halt(&mut self, _ctx: &mut LeafContext<'_>) {}

    /// Called when the leaf is reset after finishing (not halted); most leaves need nothing.
    fn reset(&mut self) {}
}

/// Why a port read or write failed at run time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PortError {
    #[error("node has no port `{0}`")]
    NoSuchPort(String),
    #[error("port `{0}` is not connected and has no default")]
    Unset(String),
    #[error("port `{port}`: {source}")]
    Blackboard {
        port: String,
        source: crate::blackboard::BlackboardError,
    },
    #[error("port `{port}` holds {found}, but {wanted} was asked for")]
    WrongType {
        port: String,
        wanted: &'static str,
        found: crate::value::ValueType,
    },
    #[error("port `{0}` is an input; it cannot be written")]
    NotWritable(String),
    /// A blackboard value outside the port's declared constraints (literals are checked at load).
    #[error("{message} (read from blackboard entry `{entry}`)")]
    Constraint {
        port: String,
        entry: String,
        /// Names the port and the constraint: "port `speed` must be in (0, 0.01], found 0.5".
        message: String,
    },
}

/// What a leaf sees during a tick or halt: the clock, its ports and the event stream.
pub struct LeafContext<'a> {
    pub(crate) now: Duration,
    pub(crate) tick: u64,
    pub(crate) node: NodeId,
    pub(crate) path: &'a str,
    pub(crate) specs: &'a [PortSpec],
    pub(crate) bindings: &'a [PortBinding],
    pub(crate) blackboard: &'a mut Blackboard,
    pub(crate) sink: &'a mut dyn EventSink,
    pub(crate) log_enabled: bool,
}

macro_rules! typed_input {
    ($name:ident, $ty:ty, $conv:ident, $what:literal) => {
        pub fn $name(&self, port: &str) -> Result<$ty, PortError> {
            let v = self.input(port)?;
            v.$conv().ok_or_else(|| PortError::WrongType {
                port: port.to_string(),
                wanted: $what,
                found: v.value_type(),
            })
        }
    };
}

impl<'a> LeafContext<'a> {
    /// The injected clock's reading for this tick.
    pub fn now(&self) -> Duration {
        self.now
    }

    pub fn tick_count(&self) -> u64 {
        self.tick
    }

    pub fn node(&self) -> NodeId {
        self.node
    }

    /// The node's path in the tree, for messages.
    pub fn path(&self) -> &str {
        self.path
    }

    fn index(&self, port: &str) -> Result<usize, PortError> {
        self.specs
            .iter()
            .position(|s| s.name == port)
            .ok_or_else(|| PortError::NoSuchPort(port.to_string()))
    }

    /// Reads an input port: its literal, or the blackboard entry it points to.
    pub fn input(&self, port: &str) -> Result<&Value, PortError> {
        let i = self.index(port)?;
        self.input_at(i)
    }

    /// Reads an input port by its position in the kind's declaration (no name lookup).
    pub fn input_at(&self, i: usize) -> Result<&Value, PortError> {
        let name = || {
            self.specs
                .get(i)
                .map(|s| s.name.clone())
                .unwrap_or_default()
        };
        match self.bindings.get(i) {
            Some(PortBinding::Literal(v)) => Ok(v),
            Some(PortBinding::Entry(id)) => {
                let v = self
                    .blackboard
                    .read(*id)
                    .map_err(|source| PortError::Blackboard {
                        port: name(),
                        source,
                    })?;
                // Literals and defaults were checked at load; an entry is checked as it is read.
                if let Some(spec) = self.specs.get(i)
                    && !spec.constraints.is_empty()
                {
                    spec.check(v).map_err(|message| PortError::Constraint {
                        port: spec.name.clone(),
                        entry: self.blackboard.entry_name(*id).to_string(),
                        message,
                    })?;
                }
                Ok(v)
            }
            Some(PortBinding::Unset) => Err(PortError::Unset(name())),
            None => Err(PortError::NoSuchPort(format!("#{i}"))),
        }
    }

    /// Whether an optional port is connected to something.
    pub fn is_set(&self, port: &str) -> bool {
        self.index(port)
            .ok()
            .and_then(|i| self.bindings.get(i))
            .is_some_and(|b| match b {
                PortBinding::Unset => false,
                PortBinding::Literal(_) => true,
                PortBinding::Entry(id) => self.blackboard.get(*id).is_some(),
            })
    }

    typed_input!(input_f64, f64, as_f64, "a float");
    typed_input!(input_i64, i64, as_i64, "an int");
    typed_input!(input_bool, bool, as_bool, "a bool");
    typed_input!(input_vec3, nalgebra::Vector3<f64>, as_vec3, "a vec3");
    typed_input!(input_pose, nalgebra::Isometry3<f64>, as_pose, "a pose");
    typed_input!(input_wrench, nalgebra::Vector6<f64>, as_wrench, "a wrench");

    pub fn input_str(&self, port: &str) -> Result<&str, PortError> {
        let v = self.input(port)?;
        v.as_str().ok_or_else(|| PortError::WrongType {
            port: port.to_string(),
            wanted: "a string",
            found: v.value_type(),
        })
    }

    /// Writes an output port. Writes to an unconnected optional output are dropped.
    pub fn output(&mut self, port: &str, v: Value) -> Result<(), PortError> {
        let i = self.index(port)?;
        if !self.specs[i].direction.writes() {
            return Err(PortError::NotWritable(port.to_string()));
        }
        match self.bindings[i] {
            PortBinding::Entry(id) => {
                self.blackboard
                    .write(id, v)
                    .map_err(|source| PortError::Blackboard {
                        port: port.to_string(),
                        source,
                    })
            }
            _ => Ok(()),
        }
    }

    /// Emits a log event from this node.
    pub fn log(&mut self, level: Level, message: &str) {
        if self.log_enabled || level == Level::Error {
            self.sink.on_event(&Event {
                tick: self.tick,
                time: self.now,
                node: self.node,
                path: self.path,
                kind: EventKind::Log { level, message },
            });
        }
    }

    /// Emits an error event; the leaf usually returns `Failure` right after.
    pub fn error(&mut self, message: &str) {
        self.log(Level::Error, message);
    }
}

/// What a leaf factory sees when the tree is built: the node's literal port values.
pub struct LeafConfig<'a> {
    pub path: &'a str,
    pub specs: &'a [PortSpec],
    pub bindings: &'a [PortBinding],
    /// The port values as written in the file (before typing), for factories that forward them.
    pub raw: &'a [(String, Literal)],
}

impl LeafConfig<'_> {
    /// A port's literal value, if the tree gave a literal (not a blackboard key).
    pub fn literal(&self, port: &str) -> Option<&Value> {
        let i = self.specs.iter().position(|s| s.name == port)?;
        match &self.bindings[i] {
            PortBinding::Literal(v) => Some(v),
            _ => None,
        }
    }
}

/// Creates leaf instances for one node kind.
pub trait LeafFactory: Send + Sync {
    fn create(&self, config: &LeafConfig<'_>) -> Result<Box<dyn Leaf>, String>;
}

impl<F> LeafFactory for F
where
    F: Fn(&LeafConfig<'_>) -> Result<Box<dyn Leaf>, String> + Send + Sync,
{
    fn create(&self, config: &LeafConfig<'_>) -> Result<Box<dyn Leaf>, String> {
        self(config)
    }
}
