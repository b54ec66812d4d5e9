//! A Piper voice's config (its `.onnx.json`), and the voices installed.

use std::collections::HashMap;
use std::path::Path;

use xsheet_core::Error;

/// One voice's config (its `.onnx.json`): what is used of it.
#[derive(Debug, Clone)]
pub(super) struct Config {
    pub(super) rate: u32,
    pub(super) espeak_voice: String,
    pub(super) ids: HashMap<char, Vec<i64>>,
    /// noise_scale, length_scale, noise_w, in the order the graph's `scales` takes them.
    pub(super) scales: [f64; 3],
    pub(super) about: String,
}

pub(super) fn read_config(path: &Path) -> Result<Config, Error> {
    let bad = |message: String| Error::Parse {
        at: xsheet_core::Location::default().in_file(path),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        at: xsheet_core::Location::default().in_file(path),
        source,
    })?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let rate = json["audio"]["sample_rate"]
        .as_u64()
        .and_then(|r| u32::try_from(r).ok())
        .filter(|r| (8_000..=48_000).contains(r))
        .ok_or_else(|| bad("no audio.sample_rate from 8000 to 48000".to_string()))?;
    let espeak_voice = json["espeak"]["voice"]
        .as_str()
        .filter(|v| {
            !v.is_empty()
                && !v.starts_with('-')
                && v.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_+".contains(c))
        })
        .ok_or_else(|| bad("no espeak.voice (such as en-us)".to_string()))?
        .to_string();
    if json["phoneme_type"].as_str().unwrap_or("espeak") != "espeak" {
        return Err(bad("its phoneme_type is not espeak".to_string()));
    }
    let map = json["phoneme_id_map"]
        .as_object()
        .ok_or_else(|| bad("no phoneme_id_map".to_string()))?;
    let mut ids = HashMap::new();
    for (symbol, value) in map {
        let mut chars = symbol.chars();
        let (Some(c), None) = (chars.next(), chars.next()) else {
            return Err(bad(format!(
                "phoneme_id_map: '{symbol}' is not one character"
            )));
        };
        let list: Option<Vec<i64>> = value
            .as_array()
            .and_then(|a| a.iter().map(serde_json::Value::as_i64).collect());
        match list {
            Some(l) if !l.is_empty() && l.iter().all(|&i| (0..100_000).contains(&i)) => {
                ids.insert(c, l);
            }
            _ => {
                return Err(bad(format!(
                    "phoneme_id_map: '{symbol}' has no list of ids"
                )))
            }
        }
    }
    for special in ['^', '$', '_', ' '] {
        if !ids.contains_key(&special) {
            return Err(bad(format!("phoneme_id_map has no '{special}'")));
        }
    }
    let inference = &json["inference"];
    let scale = |key: &str, default: f64| inference[key].as_f64().unwrap_or(default);
    let scales = [
        scale("noise_scale", 0.667),
        scale("length_scale", 1.0),
        scale("noise_w", 0.8),
    ];
    if scales
        .iter()
        .any(|s| !s.is_finite() || *s < 0.0 || *s > 10.0)
    {
        return Err(bad(format!("inference scales {scales:?} out of range")));
    }
    let language = &json["language"];
    let about = format!(
        "{} ({}), Piper voice '{}', {} quality, {} Hz",
        language["name_english"].as_str().unwrap_or("?"),
        language["country_english"].as_str().unwrap_or("?"),
        json["dataset"].as_str().unwrap_or("?"),
        json["audio"]["quality"].as_str().unwrap_or("?"),
        rate
    );
    Ok(Config {
        rate,
        espeak_voice,
        ids,
        scales,
        about,
    })
}

/// A voice's name is its file's stem: letters, digits, `_`, `-` (nothing that reaches a path).
pub(super) fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('-')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// The voices in `dir`: every `NAME.onnx` beside its `NAME.onnx.json`.
pub(super) fn installed(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().to_string();
                    let stem = name.strip_suffix(".onnx")?.to_string();
                    (plain_name(&stem) && dir.join(format!("{stem}.onnx.json")).is_file())
                        .then_some(stem)
                })
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voice_names_reach_no_path() {
        for bad in ["../x", "a/b", "-v", "", "x.onnx"] {
            assert!(!plain_name(bad), "{bad}");
        }
        assert!(plain_name("en_US-joe-medium"));
    }
}
