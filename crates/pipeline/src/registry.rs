//! The one registry of recognisers: every front end (`xsheet sync`, `xsheet live`, Python, the
//! Rhubarb drop-in) takes the same names, parsed here, and gets the same recogniser for them.
//!
//! | name | offline (`sync`, `cuts`) | live |
//! |---|---|---|
//! | `auto` (the default) | Whisper's words when its model is installed, else PocketSphinx's words (said) | the one right most often at the delay ([`xsheet_acoustic::model_for_delay`]), allphone where its model cannot load (said) |
//! | `whisper` | Whisper's words, timed by the aligner | — |
//! | `words` | PocketSphinx's word decoder, then the aligner | — |
//! | `allphone` (also `phones`, `pocketsphinx-allphone`) | PocketSphinx's allphone decoder | its allphone search, streaming |
//! | `acoustic`, `acoustic:NAME[,lag=F,…]` | an acoustic model of `models/acoustic/`, over the whole file | the same model, streaming |

use std::str::FromStr;

use xsheet_core::{Error, StreamingSource};
use xsheet_pocketsphinx::stream::StreamingPhones;

/// A recogniser, by the name every front end takes.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub enum RecognizerName {
    /// The best installed for the job: offline, Whisper (else PocketSphinx's words); live, the
    /// recogniser right most often at the session's delay.
    #[default]
    Auto,
    /// Whisper's words, timed by the PocketSphinx aligner (offline only).
    Whisper,
    /// PocketSphinx's word decoder with its trigram model, then the aligner (offline only).
    Words,
    /// PocketSphinx's allphone decoder (offline), its allphone search (live).
    Allphone,
    /// An acoustic model of `models/acoustic/`, with any decoder settings
    /// ([`xsheet_acoustic::Spec`]).
    Acoustic(xsheet_acoustic::Spec),
}

/// The name of PocketSphinx's allphone streaming recogniser, as it reports itself.
pub const ALLPHONE: &str = "pocketsphinx-allphone";

impl RecognizerName {
    /// The names [`FromStr`] takes (`acoustic:NAME` stands for any model's name).
    pub const NAMES: &'static [&'static str] = &[
        "auto",
        "whisper",
        "words",
        "allphone",
        "acoustic",
        "acoustic:NAME",
    ];

    /// The name, as [`FromStr`] takes it back.
    pub fn name(&self) -> String {
        match self {
            RecognizerName::Auto => "auto".into(),
            RecognizerName::Whisper => "whisper".into(),
            RecognizerName::Words => "words".into(),
            RecognizerName::Allphone => "allphone".into(),
            RecognizerName::Acoustic(spec) => spec.to_string(),
        }
    }

    /// The streaming recogniser of this name for a live session at delay `delay` (seconds),
    /// loaded now; what `auto` falls back to is told to `notice`.
    pub fn streaming(
        &self,
        delay: f64,
        notice: &mut dyn FnMut(&str),
    ) -> Result<Box<dyn StreamingSource + Send>, Error> {
        match self {
            RecognizerName::Auto => {
                let Some(model) = xsheet_acoustic::model_for_delay(delay) else {
                    // Below SHORT_DELAY allphone is right more often than any acoustic model.
                    return allphone();
                };
                match xsheet_acoustic::source_by_name(&format!("acoustic:{model}")) {
                    Ok(s) => Ok(Box::new(s)),
                    Err(e) => {
                        notice(&format!(
                            "the acoustic model {model} could not be loaded ({e}); falling back \
                             to {ALLPHONE}, right less often (give --recognizer to choose)"
                        ));
                        allphone()
                    }
                }
            }
            RecognizerName::Allphone => allphone(),
            RecognizerName::Acoustic(spec) => Ok(Box::new(spec.source()?)),
            RecognizerName::Whisper | RecognizerName::Words => Err(Error::Config(format!(
                "the recogniser '{}' hears whole recordings, not a live stream (live takes \
                 auto, allphone, acoustic and acoustic:NAME)",
                self.name()
            ))),
        }
    }
}

impl std::fmt::Display for RecognizerName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for RecognizerName {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "auto" => Ok(RecognizerName::Auto),
            "whisper" => Ok(RecognizerName::Whisper),
            "words" => Ok(RecognizerName::Words),
            "allphone" | "phones" | ALLPHONE => Ok(RecognizerName::Allphone),
            s if xsheet_acoustic::is_acoustic(s) => Ok(RecognizerName::Acoustic(s.parse()?)),
            _ => Err(Error::Config(format!(
                "unknown recognizer '{s}' (known: {})",
                RecognizerName::NAMES.join(", ")
            ))),
        }
    }
}

fn allphone() -> Result<Box<dyn StreamingSource + Send>, Error> {
    let model = xsheet_pocketsphinx::PocketSphinx::model()?;
    Ok(Box::new(StreamingPhones::new(&model)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_aliases_mean_the_same() {
        for name in ["auto", "whisper", "words", "allphone", "acoustic:gru-r3"] {
            let r: RecognizerName = name.parse().expect(name);
            assert_eq!(r.name(), name);
            assert_eq!(r.name().parse::<RecognizerName>().expect("again"), r);
        }
        for alias in ["phones", "pocketsphinx-allphone"] {
            assert_eq!(
                alias.parse::<RecognizerName>().expect(alias),
                RecognizerName::Allphone
            );
        }
        let e = "ears".parse::<RecognizerName>().expect_err("unknown");
        assert!(e.to_string().contains("'ears'") && e.to_string().contains("allphone"));
    }

    #[test]
    fn offline_recognisers_are_refused_live() {
        for r in [RecognizerName::Whisper, RecognizerName::Words] {
            let e = r.streaming(0.15, &mut |_| {}).err().expect("refused");
            assert!(e.to_string().contains("live takes"), "{e}");
        }
    }
}
