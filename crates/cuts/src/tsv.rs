//! Plain tables of cuts: `start<TAB>end<TAB>phone`, one phone a line, times in seconds.
//!
//! Reading:
//!
//! - Fields may be separated by any whitespace (tabs or spaces).
//! - A header `start end phone` may stand first (case-insensitive; `phones`, `phoneme` and
//!   `label` are taken for `phone` too).
//! - Lines whose first non-blank character is `#` are comments; blank lines are skipped.
//! - After a blank line (or at the very start), a header `start end word` (or `words`) switches
//!   to word rows: `start end word`, where the word is the rest of the line and may hold spaces.
//!   A header anywhere else is an error.
//! - A phone row has exactly three fields. Errors name the line.
//!
//! Writing gives the header `start\tend\tphone`, then one row per phone, in lower-case ARPAbet
//! with `pau` for silence, times with at most 6 decimals (trailing zeros dropped); then, when
//! there are words, a blank line, the header `start\tend\tword` and one row per word (tabs and
//! line breaks inside a word become spaces; empty words are left out). A file read, written and
//! read again gives the same cuts; other cuts come back within a microsecond.

use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Cuts, Error};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// Tab-separated `start end phone` tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tsv;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    Phones,
    Words,
}

/// The section a header line starts, if it is one.
fn header(fields: &[&str]) -> Option<Section> {
    let [start, end, label] = fields else {
        return None;
    };
    if !start.eq_ignore_ascii_case("start") || !end.eq_ignore_ascii_case("end") {
        return None;
    }
    let label = label.to_ascii_lowercase();
    match label.as_str() {
        "phone" | "phones" | "phoneme" | "label" => Some(Section::Phones),
        "word" | "words" => Some(Section::Words),
        _ => None,
    }
}

fn shorten(s: &str) -> String {
    let mut out: String = s.chars().take(32).collect();
    if out.len() < s.len() {
        out.push('…');
    }
    out
}

/// A time field, named in errors (shortened, for binary junk on one long line).
fn time(field: &str, what: &str, line: usize) -> Result<f64, Error> {
    number(field, what, line).map_err(|e| {
        let short = shorten(field);
        if short.len() < field.len() {
            Error::parse(line, format!("{what} '{short}' is not a number"))
        } else {
            e
        }
    })
}

/// Splits off the first whitespace-separated field.
fn split_field(s: &str) -> (&str, &str) {
    let s = s.trim_start();
    match s.find(char::is_whitespace) {
        Some(i) => (&s[..i], s[i..].trim_start()),
        None => (s, ""),
    }
}

impl CutReader for Tsv {
    fn name(&self) -> &'static str {
        "tsv"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["tsv"]
    }

    fn sniff(&self, text: &str) -> bool {
        let Some(first) = text
            .trim_start_matches('\u{feff}')
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
        else {
            return false;
        };
        let fields: Vec<&str> = first.split_whitespace().collect();
        if header(&fields).is_some() {
            return true;
        }
        let tabbed: Vec<&str> = first.split('\t').map(str::trim).collect();
        matches!(tabbed.as_slice(), [s, e, label]
            if s.parse::<f64>().is_ok() && e.parse::<f64>().is_ok()
                && (s.contains('.') || e.contains('.')) && !label.is_empty())
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(Error::parse(1, "empty input: no cuts in the table"));
        }
        let mut raw = RawCuts::default();
        let mut section = Section::Phones;
        let mut section_start = true;
        for (n, l) in text.lines().enumerate() {
            let line = n + 1;
            let l = l.trim();
            if l.is_empty() {
                section_start = true;
                continue;
            }
            if l.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = l.split_whitespace().take(4).collect();
            if let Some(s) = header(&fields) {
                if !section_start {
                    return Err(Error::parse(
                        line,
                        "a header line ('start end phone' or 'start end word') must come first or \
                         after a blank line",
                    ));
                }
                section = s;
                section_start = false;
                continue;
            }
            section_start = false;
            let what = match section {
                Section::Phones => "phone",
                Section::Words => "word",
            };
            let (start, rest) = split_field(l);
            let (end, label) = split_field(rest);
            let count = fields.len();
            if label.is_empty() || (section == Section::Phones && count > 3) {
                let found = if count > 3 {
                    "more than 3".to_string()
                } else {
                    count.to_string()
                };
                return Err(Error::parse(
                    line,
                    format!(
                        "expected 3 fields (start, end, {what}), found {found}: '{}'",
                        shorten(l)
                    ),
                ));
            }
            let start = time(start, "start time", line)?;
            let end = time(end, "end time", line)?;
            let span = LabelSpan {
                label: label.to_string(),
                start,
                end,
                line,
            };
            match section {
                Section::Phones => raw.phones.push(span),
                Section::Words => raw.words.push(span),
            }
        }
        crate::transcript::check_word_spans(&raw.words)?;
        Ok(raw)
    }
}

/// A time with at most 6 decimals, trailing zeros dropped.
fn fmt_time(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" | "" => "0".to_string(),
        s => s.to_string(),
    }
}

impl CutWriter for Tsv {
    fn name(&self) -> &'static str {
        "tsv"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn std::io::Write) -> Result<(), Error> {
        cuts.validate()?;
        let mut s = String::from("start\tend\tphone\n");
        for c in &cuts.phones {
            s += &format!(
                "{}\t{}\t{}\n",
                fmt_time(c.start),
                fmt_time(c.end),
                c.phone.name()
            );
        }
        let words: Vec<(f64, f64, String)> = cuts
            .words
            .iter()
            .map(|w| {
                let text = w.word.split_whitespace().collect::<Vec<_>>().join(" ");
                (w.start, w.end, text)
            })
            .filter(|(_, _, text)| !text.is_empty())
            .collect();
        if !words.is_empty() {
            s += "\nstart\tend\tword\n";
            for (start, end, text) in words {
                s += &format!("{}\t{}\t{text}\n", fmt_time(start), fmt_time(end));
            }
        }
        out.write_all(s.as_bytes())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::{Phone, PhoneCut, WordCut};

    const SAMPLE: &str = "# from an aligner\nstart\tend\tphone\n0\t0.22\tpau\n0.22  0.3 w\n0.3\t0.35\tuh1\n\n0.35\t0.39\td\n\nSTART END WORD\n# words now\n0.22\t0.39\twould\n0.39 0.5 new  york\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Tsv, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    fn write(cuts: &Cuts) -> String {
        let mut out = Vec::new();
        Tsv.write(cuts, &mut out).expect("writes");
        String::from_utf8(out).expect("utf-8")
    }

    #[test]
    fn reads_phones_then_words() {
        assert!(Tsv.sniff(SAMPLE));
        let cuts = read(SAMPLE).expect("reads");
        let names: Vec<&str> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "w", "uh", "d"]);
        assert_eq!(
            cuts.words,
            [
                WordCut::new("would", 0.22, 0.39),
                WordCut::new("new  york", 0.39, 0.5)
            ]
        );
        // No header at all.
        let cuts = read("0.0\t0.5\tm\n0.5\t1.0\tiy\n").expect("reads");
        assert_eq!(cuts.phones[1], PhoneCut::new(Phone::Iy, 0.5, 1.0));
        assert!(Tsv.sniff("0.0\t0.5\tm\n"));
        assert!(!Tsv.sniff("0 2200000 sil\n"), "HTK");
        assert!(!Tsv.sniff("    0.21 125 pau\n"), "Festival");
        assert!(!Tsv.sniff(""));
    }

    #[test]
    fn round_trip() {
        let first = read(SAMPLE).expect("reads");
        let text = write(&first);
        assert!(
            text.starts_with("start\tend\tphone\n0\t0.22\tpau\n0.22\t0.3\tw\n"),
            "{text}"
        );
        assert!(
            text.contains("\n\nstart\tend\tword\n0.22\t0.39\twould\n0.39\t0.5\tnew york\n"),
            "{text}"
        );
        let again = read(&text).expect("reads");
        assert_eq!(read(&write(&again)).expect("reads"), again);
        assert_eq!(again.phones, first.phones);
        // Other cuts come back within a microsecond.
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::Pau, 0.0, 0.1234567891),
                PhoneCut::new(Phone::Aa, 0.1234567891, 604799.9999994),
            ],
            words: vec![WordCut::new("a\tb\nc", 0.1234567891, 1.0)],
            alphabet: xsheet_core::Alphabet::Arpabet,
        };
        let back = read(&write(&cuts)).expect("reads");
        for (a, b) in back.phones.iter().zip(&cuts.phones) {
            assert_eq!(a.phone, b.phone);
            assert!((a.start - b.start).abs() <= 1e-6 && (a.end - b.end).abs() <= 1e-6);
        }
        assert_eq!(back.words[0].word, "a b c");
        assert_eq!(
            read(&write(&Cuts::default())).map(|c| c.phones.len()).ok(),
            Some(0)
        );
    }

    #[test]
    fn times_are_trimmed() {
        assert_eq!(fmt_time(0.0), "0");
        assert_eq!(fmt_time(-0.0), "0");
        assert_eq!(fmt_time(1.5), "1.5");
        assert_eq!(fmt_time(0.1234567), "0.123457");
        assert_eq!(fmt_time(2.0000001), "2");
        assert_eq!(fmt_time(10.0), "10");
    }

    #[test]
    fn bad_input_is_named() {
        assert!(err("").contains("empty input"));
        assert!(err("\n\n  \n").contains("empty input"));
        let e = err("start end phone\n0 0.2 aa\n0.2 0.4\n");
        assert_eq!(
            e,
            "line 3: expected 3 fields (start, end, phone), found 2: '0.2 0.4'"
        );
        let e = err("0 0.2 aa bb\n");
        assert!(
            e.starts_with("line 1: expected 3 fields") && e.contains("more than 3"),
            "{e}"
        );
        let e = err("0 x aa\n");
        assert_eq!(e, "line 1: end time 'x' is not a number");
        let e = err("0 1e308 aa\n");
        assert!(e.starts_with("line 1:") && e.contains("longest"), "{e}");
        let e = err("0 1e999 aa\n");
        assert!(e.starts_with("line 1:") && e.contains("not finite"), "{e}");
        let e = err("0 0.1 aa\ninf 0.2 aa\n");
        assert!(e.starts_with("line 2:") && e.contains("not finite"), "{e}");
        let e = err("NaN 0.2 aa\n");
        assert!(e.starts_with("line 1:") && e.contains("not finite"), "{e}");
        let e = err("0 0.2 zz\n");
        assert!(e.starts_with("line 1: unknown ARPAbet phone 'zz'"), "{e}");
        let e = err("0 0.2 aa\nstart end word\n0 0.2 hi\n");
        assert!(e.starts_with("line 2: a header line"), "{e}");
        let junk = "\u{1}\u{2}\u{3}".repeat(100);
        let e = err(&format!("{junk} 1 a\n"));
        assert!(e.starts_with("line 1: start time") && e.len() < 200, "{e}");
        // Truncated mid-row.
        let e = err("0\t0.22\tpau\n0.22\t0.3");
        assert!(e.starts_with("line 2: expected 3 fields"), "{e}");
    }

    #[test]
    fn overlapping_and_unsorted_are_named() {
        let e = err("0 0.5 aa\n0.4 0.6 b\n");
        assert!(e.starts_with("line 2:") && e.contains("overlap"), "{e}");
        let e = err("0.5 0.6 aa\n\n# x\n0 0.1 b\n");
        assert!(
            e.starts_with("line 4:") && e.contains("out of order"),
            "{e}"
        );
        let e = err("0.5 0.2 aa\n");
        assert!(
            e.starts_with("line 1:") && e.contains("before it starts"),
            "{e}"
        );
        let e = err("-1 0.2 aa\n");
        assert!(e.starts_with("line 1:") && e.contains("negative"), "{e}");
        let e = err("0 1 aa\n\nstart end word\n0 0.6 a\n0.5 1 b\n");
        assert!(
            e.starts_with("line 5: word 'b'") && e.contains("overlap"),
            "{e}"
        );
    }
}
