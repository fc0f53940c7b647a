//! DENSO RC8 driver over b-CAP.
pub mod protocol;
