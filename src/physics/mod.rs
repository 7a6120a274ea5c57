//! Pure physics (MODEL.md): no FFI, no unsafe, no state. Functions take numbers and return numbers.
pub mod plan;
