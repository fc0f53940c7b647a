//! The C ABI, version [`ABI_VERSION`]. Everything here is `#[repr(C)]` plain data or an
//! `extern "C"` function pointer: no Rust trait objects, `String`s or `Vec`s cross the boundary.
//!
//! Enumerations that cross the boundary are `#[repr(transparent)]` newtypes over `u32` with
//! associated constants, never Rust `enum`s: a foreign value outside a Rust enum's variants would
//! be undefined behaviour, an unknown `u32` is just an unknown code.
//!
//! Strings are [`BtStr`] (pointer + length, UTF-8, not NUL-terminated). A `BtStr` handed to a
//! callee is valid for the duration of the call; a `BtStr` returned by the host (an input string,
//! the last error) is valid until the next host call. The safe wrappers copy them at once.
//!
//! Layout rule: a new ABI version gets a new symbol name. Within a version, structs never change.

use std::ffi::c_void;
use std::marker::PhantomData;

/// The ABI version. It is part of the exported symbol's name and is checked in the returned table.
///
/// v2 (this one) added port constraints to [`BtPortDecl`] ([`BtPortConstraints`]); nothing else
/// changed. A v2 host still loads v1 plugins: it reads their ports as [`BtPortDeclV1`] (no
/// constraints) and hands them a host table that says v1 (the same layout).
pub const ABI_VERSION: u32 = 2;

/// The oldest plugin ABI this host still loads.
pub const ABI_VERSION_V1: u32 = 1;

/// Prefix of the entry symbol: the full name is `bt_plugin_entry_v2_<crate name>` (see
/// [`entry_symbol_for`]), or plain `bt_plugin_entry_v2` for a library that exports one table only
/// and is never linked together with another plugin (e.g. a plugin written in C).
pub const ENTRY_SYMBOL_PREFIX: &str = "bt_plugin_entry_v";

/// `bt_plugin_entry_v{version}_{crate}`: the entry symbol of a Rust plugin crate.
///
/// The crate name is part of the name because several primitive crates may be linked into one
/// test binary through their rlibs, and two identical `#[no_mangle]` symbols do not link.
pub fn entry_symbol_for(version: u32, crate_name: &str) -> String {
    if crate_name.is_empty() {
        format!("{ENTRY_SYMBOL_PREFIX}{version}")
    } else {
        format!("{ENTRY_SYMBOL_PREFIX}{version}_{crate_name}")
    }
}

/// Signature of the entry point: returns the plugin table, or null if building it failed.
pub type BtPluginEntry = unsafe extern "C" fn() -> *const BtPluginTable;

/// A borrowed UTF-8 string slice.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtStr {
    pub ptr: *const u8,
    pub len: usize,
}

impl BtStr {
    pub const EMPTY: BtStr = BtStr {
        ptr: std::ptr::null(),
        len: 0,
    };

    pub fn new(s: &str) -> BtStr {
        BtStr {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }

    /// # Safety
    /// `ptr..ptr+len` must be valid, initialised memory for the chosen lifetime (or `ptr` null).
    /// Invalid UTF-8 is replaced, never trusted.
    pub unsafe fn as_str<'a>(&self) -> std::borrow::Cow<'a, str> {
        if self.ptr.is_null() || self.len == 0 {
            return std::borrow::Cow::Borrowed("");
        }
        // SAFETY: the caller guarantees the memory.
        let bytes = unsafe { std::slice::from_raw_parts(self.ptr, self.len) };
        String::from_utf8_lossy(bytes)
    }
}

/// A caller-owned byte buffer the callee writes a message into (truncated to `cap`).
#[repr(C)]
#[derive(Debug)]
pub struct BtStrBuf {
    pub ptr: *mut u8,
    pub cap: usize,
    pub len: usize,
}

impl BtStrBuf {
    /// # Safety
    /// `self.ptr` must be valid for `self.cap` bytes of writes.
    pub unsafe fn write(&mut self, s: &str) {
        let mut n = s.len().min(self.cap);
        while n > 0 && !s.is_char_boundary(n) {
            n -= 1;
        }
        if !self.ptr.is_null() {
            // SAFETY: n <= cap, guaranteed writable by the caller.
            unsafe { std::ptr::copy_nonoverlapping(s.as_ptr(), self.ptr, n) };
        }
        self.len = n;
    }
}

/// A 3-vector (m, or as documented).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BtVec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// A unit quaternion `w + xi + yj + zk`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BtQuat {
    pub w: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Default for BtQuat {
    fn default() -> Self {
        BtQuat::IDENTITY
    }
}

/// A rigid-body pose: position (m) and unit-quaternion orientation.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BtPose {
    pub position: BtVec3,
    pub orientation: BtQuat,
}

/// Force (N) and torque (N·m).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BtWrench {
    pub force: BtVec3,
    pub torque: BtVec3,
}

macro_rules! code_type {
    ($(#[$m:meta])* $name:ident { $($(#[$cm:meta])* $c:ident = $v:expr),* $(,)? }) => {
        $(#[$m])*
        #[repr(transparent)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
        pub struct $name(pub u32);
        impl $name {
            $($(#[$cm])* pub const $c: $name = $name($v);)*
            /// Every named constant, for the C header.
            pub const ALL: &'static [(&'static str, $name)] = &[$((stringify!($c), $name($v))),*];
            /// The constant's name, or `unknown`.
            pub fn name(self) -> &'static str {
                match self.0 {
                    $($v => stringify!($c),)*
                    _ => "UNKNOWN",
                }
            }
        }
    };
}

code_type!(
    /// A node status, as the tick returns it.
    BtStatus {
        IDLE = 0,
        RUNNING = 1,
        SUCCESS = 2,
        FAILURE = 3,
        SKIPPED = 4,
        /// Failure because the primitive panicked (the shim caught it and logged the message).
        /// The host makes the cell safe, then reports `Failure` to the tree.
        PANICKED = 5,
    }
);

code_type!(
    /// The result of a host call. `OK` is 0; the others name what went wrong, and the host's
    /// `last_error` gives the message.
    BtCode {
        OK = 0,
        TIMEOUT = 1,
        STALE_DATA = 2,
        SATURATED = 3,
        LOST_TRACK = 4,
        UNKNOWN_BODY = 5,
        GRIPPER_FAULT = 6,
        OUT_OF_LIMITS = 7,
        UNREACHABLE = 8,
        REFUSED = 9,
        DEVICE_FAULT = 10,
        NOT_CONNECTED = 11,
        PROTOCOL = 12,
        UNKNOWN_COMMAND = 13,
        UNSUPPORTED = 14,
        /// No device with that role in the cell.
        NO_SUCH_DEVICE = 20,
        /// The host's safety layer refused the command (force, speed, joint or workspace limit).
        SAFETY_LIMIT = 21,
        /// A null pointer, a non-finite number, an unknown enum code.
        BAD_ARGUMENT = 22,
        NO_SUCH_PORT = 30,
        PORT_UNSET = 31,
        PORT_WRONG_TYPE = 32,
        PORT_NOT_WRITABLE = 33,
        /// A blackboard value outside the port's declared constraints (v2).
        PORT_CONSTRAINT = 34,
        /// The force controller refused the task configuration.
        FORCE_CONFIG = 40,
        /// No force task is active on that arm.
        FORCE_NOT_ACTIVE = 41,
        /// The primitive panicked.
        PANIC = 50,
        /// The host has no cell (e.g. listing primitives only).
        NO_CELL = 51,
        /// Anything else; see the message.
        OTHER = 99,
    }
);

code_type!(
    /// Log severity.
    BtLevel {
        DEBUG = 0,
        INFO = 1,
        WARN = 2,
        ERROR = 3,
    }
);

code_type!(
    /// Tag of a [`BtValue`].
    BtValueTag {
        NONE = 0,
        BOOL = 1,
        INT = 2,
        FLOAT = 3,
        STRING = 4,
        VEC3 = 5,
        POSE = 6,
        WRENCH = 7,
    }
);

/// A tagged port value. Only the field named by `tag` is meaningful.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtValue {
    pub tag: BtValueTag,
    /// 0 or 1.
    pub b: u8,
    pub i: i64,
    pub f: f64,
    pub s: BtStr,
    pub vec3: BtVec3,
    pub pose: BtPose,
    pub wrench: BtWrench,
}

impl Default for BtStr {
    fn default() -> Self {
        BtStr::EMPTY
    }
}

code_type!(
    /// Progress of a device command.
    BtCommandState {
        PENDING = 0,
        RUNNING = 1,
        DONE = 2,
        FAILED = 3,
        CANCELLED = 4,
    }
);

/// A command's progress; `error` is set when `state` is `FAILED` (message via `last_error`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtCommandStatus {
    pub state: BtCommandState,
    pub error: BtCode,
}

/// Cartesian motion bounds. A field `<= 0` means "the arm's declared limit" (except
/// `linear_speed`, which must be positive).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtCartesianProfile {
    pub linear_speed: f64,
    pub angular_speed: f64,
    pub linear_acceleration: f64,
    pub angular_acceleration: f64,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtJointState {
    pub positions: [f64; 6],
    pub velocities: [f64; 6],
    pub stamp_ns: u64,
}

code_type!(
    /// What the gripper fingers report about an object.
    BtObjectDetection {
        MOVING = 0,
        CONTACT_WHILE_OPENING = 1,
        CONTACT_WHILE_CLOSING = 2,
        AT_TARGET_NO_OBJECT = 3,
    }
);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtGripperState {
    pub width: f64,
    pub object: BtObjectDetection,
    pub at_target: u8,
    /// 0: no fault.
    pub faulted: u8,
    pub stamp_ns: u64,
}

code_type!(
    /// Health of a force/torque reading.
    BtSensorStatus {
        OK = 0,
        SATURATED = 1,
        STALE = 2,
    }
);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtWrenchReading {
    pub wrench: BtWrench,
    pub stamp_ns: u64,
    pub status: BtSensorStatus,
    /// Saturated axes, bit 0 = fx ... bit 5 = tz.
    pub saturated_axes: u8,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtTrackedPose {
    /// In the tracker's world frame.
    pub pose: BtPose,
    pub valid: u8,
    pub stamp_ns: u64,
}

code_type!(
    /// How one task-frame axis is controlled.
    BtAxisModeKind {
        POSITION = 0,
        FORCE = 1,
        ADMITTANCE = 2,
    }
);

/// One axis of a force task. `setpoint` is the force (N) or torque (N·m) the tool applies.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtAxisMode {
    pub kind: BtAxisModeKind,
    pub setpoint: f64,
    pub mass: f64,
    pub damping: f64,
    pub stiffness: f64,
}

code_type!(
    BtGainsKind {
        /// The controller's default stiffness-scheduled gains.
        DEFAULT = 0,
        FIXED = 1,
        ADAPTIVE = 2,
    }
);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtForceGains {
    pub kind: BtGainsKind,
    /// FIXED: (m/s)/N per axis.
    pub kp: [f64; 6],
    /// FIXED: m/N per axis.
    pub kv: [f64; 6],
    /// ADAPTIVE: loop bandwidth (rad/s).
    pub bandwidth: f64,
    /// ADAPTIVE: derivative time (s).
    pub derivative_time: f64,
}

/// Perturbation saturations. `use_default = 1` ignores the other fields. The host clamps every
/// speed to the arm's declared Cartesian speed limits.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtForceLimits {
    pub use_default: u8,
    pub max_speed: [f64; 6],
    pub approach_speed: [f64; 6],
    pub max_translation: f64,
    pub max_rotation: f64,
}

impl Default for BtForceLimits {
    fn default() -> Self {
        Self {
            use_default: 1,
            max_speed: [0.0; 6],
            approach_speed: [0.0; 6],
            max_translation: 0.0,
            max_rotation: 0.0,
        }
    }
}

/// Stop conditions. A `0` flag disables a condition; `force_limit <= 0` means "the cell's limit"
/// (the host always applies the cell's limit as an upper bound); `timeout_s <= 0` disables it.
/// Contact detection thresholds `<= 0` take the controller's defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtStopConditions {
    pub force_reached: u8,
    pub force_reached_tolerance: f64,
    pub force_reached_hold_s: f64,
    pub displacement: u8,
    pub displacement_direction: BtVec3,
    pub displacement_distance: f64,
    pub force_drop: u8,
    /// 1: `force_drop_amount` is a fraction of the reference; 0: newtons.
    pub force_drop_relative: u8,
    pub force_drop_amount: f64,
    /// 1: the drop is measured from the peak force; 0: from the setpoint.
    pub force_drop_from_peak: u8,
    pub force_limit: f64,
    pub timeout_s: f64,
    pub contact_threshold_on: f64,
    pub contact_threshold_off: f64,
    pub contact_dwell_s: f64,
}

/// A force-control task, as a primitive starts it. The reference starts at the arm's current
/// tool pose; it moves at `reference_velocity` (task frame, m/s and rad/s), integrated by the host
/// every control period, and can be set with `force_set_reference`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtForceTask {
    /// Task frame: its orientation gives the axes in the arm's base frame; its `position` is
    /// the centre of compliance, in the tool frame relative to the TCP (zero: the TCP), about
    /// which torques are controlled and rotations turn. The host refuses one over 0.5 m away.
    pub frame: BtPose,
    pub axes: [BtAxisMode; 6],
    pub gains: BtForceGains,
    pub limits: BtForceLimits,
    pub stop: BtStopConditions,
    pub reference_velocity: [f64; 6],
}

code_type!(
    /// Why a force task stopped.
    BtStopKind {
        NONE = 0,
        FORCE_REACHED = 1,
        /// `value` = displacement (m).
        DISPLACEMENT_REACHED = 2,
        /// `value` = force, `reference` = reference force.
        FORCE_DROP = 3,
        /// `value` = force.
        FORCE_LIMIT = 4,
        TIMEOUT = 5,
        /// A controller fault (non-finite input, sensor over range, clock).
        CONTROLLER_FAULT = 6,
        /// The host stopped the task: a device fault, a workspace or safety limit.
        HOST_SAFETY = 7,
    }
);

code_type!(
    BtPhase {
        IDLE = 0,
        FREE_SPACE = 1,
        CONTACT = 2,
        STOPPED = 3,
        FAULTED = 4,
    }
);

/// A force task's state, updated by the host every control period.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BtForceState {
    pub active: u8,
    pub phase: BtPhase,
    pub in_contact: u8,
    pub contact_force: f64,
    /// Task frame `[fx, fy, fz, tx, ty, tz]` the tool applies.
    pub contact_wrench: [f64; 6],
    pub force_error: [f64; 6],
    pub perturbation: [f64; 6],
    pub displacement: [f64; 6],
    pub elapsed_s: f64,
    pub stop: BtStopKind,
    pub stop_value: f64,
    pub stop_reference: f64,
    /// The last pose commanded to the arm (base frame).
    pub commanded_pose: BtPose,
}

/// Opaque host state for one call; valid only during the tick/halt it is passed to.
#[repr(C)]
pub struct BtHostCtx {
    _private: [u8; 0],
    _marker: PhantomData<(*mut u8, std::marker::PhantomPinned)>,
}

type H = *mut BtHostCtx;

/// The host's callbacks. Every device call names the device by role (`left`, `right`).
///
/// The host fills every entry (they are never null). `abi_version` and `size` come first in every
/// version, so a plugin can check them before it reads anything else: the SDK's shims refuse a
/// table of another version or smaller than theirs (see [`HostVTable::check`]).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct HostVTable {
    pub abi_version: u32,
    pub size: usize,
    pub now_ns: unsafe extern "C" fn(H) -> u64,
    pub log: unsafe extern "C" fn(H, BtLevel, BtStr),
    /// The message of the last failed call; valid until the next host call.
    pub last_error: unsafe extern "C" fn(H) -> BtStr,
    // ports
    pub get_input: unsafe extern "C" fn(H, BtStr, *mut BtValue) -> BtCode,
    pub set_output: unsafe extern "C" fn(H, BtStr, *const BtValue) -> BtCode,
    pub is_set: unsafe extern "C" fn(H, BtStr) -> u8,
    // arms
    pub arm_move_cartesian: unsafe extern "C" fn(
        H,
        BtStr,
        *const BtPose,
        *const BtCartesianProfile,
        *mut u64,
    ) -> BtCode,
    pub arm_move_joints:
        unsafe extern "C" fn(H, BtStr, *const [f64; 6], f64, f64, *mut u64) -> BtCode,
    pub arm_servo: unsafe extern "C" fn(H, BtStr, *const BtPose) -> BtCode,
    pub arm_status: unsafe extern "C" fn(H, BtStr, u64, *mut BtCommandStatus) -> BtCode,
    pub arm_stop: unsafe extern "C" fn(H, BtStr) -> BtCode,
    pub arm_tool_pose: unsafe extern "C" fn(H, BtStr, *mut BtPose) -> BtCode,
    pub arm_joint_state: unsafe extern "C" fn(H, BtStr, *mut BtJointState) -> BtCode,
    /// The arm's base in the tracker's world frame.
    pub arm_base_pose: unsafe extern "C" fn(H, BtStr, *mut BtPose) -> BtCode,
    // grippers
    pub gripper_move_to: unsafe extern "C" fn(H, BtStr, f64, f64, f64, *mut u64) -> BtCode,
    pub gripper_stop: unsafe extern "C" fn(H, BtStr) -> BtCode,
    pub gripper_status: unsafe extern "C" fn(H, BtStr, u64, *mut BtCommandStatus) -> BtCode,
    pub gripper_state: unsafe extern "C" fn(H, BtStr, *mut BtGripperState) -> BtCode,
    // force/torque sensors
    pub ft_read: unsafe extern "C" fn(H, BtStr, *mut BtWrenchReading) -> BtCode,
    pub ft_bias: unsafe extern "C" fn(H, BtStr) -> BtCode,
    // tracker
    pub tracker_pose: unsafe extern "C" fn(H, BtStr, *mut BtTrackedPose) -> BtCode,
    // force control
    pub force_start: unsafe extern "C" fn(H, BtStr, *const BtForceTask) -> BtCode,
    pub force_set_setpoint: unsafe extern "C" fn(H, BtStr, u32, f64) -> BtCode,
    pub force_set_reference: unsafe extern "C" fn(H, BtStr, *const BtPose) -> BtCode,
    pub force_set_velocity: unsafe extern "C" fn(H, BtStr, *const [f64; 6]) -> BtCode,
    pub force_state: unsafe extern "C" fn(H, BtStr, *mut BtForceState) -> BtCode,
    pub force_release: unsafe extern "C" fn(H, BtStr) -> BtCode,
    // planned motion (appended in 0.2 of v2: a plugin built with it needs a host that has it)
    /// Moves the tool to a pose (arm base frame) on the straight line or on a collision-free
    /// planned path, by a [`BtPlanMode`]; the host checks either against the cell's collision
    /// model.
    pub arm_move_planned: unsafe extern "C" fn(
        H,
        BtStr,
        *const BtPose,
        *const BtCartesianProfile,
        BtPlanMode,
        *mut u64,
    ) -> BtCode,
}

code_type!(
    /// How [`HostVTable::arm_move_planned`] chooses its path.
    BtPlanMode {
        /// The straight line when it is free, else a planned path.
        AUTO = 0,
        /// Always a planned path.
        ALWAYS = 1,
        /// Only the straight line (refused when it collides).
        NEVER = 2,
    }
);

code_type!(
    BtControlMode {
        NONE = 0,
        POSITION = 1,
        COMPLIANT = 2,
        IMPEDANCE = 3,
    }
);

code_type!(
    BtCategory {
        ACTION = 0,
        CONDITION = 1,
    }
);

code_type!(
    BtPortType {
        BOOL = 1,
        INT = 2,
        FLOAT = 3,
        STRING = 4,
        VEC3 = 5,
        POSE = 6,
        WRENCH = 7,
    }
);

code_type!(
    BtDirection {
        INPUT = 0,
        OUTPUT = 1,
        INOUT = 2,
    }
);

code_type!(
    BtDefaultKind {
        /// The tree must set the port.
        REQUIRED = 0,
        /// May be left unset.
        OPTIONAL = 1,
        /// `default_value` is used.
        VALUE = 2,
        /// `default_key` is a blackboard key.
        KEY = 3,
    }
);

code_type!(
    /// Bits of [`BtPortConstraints::flags`]; combine with `|`. No bit set: no constraint.
    ///
    /// Bits 0-15 are checks: a host refuses a manifest with one it does not know (it could not
    /// enforce it). Bits 16-31 are metadata ([`METADATA_FLAGS`]): a host ignores one it does not
    /// know, so a plugin using a newer one still loads ([`BtConstraintFlags::METADATA`]).
    BtConstraintFlags {
        /// `min` applies: the value must be `>= min` (`> min` with `MIN_EXCLUSIVE`).
        MIN = 1,
        MIN_EXCLUSIVE = 2,
        /// `max` applies: the value must be `<= max` (`< max` with `MAX_EXCLUSIVE`).
        MAX = 4,
        MAX_EXCLUSIVE = 8,
        /// A vec3 port: finite and not zero.
        NON_ZERO = 16,
        /// A vec3 port: of length 1.
        UNIT = 32,
        /// Metadata (bit 16): this string input's value is the role of the arm the primitive
        /// drives (Table II's arm column, the timeline's lane). At most one port per primitive.
        NAMES_ARM = 65536,
    }
);

impl BtConstraintFlags {
    /// The bits that are metadata, not checks (16-31).
    pub const METADATA: BtConstraintFlags = BtConstraintFlags(0xffff_0000);

    pub fn has(self, bit: BtConstraintFlags) -> bool {
        self.0 & bit.0 != 0
    }
}

impl std::ops::BitOr for BtConstraintFlags {
    type Output = BtConstraintFlags;
    fn bitor(self, o: BtConstraintFlags) -> BtConstraintFlags {
        BtConstraintFlags(self.0 | o.0)
    }
}

/// What a port accepts beyond its type (ABI v2). The host checks literals and defaults at load
/// (a located load error) and blackboard values when the primitive reads them (the read fails
/// with `PORT_CONSTRAINT`), so a primitive need not repeat these checks. Ranges apply to int and
/// float ports, `one_of` to string ports, `NON_ZERO`/`UNIT` to vec3 ports; a constraint on a port
/// of another type is a bad manifest. All zero: no constraint.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtPortConstraints {
    pub flags: BtConstraintFlags,
    pub min: f64,
    pub max: f64,
    /// The allowed strings (`one_of_len == 0`: any string).
    pub one_of: *const BtStr,
    pub one_of_len: usize,
}

impl Default for BtPortConstraints {
    fn default() -> Self {
        Self {
            flags: BtConstraintFlags(0),
            min: 0.0,
            max: 0.0,
            one_of: std::ptr::null(),
            one_of_len: 0,
        }
    }
}

/// One port of a primitive (ABI v2: v1's fields, then `constraints`).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtPortDecl {
    pub name: BtStr,
    pub ty: BtPortType,
    pub direction: BtDirection,
    pub default_kind: BtDefaultKind,
    pub default_value: BtValue,
    pub default_key: BtStr,
    pub doc: BtStr,
    pub constraints: BtPortConstraints,
}

/// A port as ABI v1 declared it (no constraints): what a v2 host reads from a v1 plugin's
/// manifest, whose `ports` point to an array of these.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtPortDeclV1 {
    pub name: BtStr,
    pub ty: BtPortType,
    pub direction: BtDirection,
    pub default_kind: BtDefaultKind,
    pub default_value: BtValue,
    pub default_key: BtStr,
    pub doc: BtStr,
}

impl From<BtPortDeclV1> for BtPortDecl {
    fn from(d: BtPortDeclV1) -> BtPortDecl {
        BtPortDecl {
            name: d.name,
            ty: d.ty,
            direction: d.direction,
            default_kind: d.default_kind,
            default_value: d.default_value,
            default_key: d.default_key,
            doc: d.doc,
            constraints: BtPortConstraints::default(),
        }
    }
}

/// What a primitive declares about itself.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct BtManifest {
    pub name: BtStr,
    pub doc: BtStr,
    pub taxonomy: *const u32,
    pub taxonomy_len: usize,
    pub control_mode: BtControlMode,
    pub category: BtCategory,
    /// `BtPortDecl`s; in a v1 plugin's table, `BtPortDeclV1`s.
    pub ports: *const BtPortDecl,
    pub ports_len: usize,
}

/// One primitive: its manifest and the leaf entry points.
///
/// `create` gets the node's configuration as JSON (`{"path": "...", "ports": {...literals}}`),
/// writes the new instance to `*out` and returns `OK`, or writes a message to `err`.
/// `tick`/`halt` get the host vtable and the call's host context. `drop` frees the instance.
/// No entry point unwinds: a panic becomes `FAILURE` (or `PANIC`) plus an error log.
///
/// The entries are `Option`s because a foreign plugin may leave one null: `Option<extern "C" fn>`
/// has the layout of a plain (nullable) function pointer, so this is still the C ABI, and the host
/// refuses a table with a null entry at load (`BadManifest` naming the entry).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct LeafVTable {
    pub manifest: BtManifest,
    pub create: Option<unsafe extern "C" fn(BtStr, *mut *mut c_void, *mut BtStrBuf) -> BtCode>,
    pub tick: Option<unsafe extern "C" fn(*mut c_void, *const HostVTable, H) -> BtStatus>,
    pub halt: Option<unsafe extern "C" fn(*mut c_void, *const HostVTable, H)>,
    pub drop: Option<unsafe extern "C" fn(*mut c_void)>,
}

/// What the entry symbol returns. Lives as long as the library (which is never unloaded).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct BtPluginTable {
    /// Must equal [`ABI_VERSION`].
    pub abi_version: u32,
    /// `size_of::<BtPluginTable>()` in the plugin's build.
    pub size: usize,
    /// Name and version of the plugin-api crate the plugin was built with.
    pub api_crate_version: BtStr,
    pub primitives: *const LeafVTable,
    pub primitives_len: usize,
}

impl HostVTable {
    /// Whether the table at `host` is one this plugin can use: non-null, ABI [`ABI_VERSION`] and
    /// at least as large as this build's `HostVTable`. Reads only the two header fields.
    ///
    /// # Safety
    /// `host` is null or points to at least the header (`abi_version`, `size`) of a host table.
    pub unsafe fn check(host: *const HostVTable) -> Result<(), String> {
        if host.is_null() {
            return Err("the host passed a null HostVTable".into());
        }
        // SAFETY: the header is valid by the caller's contract; raw place reads, no reference to
        // the (possibly shorter) whole table.
        let (version, size) = unsafe { ((*host).abi_version, (*host).size) };
        if version != ABI_VERSION {
            return Err(format!(
                "the host's HostVTable is ABI v{version}, this plugin speaks v{ABI_VERSION}"
            ));
        }
        let ours = std::mem::size_of::<HostVTable>();
        if size < ours {
            return Err(format!(
                "the host's HostVTable is {size} bytes, this plugin needs {ours}"
            ));
        }
        Ok(())
    }
}
