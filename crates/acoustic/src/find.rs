//! Acoustic models by name: `NAME.json` (and its weights) under `models/acoustic/`, wherever
//! xsheet runs from, as avatars are found.

use std::path::{Path, PathBuf};

use crate::decoder::DecoderConfig;
use crate::error::Error;
use crate::network::Network;
use crate::source::AcousticSource;

/// The model `acoustic` means when no name is given.
pub const DEFAULT_MODEL: &str = "whisper-probe";

/// The model for live delays from [`SHORT_DELAY`] up to [`LONG_DELAY`]: the probe's 1.0 s window
/// re-encoded every 40 ms instead of 80, so a frame settles at most 92.4 ms after its centre
/// (timit-dev, keyframes: 70.8% at D = 100 ms against the probe's 60.0%; 72.8% at 120 ms against
/// 67.4%; 73.0% at 150 ms against 74.0%).
pub const SHORT_DELAY_MODEL: &str = "whisper-probe-h40";

/// The shortest live delay, in seconds, for which an acoustic model beats PocketSphinx's
/// allphone search (timit-dev, keyframes: at 80 ms 61.7% against 61.5%; at 70 ms 57.9% against
/// 60.1%; at 50 ms 45.2% against 49.9%).
pub const SHORT_DELAY: f64 = 0.08;

/// The delay, in seconds, from which [`DEFAULT_MODEL`] is right more often than
/// [`SHORT_DELAY_MODEL`] (between 130 ms, 70.9% against 72.9%, and 150 ms).
pub const LONG_DELAY: f64 = 0.14;

/// The acoustic model a live session at delay `delay` (seconds) should run, by the timit-dev
/// figures above: none below [`SHORT_DELAY`] (allphone is right more often there),
/// [`SHORT_DELAY_MODEL`] up to [`LONG_DELAY`], [`DEFAULT_MODEL`] from there.
pub fn model_for_delay(delay: f64) -> Option<&'static str> {
    if delay + 1e-9 < SHORT_DELAY {
        None
    } else if delay + 1e-9 < LONG_DELAY {
        Some(SHORT_DELAY_MODEL)
    } else {
        Some(DEFAULT_MODEL)
    }
}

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

/// What a recogniser name asks for: `acoustic` (the default model), `acoustic:NAME`, either
/// followed by decoder settings, `,lag=FRAMES`, `,min=FRAMES`, `,penalty=X`, `,scale=X`
/// (`acoustic:NAME,lag=4,min=2`).
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// The model's name.
    pub model: String,
    /// The decoder's settings: those given in the name, on the decoder's defaults.
    pub decoder: DecoderConfig,
    /// The settings the name gives (`lag`, `min`, `penalty`, `scale`); the others are the
    /// model file's own (its `decoder`), else the decoder's defaults.
    pub given: Vec<&'static str>,
}

/// The prefix of every acoustic recogniser name.
pub const PREFIX: &str = "acoustic";

/// Whether `name` asks for an acoustic recogniser (`acoustic`, `acoustic:...`, `acoustic,...`).
pub fn is_acoustic(name: &str) -> bool {
    name == PREFIX
        || name
            .strip_prefix(PREFIX)
            .is_some_and(|r| r.starts_with(':') || r.starts_with(','))
}

impl std::str::FromStr for Spec {
    type Err = Error;

    fn from_str(s: &str) -> Result<Spec, Error> {
        let bad = |why: String| {
            Error::Config(format!(
                "recogniser '{s}': {why} (give acoustic, acoustic:NAME, then any of ,lag=FRAMES \
                 ,min=FRAMES ,penalty=X ,scale=X)"
            ))
        };
        if !is_acoustic(s) {
            return Err(bad("not an acoustic recogniser".into()));
        }
        let rest = &s[PREFIX.len()..];
        let mut parts = rest.split(',');
        let head = parts.next().unwrap_or("");
        let model = match head.strip_prefix(':') {
            Some(n) if !n.is_empty() => n.to_string(),
            Some(_) => return Err(bad("no model name after ':'".into())),
            None => DEFAULT_MODEL.to_string(),
        };
        let mut decoder = DecoderConfig::default();
        let mut given = Vec::new();
        for p in parts {
            let (k, v) = p
                .split_once('=')
                .ok_or_else(|| bad(format!("'{p}' is not KEY=VALUE")))?;
            let int = || {
                v.parse::<usize>()
                    .map_err(|_| bad(format!("{k}={v}: a whole number of frames")))
            };
            let real = || {
                v.parse::<f32>()
                    .map_err(|_| bad(format!("{k}={v}: a number")))
            };
            let key = match k {
                "lag" => {
                    decoder.lag = int()?;
                    "lag"
                }
                "min" => {
                    decoder.min_frames = int()?;
                    "min"
                }
                "penalty" => {
                    decoder.switch_penalty = real()?;
                    "penalty"
                }
                "scale" => {
                    decoder.scale = real()?;
                    "scale"
                }
                _ => return Err(bad(format!("unknown setting '{k}'"))),
            };
            given.push(key);
        }
        Ok(Spec {
            model,
            decoder,
            given,
        })
    }
}

/// The name again, as [`FromStr`](std::str::FromStr) takes it: `acoustic:NAME` and the settings
/// the name gave, in their order.
impl std::fmt::Display for Spec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{PREFIX}:{}", self.model)?;
        for k in &self.given {
            match *k {
                "lag" => write!(f, ",lag={}", self.decoder.lag)?,
                "min" => write!(f, ",min={}", self.decoder.min_frames)?,
                "penalty" => write!(f, ",penalty={}", self.decoder.switch_penalty)?,
                _ => write!(f, ",scale={}", self.decoder.scale)?,
            }
        }
        Ok(())
    }
}

impl Spec {
    /// The streaming source it names: the model found by name ([`find_model`]) and the
    /// decoder, with the settings given in the name over the model file's own.
    pub fn source(&self) -> Result<AcousticSource, xsheet_core::Error> {
        let net = find_model(&self.model)?;
        let config = self.decoder_for(&net);
        AcousticSource::new(net, config)
    }

    /// The decoder settings for `net`: the name's, then the model file's.
    pub fn decoder_for(&self, net: &Network) -> DecoderConfig {
        let mut c = net.decoder_config();
        for k in &self.given {
            match *k {
                "lag" => c.lag = self.decoder.lag,
                "min" => c.min_frames = self.decoder.min_frames,
                "penalty" => c.switch_penalty = self.decoder.switch_penalty,
                _ => c.scale = self.decoder.scale,
            }
        }
        c
    }
}

/// The streaming source a recogniser name asks for ([`Spec`]).
pub fn source_by_name(name: &str) -> Result<AcousticSource, xsheet_core::Error> {
    name.parse::<Spec>()?.source()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse() {
        let s: Spec = "acoustic".parse().expect("plain");
        assert_eq!(s.model, DEFAULT_MODEL);
        assert_eq!(s.decoder, DecoderConfig::default());
        let s: Spec = "acoustic:gru-v1,lag=4,min=2,penalty=1.5,scale=0.5"
            .parse()
            .expect("full");
        assert_eq!(s.model, "gru-v1");
        assert_eq!(s.given, ["lag", "min", "penalty", "scale"]);
        assert_eq!(
            s.decoder,
            DecoderConfig {
                lag: 4,
                min_frames: 2,
                switch_penalty: 1.5,
                scale: 0.5
            }
        );
        assert_eq!(
            "acoustic,lag=2".parse::<Spec>().expect("lag").decoder.lag,
            2
        );
        for bad in [
            "acoustics",
            "acoustic:",
            "acoustic,lag",
            "acoustic,lag=x",
            "acoustic,foo=1",
        ] {
            assert!(bad.parse::<Spec>().is_err(), "{bad}");
        }
        assert!(is_acoustic("acoustic:x") && !is_acoustic("allphone"));
    }
}
