//! The behaviour-tree core: tree model, node kinds, blackboard and tick semantics.
//!
//! **The core is pure.** It knows nothing of YAML, plugins, devices, threads or wall time: the
//! caller passes the clock reading into every tick. Given the same clock readings and the same
//! leaf results, it produces the same statuses and events.
//!
//! Semantics follow BehaviorTree.CPP v4, with its known faults fixed (see `docs/semantics.md`).

pub mod blackboard;
pub mod build;
pub mod def;
pub mod event;
pub mod expr;
pub mod leaf;
pub mod ports;
pub mod registry;
pub mod status;
pub mod taxonomy;
pub mod tree;
pub mod value;

pub use blackboard::{Blackboard, BlackboardError, SlotId};
pub use build::{BuildError, BuildOutput, build, did_you_mean};
pub use def::{GuardKind, NodeDef, SourceRef, TreeDef, TreeLibrary};
pub use event::{
    Event, EventKind, EventMask, EventSink, Level, NullSink, RecordedEvent, RecordedKind, Recorder,
};
pub use leaf::{Leaf, LeafConfig, LeafContext, LeafFactory, PortError};
pub use ports::{Bound, PortBinding, PortConstraints, PortDefault, PortDirection, PortSpec};
pub use registry::{
    ChildCount, KindMeta, LeafKindDecl, NodeCategory, NodeKind, Registry, RegistryError,
};
pub use status::Status;
pub use taxonomy::{taxonomy_label, taxonomy_name};
pub use tree::{NodeCounters, NodeId, NodeInfo, Tree};
pub use value::{ConvertError, Literal, ScalarType, Value, ValueType};
