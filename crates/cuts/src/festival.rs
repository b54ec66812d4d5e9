//! Festival's label files: `.segs` and `.words` (xwaves label format), and the end-time-only
//! listing of the thesis (section 5.1).
//!
//! Festival's `(utt.save.segs utt "f.segs")` writes an xwaves header ending in a line `#`, then one
//! `end colour label` line per phone:
//!
//! ```text
//! #
//! 0.1750 100 pau
//! 0.2400 100 w
//! ```
//!
//! The thesis lists the same timings as bare `end label` pairs, several to a line, after an
//! optional `#`:
//!
//! ```text
//! # 0.2200 pau 0.2771 w 0.3367 uh 0.3893 d
//! ```
//!
//! - Everything up to the first line that starts with `#` is header and is skipped (xwaves writes
//!   `signal`, `nfields`, `separator` lines there). Without such a line the whole file is labels.
//! - The form is decided once per file by the first label line: three fields of which the first
//!   two are numbers is the xwaves form, and then every line must be one; otherwise the file is
//!   `end label` pairs, read as one stream (a pair may not be split by a line break in the
//!   thesis, but nothing breaks if it is). In the xwaves form, fields after a `;` are ignored.
//! - Only end times are given. A label starts where the one before it ends, the first at 0, so the
//!   ends must not decrease.
//! - The labels are whatever phone set the voice uses; `voice_cmu_us_slt_arctic_hts` and the other
//!   US voices use the radio set, ARPAbet in lower case with `pau` and `ax`. The alphabet is
//!   detected.
//!
//! **Words.** `(utt.save.words utt "f.words")` writes the same shape with words for labels, and
//! nothing in the text says which a file is. The reader always returns the spans in
//! [`RawCuts::phones`]; a caller reading a words file calls [`CutReader::read`] and takes the
//! spans as words. Since a words file has no pauses, each word starts where the word before it
//! ends, taking in the pause before it; [`snap_word_starts`] moves the starts past those pauses
//! once the phones are known.
//!
//! **Writing.** [`Festival`] writes the `.segs` form with the header `#` and four decimals, as
//! Festival does. The form has no gaps, so a gap between phones (or before the first) is written
//! as a `pau`. [`write_words`] writes a `.words` file.

use std::io::Write;

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Cuts, Error, Location, PhoneCut, WordCut, TIME_EPSILON};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// Festival's `.segs` / `.words` format.
#[derive(Debug, Clone, Copy, Default)]
pub struct Festival;

fn is_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

/// `(end, label, line)` triples in file order, before times are checked.
fn entries(text: &str) -> Result<Vec<(&str, &str, usize)>, Error> {
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .collect();
    // The header, if any, ends at the first line that starts with '#'; what follows the '#' on
    // that line is already labels.
    let body: Vec<(usize, &str)> = match lines.iter().position(|(_, l)| l.starts_with('#')) {
        Some(h) => {
            let mut body = Vec::with_capacity(lines.len() - h);
            let (n, first) = lines[h];
            body.push((n, first.get(1..).unwrap_or("")));
            body.extend_from_slice(&lines[h + 1..]);
            body
        }
        None => lines,
    };
    let first = body
        .iter()
        .map(|&(n, l)| (n, tokens(l)))
        .find(|(_, t)| !t.is_empty());
    let Some((_, first)) = first else {
        return Err(Error::parse(
            1,
            "no labels: the file is empty (or holds only a header)",
        ));
    };
    let xwaves = first.len() >= 3 && is_number(first[0]) && is_number(first[1]) && {
        first.len() == 3 || first[3].starts_with(';')
    };
    let mut out = Vec::new();
    if xwaves {
        for &(n, l) in &body {
            let fields = tokens(l);
            match fields.as_slice() {
                [] => {}
                [end, colour, label, rest @ ..] if rest.is_empty() || rest[0].starts_with(';') => {
                    if !is_number(colour) {
                        return Err(Error::parse(
                            n,
                            format!(
                                "expected 'end colour label': colour '{colour}' is not a number"
                            ),
                        ));
                    }
                    out.push((*end, *label, n));
                }
                _ => {
                    return Err(Error::parse(
                        n,
                        format!(
                            "expected 'end colour label', found {} field{}{}",
                            fields.len(),
                            if fields.len() == 1 { "" } else { "s" },
                            if fields.len() < 3 {
                                " (truncated line?)"
                            } else {
                                ""
                            }
                        ),
                    ))
                }
            }
        }
    } else {
        let mut pending: Option<(&str, usize)> = None;
        for &(n, l) in &body {
            for token in l.split_whitespace() {
                match pending.take() {
                    None => pending = Some((token, n)),
                    Some((end, m)) => out.push((end, token, m)),
                }
            }
        }
        if let Some((end, n)) = pending {
            return Err(Error::parse(
                n,
                format!("end time '{end}' has no label after it (truncated file?)"),
            ));
        }
    }
    Ok(out)
}

fn tokens(s: &str) -> Vec<&str> {
    s.split_whitespace().collect()
}

fn read_spans(text: &str) -> Result<Vec<LabelSpan>, Error> {
    let mut start = 0.0f64;
    let mut spans = Vec::new();
    for (end, label, line) in entries(text)? {
        if !is_number(end) {
            return Err(Error::parse(
                line,
                format!("expected an end time, found '{end}'"),
            ));
        }
        let end = number(end, "end time", line)?;
        if end < 0.0 {
            return Err(Error::InvalidCuts {
                at: Location::line(line),
                message: format!("negative end time {end} of '{label}'"),
            });
        }
        if end + TIME_EPSILON < start {
            return Err(Error::InvalidCuts {
                at: Location::line(line),
                message: format!(
                    "end time {end} of '{label}' is before the end before it ({start}): lines out of order"
                ),
            });
        }
        check_span(start, end, || Location::line(line))?;
        spans.push(LabelSpan {
            label: label.to_string(),
            start,
            end,
            line,
        });
        start = end;
    }
    Ok(spans)
}

impl CutReader for Festival {
    fn name(&self) -> &'static str {
        "festival"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["segs", "words"]
    }

    /// A header line `#` followed by labels that read, or `end label` pairs with decimal times.
    /// An xwaves colour is a whole number, which tells `end colour label` from the `start end
    /// label` of HTK or TIMIT files in seconds.
    fn sniff(&self, text: &str) -> bool {
        let has_hash = text.lines().any(|l| l.trim_start().starts_with('#'));
        let mut tokens = text.split_whitespace().filter(|t| *t != "#");
        let first_is_decimal = tokens
            .next()
            .is_some_and(|t| t.contains('.') && is_number(t));
        let second_is_decimal = tokens.next().is_some_and(|t| t.contains('.'));
        (has_hash || first_is_decimal) && !second_is_decimal && read_spans(text).is_ok()
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        Ok(RawCuts {
            phones: read_spans(text)?,
            words: Vec::new(),
            alphabet: None,
            word_marks: Vec::new(),
        })
    }
}

fn check_label(kind: &str, index: usize, label: &str) -> Result<(), Error> {
    if label.is_empty() || label.chars().any(char::is_whitespace) {
        return Err(Error::InvalidCuts {
            at: Location::default(),
            message: format!(
                "{kind} {} '{label}' is empty or holds white space, which a Festival label cannot",
                index + 1
            ),
        });
    }
    Ok(())
}

impl CutWriter for Festival {
    fn name(&self) -> &'static str {
        "festival"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn Write) -> Result<(), Error> {
        cuts.validate()?;
        writeln!(out, "#")?;
        let mut at = 0.0f64;
        for cut in &cuts.phones {
            if cut.start > at + TIME_EPSILON {
                writeln!(out, "{:.4} 100 pau", cut.start)?;
            }
            writeln!(out, "{:.4} 100 {}", cut.end, cut.phone.name())?;
            at = cut.end;
        }
        Ok(())
    }
}

/// Writes words as a Festival `.words` file (`end 100 word`, after a header `#`). Word starts
/// are not written: the form has none.
pub fn write_words(words: &[WordCut], out: &mut dyn Write) -> Result<(), Error> {
    writeln!(out, "#")?;
    let mut last = 0.0f64;
    for (i, w) in words.iter().enumerate() {
        check_span(w.start, w.end, Location::default)?;
        check_label("word", i, &w.word)?;
        if w.end + TIME_EPSILON < last {
            return Err(Error::InvalidCuts {
                at: Location::default(),
                message: format!("word {} '{}' ends before the word before it", i + 1, w.word),
            });
        }
        last = w.end;
        writeln!(out, "{:.4} 100 {}", w.end, w.word)?;
    }
    Ok(())
}

/// Moves each word's start past the pauses at its beginning, so that a word read from an
/// end-time-only `.words` file starts at its first phone instead of at the end of the word before
/// it. A word made only of pauses is left as it is.
pub fn snap_word_starts(words: &mut [WordCut], phones: &[PhoneCut]) {
    for w in words.iter_mut() {
        let first = phones.iter().find(|p| {
            !p.phone.is_pause()
                && p.end > w.start + TIME_EPSILON
                && p.start + TIME_EPSILON >= w.start
                && p.start < w.end - TIME_EPSILON
        });
        if let Some(p) = first {
            w.start = p.start;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::{Alphabet, Phone};

    /// Festival's own output for "I love you" with voice_cmu_us_slt_arctic_hts.
    const SEGS: &str = "#\n0.1750 100 pau\n0.2600 100 ay\n0.3350 100 l\n0.4250 100 ah\n\
                        0.4950 100 v\n0.6100 100 y\n0.7850 100 uw\n0.9700 100 pau\n";
    const WORDS: &str = "#\n0.2600 100 I\n0.4950 100 love\n0.7850 100 you\n";

    /// The thesis's section 5.1 listing, with its OCR errors (`1`, `av`) corrected.
    const THESIS: &str = "# 0.2200 pau 0.2771 w 0.3367 uh 0.3893 d 0.4396 y 0.5658 uw 0.6372 l \
        0.7608 ay 0.8181 k 0.8963 t 0.9473 ax 1.0875 s 1.2219 iy 1.2590 ax 1.3473 m 1.4645 uw\n\n\
        1.5144 v 1.5993 iy 1.6576 w 1.7010 ax 1.7339 dh 1.8064 m 2.0172 iy 2.4660 pau\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Festival, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn reads_festival_segs() {
        let cuts = read(SEGS).expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::Arpabet);
        assert_eq!(cuts.phones.len(), 8);
        assert_eq!(cuts.phones[0].start, 0.0);
        assert_eq!(cuts.phones[1].phone, Phone::Ay);
        assert_eq!((cuts.phones[1].start, cuts.phones[1].end), (0.175, 0.26));
    }

    #[test]
    fn reads_the_thesis_listing() {
        let cuts = read(THESIS).expect("reads");
        assert_eq!(cuts.phones.len(), 24);
        assert_eq!(cuts.phones[6].phone, Phone::L);
        assert_eq!(cuts.phones[7].phone, Phone::Ay);
        assert_eq!(cuts.phones[23].end, 2.466);
        assert!((cuts.phones[23].duration() - 0.4488).abs() < 1e-9);
        // The same without the '#', and with one pair a line.
        let plain: String = THESIS
            .trim_start_matches('#')
            .split_whitespace()
            .collect::<Vec<_>>()
            .chunks(2)
            .map(|p| p.join(" ") + "\n")
            .collect();
        assert_eq!(read(&plain).expect("reads"), cuts);
        // The thesis's word file.
        let raw = Festival
            .read(
                "#\n0.3893 Would\n0.5658 you\n0.8181 like\n",
                &ReadOptions::default(),
            )
            .expect("reads");
        assert_eq!(raw.phones[2].label, "like");
        assert_eq!((raw.phones[2].start, raw.phones[2].end), (0.5658, 0.8181));
    }

    #[test]
    fn header_lines_are_skipped() {
        let text = "signal a\ntype 0\ncolor 121\nnfields 1\n#\n0.1750 125 pau ; extra\n";
        let cuts = read(text).expect("reads");
        assert_eq!(cuts.phones.len(), 1);
        assert_eq!(cuts.phones[0].end, 0.175);
    }

    #[test]
    fn round_trip_is_byte_exact() {
        let first = read(SEGS).expect("reads");
        let mut buf = Vec::new();
        Festival.write(&first, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(text, SEGS);
        assert_eq!(read(&text).expect("reads back"), first);
        let first = read(THESIS).expect("reads");
        let mut buf = Vec::new();
        Festival.write(&first, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(read(&text).expect("reads back"), first);
    }

    #[test]
    fn gaps_become_pauses() {
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::Aa, 0.1, 0.2),
                PhoneCut::new(Phone::B, 0.3, 0.4),
            ],
            ..Cuts::default()
        };
        let mut buf = Vec::new();
        Festival.write(&cuts, &mut buf).expect("writes");
        assert_eq!(
            String::from_utf8(buf).expect("utf8"),
            "#\n0.1000 100 pau\n0.2000 100 aa\n0.3000 100 pau\n0.4000 100 b\n"
        );
    }

    #[test]
    fn words_round_trip_and_snap() {
        let phones = read(SEGS).expect("reads").phones;
        let raw = Festival
            .read(WORDS, &ReadOptions::default())
            .expect("reads");
        let mut words: Vec<WordCut> = raw
            .phones
            .iter()
            .map(|s| WordCut::new(s.label.clone(), s.start, s.end))
            .collect();
        assert_eq!(words[0].start, 0.0);
        snap_word_starts(&mut words, &phones);
        assert_eq!(
            words.iter().map(|w| (w.start, w.end)).collect::<Vec<_>>(),
            [(0.175, 0.26), (0.26, 0.495), (0.495, 0.785)]
        );
        let mut buf = Vec::new();
        write_words(&words, &mut buf).expect("writes");
        assert_eq!(String::from_utf8(buf).expect("utf8"), WORDS);
    }

    #[test]
    fn bad_input_names_line_and_problem() {
        assert!(err("").contains("empty"));
        assert!(err("#\n").contains("empty"));
        assert!(err("nfields 1\n#\n\n").contains("empty"));
        let e = err("#\n0.1750 100 pau\n0.2600 100\n");
        assert!(e.contains("line 3") && e.contains("truncated"), "{e}");
        let e = err("#\n0.1750 100 pau\n0.2600 x ay\n");
        assert!(e.contains("line 3") && e.contains("colour"), "{e}");
        let e = err("#\n0.1750 100 pau\n0.2600 100 ay extra\n");
        assert!(e.contains("line 3") && e.contains("4 fields"), "{e}");
        let e = err("# 0.22 pau 0.27\n");
        assert!(e.contains("line 1") && e.contains("no label"), "{e}");
        let e = err("# 0.22 pau\nw 0.3\n");
        assert!(
            e.contains("line 2") && e.contains("expected an end time"),
            "{e}"
        );
        let e = err("#\n0.1750 100 pau\n1e308 100 ay\n");
        assert!(e.contains("line 3") && e.contains("longest"), "{e}");
        let e = err("#\n0.1750 100 pau\ninf 100 ay\n");
        assert!(e.contains("line 3") && e.contains("finite"), "{e}");
        let e = err("#\n0.1750 100 pau\nnan 100 ay\n");
        assert!(e.contains("line 3") && e.contains("finite"), "{e}");
        let e = err("#\n0.1750 100 pau\n99999999999999999999 100 ay\n");
        assert!(e.contains("line 3") && e.contains("longest"), "{e}");
        let e = err("#\n0.5 100 pau\n0.2 100 ay\n");
        assert!(e.contains("line 3") && e.contains("out of order"), "{e}");
        let e = err("#\n-0.5 100 pau\n");
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        let e = err("#\n0.5 100 qq\n");
        assert!(e.contains("line 2") && e.contains("qq"), "{e}");
        let e = err("\u{1}\u{2} \u{fffd}\n");
        assert!(e.contains("line 1"), "{e}");
    }
}
