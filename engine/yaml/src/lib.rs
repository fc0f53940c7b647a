//! bt-yaml
