//! What xsheet's tests share. Dev-only: no crate depends on it outside `[dev-dependencies]`.

pub mod alloc;
pub mod devtools;
