/* The bt plugin C ABI, version 2. Generated from engine/plugin-api/src/abi.rs by
 * tests/header.rs (cbindgen); do not edit: UPDATE_HEADER=1 cargo test -p bt-plugin-api --test header.
 * A C plugin exports `const BtPluginTable *bt_plugin_entry_v2(void)`; see docs/plugins.md.
 * A v1 plugin (`bt_plugin_entry_v1`, `BtPortDeclV1` ports, no constraints) still loads. */

#ifndef BT_PLUGIN_H
#define BT_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#define BT_ABI_VERSION 2u
#define BT_ABI_VERSION_V1 1u

/* Opaque host state for one call; valid only during the tick/halt it is passed to. */
typedef struct BtHostCtx BtHostCtx;

typedef uint32_t BtStatus;
#define BT_STATUS_IDLE ((BtStatus)0u)
#define BT_STATUS_RUNNING ((BtStatus)1u)
#define BT_STATUS_SUCCESS ((BtStatus)2u)
#define BT_STATUS_FAILURE ((BtStatus)3u)
#define BT_STATUS_SKIPPED ((BtStatus)4u)
#define BT_STATUS_PANICKED ((BtStatus)5u)

typedef uint32_t BtCode;
#define BT_CODE_OK ((BtCode)0u)
#define BT_CODE_TIMEOUT ((BtCode)1u)
#define BT_CODE_STALE_DATA ((BtCode)2u)
#define BT_CODE_SATURATED ((BtCode)3u)
#define BT_CODE_LOST_TRACK ((BtCode)4u)
#define BT_CODE_UNKNOWN_BODY ((BtCode)5u)
#define BT_CODE_GRIPPER_FAULT ((BtCode)6u)
#define BT_CODE_OUT_OF_LIMITS ((BtCode)7u)
#define BT_CODE_UNREACHABLE ((BtCode)8u)
#define BT_CODE_REFUSED ((BtCode)9u)
#define BT_CODE_DEVICE_FAULT ((BtCode)10u)
#define BT_CODE_NOT_CONNECTED ((BtCode)11u)
#define BT_CODE_PROTOCOL ((BtCode)12u)
#define BT_CODE_UNKNOWN_COMMAND ((BtCode)13u)
#define BT_CODE_UNSUPPORTED ((BtCode)14u)
#define BT_CODE_NO_SUCH_DEVICE ((BtCode)20u)
#define BT_CODE_SAFETY_LIMIT ((BtCode)21u)
#define BT_CODE_BAD_ARGUMENT ((BtCode)22u)
#define BT_CODE_NO_SUCH_PORT ((BtCode)30u)
#define BT_CODE_PORT_UNSET ((BtCode)31u)
#define BT_CODE_PORT_WRONG_TYPE ((BtCode)32u)
#define BT_CODE_PORT_NOT_WRITABLE ((BtCode)33u)
#define BT_CODE_PORT_CONSTRAINT ((BtCode)34u)
#define BT_CODE_FORCE_CONFIG ((BtCode)40u)
#define BT_CODE_FORCE_NOT_ACTIVE ((BtCode)41u)
#define BT_CODE_PANIC ((BtCode)50u)
#define BT_CODE_NO_CELL ((BtCode)51u)
#define BT_CODE_OTHER ((BtCode)99u)

typedef uint32_t BtLevel;
#define BT_LEVEL_DEBUG ((BtLevel)0u)
#define BT_LEVEL_INFO ((BtLevel)1u)
#define BT_LEVEL_WARN ((BtLevel)2u)
#define BT_LEVEL_ERROR ((BtLevel)3u)

typedef uint32_t BtValueTag;
#define BT_VALUE_TAG_NONE ((BtValueTag)0u)
#define BT_VALUE_TAG_BOOL ((BtValueTag)1u)
#define BT_VALUE_TAG_INT ((BtValueTag)2u)
#define BT_VALUE_TAG_FLOAT ((BtValueTag)3u)
#define BT_VALUE_TAG_STRING ((BtValueTag)4u)
#define BT_VALUE_TAG_VEC3 ((BtValueTag)5u)
#define BT_VALUE_TAG_POSE ((BtValueTag)6u)
#define BT_VALUE_TAG_WRENCH ((BtValueTag)7u)

typedef uint32_t BtCommandState;
#define BT_COMMAND_STATE_PENDING ((BtCommandState)0u)
#define BT_COMMAND_STATE_RUNNING ((BtCommandState)1u)
#define BT_COMMAND_STATE_DONE ((BtCommandState)2u)
#define BT_COMMAND_STATE_FAILED ((BtCommandState)3u)
#define BT_COMMAND_STATE_CANCELLED ((BtCommandState)4u)

typedef uint32_t BtObjectDetection;
#define BT_OBJECT_DETECTION_MOVING ((BtObjectDetection)0u)
#define BT_OBJECT_DETECTION_CONTACT_WHILE_OPENING ((BtObjectDetection)1u)
#define BT_OBJECT_DETECTION_CONTACT_WHILE_CLOSING ((BtObjectDetection)2u)
#define BT_OBJECT_DETECTION_AT_TARGET_NO_OBJECT ((BtObjectDetection)3u)

typedef uint32_t BtSensorStatus;
#define BT_SENSOR_STATUS_OK ((BtSensorStatus)0u)
#define BT_SENSOR_STATUS_SATURATED ((BtSensorStatus)1u)
#define BT_SENSOR_STATUS_STALE ((BtSensorStatus)2u)

typedef uint32_t BtAxisModeKind;
#define BT_AXIS_MODE_KIND_POSITION ((BtAxisModeKind)0u)
#define BT_AXIS_MODE_KIND_FORCE ((BtAxisModeKind)1u)
#define BT_AXIS_MODE_KIND_ADMITTANCE ((BtAxisModeKind)2u)

typedef uint32_t BtGainsKind;
#define BT_GAINS_KIND_DEFAULT ((BtGainsKind)0u)
#define BT_GAINS_KIND_FIXED ((BtGainsKind)1u)
#define BT_GAINS_KIND_ADAPTIVE ((BtGainsKind)2u)

typedef uint32_t BtStopKind;
#define BT_STOP_KIND_NONE ((BtStopKind)0u)
#define BT_STOP_KIND_FORCE_REACHED ((BtStopKind)1u)
#define BT_STOP_KIND_DISPLACEMENT_REACHED ((BtStopKind)2u)
#define BT_STOP_KIND_FORCE_DROP ((BtStopKind)3u)
#define BT_STOP_KIND_FORCE_LIMIT ((BtStopKind)4u)
#define BT_STOP_KIND_TIMEOUT ((BtStopKind)5u)
#define BT_STOP_KIND_CONTROLLER_FAULT ((BtStopKind)6u)
#define BT_STOP_KIND_HOST_SAFETY ((BtStopKind)7u)

typedef uint32_t BtPhase;
#define BT_PHASE_IDLE ((BtPhase)0u)
#define BT_PHASE_FREE_SPACE ((BtPhase)1u)
#define BT_PHASE_CONTACT ((BtPhase)2u)
#define BT_PHASE_STOPPED ((BtPhase)3u)
#define BT_PHASE_FAULTED ((BtPhase)4u)

typedef uint32_t BtPlanMode;
#define BT_PLAN_MODE_AUTO ((BtPlanMode)0u)
#define BT_PLAN_MODE_ALWAYS ((BtPlanMode)1u)
#define BT_PLAN_MODE_NEVER ((BtPlanMode)2u)

typedef uint32_t BtControlMode;
#define BT_CONTROL_MODE_NONE ((BtControlMode)0u)
#define BT_CONTROL_MODE_POSITION ((BtControlMode)1u)
#define BT_CONTROL_MODE_COMPLIANT ((BtControlMode)2u)
#define BT_CONTROL_MODE_IMPEDANCE ((BtControlMode)3u)

typedef uint32_t BtCategory;
#define BT_CATEGORY_ACTION ((BtCategory)0u)
#define BT_CATEGORY_CONDITION ((BtCategory)1u)

typedef uint32_t BtPortType;
#define BT_PORT_TYPE_BOOL ((BtPortType)1u)
#define BT_PORT_TYPE_INT ((BtPortType)2u)
#define BT_PORT_TYPE_FLOAT ((BtPortType)3u)
#define BT_PORT_TYPE_STRING ((BtPortType)4u)
#define BT_PORT_TYPE_VEC3 ((BtPortType)5u)
#define BT_PORT_TYPE_POSE ((BtPortType)6u)
#define BT_PORT_TYPE_WRENCH ((BtPortType)7u)

typedef uint32_t BtDirection;
#define BT_DIRECTION_INPUT ((BtDirection)0u)
#define BT_DIRECTION_OUTPUT ((BtDirection)1u)
#define BT_DIRECTION_INOUT ((BtDirection)2u)

typedef uint32_t BtDefaultKind;
#define BT_DEFAULT_KIND_REQUIRED ((BtDefaultKind)0u)
#define BT_DEFAULT_KIND_OPTIONAL ((BtDefaultKind)1u)
#define BT_DEFAULT_KIND_VALUE ((BtDefaultKind)2u)
#define BT_DEFAULT_KIND_KEY ((BtDefaultKind)3u)

typedef uint32_t BtConstraintFlags;
#define BT_CONSTRAINT_FLAGS_MIN ((BtConstraintFlags)1u)
#define BT_CONSTRAINT_FLAGS_MIN_EXCLUSIVE ((BtConstraintFlags)2u)
#define BT_CONSTRAINT_FLAGS_MAX ((BtConstraintFlags)4u)
#define BT_CONSTRAINT_FLAGS_MAX_EXCLUSIVE ((BtConstraintFlags)8u)
#define BT_CONSTRAINT_FLAGS_NON_ZERO ((BtConstraintFlags)16u)
#define BT_CONSTRAINT_FLAGS_UNIT ((BtConstraintFlags)32u)
#define BT_CONSTRAINT_FLAGS_NAMES_ARM ((BtConstraintFlags)65536u)
/* Bits 16-31 are metadata: a host ignores one it does not know (it refuses an unknown check bit). */
#define BT_CONSTRAINT_FLAGS_METADATA ((BtConstraintFlags)4294901760u)



/**
 * A borrowed UTF-8 string slice.
 */
typedef struct {
  const uint8_t *ptr;
  size_t len;
} BtStr;

/**
 * A 3-vector (m, or as documented).
 */
typedef struct {
  double x;
  double y;
  double z;
} BtVec3;

/**
 * A unit quaternion `w + xi + yj + zk`.
 */
typedef struct {
  double w;
  double x;
  double y;
  double z;
} BtQuat;

/**
 * A rigid-body pose: position (m) and unit-quaternion orientation.
 */
typedef struct {
  BtVec3 position;
  BtQuat orientation;
} BtPose;

/**
 * Force (N) and torque (N·m).
 */
typedef struct {
  BtVec3 force;
  BtVec3 torque;
} BtWrench;

/**
 * A tagged port value. Only the field named by `tag` is meaningful.
 */
typedef struct {
  BtValueTag tag;
  /**
   * 0 or 1.
   */
  uint8_t b;
  int64_t i;
  double f;
  BtStr s;
  BtVec3 vec3;
  BtPose pose;
  BtWrench wrench;
} BtValue;

/**
 * What a port accepts beyond its type (ABI v2). The host checks literals and defaults at load
 * (a located load error) and blackboard values when the primitive reads them (the read fails
 * with `PORT_CONSTRAINT`), so a primitive need not repeat these checks. Ranges apply to int and
 * float ports, `one_of` to string ports, `NON_ZERO`/`UNIT` to vec3 ports; a constraint on a port
 * of another type is a bad manifest. All zero: no constraint.
 */
typedef struct {
  BtConstraintFlags flags;
  double min;
  double max;
  /**
   * The allowed strings (`one_of_len == 0`: any string).
   */
  const BtStr *one_of;
  size_t one_of_len;
} BtPortConstraints;

/**
 * One port of a primitive (ABI v2: v1's fields, then `constraints`).
 */
typedef struct {
  BtStr name;
  BtPortType ty;
  BtDirection direction;
  BtDefaultKind default_kind;
  BtValue default_value;
  BtStr default_key;
  BtStr doc;
  BtPortConstraints constraints;
} BtPortDecl;

/**
 * What a primitive declares about itself.
 */
typedef struct {
  BtStr name;
  BtStr doc;
  const uint32_t *taxonomy;
  size_t taxonomy_len;
  BtControlMode control_mode;
  BtCategory category;
  /**
   * `BtPortDecl`s; in a v1 plugin's table, `BtPortDeclV1`s.
   */
  const BtPortDecl *ports;
  size_t ports_len;
} BtManifest;

/**
 * A caller-owned byte buffer the callee writes a message into (truncated to `cap`).
 */
typedef struct {
  uint8_t *ptr;
  size_t cap;
  size_t len;
} BtStrBuf;

typedef BtHostCtx *BtHostCtxPtr;

/**
 * Cartesian motion bounds. A field `<= 0` means "the arm's declared limit" (except
 * `linear_speed`, which must be positive).
 */
typedef struct {
  double linear_speed;
  double angular_speed;
  double linear_acceleration;
  double angular_acceleration;
} BtCartesianProfile;

/**
 * A command's progress; `error` is set when `state` is `FAILED` (message via `last_error`).
 */
typedef struct {
  BtCommandState state;
  BtCode error;
} BtCommandStatus;

typedef struct {
  double positions[6];
  double velocities[6];
  uint64_t stamp_ns;
} BtJointState;

typedef struct {
  double width;
  BtObjectDetection object;
  uint8_t at_target;
  /**
   * 0: no fault.
   */
  uint8_t faulted;
  uint64_t stamp_ns;
} BtGripperState;

typedef struct {
  BtWrench wrench;
  uint64_t stamp_ns;
  BtSensorStatus status;
  /**
   * Saturated axes, bit 0 = fx ... bit 5 = tz.
   */
  uint8_t saturated_axes;
} BtWrenchReading;

typedef struct {
  /**
   * In the tracker's world frame.
   */
  BtPose pose;
  uint8_t valid;
  uint64_t stamp_ns;
} BtTrackedPose;

/**
 * One axis of a force task. `setpoint` is the force (N) or torque (N·m) the tool applies.
 */
typedef struct {
  BtAxisModeKind kind;
  double setpoint;
  double mass;
  double damping;
  double stiffness;
} BtAxisMode;

typedef struct {
  BtGainsKind kind;
  /**
   * FIXED: (m/s)/N per axis.
   */
  double kp[6];
  /**
   * FIXED: m/N per axis.
   */
  double kv[6];
  /**
   * ADAPTIVE: loop bandwidth (rad/s).
   */
  double bandwidth;
  /**
   * ADAPTIVE: derivative time (s).
   */
  double derivative_time;
} BtForceGains;

/**
 * Perturbation saturations. `use_default = 1` ignores the other fields. The host clamps every
 * speed to the arm's declared Cartesian speed limits.
 */
typedef struct {
  uint8_t use_default;
  double max_speed[6];
  double approach_speed[6];
  double max_translation;
  double max_rotation;
} BtForceLimits;

/**
 * Stop conditions. A `0` flag disables a condition; `force_limit <= 0` means "the cell's limit"
 * (the host always applies the cell's limit as an upper bound); `timeout_s <= 0` disables it.
 * Contact detection thresholds `<= 0` take the controller's defaults.
 */
typedef struct {
  uint8_t force_reached;
  double force_reached_tolerance;
  double force_reached_hold_s;
  uint8_t displacement;
  BtVec3 displacement_direction;
  double displacement_distance;
  uint8_t force_drop;
  /**
   * 1: `force_drop_amount` is a fraction of the reference; 0: newtons.
   */
  uint8_t force_drop_relative;
  double force_drop_amount;
  /**
   * 1: the drop is measured from the peak force; 0: from the setpoint.
   */
  uint8_t force_drop_from_peak;
  double force_limit;
  double timeout_s;
  double contact_threshold_on;
  double contact_threshold_off;
  double contact_dwell_s;
} BtStopConditions;

/**
 * A force-control task, as a primitive starts it. The reference starts at the arm's current
 * tool pose; it moves at `reference_velocity` (task frame, m/s and rad/s), integrated by the host
 * every control period, and can be set with `force_set_reference`.
 */
typedef struct {
  /**
   * Task frame: its orientation gives the axes in the arm's base frame; its `position` is
   * the centre of compliance, in the tool frame relative to the TCP (zero: the TCP), about
   * which torques are controlled and rotations turn. The host refuses one over 0.5 m away.
   */
  BtPose frame;
  BtAxisMode axes[6];
  BtForceGains gains;
  BtForceLimits limits;
  BtStopConditions stop;
  double reference_velocity[6];
} BtForceTask;

/**
 * A force task's state, updated by the host every control period.
 */
typedef struct {
  uint8_t active;
  BtPhase phase;
  uint8_t in_contact;
  double contact_force;
  /**
   * Task frame `[fx, fy, fz, tx, ty, tz]` the tool applies.
   */
  double contact_wrench[6];
  double force_error[6];
  double perturbation[6];
  double displacement[6];
  double elapsed_s;
  BtStopKind stop;
  double stop_value;
  double stop_reference;
  /**
   * The last pose commanded to the arm (base frame).
   */
  BtPose commanded_pose;
} BtForceState;

/**
 * The host's callbacks. Every device call names the device by role (`left`, `right`).
 *
 * The host fills every entry (they are never null). `abi_version` and `size` come first in every
 * version, so a plugin can check them before it reads anything else: the SDK's shims refuse a
 * table of another version or smaller than theirs (see [`HostVTable::check`]).
 */
typedef struct {
  uint32_t abi_version;
  size_t size;
  uint64_t (*now_ns)(BtHostCtxPtr);
  void (*log)(BtHostCtxPtr, BtLevel, BtStr);
  /**
   * The message of the last failed call; valid until the next host call.
   */
  BtStr (*last_error)(BtHostCtxPtr);
  BtCode (*get_input)(BtHostCtxPtr, BtStr, BtValue*);
  BtCode (*set_output)(BtHostCtxPtr, BtStr, const BtValue*);
  uint8_t (*is_set)(BtHostCtxPtr, BtStr);
  BtCode (*arm_move_cartesian)(BtHostCtxPtr,
                               BtStr,
                               const BtPose*,
                               const BtCartesianProfile*,
                               uint64_t*);
  BtCode (*arm_move_joints)(BtHostCtxPtr, BtStr, const double(*)[6], double, double, uint64_t*);
  BtCode (*arm_servo)(BtHostCtxPtr, BtStr, const BtPose*);
  BtCode (*arm_status)(BtHostCtxPtr, BtStr, uint64_t, BtCommandStatus*);
  BtCode (*arm_stop)(BtHostCtxPtr, BtStr);
  BtCode (*arm_tool_pose)(BtHostCtxPtr, BtStr, BtPose*);
  BtCode (*arm_joint_state)(BtHostCtxPtr, BtStr, BtJointState*);
  /**
   * The arm's base in the tracker's world frame.
   */
  BtCode (*arm_base_pose)(BtHostCtxPtr, BtStr, BtPose*);
  BtCode (*gripper_move_to)(BtHostCtxPtr, BtStr, double, double, double, uint64_t*);
  BtCode (*gripper_stop)(BtHostCtxPtr, BtStr);
  BtCode (*gripper_status)(BtHostCtxPtr, BtStr, uint64_t, BtCommandStatus*);
  BtCode (*gripper_state)(BtHostCtxPtr, BtStr, BtGripperState*);
  BtCode (*ft_read)(BtHostCtxPtr, BtStr, BtWrenchReading*);
  BtCode (*ft_bias)(BtHostCtxPtr, BtStr);
  BtCode (*tracker_pose)(BtHostCtxPtr, BtStr, BtTrackedPose*);
  BtCode (*force_start)(BtHostCtxPtr, BtStr, const BtForceTask*);
  BtCode (*force_set_setpoint)(BtHostCtxPtr, BtStr, uint32_t, double);
  BtCode (*force_set_reference)(BtHostCtxPtr, BtStr, const BtPose*);
  BtCode (*force_set_velocity)(BtHostCtxPtr, BtStr, const double(*)[6]);
  BtCode (*force_state)(BtHostCtxPtr, BtStr, BtForceState*);
  BtCode (*force_release)(BtHostCtxPtr, BtStr);
  /**
   * Moves the tool to a pose (arm base frame) on the straight line or on a collision-free
   * planned path, by a [`BtPlanMode`]; the host checks either against the cell's collision
   * model.
   */
  BtCode (*arm_move_planned)(BtHostCtxPtr,
                             BtStr,
                             const BtPose*,
                             const BtCartesianProfile*,
                             BtPlanMode,
                             uint64_t*);
} HostVTable;

/**
 * One primitive: its manifest and the leaf entry points.
 *
 * `create` gets the node's configuration as JSON (`{"path": "...", "ports": {...literals}}`),
 * writes the new instance to `*out` and returns `OK`, or writes a message to `err`.
 * `tick`/`halt` get the host vtable and the call's host context. `drop` frees the instance.
 * No entry point unwinds: a panic becomes `FAILURE` (or `PANIC`) plus an error log.
 *
 * The entries are `Option`s because a foreign plugin may leave one null: `Option<extern "C" fn>`
 * has the layout of a plain (nullable) function pointer, so this is still the C ABI, and the host
 * refuses a table with a null entry at load (`BadManifest` naming the entry).
 */
typedef struct {
  BtManifest manifest;
  BtCode (*create)(BtStr, void**, BtStrBuf*);
  BtStatus (*tick)(void*, const HostVTable*, BtHostCtxPtr);
  void (*halt)(void*, const HostVTable*, BtHostCtxPtr);
  void (*drop)(void*);
} LeafVTable;

/**
 * What the entry symbol returns. Lives as long as the library (which is never unloaded).
 */
typedef struct {
  /**
   * Must equal [`ABI_VERSION`].
   */
  uint32_t abi_version;
  /**
   * `size_of::<BtPluginTable>()` in the plugin's build.
   */
  size_t size;
  /**
   * Name and version of the plugin-api crate the plugin was built with.
   */
  BtStr api_crate_version;
  const LeafVTable *primitives;
  size_t primitives_len;
} BtPluginTable;

/**
 * Signature of the entry point: returns the plugin table, or null if building it failed.
 */
typedef const BtPluginTable *(*BtPluginEntry)(void);

/**
 * A port as ABI v1 declared it (no constraints): what a v2 host reads from a v1 plugin's
 * manifest, whose `ports` point to an array of these.
 */
typedef struct {
  BtStr name;
  BtPortType ty;
  BtDirection direction;
  BtDefaultKind default_kind;
  BtValue default_value;
  BtStr default_key;
  BtStr doc;
} BtPortDeclV1;



#endif  /* BT_PLUGIN_H */
