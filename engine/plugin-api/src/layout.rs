//! The ABI layout (v2, and v1's port declaration, which v2 hosts still read), pinned: a field
//! that moves, a type that grows or an alignment that changes fails the build here, not in a
//! plugin at run time. The numbers are for 64-bit targets (the
//! only ones built); the C header (`include/bt_plugin.h`) must agree, and the C plugin test checks
//! it with `_Static_assert`s. Changing a number here means a new ABI version (see `abi.rs`).

#![cfg(target_pointer_width = "64")]

use crate::abi::*;
use std::mem::{align_of, offset_of, size_of};

macro_rules! pin_layout {
    ($t:ty, size $s:expr, align $a:expr $(, $f:ident @ $o:expr)* $(,)?) => {
        const _: () = {
            assert!(size_of::<$t>() == $s, concat!("ABI: size of ", stringify!($t), " changed"));
            assert!(align_of::<$t>() == $a, concat!("ABI: alignment of ", stringify!($t), " changed"));
            $(assert!(
                offset_of!($t, $f) == $o,
                concat!("ABI: offset of ", stringify!($t), ".", stringify!($f), " changed")
            );)*
        };
    };
}

// The u32 code newtypes.
pin_layout!(BtStatus, size 4, align 4);
pin_layout!(BtCode, size 4, align 4);
pin_layout!(BtLevel, size 4, align 4);
pin_layout!(BtValueTag, size 4, align 4);
pin_layout!(BtCommandState, size 4, align 4);
pin_layout!(BtObjectDetection, size 4, align 4);
pin_layout!(BtSensorStatus, size 4, align 4);
pin_layout!(BtAxisModeKind, size 4, align 4);
pin_layout!(BtGainsKind, size 4, align 4);
pin_layout!(BtStopKind, size 4, align 4);
pin_layout!(BtPhase, size 4, align 4);
pin_layout!(BtPlanMode, size 4, align 4);
pin_layout!(BtControlMode, size 4, align 4);
pin_layout!(BtCategory, size 4, align 4);
pin_layout!(BtPortType, size 4, align 4);
pin_layout!(BtDirection, size 4, align 4);
pin_layout!(BtDefaultKind, size 4, align 4);
pin_layout!(BtConstraintFlags, size 4, align 4);

// Nullable function pointers are plain pointers (the null-pointer optimisation is guaranteed for
// `Option<extern "C" fn>`), which is what keeps `LeafVTable`'s `Option` entries plain C function pointers.
pin_layout!(Option<BtPluginEntry>, size 8, align 8);
pin_layout!(BtHostCtx, size 0, align 1);

pin_layout!(BtStr, size 16, align 8, ptr @ 0, len @ 8);
pin_layout!(BtStrBuf, size 24, align 8, ptr @ 0, cap @ 8, len @ 16);
pin_layout!(BtVec3, size 24, align 8, x @ 0, y @ 8, z @ 16);
pin_layout!(BtQuat, size 32, align 8, w @ 0, x @ 8, y @ 16, z @ 24);
pin_layout!(BtPose, size 56, align 8, position @ 0, orientation @ 24);
pin_layout!(BtWrench, size 48, align 8, force @ 0, torque @ 24);
pin_layout!(BtValue, size 168, align 8, tag @ 0, b @ 4, i @ 8, f @ 16, s @ 24, vec3 @ 40, pose @ 64, wrench @ 120);
pin_layout!(BtCommandStatus, size 8, align 4, state @ 0, error @ 4);
pin_layout!(BtCartesianProfile, size 32, align 8, linear_speed @ 0, angular_speed @ 8, linear_acceleration @ 16, angular_acceleration @ 24);
pin_layout!(BtJointState, size 104, align 8, positions @ 0, velocities @ 48, stamp_ns @ 96);
pin_layout!(BtGripperState, size 24, align 8, width @ 0, object @ 8, at_target @ 12, faulted @ 13, stamp_ns @ 16);
pin_layout!(BtWrenchReading, size 64, align 8, wrench @ 0, stamp_ns @ 48, status @ 56, saturated_axes @ 60);
pin_layout!(BtTrackedPose, size 72, align 8, pose @ 0, valid @ 56, stamp_ns @ 64);
pin_layout!(BtAxisMode, size 40, align 8, kind @ 0, setpoint @ 8, mass @ 16, damping @ 24, stiffness @ 32);
pin_layout!(BtForceGains, size 120, align 8, kind @ 0, kp @ 8, kv @ 56, bandwidth @ 104, derivative_time @ 112);
pin_layout!(BtForceLimits, size 120, align 8, use_default @ 0, max_speed @ 8, approach_speed @ 56, max_translation @ 104, max_rotation @ 112);
pin_layout!(BtStopConditions, size 128, align 8, force_reached @ 0, force_reached_tolerance @ 8, force_reached_hold_s @ 16, displacement @ 24, displacement_direction @ 32, displacement_distance @ 56, force_drop @ 64, force_drop_relative @ 65, force_drop_amount @ 72, force_drop_from_peak @ 80, force_limit @ 88, timeout_s @ 96, contact_threshold_on @ 104, contact_threshold_off @ 112, contact_dwell_s @ 120);
pin_layout!(BtForceTask, size 712, align 8, frame @ 0, axes @ 56, gains @ 296, limits @ 416, stop @ 536, reference_velocity @ 664);
pin_layout!(BtForceState, size 304, align 8, active @ 0, phase @ 4, in_contact @ 8, contact_force @ 16, contact_wrench @ 24, force_error @ 72, perturbation @ 120, displacement @ 168, elapsed_s @ 216, stop @ 224, stop_value @ 232, stop_reference @ 240, commanded_pose @ 248);
pin_layout!(HostVTable, size 240, align 8, abi_version @ 0, size @ 8, now_ns @ 16, log @ 24, last_error @ 32, get_input @ 40, set_output @ 48, is_set @ 56, arm_move_cartesian @ 64, arm_move_joints @ 72, arm_servo @ 80, arm_status @ 88, arm_stop @ 96, arm_tool_pose @ 104, arm_joint_state @ 112, arm_base_pose @ 120, gripper_move_to @ 128, gripper_stop @ 136, gripper_status @ 144, gripper_state @ 152, ft_read @ 160, ft_bias @ 168, tracker_pose @ 176, force_start @ 184, force_set_setpoint @ 192, force_set_reference @ 200, force_set_velocity @ 208, force_state @ 216, force_release @ 224, arm_move_planned @ 232);
pin_layout!(BtPortConstraints, size 40, align 8, flags @ 0, min @ 8, max @ 16, one_of @ 24, one_of_len @ 32);
// v2: v1's port declaration, then the constraints.
pin_layout!(BtPortDecl, size 272, align 8, name @ 0, ty @ 16, direction @ 20, default_kind @ 24, default_value @ 32, default_key @ 200, doc @ 216, constraints @ 232);
// v1, as v1 plugins lay it out (unchanged since v1).
pin_layout!(BtPortDeclV1, size 232, align 8, name @ 0, ty @ 16, direction @ 20, default_kind @ 24, default_value @ 32, default_key @ 200, doc @ 216);
pin_layout!(BtManifest, size 72, align 8, name @ 0, doc @ 16, taxonomy @ 32, taxonomy_len @ 40, control_mode @ 48, category @ 52, ports @ 56, ports_len @ 64);
pin_layout!(LeafVTable, size 104, align 8, manifest @ 0, create @ 72, tick @ 80, halt @ 88, drop @ 96);
pin_layout!(BtPluginTable, size 48, align 8, abi_version @ 0, size @ 8, api_crate_version @ 16, primitives @ 32, primitives_len @ 40);
