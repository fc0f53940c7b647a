//! stub
pub mod config;
pub mod wire;
