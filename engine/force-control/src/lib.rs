//! force-control
