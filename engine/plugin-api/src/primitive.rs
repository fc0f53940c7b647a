//! The safe side for primitive authors: [`Primitive`], [`PrimitiveContext`] and device handles.

use crate::abi::*;
use crate::math::{Pose, Vec3, Wrench};
use std::fmt;
use std::marker::PhantomData;
use std::time::Duration;

/// What a tick returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    Running,
    Success,
    Failure,
    Skipped,
}

impl From<Status> for BtStatus {
    fn from(s: Status) -> BtStatus {
        match s {
            Status::Running => BtStatus::RUNNING,
            Status::Success => BtStatus::SUCCESS,
            Status::Failure => BtStatus::FAILURE,
            Status::Skipped => BtStatus::SKIPPED,
        }
    }
}

/// Log severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    Debug,
    Info,
    Warn,
    Error,
}

impl From<Level> for BtLevel {
    fn from(l: Level) -> BtLevel {
        match l {
            Level::Debug => BtLevel::DEBUG,
            Level::Info => BtLevel::INFO,
            Level::Warn => BtLevel::WARN,
            Level::Error => BtLevel::ERROR,
        }
    }
}

/// The control mode a primitive declares (`position`, `compliant`, `impedance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControlMode {
    Position,
    Compliant,
    Impedance,
}

impl ControlMode {
    pub fn as_str(self) -> &'static str {
        match self {
            ControlMode::Position => "position",
            ControlMode::Compliant => "compliant",
            ControlMode::Impedance => "impedance",
        }
    }
}

/// Action (may run) or condition (never returns Running).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Category {
    Action,
    Condition,
}

/// A port's value type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortType {
    Bool,
    Int,
    Float,
    String,
    Vec3,
    Pose,
    Wrench,
}

impl PortType {
    pub fn name(self) -> &'static str {
        match self {
            PortType::Bool => "bool",
            PortType::Int => "int",
            PortType::Float => "float",
            PortType::String => "string",
            PortType::Vec3 => "vec3",
            PortType::Pose => "pose",
            PortType::Wrench => "wrench",
        }
    }
}

/// Which way data flows through a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    Input,
    Output,
    InOut,
}

/// A typed port value.
#[derive(Debug, Clone, PartialEq)]
pub enum PortValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    String(String),
    Vec3(Vec3),
    Pose(Pose),
    Wrench(Wrench),
}

impl PortValue {
    pub fn port_type(&self) -> PortType {
        match self {
            PortValue::Bool(_) => PortType::Bool,
            PortValue::Int(_) => PortType::Int,
            PortValue::Float(_) => PortType::Float,
            PortValue::String(_) => PortType::String,
            PortValue::Vec3(_) => PortType::Vec3,
            PortValue::Pose(_) => PortType::Pose,
            PortValue::Wrench(_) => PortType::Wrench,
        }
    }

    /// As a `BtValue`; the string (if any) borrows from `self`.
    pub fn to_bt(&self) -> BtValue {
        let mut v = BtValue::default();
        match self {
            PortValue::Bool(b) => {
                v.tag = BtValueTag::BOOL;
                v.b = *b as u8;
            }
            PortValue::Int(i) => {
                v.tag = BtValueTag::INT;
                v.i = *i;
            }
            PortValue::Float(f) => {
                v.tag = BtValueTag::FLOAT;
                v.f = *f;
            }
            PortValue::String(s) => {
                v.tag = BtValueTag::STRING;
                v.s = BtStr::new(s);
            }
            PortValue::Vec3(x) => {
                v.tag = BtValueTag::VEC3;
                v.vec3 = *x;
            }
            PortValue::Pose(p) => {
                v.tag = BtValueTag::POSE;
                v.pose = *p;
            }
            PortValue::Wrench(w) => {
                v.tag = BtValueTag::WRENCH;
                v.wrench = *w;
            }
        }
        v
    }

    /// From a `BtValue`, copying its string.
    ///
    /// # Safety
    /// A `STRING` value's `s` must point to valid memory.
    pub unsafe fn from_bt(v: &BtValue) -> Option<PortValue> {
        Some(match v.tag {
            BtValueTag::BOOL => PortValue::Bool(v.b != 0),
            BtValueTag::INT => PortValue::Int(v.i),
            BtValueTag::FLOAT => PortValue::Float(v.f),
            // SAFETY: forwarded to the caller.
            BtValueTag::STRING => PortValue::String(unsafe { v.s.as_str() }.into_owned()),
            BtValueTag::VEC3 => PortValue::Vec3(v.vec3),
            BtValueTag::POSE => PortValue::Pose(v.pose),
            BtValueTag::WRENCH => PortValue::Wrench(v.wrench),
            _ => return None,
        })
    }
}

macro_rules! from_for_port_value {
    ($($t:ty => $v:ident),*) => {$(
        impl From<$t> for PortValue {
            fn from(x: $t) -> PortValue { PortValue::$v(x.into()) }
        }
    )*};
}
from_for_port_value!(bool => Bool, i64 => Int, f64 => Float, String => String, &str => String,
    Vec3 => Vec3, Pose => Pose, Wrench => Wrench);

/// What a port takes when the tree does not set it.
#[derive(Debug, Clone, PartialEq)]
pub enum PortDefault {
    Required,
    Optional,
    Value(PortValue),
    /// A blackboard key, as if the tree had written `{key}`.
    Key(String),
}

/// What a port accepts beyond its type, declared once in the manifest. The host checks it: a
/// literal or default outside it is a load error located at the value, and a blackboard value
/// outside it fails the primitive's read of the port (`PORT_CONSTRAINT`, naming the port and the
/// constraint). `create` and `tick` need not check it again.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Constraints {
    /// `(bound, exclusive)`: the value must be `>= bound` (`> bound` if exclusive).
    pub min: Option<(f64, bool)>,
    /// `(bound, exclusive)`: the value must be `<= bound` (`< bound` if exclusive).
    pub max: Option<(f64, bool)>,
    /// The allowed strings (empty: any).
    pub one_of: Vec<String>,
    /// A vec3 that is finite and not zero.
    pub non_zero: bool,
    /// A vec3 of length 1.
    pub unit: bool,
    /// Not a check: the value is the role of the arm the primitive drives.
    pub names_arm: bool,
}

impl Constraints {
    pub fn is_empty(&self) -> bool {
        *self == Constraints::default()
    }
}

/// One port of a primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct PortDecl {
    pub name: String,
    pub ty: PortType,
    pub direction: Direction,
    pub default: PortDefault,
    pub doc: String,
    pub constraints: Constraints,
}

impl PortDecl {
    /// A required input.
    pub fn input(name: &str, ty: PortType) -> Self {
        Self {
            name: name.into(),
            ty,
            direction: Direction::Input,
            default: PortDefault::Required,
            doc: String::new(),
            constraints: Constraints::default(),
        }
    }

    /// An optional output.
    pub fn output(name: &str, ty: PortType) -> Self {
        Self {
            direction: Direction::Output,
            default: PortDefault::Optional,
            ..Self::input(name, ty)
        }
    }

    pub fn inout(name: &str, ty: PortType) -> Self {
        Self {
            direction: Direction::InOut,
            ..Self::input(name, ty)
        }
    }

    pub fn default(mut self, v: impl Into<PortValue>) -> Self {
        self.default = PortDefault::Value(v.into());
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

    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.into();
        self
    }

    /// The value must be `>= v` (int and float ports).
    pub fn min(mut self, v: f64) -> Self {
        self.constraints.min = Some((v, false));
        self
    }

    /// The value must be `> v`.
    pub fn min_exclusive(mut self, v: f64) -> Self {
        self.constraints.min = Some((v, true));
        self
    }

    /// The value must be `<= v`.
    pub fn max(mut self, v: f64) -> Self {
        self.constraints.max = Some((v, false));
        self
    }

    /// The value must be `< v`.
    pub fn max_exclusive(mut self, v: f64) -> Self {
        self.constraints.max = Some((v, true));
        self
    }

    /// The value must be `> 0`.
    pub fn positive(self) -> Self {
        self.min_exclusive(0.0)
    }

    /// The value must be `>= 0`.
    pub fn non_negative(self) -> Self {
        self.min(0.0)
    }

    /// The value must be one of these strings (string ports).
    pub fn one_of(mut self, allowed: &[&str]) -> Self {
        self.constraints.one_of = allowed.iter().map(|s| s.to_string()).collect();
        self
    }

    /// A finite, non-zero vector (vec3 ports).
    pub fn non_zero(mut self) -> Self {
        self.constraints.non_zero = true;
        self
    }

    /// A vector of length 1 (vec3 ports).
    pub fn unit(mut self) -> Self {
        self.constraints.unit = true;
        self
    }

    /// The value is the role of the arm the primitive drives (string inputs; at most one port):
    /// Table II and the timeline put the primitive's runs in that arm's lane.
    pub fn names_arm(mut self) -> Self {
        self.constraints.names_arm = true;
        self
    }
}

/// What a primitive declares: name, taxonomy numbers, control mode, category and ports.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    pub name: String,
    pub doc: String,
    pub taxonomy: Vec<u32>,
    pub control_mode: Option<ControlMode>,
    pub category: Category,
    pub ports: Vec<PortDecl>,
}

impl Manifest {
    /// An action named `name` (the node kind used in tree files).
    pub fn action(name: &str) -> Self {
        Self {
            name: name.into(),
            doc: String::new(),
            taxonomy: Vec::new(),
            control_mode: None,
            category: Category::Action,
            ports: Vec::new(),
        }
    }

    pub fn condition(name: &str) -> Self {
        Self {
            category: Category::Condition,
            ..Self::action(name)
        }
    }

    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.into();
        self
    }

    pub fn taxonomy(mut self, numbers: &[u32]) -> Self {
        self.taxonomy = numbers.to_vec();
        self
    }

    pub fn control_mode(mut self, mode: ControlMode) -> Self {
        self.control_mode = Some(mode);
        self
    }

    pub fn port(mut self, port: PortDecl) -> Self {
        self.ports.push(port);
        self
    }
}

/// An error from the host (device, port, safety layer), with its code and message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ApiError {
    pub code: BtCode,
    pub message: String,
}

impl fmt::Display for ApiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.message.is_empty() {
            write!(f, "{}", self.code.name().to_ascii_lowercase())
        } else {
            f.write_str(&self.message)
        }
    }
}

impl std::error::Error for ApiError {}

pub type ApiResult<T> = Result<T, ApiError>;

/// The node's configuration at load: its path and the port values the tree gave as literals.
#[derive(Debug, Clone)]
pub struct Config {
    path: String,
    ports: Vec<(String, PortValue)>,
}

impl Config {
    /// Parses the JSON the host passes to `create`, typed by the manifest's ports.
    pub fn from_json(json: &str, manifest: &Manifest) -> Result<Config, String> {
        let v: serde_json::Value =
            serde_json::from_str(json).map_err(|e| format!("bad config JSON: {e}"))?;
        let path = v
            .get("path")
            .and_then(|p| p.as_str())
            .unwrap_or_default()
            .to_string();
        let mut ports = Vec::new();
        if let Some(obj) = v.get("ports").and_then(|p| p.as_object()) {
            for (name, val) in obj {
                let Some(decl) = manifest.ports.iter().find(|p| &p.name == name) else {
                    return Err(format!("unknown port `{name}`"));
                };
                let pv = crate::json::value_from_json(val, decl.ty)
                    .ok_or_else(|| format!("port `{name}`: expected {}", decl.ty.name()))?;
                ports.push((name.clone(), pv));
            }
        }
        Ok(Config { path, ports })
    }

    /// A config for tests: a path and literal port values.
    pub fn new(path: &str, ports: Vec<(String, PortValue)>) -> Self {
        Self {
            path: path.into(),
            ports,
        }
    }

    /// The node's path in the tree, for messages.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// A port's literal value, if the tree gave a literal (not a `{key}`).
    pub fn literal(&self, port: &str) -> Option<&PortValue> {
        self.ports.iter().find(|(n, _)| n == port).map(|(_, v)| v)
    }

    pub fn literal_str(&self, port: &str) -> Option<&str> {
        match self.literal(port)? {
            PortValue::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn literal_f64(&self, port: &str) -> Option<f64> {
        match self.literal(port)? {
            PortValue::Float(f) => Some(*f),
            PortValue::Int(i) => Some(*i as f64),
            _ => None,
        }
    }

    pub fn literal_i64(&self, port: &str) -> Option<i64> {
        match self.literal(port)? {
            PortValue::Int(i) => Some(*i),
            _ => None,
        }
    }
}

/// A primitive: one leaf kind, written in safe Rust.
///
/// `create` runs when the tree is loaded (validate literal ports there, so mistakes are load
/// errors); `tick` must return in microseconds (start a command, return `Running`, poll it on the
/// next ticks); `halt` stops whatever the primitive started and leaves the devices safe.
pub trait Primitive: Send + Sized + 'static {
    /// The primitive's declaration. Called when the plugin table is built, and at each `create`.
    fn manifest() -> Manifest;
    /// A new instance for one node of a tree.
    fn create(config: &Config) -> Result<Self, String>;
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status;
    /// Stops the action; called only on a running instance.
    fn halt(&mut self, _ctx: &mut PrimitiveContext<'_>) {}
}

/// A handle to a device command, to poll with `status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CommandId(pub u64);

/// Progress of a device command.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandStatus {
    Pending,
    Running,
    Done,
    Failed(ApiError),
    Cancelled,
}

impl CommandStatus {
    pub fn is_finished(&self) -> bool {
        !matches!(self, CommandStatus::Pending | CommandStatus::Running)
    }
}

/// Motion bounds for a Cartesian move. Fields `<= 0` (other than `linear_speed`) take the
/// arm's declared limits.
pub type CartesianProfile = BtCartesianProfile;

/// How [`ArmHandle::move_planned`] chooses its path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanMode {
    /// The straight line when it is free, else a planned path.
    Auto,
    /// Always a planned path.
    Always,
    /// Only the straight line (refused when it collides).
    Never,
}

impl PlanMode {
    /// `auto`, `always` or `never`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "auto" => Some(PlanMode::Auto),
            "always" => Some(PlanMode::Always),
            "never" => Some(PlanMode::Never),
            _ => None,
        }
    }
}

impl BtCartesianProfile {
    /// At most `linear_speed` m/s; the other bounds are the arm's declared limits.
    pub fn speed(linear_speed: f64) -> Self {
        Self {
            linear_speed,
            ..Self::default()
        }
    }
}

pub type JointState = BtJointState;
pub type ForceTask = BtForceTask;
pub type ForceState = BtForceState;

/// What the gripper fingers report about an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectDetection {
    Moving,
    ContactWhileOpening,
    ContactWhileClosing,
    AtTargetNoObject,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperState {
    pub width: f64,
    pub object: ObjectDetection,
    pub at_target: bool,
    pub faulted: bool,
    pub stamp: Duration,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorStatus {
    Ok,
    /// Bit mask of saturated axes (bit 0 = fx).
    Saturated(u8),
    Stale,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchReading {
    pub wrench: Wrench,
    pub stamp: Duration,
    pub status: SensorStatus,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedPose {
    /// World (tracker) frame.
    pub pose: Pose,
    pub valid: bool,
    pub stamp: Duration,
}

impl BtForceTask {
    /// A task in `frame` (arm base frame) with every axis in position mode.
    pub fn new(frame: Pose) -> Self {
        Self {
            frame,
            ..Self::default()
        }
    }

    /// Moves the centre of compliance to `centre` (tool frame, from the TCP): torques are
    /// controlled about it and rotations turn about it. For a peg, its tip.
    pub fn compliance_centre(mut self, centre: Vec3) -> Self {
        self.frame.position = centre;
        self
    }

    /// Explicit force control on axis `axis` (0..6 = x y z rx ry rz) to `setpoint`.
    pub fn force(mut self, axis: usize, setpoint: f64) -> Self {
        if let Some(a) = self.axes.get_mut(axis) {
            *a = BtAxisMode {
                kind: BtAxisModeKind::FORCE,
                setpoint,
                ..BtAxisMode::default()
            };
        }
        self
    }

    /// Admittance on axis `axis`: `M ẍ + D ẋ + K x = f_r − f_s`.
    pub fn admittance(
        mut self,
        axis: usize,
        mass: f64,
        damping: f64,
        stiffness: f64,
        setpoint: f64,
    ) -> Self {
        if let Some(a) = self.axes.get_mut(axis) {
            *a = BtAxisMode {
                kind: BtAxisModeKind::ADMITTANCE,
                setpoint,
                mass,
                damping,
                stiffness,
            };
        }
        self
    }

    pub fn timeout(mut self, seconds: f64) -> Self {
        self.stop.timeout_s = seconds;
        self
    }

    pub fn force_limit(mut self, newtons: f64) -> Self {
        self.stop.force_limit = newtons;
        self
    }

    pub fn stop_on_force_reached(mut self, tolerance: f64, hold_s: f64) -> Self {
        self.stop.force_reached = 1;
        self.stop.force_reached_tolerance = tolerance;
        self.stop.force_reached_hold_s = hold_s;
        self
    }

    pub fn stop_on_displacement(mut self, direction: Vec3, distance: f64) -> Self {
        self.stop.displacement = 1;
        self.stop.displacement_direction = direction;
        self.stop.displacement_distance = distance;
        self
    }

    /// Stop when the force drops by `amount` (newtons, or a fraction if `relative`) below the
    /// setpoint (or the peak, if `from_peak`).
    pub fn stop_on_force_drop(mut self, amount: f64, relative: bool, from_peak: bool) -> Self {
        self.stop.force_drop = 1;
        self.stop.force_drop_amount = amount;
        self.stop.force_drop_relative = relative as u8;
        self.stop.force_drop_from_peak = from_peak as u8;
        self
    }

    /// Moves the reference at this twist (task frame) every control period.
    pub fn reference_velocity(mut self, twist: [f64; 6]) -> Self {
        self.reference_velocity = twist;
        self
    }
}

impl BtForceState {
    pub fn is_active(&self) -> bool {
        self.active != 0
    }

    pub fn in_contact(&self) -> bool {
        self.in_contact != 0
    }

    /// `Some` once a stop condition or fault has fired.
    pub fn stopped(&self) -> Option<BtStopKind> {
        (self.stop != BtStopKind::NONE).then_some(self.stop)
    }
}

#[derive(Clone, Copy)]
struct Raw<'c> {
    host: &'c HostVTable,
    ctx: *mut BtHostCtx,
}

impl Raw<'_> {
    fn err(&self, code: BtCode) -> ApiError {
        // SAFETY: the host contract: last_error returns a string valid until the next call,
        // copied here at once.
        let message = unsafe { (self.host.last_error)(self.ctx).as_str() }.into_owned();
        ApiError { code, message }
    }

    fn check(&self, code: BtCode) -> ApiResult<()> {
        if code == BtCode::OK {
            Ok(())
        } else {
            Err(self.err(code))
        }
    }

    fn command_status(&self, s: BtCommandStatus) -> CommandStatus {
        match s.state {
            BtCommandState::PENDING => CommandStatus::Pending,
            BtCommandState::RUNNING => CommandStatus::Running,
            BtCommandState::DONE => CommandStatus::Done,
            BtCommandState::CANCELLED => CommandStatus::Cancelled,
            _ => CommandStatus::Failed(self.err(s.error)),
        }
    }
}

fn ns(n: u64) -> Duration {
    Duration::from_nanos(n)
}

/// What a primitive sees during a tick or halt: its ports, the clock, the log, and the cell's
/// devices through the host. Every device call goes through the host's safety layer.
pub struct PrimitiveContext<'a> {
    raw: Raw<'a>,
    _not_send: PhantomData<*mut ()>,
}

impl<'a> PrimitiveContext<'a> {
    /// Wraps the host's vtable and context for one call. Used by the export shims.
    ///
    /// # Safety
    /// `ctx` must be the context the host passed to this tick or halt, and `host` its vtable.
    #[doc(hidden)]
    pub unsafe fn from_raw(host: &'a HostVTable, ctx: *mut BtHostCtx) -> Self {
        Self {
            raw: Raw { host, ctx },
            _not_send: PhantomData,
        }
    }

    /// The injected clock's reading.
    pub fn now(&self) -> Duration {
        // SAFETY: a host callback with the context it gave us.
        ns(unsafe { (self.raw.host.now_ns)(self.raw.ctx) })
    }

    /// Emits a log event from this node (it reaches the host's event stream and tracing output).
    pub fn log(&self, level: Level, message: &str) {
        // SAFETY: the message outlives the call.
        unsafe { (self.raw.host.log)(self.raw.ctx, level.into(), BtStr::new(message)) }
    }

    pub fn debug(&self, message: &str) {
        self.log(Level::Debug, message)
    }

    pub fn info(&self, message: &str) {
        self.log(Level::Info, message)
    }

    pub fn warn(&self, message: &str) {
        self.log(Level::Warn, message)
    }

    /// Emits an error event; usually followed by returning `Failure`.
    pub fn error(&self, message: &str) {
        self.log(Level::Error, message)
    }

    /// Reads an input port (literal or blackboard entry).
    pub fn input(&self, port: &str) -> ApiResult<PortValue> {
        let mut v = BtValue::default();
        // SAFETY: `v` is a valid out pointer; the returned string is copied before the next call.
        let code = unsafe { (self.raw.host.get_input)(self.raw.ctx, BtStr::new(port), &mut v) };
        self.raw.check(code)?;
        // SAFETY: the host's string is valid until the next host call.
        unsafe { PortValue::from_bt(&v) }.ok_or_else(|| ApiError {
            code: BtCode::PORT_WRONG_TYPE,
            message: format!("port `{port}`: the host returned an unknown value tag"),
        })
    }

    fn wrong(port: &str, wanted: &str, got: &PortValue) -> ApiError {
        ApiError {
            code: BtCode::PORT_WRONG_TYPE,
            message: format!(
                "port `{port}` holds a {}, but a {wanted} was asked for",
                got.port_type().name()
            ),
        }
    }

    pub fn input_f64(&self, port: &str) -> ApiResult<f64> {
        match self.input(port)? {
            PortValue::Float(f) => Ok(f),
            PortValue::Int(i) => Ok(i as f64),
            other => Err(Self::wrong(port, "float", &other)),
        }
    }

    pub fn input_i64(&self, port: &str) -> ApiResult<i64> {
        match self.input(port)? {
            PortValue::Int(i) => Ok(i),
            other => Err(Self::wrong(port, "int", &other)),
        }
    }

    pub fn input_bool(&self, port: &str) -> ApiResult<bool> {
        match self.input(port)? {
            PortValue::Bool(b) => Ok(b),
            other => Err(Self::wrong(port, "bool", &other)),
        }
    }

    pub fn input_str(&self, port: &str) -> ApiResult<String> {
        match self.input(port)? {
            PortValue::String(s) => Ok(s),
            other => Err(Self::wrong(port, "string", &other)),
        }
    }

    pub fn input_vec3(&self, port: &str) -> ApiResult<Vec3> {
        match self.input(port)? {
            PortValue::Vec3(v) => Ok(v),
            other => Err(Self::wrong(port, "vec3", &other)),
        }
    }

    pub fn input_pose(&self, port: &str) -> ApiResult<Pose> {
        match self.input(port)? {
            PortValue::Pose(p) => Ok(p),
            other => Err(Self::wrong(port, "pose", &other)),
        }
    }

    pub fn input_wrench(&self, port: &str) -> ApiResult<Wrench> {
        match self.input(port)? {
            PortValue::Wrench(w) => Ok(w),
            other => Err(Self::wrong(port, "wrench", &other)),
        }
    }

    /// Whether an optional port is connected to a literal or an existing entry.
    pub fn is_set(&self, port: &str) -> bool {
        // SAFETY: plain call.
        unsafe { (self.raw.host.is_set)(self.raw.ctx, BtStr::new(port)) != 0 }
    }

    /// Writes an output port (dropped if the port is not connected).
    pub fn output(&mut self, port: &str, value: impl Into<PortValue>) -> ApiResult<()> {
        let v = value.into();
        let bt = v.to_bt();
        // SAFETY: `bt` borrows from `v`, alive during the call.
        let code = unsafe { (self.raw.host.set_output)(self.raw.ctx, BtStr::new(port), &bt) };
        self.raw.check(code)
    }

    /// The arm with this role (`left`, `right`).
    pub fn arm<'r>(&'r self, role: &'r str) -> ArmHandle<'r> {
        ArmHandle {
            raw: self.raw,
            role,
        }
    }

    pub fn gripper<'r>(&'r self, role: &'r str) -> GripperHandle<'r> {
        GripperHandle {
            raw: self.raw,
            role,
        }
    }

    pub fn ft<'r>(&'r self, role: &'r str) -> FtHandle<'r> {
        FtHandle {
            raw: self.raw,
            role,
        }
    }

    pub fn tracker(&self) -> TrackerHandle<'_> {
        TrackerHandle { raw: self.raw }
    }

    /// The force-control service of the arm with this role.
    pub fn force<'r>(&'r self, role: &'r str) -> ForceHandle<'r> {
        ForceHandle {
            raw: self.raw,
            role,
        }
    }
}

macro_rules! call {
    ($self:ident, $f:ident $(, $a:expr)*) => {{
        // SAFETY: host callback with its own context; every pointer argument is a live local.
        let code = unsafe { ($self.raw.host.$f)($self.raw.ctx, BtStr::new($self.role) $(, $a)*) };
        $self.raw.check(code)
    }};
}

/// An arm, through the host's safety layer.
pub struct ArmHandle<'r> {
    raw: Raw<'r>,
    role: &'r str,
}

impl ArmHandle<'_> {
    /// Moves the tool to `target` (arm base frame).
    pub fn move_cartesian(
        &self,
        target: &Pose,
        profile: &CartesianProfile,
    ) -> ApiResult<CommandId> {
        let mut id = 0u64;
        call!(self, arm_move_cartesian, target, profile, &mut id)?;
        Ok(CommandId(id))
    }

    /// Moves the tool to `target` (arm base frame) on the straight line or a collision-free
    /// planned path, as `plan` says; the host checks either against the cell's collision model
    /// (a planned path needs a cell that has one).
    pub fn move_planned(
        &self,
        target: &Pose,
        profile: &CartesianProfile,
        plan: PlanMode,
    ) -> ApiResult<CommandId> {
        let mut id = 0u64;
        let mode = match plan {
            PlanMode::Auto => BtPlanMode::AUTO,
            PlanMode::Always => BtPlanMode::ALWAYS,
            PlanMode::Never => BtPlanMode::NEVER,
        };
        call!(self, arm_move_planned, target, profile, mode, &mut id)?;
        Ok(CommandId(id))
    }

    /// Moves the joints to `target` (rad) at fractions (0, 1] of their declared velocity and
    /// acceleration.
    pub fn move_joints(
        &self,
        target: &[f64; 6],
        velocity_scaling: f64,
        acceleration_scaling: f64,
    ) -> ApiResult<CommandId> {
        let mut id = 0u64;
        call!(
            self,
            arm_move_joints,
            target,
            velocity_scaling,
            acceleration_scaling,
            &mut id
        )?;
        Ok(CommandId(id))
    }

    /// Streams one Cartesian setpoint (refused while a force task runs on this arm).
    pub fn servo(&self, setpoint: &Pose) -> ApiResult<()> {
        call!(self, arm_servo, setpoint)
    }

    pub fn status(&self, id: CommandId) -> ApiResult<CommandStatus> {
        let mut s = BtCommandStatus::default();
        call!(self, arm_status, id.0, &mut s)?;
        Ok(self.raw.command_status(s))
    }

    /// Stops any motion and holds the pose.
    pub fn stop(&self) -> ApiResult<()> {
        call!(self, arm_stop)
    }

    /// Tool pose in the arm's base frame.
    pub fn tool_pose(&self) -> ApiResult<Pose> {
        let mut p = Pose::default();
        call!(self, arm_tool_pose, &mut p)?;
        Ok(p)
    }

    pub fn joint_state(&self) -> ApiResult<JointState> {
        let mut j = JointState::default();
        call!(self, arm_joint_state, &mut j)?;
        Ok(j)
    }

    /// The arm's base in the tracker's world frame.
    pub fn base_pose(&self) -> ApiResult<Pose> {
        let mut p = Pose::default();
        call!(self, arm_base_pose, &mut p)?;
        Ok(p)
    }
}

/// A gripper, through the host's safety layer.
pub struct GripperHandle<'r> {
    raw: Raw<'r>,
    role: &'r str,
}

impl GripperHandle<'_> {
    /// Moves the fingers to `width` (m) at `speed` (m/s) with at most `force` (N).
    pub fn move_to(&self, width: f64, speed: f64, force: f64) -> ApiResult<CommandId> {
        let mut id = 0u64;
        call!(self, gripper_move_to, width, speed, force, &mut id)?;
        Ok(CommandId(id))
    }

    pub fn stop(&self) -> ApiResult<()> {
        call!(self, gripper_stop)
    }

    pub fn status(&self, id: CommandId) -> ApiResult<CommandStatus> {
        let mut s = BtCommandStatus::default();
        call!(self, gripper_status, id.0, &mut s)?;
        Ok(self.raw.command_status(s))
    }

    pub fn state(&self) -> ApiResult<GripperState> {
        let mut s = BtGripperState::default();
        call!(self, gripper_state, &mut s)?;
        Ok(GripperState {
            width: s.width,
            object: match s.object {
                BtObjectDetection::CONTACT_WHILE_OPENING => ObjectDetection::ContactWhileOpening,
                BtObjectDetection::CONTACT_WHILE_CLOSING => ObjectDetection::ContactWhileClosing,
                BtObjectDetection::AT_TARGET_NO_OBJECT => ObjectDetection::AtTargetNoObject,
                _ => ObjectDetection::Moving,
            },
            at_target: s.at_target != 0,
            faulted: s.faulted != 0,
            stamp: ns(s.stamp_ns),
        })
    }
}

/// A force/torque sensor.
pub struct FtHandle<'r> {
    raw: Raw<'r>,
    role: &'r str,
}

impl FtHandle<'_> {
    /// The newest reading (sensor frame, software bias removed).
    pub fn read(&self) -> ApiResult<WrenchReading> {
        let mut r = BtWrenchReading::default();
        call!(self, ft_read, &mut r)?;
        Ok(WrenchReading {
            wrench: r.wrench,
            stamp: ns(r.stamp_ns),
            status: match r.status {
                BtSensorStatus::SATURATED => SensorStatus::Saturated(r.saturated_axes),
                BtSensorStatus::STALE => SensorStatus::Stale,
                _ => SensorStatus::Ok,
            },
        })
    }

    /// Sets the software bias to the current reading.
    pub fn bias(&self) -> ApiResult<()> {
        call!(self, ft_bias)
    }
}

/// The motion-capture tracker.
pub struct TrackerHandle<'r> {
    raw: Raw<'r>,
}

impl TrackerHandle<'_> {
    /// The latest pose of `body` in the world frame.
    pub fn pose(&self, body: &str) -> ApiResult<TrackedPose> {
        let mut t = BtTrackedPose::default();
        // SAFETY: host callback with live pointers.
        let code = unsafe { (self.raw.host.tracker_pose)(self.raw.ctx, BtStr::new(body), &mut t) };
        self.raw.check(code)?;
        Ok(TrackedPose {
            pose: t.pose,
            valid: t.valid != 0,
            stamp: ns(t.stamp_ns),
        })
    }
}

/// The force-control service of one arm. The host runs the controller at its control rate; the
/// primitive sets targets and reads state, and never runs its own loop.
pub struct ForceHandle<'r> {
    raw: Raw<'r>,
    role: &'r str,
}

impl ForceHandle<'_> {
    /// Starts a task from the arm's current pose (replacing a running one). Setpoints beyond the
    /// cell's force limits are refused with `SAFETY_LIMIT`.
    pub fn start(&self, task: &ForceTask) -> ApiResult<()> {
        call!(self, force_start, task)
    }

    /// Changes the setpoint of a force axis (0..6) of the running task.
    pub fn set_setpoint(&self, axis: usize, value: f64) -> ApiResult<()> {
        call!(self, force_set_setpoint, axis as u32, value)
    }

    /// Moves the task's reference pose (arm base frame).
    pub fn set_reference(&self, pose: &Pose) -> ApiResult<()> {
        call!(self, force_set_reference, pose)
    }

    /// Sets the reference's velocity (task frame), integrated every control period.
    pub fn set_velocity(&self, twist: [f64; 6]) -> ApiResult<()> {
        call!(self, force_set_velocity, &twist)
    }

    pub fn state(&self) -> ApiResult<ForceState> {
        let mut s = ForceState::default();
        call!(self, force_state, &mut s)?;
        Ok(s)
    }

    /// Ends the task; the arm holds the last commanded pose in position control.
    pub fn release(&self) -> ApiResult<()> {
        call!(self, force_release)
    }
}
