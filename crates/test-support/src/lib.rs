//! Helpers for xsheet's own tests, used only as a dev-dependency (`publish = false`).

pub mod devtools;
