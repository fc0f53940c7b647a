//! arm-kinematics
