//! `eval` as a library call: a hand-labelled corpus through the ears, scored.
//!
//! The whole corpus goes through one run, as [`crate::Syncer::sync_files`] does (models loaded
//! once, clips sharing Whisper's window); the run's time, model load included, is shared among
//! the utterances in proportion to their length.

use std::path::Path;
use std::str::FromStr;
use std::time::Instant;

use xsheet_core::{Cuts, Error};
use xsheet_eval::{Corpus, Scores, Timing};

use crate::ears::{Ears, EarsOptions, Job};

/// Which conditions are scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Conditions {
    /// With and without the transcript.
    #[default]
    Both,
    /// With the transcript (alignment).
    Align,
    /// Without (recognition).
    Recognize,
}

impl Conditions {
    /// Every choice's name ([`Conditions::name`]), as `xsheet eval --mode` takes them.
    pub const NAMES: &'static [&'static str] = &["both", "align", "recognize"];

    /// Its name: `both`, `align` or `recognize`.
    pub fn name(self) -> &'static str {
        match self {
            Conditions::Both => "both",
            Conditions::Align => "align",
            Conditions::Recognize => "recognize",
        }
    }
}

impl FromStr for Conditions {
    type Err = Error;

    /// The conditions by their name ([`Conditions::NAMES`]).
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "both" => Ok(Conditions::Both),
            "align" => Ok(Conditions::Align),
            "recognize" => Ok(Conditions::Recognize),
            _ => Err(Error::Config(format!(
                "unknown mode '{s}' (known: {})",
                Conditions::NAMES.join(", ")
            ))),
        }
    }
}

/// The scores of one condition.
#[derive(Debug)]
pub struct Report {
    /// `"with transcript"` or `"without transcript"`.
    pub condition: &'static str,
    /// The source that made the cuts (`pocketsphinx-align`, `whisper-tiny.en`).
    pub source: String,
    /// The scores, per speaker and overall.
    pub scores: Scores,
    /// Seconds the whole run took, model load included.
    pub seconds: f64,
    /// Seconds hearing words and aligning them, where the source says (without a transcript).
    pub timing: Option<(f64, f64)>,
    /// Warnings about the corpus's files.
    pub warnings: Vec<String>,
    /// What the ears said on loading (a fallback they took).
    pub notices: Vec<String>,
}

/// Scores the ears on the corpus in `dir` (`<utt>.wav`, `<utt>.phn`, `<utt>.txt`). A file that
/// fails stops the evaluation: every utterance must be scored.
pub fn evaluate(
    dir: &Path,
    ears: &EarsOptions,
    conditions: Conditions,
) -> Result<Vec<Report>, Error> {
    let corpus = Corpus::open(dir)?;
    let mut references = Vec::new();
    for utt in corpus.utterances() {
        references.push(utt.load()?);
    }
    let mut durations = Vec::with_capacity(references.len());
    for utt in corpus.utterances() {
        let info = xsheet_decode::WavSource::open(&utt.wav)?;
        durations.push(info.info().output_len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64);
    }
    let total: f64 = durations.iter().sum();
    let mut reports = Vec::new();
    for (condition, with_text) in [("with transcript", true), ("without transcript", false)] {
        if (with_text && conditions == Conditions::Recognize)
            || (!with_text && conditions == Conditions::Align)
        {
            continue;
        }
        let jobs: Vec<Job> = corpus
            .utterances()
            .iter()
            .zip(&references)
            .map(|(utt, r)| Job {
                audio: utt.wav.clone(),
                transcript: with_text.then(|| r.transcript.clone()),
            })
            .collect();
        let started = Instant::now();
        let mut loaded = Ears::new(ears)?;
        let source = if with_text {
            "pocketsphinx-align".to_string()
        } else {
            loaded.name().to_string()
        };
        let mut found: Vec<Option<Cuts>> = (0..jobs.len()).map(|_| None).collect();
        let mut failure = None;
        let mut warnings = Vec::new();
        loaded.cuts_of_files(&jobs, |i, f| {
            warnings.extend(f.warnings);
            match f.cuts {
                Ok(c) => found[i] = Some(c),
                Err(e) => failure = failure.take().or(Some(e)),
            }
        });
        if let Some(e) = failure {
            return Err(e);
        }
        let seconds = started.elapsed().as_secs_f64();
        let mut scores = Scores::new();
        for (k, utt) in corpus.utterances().iter().enumerate() {
            let cuts = found[k].take().unwrap_or_default();
            scores.add(
                &utt.id,
                &utt.speaker,
                &references[k].cuts.phones,
                &cuts.phones,
                Timing {
                    audio_seconds: durations[k],
                    processing_seconds: seconds * durations[k] / total.max(1e-9),
                },
            )?;
        }
        reports.push(Report {
            condition,
            source,
            scores,
            seconds,
            timing: loaded.timing().filter(|_| !with_text),
            warnings,
            notices: loaded.notices().to_vec(),
        });
    }
    Ok(reports)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditions_are_read_by_their_names() {
        for name in Conditions::NAMES {
            let c: Conditions = name.parse().expect("a name");
            assert_eq!(c.name(), *name);
        }
        let e = "all".parse::<Conditions>().expect_err("no such mode");
        assert_eq!(
            e.to_string(),
            "unknown mode 'all' (known: both, align, recognize)"
        );
    }
}
