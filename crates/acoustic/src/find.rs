//! Acoustic models by name: `NAME.json` (and its weights) under `models/acoustic/`, wherever
//! xsheet runs from, as avatars are found.

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::network::Network;

/// The model `acoustic` means when no name is given.
pub const DEFAULT_MODEL: &str = "default";

/// The folders searched for `NAME.json`, in order: `$XSHEET_ACOUSTIC` (a folder), the working
/// directory's `models/acoustic`, the one beside the executable (and its parents up to three
/// levels, for `target/release/xsheet` in a checkout), the installed models folder's
/// `acoustic/` ([`xsheet_core::models_dir`]), and the source tree's.
pub fn model_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("XSHEET_ACOUSTIC").filter(|d| !d.is_empty()) {
        dirs.push(PathBuf::from(d));
    }
    dirs.push(PathBuf::from("models/acoustic"));
    if let Some(exe) = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok())
    {
        for dir in exe.ancestors().skip(1).take(4) {
            dirs.push(dir.join("models/acoustic"));
        }
    }
    dirs.push(xsheet_core::models_dir().join("acoustic"));
    dirs.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/acoustic"));
    dirs
}

/// A name, not a path: letters, digits, `-`, `_` and `.`, not starting with `.`.
fn is_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The names of the models in [`model_dirs`], sorted, each once.
pub fn model_names() -> Vec<String> {
    let mut names = Vec::new();
    for dir in model_dirs() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json")
                && !p.to_string_lossy().ends_with(".vectors.json")
            {
                if let Some(n) = p
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .filter(|n| is_name(n))
                {
                    names.push(n.to_string());
                }
            }
        }
    }
    names.sort();
    names.dedup();
    names
}

/// The model of this name from [`model_dirs`] (the first folder that has `NAME.json`). Only
/// names are taken, never paths.
pub fn find_model(name: &str) -> Result<Network, Error> {
    let dirs = model_dirs();
    let not_found = || Error::NotFound {
        name: name.to_string(),
        searched: dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        known: {
            let n = model_names();
            if n.is_empty() {
                "none".to_string()
            } else {
                n.join(", ")
            }
        },
    };
    if !is_name(name) {
        return Err(not_found());
    }
    for dir in &dirs {
        let json = dir.join(format!("{name}.json"));
        if json.is_file() {
            return Network::load(&json);
        }
    }
    Err(not_found())
}
