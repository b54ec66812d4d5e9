//! HTK and HTS label files (`.lab`), HTK master label files (`.mlf`) and HVite output (`.rec`).
//!
//! ```text
//! 0 1750000 pau
//! 1750000 2400000 w would
//! 2400000 2850000 uh
//! ```
//!
//! - A line is `start end label [score] [word [word-score]]`. Times are in HTK's 100 ns units
//!   (whole numbers), or seconds when any time field of the file has a decimal point (decided once
//!   for the whole file). HTK allows a label with no times; lip-sync cannot use one, so it is an
//!   error.
//! - An HTS full-context label (`x^pau-w+uh=d@1_2/A:...`) or an HTK triphone (`pau-w+uh`) stands for
//!   its centre phone, the one between `-` and `+`. A right biphone (`w+uh`) stands for the phone
//!   before `+`.
//! - A word field (the 5th field after a score, or the 4th when it is not a number) starts a word
//!   on that phone. The word lasts until the next word starts or a silence phone comes. Word fields
//!   that name silence (`SIL`, `sp`, `<s>`) or HTK's special words (`!SENT_START`, `!ENTER`) end
//!   the word before them and start none.
//! - An MLF may hold one utterance: `#!MLF!#`, a quoted file name, the labels and a `.` line. A
//!   second utterance, or HTK's alternative lists (`///`), are errors.
//!
//! **Writing.** [`Htk`] writes `start end phone` in 100 ns units, with each word on its first phone
//! as a 4th field (a word that reads as a number gets a score `0` before it, so that it is not
//! read back as a score). A word that no phone overlaps cannot be written and is left out.

use std::io::Write;

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::{lookup, LabelSpan, Mapped};
use xsheet_core::{Alphabet, Cuts, Error, Location, Phone, TIME_EPSILON};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// The HTK / HTS label format.
#[derive(Debug, Clone, Copy, Default)]
pub struct Htk;

/// HTK's time unit: 100 ns.
pub const UNITS_PER_SECOND: f64 = 1e7;

/// One label line, split.
struct Line<'a> {
    line: usize,
    start: &'a str,
    end: &'a str,
    label: &'a str,
    word: Option<&'a str>,
}

fn is_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

/// Splits the text into label lines, stepping over the MLF wrapper.
fn split(text: &str) -> Result<Vec<Line<'_>>, Error> {
    let mut out = Vec::new();
    let mut utterances = 0usize;
    let mut closed = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        if trimmed == "#!MLF!#" {
            if line != 1 && !out.is_empty() {
                return Err(Error::parse(line, "'#!MLF!#' in the middle of the labels"));
            }
            continue;
        }
        if trimmed.starts_with('"') {
            utterances += 1;
            if utterances > 1 {
                return Err(Error::parse(
                    line,
                    "this MLF holds more than one utterance; only one can be read (split it first)",
                ));
            }
            continue;
        }
        if trimmed == "." {
            closed = true;
            continue;
        }
        if trimmed == "///" {
            return Err(Error::parse(
                line,
                "alternative label lists ('///') are not supported",
            ));
        }
        if closed {
            return Err(Error::parse(
                line,
                "label after the end of the utterance ('.')",
            ));
        }
        if trimmed.starts_with('#') {
            return Err(Error::parse(
                line,
                format!(
                    "'{trimmed}' is not an HTK label line; a header ending in '#' is an xwaves/Festival label file (--cut-format festival)"
                ),
            ));
        }
        let fields: Vec<&str> = trimmed.split_whitespace().collect();
        let (start, end, label, tail) = match fields.as_slice() {
            [start, end, label, tail @ ..] if is_number(start) && is_number(end) => {
                (*start, *end, *label, tail)
            }
            [start, end] if is_number(start) && is_number(end) => {
                return Err(Error::parse(line, "times with no label (truncated line?)"))
            }
            [start, ..] if is_number(start) => {
                return Err(Error::parse(
                    line,
                    "expected 'start end label': only one time is given",
                ))
            }
            [label, ..] => {
                return Err(Error::parse(
                    line,
                    format!("label '{label}' has no times: expected 'start end label'"),
                ))
            }
            [] => continue,
        };
        let word = match tail {
            [] => None,
            [x] if is_number(x) => None,
            [w] => Some(*w),
            [s, w] if is_number(s) => Some(*w),
            [w, s] if is_number(s) => Some(*w),
            [s, w, ws] if is_number(s) && is_number(ws) => Some(*w),
            _ => {
                return Err(Error::parse(
                    line,
                    format!(
                        "expected 'start end label [score] [word [score]]', found {} fields",
                        fields.len()
                    ),
                ))
            }
        };
        out.push(Line {
            line,
            start,
            end,
            label,
            word,
        });
    }
    Ok(out)
}

/// Parses a time in 100 ns units (a whole, non-negative number) into seconds.
fn units(field: &str, what: &str, line: usize) -> Result<f64, Error> {
    if field.is_empty() || !field.bytes().all(|b| b.is_ascii_digit()) {
        let why = if field.starts_with('-') && field.len() > 1 {
            "is negative"
        } else {
            "is not a whole number of 100 ns units"
        };
        return Err(Error::parse(line, format!("{what} '{field}' {why}")));
    }
    let n: u64 = field
        .parse()
        .map_err(|_| Error::parse(line, format!("{what} '{field}' is too large")))?;
    Ok(n as f64 / UNITS_PER_SECOND)
}

/// The phone that a context-dependent label stands for: the centre of `l-c+r` (and of HTS's
/// full-context labels), the `c` of `c+r`; any other label as it is.
pub fn centre_phone(label: &str) -> &str {
    if let Some(minus) = label.find('-') {
        let after = &label[minus + 1..];
        if let Some(plus) = after.find('+') {
            return &after[..plus];
        }
    }
    match label.find('+') {
        Some(plus) if plus > 0 => &label[..plus],
        _ => label,
    }
}

fn is_silence(label: &str) -> bool {
    matches!(
        lookup(Alphabet::Arpabet, label),
        Some(Mapped::Phones([Phone::Pau]))
    )
}

/// True for a word field that names no word: silence, or HTK's `!SENT_START` and the like.
fn is_silence_word(word: &str) -> bool {
    word.starts_with('!') || is_silence(word)
}

impl CutReader for Htk {
    fn name(&self) -> &'static str {
        "htk"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["lab", "mlf", "rec"]
    }

    /// An MLF header, context-dependent labels, or whole times that fall on whole milliseconds
    /// (HTK's frames are 5 or 10 ms, which TIMIT's sample numbers rarely are).
    fn sniff(&self, text: &str) -> bool {
        if text.trim_start().starts_with("#!MLF!#") {
            return true;
        }
        let Ok(lines) = split(text) else {
            return false;
        };
        if lines.is_empty() {
            return false;
        }
        if lines
            .iter()
            .all(|l| l.label.contains('-') && l.label.contains('+'))
        {
            return true;
        }
        let on_ms = |s: &str| s.parse::<u64>().is_ok_and(|n| n % 10_000 == 0);
        lines.iter().all(|l| on_ms(l.start) && on_ms(l.end))
            && lines
                .iter()
                .any(|l| l.end.parse::<u64>().is_ok_and(|n| n > 0))
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        let lines = split(text)?;
        if lines.is_empty() {
            return Err(Error::parse(
                1,
                "no 'start end label' lines: the file is empty",
            ));
        }
        let seconds = lines
            .iter()
            .any(|l| l.start.contains('.') || l.end.contains('.'));
        let time = |field: &str, what: &str, line: usize| {
            if seconds {
                number(field, what, line)
            } else {
                units(field, what, line)
            }
        };
        let mut phones = Vec::with_capacity(lines.len());
        let mut words: Vec<LabelSpan> = Vec::new();
        // The word being built, and whether it is still open.
        let mut open = false;
        for l in &lines {
            let start = time(l.start, "start", l.line)?;
            let end = time(l.end, "end", l.line)?;
            check_span(start, end, || Location::line(l.line))?;
            let label = centre_phone(l.label);
            if label.is_empty() {
                return Err(Error::parse(
                    l.line,
                    format!("label '{}' has an empty centre phone", l.label),
                ));
            }
            phones.push(LabelSpan {
                label: label.to_string(),
                start,
                end,
                line: l.line,
            });
            if let Some(word) = l.word {
                open = false;
                if !is_silence_word(word) {
                    words.push(LabelSpan {
                        label: word.to_string(),
                        start,
                        end,
                        line: l.line,
                    });
                    open = !is_silence(label);
                    continue;
                }
            }
            if is_silence(label) {
                open = false;
            } else if open {
                if let Some(w) = words.last_mut() {
                    w.end = end;
                }
            }
        }
        Ok(RawCuts {
            phones,
            words,
            alphabet: None,
            word_marks: Vec::new(),
        })
    }
}

/// Seconds to 100 ns units (the times are checked finite and in range first).
fn to_units(t: f64) -> u64 {
    (t * UNITS_PER_SECOND).round() as u64
}

impl CutWriter for Htk {
    fn name(&self) -> &'static str {
        "htk"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn Write) -> Result<(), Error> {
        cuts.validate()?;
        // For each phone, the word that starts on it: the first non-pause phone that overlaps
        // the word and follows the previous word's phone.
        let mut word_at: Vec<Option<&str>> = vec![None; cuts.phones.len()];
        let mut next = 0usize;
        for (wi, w) in cuts.words.iter().enumerate() {
            if w.word.is_empty() || w.word.chars().any(char::is_whitespace) {
                return Err(Error::InvalidCuts {
                    at: Location::default(),
                    message: format!(
                        "word {} '{}' is empty or holds white space, which an HTK label cannot",
                        wi + 1,
                        w.word
                    ),
                });
            }
            let found = cuts.phones.iter().enumerate().skip(next).find(|(_, p)| {
                !p.phone.is_pause()
                    && p.end > w.start + TIME_EPSILON
                    && p.start < w.end - TIME_EPSILON
            });
            if let Some((i, _)) = found {
                word_at[i] = Some(&w.word);
                next = i + 1;
            }
        }
        for (cut, word) in cuts.phones.iter().zip(word_at) {
            write!(
                out,
                "{} {} {}",
                to_units(cut.start),
                to_units(cut.end),
                cut.phone.name()
            )?;
            match word {
                Some(w) if is_number(w) => write!(out, " 0 {w}")?,
                Some(w) => write!(out, " {w}")?,
                None => {}
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::{PhoneCut, WordCut};

    const LAB: &str = "0 1750000 pau\n1750000 2400000 w would\n2400000 2850000 uh\n\
                       2850000 3350000 d\n3350000 4200000 y you\n4200000 4550000 uw\n\
                       4550000 6000000 pau\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Htk, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    fn words(cuts: &Cuts) -> Vec<(&str, f64, f64)> {
        cuts.words
            .iter()
            .map(|w| (w.word.as_str(), w.start, w.end))
            .collect()
    }

    #[test]
    fn reads_phones_and_words() {
        let cuts = read(LAB).expect("reads");
        assert_eq!(cuts.phones.len(), 7);
        assert_eq!(cuts.phones[1].phone, Phone::W);
        assert_eq!(cuts.phones[1].start, 0.175);
        assert_eq!(
            words(&cuts),
            [("would", 0.175, 0.335), ("you", 0.335, 0.455)]
        );
    }

    #[test]
    fn seconds_scores_and_mlf() {
        let text = "#!MLF!#\n\"*/a.rec\"\n0.0 0.2 sil -50.5 SIL\n0.2 0.3 hh -12 hello\n\
                    0.3 0.4 ax -3.5\n0.4 0.5 l\n0.5 0.6 ow\n0.6 0.7 sp -1 sp\n0.7 0.9 sil\n.\n";
        let cuts = read(text).expect("reads");
        assert_eq!(cuts.phones.len(), 7);
        assert_eq!(cuts.phones[0].phone, Phone::Pau);
        assert_eq!(words(&cuts), [("hello", 0.2, 0.6)]);
        let e = err("#!MLF!#\n\"a.lab\"\n0 1 aa\n.\n\"b.lab\"\n0 1 aa\n.\n");
        assert!(e.contains("line 5") && e.contains("more than one"), "{e}");
        let e = err("0 100000 aa\n.\n100000 200000 b\n");
        assert!(e.contains("line 3") && e.contains("after the end"), "{e}");
    }

    #[test]
    fn word_score_forms() {
        // word then aux score; score then word then aux score.
        let cuts = read("0 1000000 hh hi -3\n1000000 2000000 ay\n2000000 3000000 b -1 by -2\n")
            .expect("reads");
        assert_eq!(words(&cuts), [("hi", 0.0, 0.2), ("by", 0.2, 0.3)]);
        let e = err("0 1000000 hh hi there\n");
        assert!(e.contains("line 1") && e.contains("fields"), "{e}");
    }

    #[test]
    fn full_context_labels_take_the_centre() {
        assert_eq!(
            centre_phone("x^pau-w+uh=d@1_2/A:0_0_0/B:x-x-x@x-x&x-x#x-x$"),
            "w"
        );
        assert_eq!(centre_phone("pau-w+uh"), "w");
        assert_eq!(centre_phone("w+uh"), "w");
        assert_eq!(centre_phone("ax-h"), "ax-h");
        assert_eq!(centre_phone("++NOISE++"), "++NOISE++");
        assert_eq!(centre_phone("-"), "-");
        assert_eq!(centre_phone("a-+"), "");
        let text = "0 1750000 x^x-pau+w=uh@x_x/A:0_0_0\n\
                    1750000 2400000 x^pau-w+uh=d@1_2/A:0_0_0\n\
                    2400000 2850000 pau^w-uh+d=y@2_1/A:0_0_0\n";
        let cuts = read(text).expect("reads");
        let names: Vec<_> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "w", "uh"]);
        assert!(Htk.sniff(text));
        let e = err("0 100000 a-+b\n");
        assert!(e.contains("line 1") && e.contains("empty centre"), "{e}");
    }

    #[test]
    fn round_trip() {
        let first = read(LAB).expect("reads");
        let mut buf = Vec::new();
        Htk.write(&first, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(text, LAB);
        assert_eq!(read(&text).expect("reads back"), first);
    }

    #[test]
    fn numeric_words_get_a_score() {
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::T, 0.0, 0.1),
                PhoneCut::new(Phone::Uw, 0.1, 0.2),
            ],
            words: vec![WordCut::new("2", 0.0, 0.2)],
            alphabet: Alphabet::Arpabet,
        };
        let mut buf = Vec::new();
        Htk.write(&cuts, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(text, "0 1000000 t 0 2\n1000000 2000000 uw\n");
        assert_eq!(read(&text).expect("reads back"), cuts);
    }

    #[test]
    fn bad_input_names_line_and_problem() {
        assert!(err("").contains("empty"));
        assert!(err("#!MLF!#\n").contains("empty"));
        let e = err("0 1750000 pau\naa\n");
        assert!(e.contains("line 2") && e.contains("no times"), "{e}");
        let e = err("0 1750000 pau\n1750000 2400000\n");
        assert!(e.contains("line 2") && e.contains("truncated"), "{e}");
        let e = err("0 1750000 pau\n1750000 w\n");
        assert!(e.contains("line 2") && e.contains("one time"), "{e}");
        let e = err("0 1750000 pau\n1750000 1e308 w\n");
        assert!(e.contains("line 2") && e.contains("whole number"), "{e}");
        let e = err("0 0.5 pau\n0.5 1e308 w\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("0 0.5 pau\n0.5 inf w\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("0 0.5 pau\n0.5 nan w\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("0 99999999999999999999 pau\n");
        assert!(e.contains("line 1") && e.contains("too large"), "{e}");
        let e = err("0 18446744073709551615 pau\n");
        assert!(e.contains("line 1") && e.contains("longest"), "{e}");
        let e = err("0 1750000 pau\n1700000 2400000 w\n");
        assert!(e.contains("line 2") && e.contains("overlap"), "{e}");
        let e = err("1750000 2400000 w\n0 1750000 pau\n");
        assert!(e.contains("line 2") && e.contains("order"), "{e}");
        let e = err("-10 1750000 pau\n");
        assert!(e.contains("line 1") && e.contains("negative"), "{e}");
        let e = err("#\n0.175 100 pau\n");
        assert!(e.contains("line 1") && e.contains("festival"), "{e}");
        let e = err("0 1 a\n///\n0 1 b\n");
        assert!(e.contains("line 2") && e.contains("alternative"), "{e}");
        let e = err("\u{7f}\u{3}\u{fffd}\n");
        assert!(e.contains("line 1"), "{e}");
        let e = err("0 1750000 qq\n");
        assert!(e.contains("line 1") && e.contains("qq"), "{e}");
    }
}
