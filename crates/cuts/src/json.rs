//! xsheet's own JSON cut format. This comment is the format's specification.
//!
//! # Format
//!
//! A file is one JSON object (UTF-8; a UTF-8 or UTF-16 byte-order mark is allowed when read from
//! a file):
//!
//! ```json
//! {
//!   "alphabet": "arpabet",
//!   "phones": [
//!     {"phone": "pau", "start": 0.0, "end": 0.22},
//!     {"phone": "w", "start": 0.22, "end": 0.29},
//!     {"phone": "uh", "start": 0.29, "end": 0.34}
//!   ],
//!   "words": [
//!     {"word": "would", "start": 0.22, "end": 0.39, "emotion": null},
//!     {"word": "me", "start": 2.0, "end": 2.1, "emotion": "question", "scope": "sentence_end", "sentence_end": true}
//!   ]
//! }
//! ```
//!
//! The top-level keys:
//!
//! | key | required | value |
//! |---|---|---|
//! | `phones` | yes | an array of phone objects, in time order (may be empty) |
//! | `alphabet` | no | the alphabet of the phone labels: `"arpabet"`, `"timit"`, `"ipa"`, `"xsampa"` (or `"sampa"`), `"espeak"`, case-insensitive; absent or `null`: detected from the labels |
//! | `words` | no | an array of word objects, in time order; absent or `null`: no words |
//!
//! A phone object has exactly these keys, all required:
//!
//! | key | value |
//! |---|---|
//! | `phone` | string: the label in `alphabet` (ARPAbet may carry CMUdict stress digits, `"AY1"`); `""`, `"pau"`, `"sil"`, `"sp"` and the other silence labels mean silence |
//! | `start` | number: seconds from the start of the audio |
//! | `end` | number: seconds from the start of the audio |
//!
//! A word object has these keys:
//!
//! | key | required | value |
//! |---|---|---|
//! | `word` | yes | string: the word as written; a word that is empty (or only spaces) is ignored |
//! | `start`, `end` | yes | numbers: seconds |
//! | `emotion` | no | `null`, or one of the eight tags of METHOD.md section 7 without brackets: `"love"`, `"confused"`, `"question"`, `"shrug"`, `"angry"`, `"bored"`, `"suspicious"`, `"scared"` (case-insensitive) |
//! | `scope` | no | where the emotion plays: `"word"` (default: while the word is spoken) or `"sentence_end"` (from the word into the pause after the sentence); ignored without an emotion |
//! | `sentence_end` | no | `true` when the word ends a sentence; default `false` |
//! | `confidence` | no | number from 0 to 1: how sure the recogniser that heard the word was (Whisper's mean token probability); absent for words from a transcript |
//!
//! Rules, checked on reading:
//!
//! - Unknown keys, anywhere, are errors (so that a misspelt optional key is not silently lost),
//!   and so are duplicate keys.
//! - Times are finite numbers, `0 ≤ start ≤ end`, at most a week (604800 s). JSON has no
//!   infinity or NaN; a number too large for a double is an error.
//! - Phones are in order and do not overlap; the same for words. Overlaps up to 0.1 ms are
//!   tolerated. Gaps between phones are pauses.
//! - Errors name the line: the line of the phone or word object for a problem with one, else
//!   the line where the JSON parser stopped.
//!
//! # Writing
//!
//! The writer gives `"alphabet": "arpabet"` and lower-case ARPAbet labels (`"pau"` for silence),
//! one phone or word object per line, times as the shortest decimal that reads back to the same
//! number. `words` is left out when there are none; each word has `emotion` (`null` when it has
//! none), and `scope` when it has one; `sentence_end` is written only when `true`, `confidence`
//! only when known.
//!
//! # Emotions through the reader trait
//!
//! [`crate::RawCuts`] has no place for a word's emotion or sentence end, so [`crate::read_str`]
//! with this reader keeps them ([`read_full`] is the same, for callers that name the format).

use serde::Deserialize;
use serde_json::value::RawValue;

use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Alphabet, Cuts, Emotion, EmotionScope, Error};

use crate::{CutReader, CutWriter, RawCuts, ReadOptions, ReadResult};

/// xsheet's JSON cut format (see the module documentation for the specification).
#[derive(Debug, Clone, Copy, Default)]
pub struct Json;

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a JSON object with a \"phones\" array"
)]
struct FileObj<'a> {
    #[serde(borrow)]
    phones: Vec<&'a RawValue>,
    #[serde(default, borrow)]
    words: Option<Vec<&'a RawValue>>,
    #[serde(default, borrow)]
    alphabet: Option<&'a RawValue>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a phone object such as {\"phone\": \"aa\", \"start\": 0.1, \"end\": 0.2}"
)]
struct PhoneObj {
    phone: String,
    start: f64,
    end: f64,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a word object such as {\"word\": \"hi\", \"start\": 0.1, \"end\": 0.2}"
)]
struct WordObj {
    word: String,
    start: f64,
    end: f64,
    #[serde(default)]
    emotion: Option<String>,
    #[serde(default)]
    scope: Option<String>,
    #[serde(default)]
    sentence_end: Option<bool>,
    #[serde(default)]
    confidence: Option<f32>,
}

/// A word's emotion and sentence end, beside its span.
type Marks = crate::WordMarks;

/// Line numbers of byte offsets in one text.
struct Lines<'a> {
    text: &'a str,
    newlines: Vec<usize>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        let newlines = text
            .bytes()
            .enumerate()
            .filter(|(_, b)| *b == b'\n')
            .map(|(i, _)| i)
            .collect();
        Lines { text, newlines }
    }

    /// The 1-based line where `part`, a slice of the text, begins.
    fn of(&self, part: &str) -> usize {
        let base = self.text.as_ptr() as usize;
        let offset = (part.as_ptr() as usize)
            .checked_sub(base)
            .filter(|&o| o <= self.text.len())
            .unwrap_or(0);
        self.newlines.partition_point(|&n| n < offset) + 1
    }
}

/// A serde_json error as ours, at `base` (the line where the parsed text begins) plus its line.
/// `text` is what was parsed, to tell an error at its very end (a truncated file).
fn json_error(e: &serde_json::Error, text: &str, base: usize, context: &str) -> Error {
    let full = e.to_string();
    let message = full
        .rsplit_once(" at line ")
        .map_or(full.as_str(), |(m, _)| m);
    let line = base + e.line().max(1) - 1;
    let last_line = text.trim_end().lines().count().max(1);
    let last_len = text
        .trim_end()
        .lines()
        .last()
        .map_or(0, |l| l.chars().count());
    let at_end = e.is_eof() || (e.line() >= last_line && e.column() >= last_len);
    let hint = if at_end && !e.is_data() {
        " (the file ends early: truncated?)"
    } else {
        ""
    };
    let kind = if e.is_syntax() || e.is_eof() {
        "invalid JSON: "
    } else {
        ""
    };
    let message = if e.column() > 0 {
        format!("{context}{kind}{message}, column {}{hint}", e.column())
    } else {
        format!("{context}{kind}{message}{hint}")
    };
    Error::parse(line, message)
}

fn parse_emotion(name: &str, at: &str, line: usize) -> Result<Emotion, Error> {
    Emotion::ALL
        .into_iter()
        .find(|e| e.name().eq_ignore_ascii_case(name.trim()))
        .ok_or_else(|| {
            let known: Vec<&str> = Emotion::ALL.iter().map(|e| e.name()).collect();
            Error::parse(
                line,
                format!(
                    "{at}: unknown emotion \"{name}\" (known: {})",
                    known.join(", ")
                ),
            )
        })
}

fn parse_scope(scope: Option<&str>, at: &str, line: usize) -> Result<EmotionScope, Error> {
    match scope.map(|s| s.trim().to_ascii_lowercase()).as_deref() {
        None | Some("word") => Ok(EmotionScope::Word),
        Some("sentence_end" | "sentence-end" | "sentenceend") => Ok(EmotionScope::SentenceEnd),
        Some(_) => Err(Error::parse(
            line,
            format!(
                "{at}: unknown scope \"{}\" (known: \"word\", \"sentence_end\")",
                scope.unwrap_or_default()
            ),
        )),
    }
}

/// Reads the text into spans and, beside each word, its emotion and sentence end.
fn parse(text: &str) -> Result<(RawCuts, Vec<Marks>), Error> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(Error::parse(1, "empty input: not a JSON cut file"));
    }
    let lines = Lines::new(text);
    if !text.trim_start().starts_with('{') {
        let line = lines.of(text.trim_start());
        return Err(Error::parse(
            line,
            "not a JSON cut file: it must be one JSON object, {...}, with a \"phones\" array",
        ));
    }
    let file: FileObj<'_> = serde_json::from_str(text).map_err(|e| json_error(&e, text, 1, ""))?;
    let alphabet = match file.alphabet {
        None => None,
        Some(raw) => {
            let line = lines.of(raw.get());
            let name: Option<String> = serde_json::from_str(raw.get())
                .map_err(|e| json_error(&e, raw.get(), line, "\"alphabet\": "))?;
            match name {
                None => None,
                Some(name) => Some(
                    name.parse::<Alphabet>()
                        .map_err(|e| Error::parse(line, format!("\"alphabet\": {e}")))?,
                ),
            }
        }
    };
    let mut phones = Vec::with_capacity(file.phones.len());
    for (i, raw) in file.phones.iter().enumerate() {
        let line = lines.of(raw.get());
        let p: PhoneObj = serde_json::from_str(raw.get())
            .map_err(|e| json_error(&e, raw.get(), line, &format!("phones[{i}]: ")))?;
        phones.push(LabelSpan {
            label: p.phone.trim().to_string(),
            start: p.start,
            end: p.end,
            line,
        });
    }
    let mut words = Vec::new();
    let mut marks = Vec::new();
    for (i, raw) in file.words.unwrap_or_default().iter().enumerate() {
        let line = lines.of(raw.get());
        let at = format!("words[{i}]");
        let w: WordObj = serde_json::from_str(raw.get())
            .map_err(|e| json_error(&e, raw.get(), line, &format!("{at}: ")))?;
        let scope = parse_scope(w.scope.as_deref(), &at, line)?;
        let emotion = match &w.emotion {
            None => None,
            Some(name) => Some((parse_emotion(name, &at, line)?, scope)),
        };
        if w.word.trim().is_empty() {
            continue;
        }
        words.push(LabelSpan {
            label: w.word.trim().to_string(),
            start: w.start,
            end: w.end,
            line,
        });
        if let Some(c) = w.confidence {
            if !(0.0..=1.0).contains(&c) {
                return Err(Error::parse(
                    line,
                    format!("{at}: confidence {c} is not between 0 and 1"),
                ));
            }
        }
        marks.push((emotion, w.sentence_end.unwrap_or(false), w.confidence));
    }
    crate::transcript::check_word_spans(&words)?;
    Ok((
        RawCuts {
            phones,
            words,
            alphabet,
            word_marks: Vec::new(),
        },
        marks,
    ))
}

/// Reads a JSON cut file, with the words' emotions and sentence ends.
pub fn read_full(text: &str, options: &ReadOptions) -> Result<ReadResult, Error> {
    crate::read_str(&Json, text, options)
}

impl CutReader for Json {
    fn name(&self) -> &'static str {
        "json"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["json"]
    }

    fn sniff(&self, text: &str) -> bool {
        let t = text.trim_start_matches('\u{feff}').trim_start();
        t.starts_with('{') && t.contains("\"phones\"")
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        parse(text).map(|(mut raw, marks)| {
            raw.word_marks = marks;
            raw
        })
    }
}

fn num(x: f64) -> Result<String, Error> {
    serde_json::to_string(&x).map_err(|e| Error::engine(format!("cannot write time {x}"), e))
}

fn string(s: &str) -> Result<String, Error> {
    serde_json::to_string(s).map_err(|e| Error::engine(format!("cannot write \"{s}\""), e))
}

impl CutWriter for Json {
    fn name(&self) -> &'static str {
        "json"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn std::io::Write) -> Result<(), Error> {
        cuts.validate()?;
        let mut s = String::from("{\n  \"alphabet\": \"arpabet\",\n  \"phones\": [");
        for (i, c) in cuts.phones.iter().enumerate() {
            s += if i == 0 { "\n" } else { ",\n" };
            s += &format!(
                "    {{\"phone\": \"{}\", \"start\": {}, \"end\": {}}}",
                c.phone.name(),
                num(c.start)?,
                num(c.end)?
            );
        }
        s += if cuts.phones.is_empty() { "]" } else { "\n  ]" };
        if !cuts.words.is_empty() {
            s += ",\n  \"words\": [";
            for (i, w) in cuts.words.iter().enumerate() {
                s += if i == 0 { "\n" } else { ",\n" };
                s += &format!(
                    "    {{\"word\": {}, \"start\": {}, \"end\": {}, \"emotion\": ",
                    string(&w.word)?,
                    num(w.start)?,
                    num(w.end)?
                );
                match w.emotion {
                    None => s += "null",
                    Some((e, scope)) => {
                        let scope = match scope {
                            EmotionScope::Word => "word",
                            EmotionScope::SentenceEnd => "sentence_end",
                        };
                        s += &format!("\"{}\", \"scope\": \"{scope}\"", e.name());
                    }
                }
                if w.sentence_end {
                    s += ", \"sentence_end\": true";
                }
                if let Some(c) = w.confidence {
                    // Four decimals: what a confidence means, and it reads back the same.
                    s += &format!(
                        ", \"confidence\": {}",
                        num((f64::from(c) * 1e4).round() / 1e4)?
                    );
                }
                s += "}";
            }
            s += "\n  ]";
        }
        s += "\n}\n";
        out.write_all(s.as_bytes())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::{Phone, PhoneCut, WordCut};

    const SAMPLE: &str = r#"{
  "alphabet": "arpabet",
  "phones": [
    {"phone": "pau", "start": 0.0, "end": 0.22},
    {"phone": "W", "start": 0.22, "end": 0.29},
    {"phone": "uh1", "start": 0.29, "end": 0.34},
    {"phone": "d", "start": 0.34, "end": 0.39},
    {"phone": "", "start": 0.39, "end": 0.5}
  ],
  "words": [
    {"word": "would", "start": 0.22, "end": 0.39, "emotion": null},
    {"word": "", "start": 0.39, "end": 0.5},
    {"word": "me", "start": 0.39, "end": 0.5, "emotion": "question", "scope": "sentence_end", "sentence_end": true}
  ]
}"#;

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Json, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn reads_the_documented_format() {
        assert!(Json.sniff(SAMPLE));
        let cuts = read(SAMPLE).expect("reads");
        let names: Vec<&str> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "w", "uh", "d", "pau"]);
        assert_eq!(cuts.words.len(), 2);
        assert_eq!(
            cuts.words[1].emotion,
            Some((Emotion::Question, EmotionScope::SentenceEnd)),
            "the trait path keeps emotions"
        );
        let full = read_full(SAMPLE, &ReadOptions::default())
            .expect("reads")
            .cuts;
        assert_eq!(full.words[0].emotion, None);
        assert_eq!(
            full.words[1].emotion,
            Some((Emotion::Question, EmotionScope::SentenceEnd))
        );
        assert!(full.words[1].sentence_end);
        // Minimal: only phones, alphabet detected.
        let cuts = read(r#"{"phones": [{"phone": "h#", "start": 0, "end": 1}, {"phone": "bcl", "start": 1, "end": 2}, {"phone": "b", "start": 2, "end": 3}]}"#).expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::Timit);
        assert_eq!(cuts.phones.len(), 2);
        let cuts = read(r#"{"phones": [], "words": null, "alphabet": null}"#).expect("reads");
        assert_eq!(cuts, Cuts::default());
    }

    fn sample() -> Cuts {
        let mut me = WordCut::new("\"me\"\\\n\ttoo", 0.6, 0.9123456789);
        me.emotion = Some((Emotion::Love, EmotionScope::Word));
        me.sentence_end = true;
        Cuts {
            phones: vec![
                PhoneCut::new(Phone::Pau, 0.0, 0.22),
                PhoneCut::new(Phone::W, 0.22, 0.3),
                PhoneCut::new(Phone::M, 0.6, 0.7),
                PhoneCut::new(Phone::Iy, 0.7, 0.9123456789),
            ],
            words: vec![WordCut::new("would", 0.22, 0.39), me],
            alphabet: Alphabet::Arpabet,
        }
    }

    fn write(cuts: &Cuts) -> String {
        let mut out = Vec::new();
        Json.write(cuts, &mut out).expect("writes");
        String::from_utf8(out).expect("utf-8")
    }

    #[test]
    fn round_trip() {
        let cuts = sample();
        let text = write(&cuts);
        assert!(
            text.contains("\n    {\"phone\": \"pau\", \"start\": 0.0, \"end\": 0.22},\n"),
            "{text}"
        );
        assert!(Json.sniff(&text));
        // Valid JSON by serde's standard, too.
        assert!(serde_json::from_str::<serde_json::Value>(&text).is_ok());
        let back = read_full(&text, &ReadOptions::default())
            .expect("reads")
            .cuts;
        assert_eq!(back, cuts);
        let first = read(SAMPLE).expect("reads");
        assert_eq!(read(&write(&first)).expect("reads"), first);
        let empty = write(&Cuts::default());
        assert_eq!(
            empty,
            "{\n  \"alphabet\": \"arpabet\",\n  \"phones\": []\n}\n"
        );
        assert_eq!(read(&empty).expect("reads"), Cuts::default());
    }

    #[test]
    fn errors_name_the_line_and_the_object() {
        assert!(err("").contains("empty input"));
        assert!(err(" \n ").contains("empty input"));
        let e = err(&SAMPLE[..120]);
        assert!(
            e.starts_with("line 5: invalid JSON") && e.contains("truncated"),
            "{e}"
        );
        let cut = SAMPLE.find("0.29},").map_or(0, |i| i + 6);
        let e = err(&SAMPLE[..cut]);
        assert!(
            e.starts_with("line 5: invalid JSON: EOF") && e.contains("truncated"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("\"end\": 0.34}", "\"stop\": 0.34}"));
        assert!(
            e.starts_with("line 6: phones[2]: unknown field `stop`"),
            "{e}"
        );
        let e = err(&SAMPLE.replace(", \"end\": 0.34}", "}"));
        assert!(
            e.starts_with("line 6: phones[2]: missing field `end`"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("0.34}", "\"0.34\"}"));
        assert!(
            e.starts_with("line 6: phones[2]: invalid type: string"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("\"uh1\"", "\"zz\""));
        assert!(e.starts_with("line 6: unknown ARPAbet phone 'zz'"), "{e}");
        let e = err(&SAMPLE.replace("\"question\"", "\"happy\""));
        assert!(
            e.starts_with("line 13: words[2]: unknown emotion \"happy\""),
            "{e}"
        );
        let e = err(&SAMPLE.replace("\"sentence_end\",", "\"later\","));
        assert!(e.starts_with("line 13: words[2]: unknown scope"), "{e}");
        let e = err(&SAMPLE.replace("\"arpabet\"", "\"klingon\""));
        assert!(
            e.starts_with("line 2: \"alphabet\": unknown alphabet"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("\"alphabet\"", "\"alfabet\""));
        assert!(
            e.contains("line 2") && e.contains("unknown field `alfabet`"),
            "{e}"
        );
        let e = err("[1, 2]");
        assert!(
            e.starts_with("line 1: not a JSON cut file: it must be one JSON object"),
            "{e}"
        );
        let e = err("{\"words\": []}");
        assert!(e.contains("missing field `phones`"), "{e}");
        let e = err("\u{1}\u{2}garbage\u{7f}");
        assert!(e.starts_with("line 1: not a JSON cut file"), "{e}");
        let e = err("{\"phones\": 3}");
        assert!(
            e.starts_with("line 1: invalid type: integer `3`, expected a sequence"),
            "{e}"
        );
        let e = err("\n\n{\"phones\": [3]}");
        assert!(
            e.starts_with("line 3: phones[0]: invalid type: integer `3`, expected a phone object"),
            "{e}"
        );
    }

    #[test]
    fn bad_numbers_are_named() {
        let e = err(&SAMPLE.replace("0.34}", "1e308}"));
        assert!(e.starts_with("line 6:") && e.contains("longest"), "{e}");
        let e = err(&SAMPLE.replace("0.34}", "1e999}"));
        assert!(
            e.starts_with("line 6: phones[2]: invalid JSON: number out of range"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("0.34}", "inf}"));
        assert!(
            e.starts_with("line 6: invalid JSON: expected value, column 44"),
            "{e}"
        );
        let e = err(&SAMPLE.replace("0.34}", "NaN}"));
        assert!(e.starts_with("line 6: invalid JSON"), "{e}");
        let e = err(&SAMPLE.replace("\"start\": 0.29", "\"start\": -0.29"));
        assert!(e.starts_with("line 6:") && e.contains("negative"), "{e}");
    }

    #[test]
    fn overlapping_and_unsorted_are_named() {
        let e = err(&SAMPLE.replace("\"start\": 0.29", "\"start\": 0.25"));
        assert!(e.starts_with("line 6:") && e.contains("overlap"), "{e}");
        let e = err(&SAMPLE.replace(
            "\"start\": 0.29, \"end\": 0.34",
            "\"start\": 0.0, \"end\": 0.1",
        ));
        assert!(
            e.starts_with("line 6:") && e.contains("out of order"),
            "{e}"
        );
        let e = err(&SAMPLE.replace(
            "\"start\": 0.29, \"end\": 0.34",
            "\"start\": 0.29, \"end\": 0.2",
        ));
        assert!(
            e.starts_with("line 6:") && e.contains("before it starts"),
            "{e}"
        );
        let e = err(&SAMPLE.replace(
            "\"start\": 0.22, \"end\": 0.39, \"emotion\"",
            "\"start\": 0.22, \"end\": 0.45, \"emotion\"",
        ));
        assert!(
            e.starts_with("line 13:") && e.contains("words overlap"),
            "{e}"
        );
    }

    #[test]
    fn one_line_files_still_name_the_object() {
        let e = err(
            r#"{"phones": [{"phone": "aa", "start": 0, "end": 1}, {"phone": "aa", "start": 1}]}"#,
        );
        assert!(
            e.starts_with("line 1: phones[1]: missing field `end`"),
            "{e}"
        );
    }
}
