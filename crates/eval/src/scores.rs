//! Scores of a corpus: per utterance, per speaker and overall, and their report.
//!
//! Every aggregate is a sum of counts (errors, boundaries, frames, seconds), and every rate is
//! computed from the sums: a corpus's phone error rate is its total errors over its total
//! reference phones, never a mean of per-utterance rates.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write;

use serde::Serialize;
use serde_json::{json, Value};
use xsheet_core::{Cuts, Error, KeyMap, Location, PhoneCut, Result};

use crate::metrics::{
    boundary_matches, keyframe_accuracy, phone_errors, BoundaryCounts, KeyframeCounts, PhoneErrors,
};

/// The summed counts of one or more utterances.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Counts {
    /// Utterances summed.
    pub utterances: u64,
    /// Phone error counts ([`phone_errors`]).
    pub phones: PhoneErrors,
    /// Boundary counts ([`boundary_matches`]).
    pub boundaries: BoundaryCounts,
    /// Keyframe frame counts ([`keyframe_accuracy`]).
    pub keyframes: KeyframeCounts,
    /// Seconds of audio, as the caller measured them.
    pub audio_seconds: f64,
    /// Seconds spent producing the hypotheses, as the caller measured them.
    pub processing_seconds: f64,
}

impl Counts {
    /// Adds another's counts.
    pub fn add(&mut self, other: &Counts) {
        self.utterances += other.utterances;
        self.phones.add(&other.phones);
        self.boundaries.add(&other.boundaries);
        self.keyframes.add(&other.keyframes);
        self.audio_seconds += other.audio_seconds;
        self.processing_seconds += other.processing_seconds;
    }

    /// Processing seconds ÷ audio seconds, or `None` with no audio.
    pub fn real_time_factor(&self) -> Option<f64> {
        (self.audio_seconds > 0.0).then(|| self.processing_seconds / self.audio_seconds)
    }
}

/// How long an utterance is and how long its hypothesis took to make, both measured by the caller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timing {
    /// Seconds of audio (the real-time factor's denominator).
    pub audio_seconds: f64,
    /// Seconds spent recognising or aligning it.
    pub processing_seconds: f64,
}

/// The counts of one utterance, with no timing: all three metrics of a hypothesis against a
/// reference.
pub fn score(reference: &[PhoneCut], hypothesis: &[PhoneCut], keymap: &KeyMap) -> Counts {
    Counts {
        utterances: 1,
        phones: phone_errors(reference, hypothesis),
        boundaries: boundary_matches(reference, hypothesis),
        keyframes: keyframe_accuracy(reference, hypothesis, keymap),
        audio_seconds: 0.0,
        processing_seconds: 0.0,
    }
}

/// One utterance's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UtteranceScore {
    /// The utterance id.
    pub id: String,
    /// Its speaker.
    pub speaker: String,
    /// Its counts.
    pub counts: Counts,
}

/// The scores of a run over a corpus: each utterance's counts, and their sums by speaker and
/// overall.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scores {
    keymap: KeyMap,
    utterances: Vec<UtteranceScore>,
}

impl Scores {
    /// No utterances yet, keyframes from the default avatar's table.
    pub fn new() -> Scores {
        Scores::default()
    }

    /// No utterances yet, keyframes from an avatar's table.
    pub fn with_keymap(keymap: KeyMap) -> Scores {
        Scores {
            keymap,
            utterances: Vec::new(),
        }
    }

    /// Scores one utterance's hypothesis against its reference and keeps the result. Both cut
    /// lists must be in order and not overlap ([`Cuts::validate`]), and the timing must be finite
    /// and not negative; errors name the utterance.
    pub fn add(
        &mut self,
        id: &str,
        speaker: &str,
        reference: &[PhoneCut],
        hypothesis: &[PhoneCut],
        timing: Timing,
    ) -> Result<&UtteranceScore> {
        for (side, cuts) in [("reference", reference), ("hypothesis", hypothesis)] {
            let checked = Cuts {
                phones: cuts.to_vec(),
                ..Cuts::default()
            };
            checked.validate().map_err(|e| Error::InvalidCuts {
                at: Location::default(),
                message: format!("utterance '{id}', {side} phones: {e}"),
            })?;
        }
        for (what, v) in [
            ("audio seconds", timing.audio_seconds),
            ("processing seconds", timing.processing_seconds),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Config(format!(
                    "utterance '{id}': {what} must be a finite, non-negative number, not {v}"
                )));
            }
        }
        let mut counts = score(reference, hypothesis, &self.keymap);
        counts.audio_seconds = timing.audio_seconds;
        counts.processing_seconds = timing.processing_seconds;
        self.utterances.push(UtteranceScore {
            id: id.to_string(),
            speaker: speaker.to_string(),
            counts,
        });
        let last = self.utterances.len() - 1;
        Ok(&self.utterances[last])
    }

    /// Keeps an utterance scored elsewhere.
    pub fn push(&mut self, score: UtteranceScore) {
        self.utterances.push(score);
    }

    /// Every utterance's scores, in the order they were added.
    pub fn utterances(&self) -> &[UtteranceScore] {
        &self.utterances
    }

    /// The sums over every utterance.
    pub fn overall(&self) -> Counts {
        let mut total = Counts::default();
        for u in &self.utterances {
            total.add(&u.counts);
        }
        total
    }

    /// The sums per speaker, sorted by speaker.
    pub fn speakers(&self) -> Vec<(String, Counts)> {
        let mut by: BTreeMap<&str, Counts> = BTreeMap::new();
        for u in &self.utterances {
            by.entry(u.speaker.as_str()).or_default().add(&u.counts);
        }
        by.into_iter().map(|(s, c)| (s.to_string(), c)).collect()
    }

    /// A readable table: one row per speaker and one overall, then the overall keyframe
    /// confusion matrix.
    pub fn table(&self) -> String {
        let overall = self.overall();
        let speakers = self.speakers();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "xsheet eval: {} utterances, {} speakers, {:.1} s of audio",
            overall.utterances,
            speakers.len(),
            overall.audio_seconds
        );
        let _ = writeln!(
            out,
            "PER: 39 phones (ax = ah), silence removed. Boundaries: reference boundaries matched \
             one-to-one. Keys: 10 ms frames; rest = all-silence floor."
        );
        let _ = writeln!(out);
        let name_width = speakers
            .iter()
            .map(|(s, _)| s.len())
            .chain([7])
            .max()
            .unwrap_or(7);
        let _ = writeln!(
            out,
            "{:<name_width$} {:>5} {:>8} {:>6} {:>7} {:>5} {:>5} {:>5} {:>6} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6}",
            "speaker", "utts", "audio s", "RTF", "phones", "S", "D", "I", "PER%", "bounds",
            "<=20ms%", "<=50ms%", "frames", "key%", "rest%"
        );
        let row = |out: &mut String, name: &str, c: &Counts| {
            let _ = writeln!(
                out,
                "{:<name_width$} {:>5} {:>8.1} {:>6} {:>7} {:>5} {:>5} {:>5} {:>6} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6}",
                name,
                c.utterances,
                c.audio_seconds,
                fixed(c.real_time_factor(), 3),
                c.phones.reference,
                c.phones.substitutions,
                c.phones.deletions,
                c.phones.insertions,
                percent(c.phones.rate()),
                c.boundaries.reference,
                percent(c.boundaries.accuracy_20ms()),
                percent(c.boundaries.accuracy_50ms()),
                c.keyframes.frames,
                percent(c.keyframes.accuracy()),
                percent(c.keyframes.rest_share()),
            );
        };
        for (speaker, c) in &speakers {
            row(&mut out, speaker, c);
        }
        row(&mut out, "overall", &overall);
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "keyframe confusion, overall (rows: reference key, columns: hypothesis key; frames)"
        );
        let _ = write!(out, "{:>4}", "");
        for h in 1..=8 {
            let _ = write!(out, " {h:>7}");
        }
        let _ = writeln!(out);
        for (r, cells) in overall.keyframes.confusion.iter().enumerate() {
            let _ = write!(out, "{:>4}", r + 1);
            for cell in cells {
                let _ = write!(out, " {cell:>7}");
            }
            let _ = writeln!(out);
        }
        out
    }

    /// The machine-readable report: `version`, the metric `definitions`, then `overall`,
    /// `speakers` and `utterances`, each with its counts and the rates computed from them
    /// (`null` where a rate has no denominator).
    pub fn to_json(&self) -> Value {
        let speakers: Vec<Value> = self
            .speakers()
            .iter()
            .map(|(s, c)| with_fields(counts_json(c), [("speaker", json!(s))]))
            .collect();
        let utterances: Vec<Value> = self
            .utterances
            .iter()
            .map(|u| {
                with_fields(
                    counts_json(&u.counts),
                    [("id", json!(u.id)), ("speaker", json!(u.speaker))],
                )
            })
            .collect();
        json!({
            "version": 1,
            "definitions": {
                "per": "(S + D + I) / N after folding both sides to CMUdict's 39 phones (ax -> ah) \
                        and removing silence; Levenshtein alignment, ties to fewer substitutions",
                "boundaries": "share of reference boundaries (changes of folded label, silence \
                               included, uncovered time = silence) matched one-to-one by a \
                               hypothesis boundary within 20 ms / 50 ms (maximum matching)",
                "keyframes": "share of 10 ms frames (centre at (k + 0.5) * 10 ms, from 0 to the \
                              reference's end) whose hypothesis key equals the reference key; key \
                              = first key, d/l/v at-start form, silence and uncovered time = 1",
                "rest_share": "share of reference frames at key 1: the accuracy of an \
                               all-silence hypothesis",
                "real_time_factor": "processing seconds / audio seconds",
            },
            "overall": counts_json(&self.overall()),
            "speakers": speakers,
            "utterances": utterances,
        })
    }

    /// Writes the table to `table`, and the JSON (pretty-printed, one trailing newline) to `json`
    /// when given.
    pub fn report(&self, table: &mut dyn Write, json: Option<&mut dyn Write>) -> Result<()> {
        table.write_all(self.table().as_bytes())?;
        if let Some(out) = json {
            let text = serde_json::to_string_pretty(&self.to_json())
                .map_err(|e| Error::engine("cannot write the JSON report", e))?;
            out.write_all(text.as_bytes())?;
            out.write_all(b"\n")?;
        }
        Ok(())
    }
}

/// A rate as a percentage with one decimal, or `-`.
fn percent(rate: Option<f64>) -> String {
    rate.map_or_else(|| "-".to_string(), |r| format!("{:.1}", r * 100.0))
}

/// A number with `digits` decimals, or `-`.
fn fixed(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
}

/// A JSON object with some fields put first.
fn with_fields<const N: usize>(body: Value, first: [(&str, Value); N]) -> Value {
    let mut map = serde_json::Map::new();
    for (k, v) in first {
        map.insert(k.to_string(), v);
    }
    if let Value::Object(rest) = body {
        map.extend(rest);
    }
    Value::Object(map)
}

fn counts_json(c: &Counts) -> Value {
    json!({
        "utterances": c.utterances,
        "audio_seconds": c.audio_seconds,
        "processing_seconds": c.processing_seconds,
        "real_time_factor": c.real_time_factor(),
        "phones": {
            "reference": c.phones.reference,
            "hypothesis": c.phones.hypothesis,
            "substitutions": c.phones.substitutions,
            "deletions": c.phones.deletions,
            "insertions": c.phones.insertions,
            "per": c.phones.rate(),
        },
        "boundaries": {
            "reference": c.boundaries.reference,
            "hypothesis": c.boundaries.hypothesis,
            "within_20ms": c.boundaries.within_20ms,
            "within_50ms": c.boundaries.within_50ms,
            "accuracy_20ms": c.boundaries.accuracy_20ms(),
            "accuracy_50ms": c.boundaries.accuracy_50ms(),
        },
        "keyframes": {
            "frames": c.keyframes.frames,
            "matched": c.keyframes.matched,
            "reference_rest": c.keyframes.reference_rest,
            "accuracy": c.keyframes.accuracy(),
            "rest_share": c.keyframes.rest_share(),
            "confusion": c.keyframes.confusion,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use xsheet_core::Phone::*;

    fn chain(spec: &[(xsheet_core::Phone, u32)]) -> Vec<PhoneCut> {
        let mut t = 0;
        spec.iter()
            .map(|&(p, d)| {
                let c = PhoneCut::new(p, f64::from(t) / 1000.0, f64::from(t + d) / 1000.0);
                t += d;
                c
            })
            .collect()
    }

    #[test]
    fn aggregates_are_sums_of_counts_not_means_of_ratios() {
        let mut scores = Scores::new();
        // Speaker a, utterance 1: 3 phones, 1 substitution. Utterance 2: 1 phone, 1 deletion.
        let r1 = chain(&[(Pau, 100), (S, 100), (Iy, 100), (T, 100), (Pau, 100)]);
        let h1 = chain(&[(Pau, 100), (S, 100), (Ih, 100), (T, 100), (Pau, 100)]);
        let r2 = chain(&[(Pau, 100), (Aa, 100), (Pau, 100)]);
        let h2 = chain(&[(Pau, 300)]);
        let t = |a, p| Timing {
            audio_seconds: a,
            processing_seconds: p,
        };
        scores.add("a_1", "a", &r1, &h1, t(0.5, 0.1)).expect("ok");
        scores.add("a_2", "a", &r2, &h2, t(0.3, 0.3)).expect("ok");
        scores.add("b_1", "b", &r1, &r1, t(0.5, 0.0)).expect("ok");
        let a = &scores.speakers()[0].1;
        // 2 errors over 4 phones: 50%, not the mean of 33% and 100%.
        assert_eq!(a.phones.rate(), Some(0.5));
        assert_eq!(a.utterances, 2);
        assert_eq!(a.real_time_factor(), Some(0.4 / 0.8));
        let all = scores.overall();
        assert_eq!((all.phones.errors(), all.phones.reference), (2, 7));
        assert_eq!(all.utterances, 3);
        let json = scores.to_json();
        assert_eq!(json["overall"]["phones"]["reference"], 7);
        assert_eq!(json["speakers"][1]["speaker"], "b");
        assert_eq!(json["speakers"][1]["phones"]["per"], 0.0);
        assert_eq!(json["utterances"][1]["id"], "a_2");
        assert_eq!(json["utterances"][1]["keyframes"]["matched"], 20);
        assert_eq!(json["utterances"][1]["keyframes"]["frames"], 30);
        let table = scores.table();
        assert!(table.contains("overall"), "{table}");
        assert!(table.lines().any(|l| l.starts_with("b ")), "{table}");
        let mut text = Vec::new();
        let mut json_out = Vec::new();
        scores
            .report(&mut text, Some(&mut json_out))
            .expect("writes");
        let parsed: Value = serde_json::from_slice(&json_out).expect("valid JSON");
        assert_eq!(parsed["overall"]["utterances"], 3);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_utterance() {
        let mut scores = Scores::new();
        let r = chain(&[(Aa, 100)]);
        let overlapping = vec![PhoneCut::new(Aa, 0.0, 0.2), PhoneCut::new(B, 0.1, 0.3)];
        let e = scores
            .add("u_7", "u", &r, &overlapping, Timing::default())
            .expect_err("overlap");
        assert!(
            e.to_string().contains("u_7") && e.to_string().contains("hypothesis"),
            "{e}"
        );
        let timing = Timing {
            audio_seconds: f64::NAN,
            processing_seconds: 0.0,
        };
        assert!(scores.add("u_8", "u", &r, &r, timing).is_err());
        assert!(scores.utterances().is_empty());
        // Empty scores report without dividing by zero.
        assert!(scores.table().contains(" - "));
        assert!(scores.to_json()["overall"]["phones"]["per"].is_null());
    }
}
