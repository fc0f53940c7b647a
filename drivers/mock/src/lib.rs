//! driver-mock
