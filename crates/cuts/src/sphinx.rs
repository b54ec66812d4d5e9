//! CMU Sphinx segmentations, as `pocketsphinx_continuous -time yes` prints them (0.8 and
//! 5prealpha): one `label start end [confidence]` line per segment.
//!
//! ```text
//! <s> 0.000 0.140 1.000000
//! the(2) 0.150 0.300 0.987000
//! <sil> 0.310 0.440 1.000000
//! ```
//!
//! - **The end is corrected.** pocketsphinx prints a segment's last frame, `ef / frate`, which is
//!   the *start* of its last 10 ms frame. The segment really ends one frame later, so the reader
//!   adds 0.01 s to every printed end (and the writer takes it off again). Without it every segment
//!   would end 10 ms before the next one starts.
//! - Alternate-pronunciation markers (`the(2)`) are removed. `<s>`, `</s>`, `<sil>`, `SIL`,
//!   `++NOISE++`, `[NOISE]` and the like are fillers.
//! - Lines that carry no segment are skipped: pocketsphinx's log (`INFO: ...`, `ERROR: ...`), the
//!   hypothesis line (`000000000: would you like` in 0.8, the bare words in 5prealpha) and its
//!   prompts (`READY....`). A line whose second field is a time must be a whole segment, or it is an
//!   error; a file with no segment at all is an error.
//! - **Phones or words.** When every label that is not a filler is an ARPAbet phone (allphone
//!   mode, `-allphone`), the segments are phones, fillers being pauses. Otherwise the file is a word
//!   segmentation: the words go to [`RawCuts::words`], fillers are dropped, and there are no phones
//!   (a caller needs phones from elsewhere, or uses the words with them).
//!
//! **Writing.** [`Sphinx`] writes `LABEL start end 1.000000` with three decimals: phones in upper
//! case as allphone mode does, pauses as `SIL`, and ends 0.01 s early as pocketsphinx prints them.
//! When the cuts hold words and no phones it writes the words ([`write_words`]), with `<s>` and
//! `<sil>` in the gaps.

use std::io::Write;

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::{lookup, LabelSpan, Mapped};
use xsheet_core::{Alphabet, Cuts, Error, Location, Phone, WordCut, TIME_EPSILON};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// The pocketsphinx `-time yes` segmentation format.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sphinx;

/// pocketsphinx's frame length, in seconds (`-frate 100`).
pub const FRAME: f64 = 0.01;

fn is_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

/// Removes an alternate-pronunciation marker: `the(2)` → `the`.
pub fn strip_alternate(label: &str) -> &str {
    let mut label = label;
    // Repeated markers (`the(2)(3)`) are stripped too, so that what is written reads back.
    while let Some(open) = label.rfind('(') {
        let inner = &label[open + 1..];
        if open > 0
            && inner.len() > 1
            && inner.ends_with(')')
            && inner[..inner.len() - 1].bytes().all(|b| b.is_ascii_digit())
        {
            label = &label[..open];
        } else {
            break;
        }
    }
    label
}

fn is_filler(label: &str) -> bool {
    matches!(
        lookup(Alphabet::Arpabet, label),
        Some(Mapped::Phones([Phone::Pau]))
    )
}

/// Rounds to a microsecond, so that adding the frame gives `0.15`, not `0.15000000000000002`.
/// Times too large to be real are left as they are, for the range check to report.
fn micro(t: f64) -> f64 {
    if t.abs() < 1e12 {
        (t * 1e6).round() / 1e6
    } else {
        t
    }
}

/// A line that is pocketsphinx's log, prompt or hypothesis, not a segment.
fn is_chatter(fields: &[&str]) -> bool {
    match fields {
        [] => true,
        [first, ..] if first.ends_with(':') => true,
        [_, second, ..] => !is_number(second),
        [_] => true,
    }
}

fn segments(text: &str) -> Result<Vec<LabelSpan>, Error> {
    let mut out: Vec<LabelSpan> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let fields: Vec<&str> = raw.split_whitespace().collect();
        if is_chatter(&fields) {
            continue;
        }
        let (label, start, end) =
            match fields.as_slice() {
                [label, start, end] => (*label, *start, *end),
                [label, start, end, confidence] => {
                    number(confidence, "confidence", line)?;
                    (*label, *start, *end)
                }
                [_, _] => return Err(Error::parse(
                    line,
                    "expected 'label start end [confidence]': the end is missing (truncated line?)",
                )),
                _ => {
                    return Err(Error::parse(
                        line,
                        format!(
                            "expected 'label start end [confidence]', found {} fields",
                            fields.len()
                        ),
                    ))
                }
            };
        let label = strip_alternate(label);
        if label.is_empty() || label.parse::<f64>().is_ok() {
            return Err(Error::parse(
                line,
                format!("the label '{label}' is a number: is the word or phone missing?"),
            ));
        }
        let start = micro(number(start, "start", line)?);
        let printed = number(end, "end", line)?;
        let end = micro(printed + FRAME);
        check_span(start, end, || Location::line(line))?;
        out.push(LabelSpan {
            label: label.to_string(),
            start,
            end,
            line,
        });
    }
    if out.is_empty() {
        return Err(Error::parse(
            1,
            "no 'label start end' segments (is this pocketsphinx output with -time yes?)",
        ));
    }
    Ok(out)
}

impl CutReader for Sphinx {
    fn name(&self) -> &'static str {
        "sphinx"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["sphinx"]
    }

    /// Segments whose times have decimals, opening with a sentence or silence marker or carrying a
    /// confidence.
    fn sniff(&self, text: &str) -> bool {
        let Ok(segs) = segments(text) else {
            return false;
        };
        let lines: Vec<Vec<&str>> = text
            .lines()
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .filter(|f| !is_chatter(f))
            .collect();
        let decimals = lines.iter().all(|f| {
            f.get(1).is_some_and(|t| t.contains('.')) && f.get(2).is_some_and(|t| t.contains('.'))
        });
        let marker = segs
            .first()
            .is_some_and(|s| matches!(s.label.as_str(), "<s>" | "<sil>" | "SIL" | "sil"));
        let confidence = lines.iter().all(|f| f.len() == 4);
        decimals && (marker || confidence) && segs.first().is_some_and(|s| !is_number(&s.label))
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        let segs = segments(text)?;
        let phones = segs
            .iter()
            .all(|s| is_filler(&s.label) || Phone::from_arpabet(&s.label).is_some());
        if phones {
            return Ok(RawCuts {
                phones: segs,
                words: Vec::new(),
                alphabet: Some(Alphabet::Arpabet),
                word_marks: Vec::new(),
            });
        }
        let words: Vec<LabelSpan> = segs.into_iter().filter(|s| !is_filler(&s.label)).collect();
        let mut last_end = 0.0f64;
        for w in &words {
            if w.start + TIME_EPSILON < last_end {
                return Err(Error::InvalidCuts {
                    at: Location::line(w.line),
                    message: format!(
                        "word '{}' starts at {} s, before the word before it ends ({last_end} s): segments overlap or are out of order",
                        w.label, w.start
                    ),
                });
            }
            last_end = last_end.max(w.end);
        }
        Ok(RawCuts {
            phones: Vec::new(),
            words,
            alphabet: None,
            word_marks: Vec::new(),
        })
    }
}

fn write_segment(out: &mut dyn Write, label: &str, start: f64, end: f64) -> Result<(), Error> {
    writeln!(out, "{label} {start:.3} {:.3} 1.000000", end - FRAME)?;
    Ok(())
}

impl CutWriter for Sphinx {
    fn name(&self) -> &'static str {
        "sphinx"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn Write) -> Result<(), Error> {
        cuts.validate()?;
        if cuts.phones.is_empty() && !cuts.words.is_empty() {
            return write_words(&cuts.words, out);
        }
        for cut in &cuts.phones {
            let label = if cut.phone.is_pause() {
                "SIL".to_string()
            } else {
                cut.phone.name().to_ascii_uppercase()
            };
            write_segment(out, &label, cut.start, cut.end)?;
        }
        Ok(())
    }
}

/// Writes words as a pocketsphinx word segmentation: `<s>` before the first word when it does not
/// start at 0, `<sil>` in the gaps between words.
pub fn write_words(words: &[WordCut], out: &mut dyn Write) -> Result<(), Error> {
    let mut at = 0.0f64;
    for (i, w) in words.iter().enumerate() {
        check_span(w.start, w.end, Location::default)?;
        if w.word.is_empty() || w.word.chars().any(char::is_whitespace) || is_number(&w.word) {
            return Err(Error::InvalidCuts {
                at: Location::default(),
                message: format!(
                    "word {} '{}' is empty, a number or holds white space, which a Sphinx segment cannot",
                    i + 1,
                    w.word
                ),
            });
        }
        if w.start + TIME_EPSILON < at {
            return Err(Error::InvalidCuts {
                at: Location::default(),
                message: format!(
                    "word {} '{}' starts before the word before it ends",
                    i + 1,
                    w.word
                ),
            });
        }
        if w.start > at + TIME_EPSILON {
            write_segment(out, if i == 0 { "<s>" } else { "<sil>" }, at, w.start)?;
        }
        write_segment(out, &w.word, w.start, w.end)?;
        at = w.end;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::PhoneCut;

    const WORDS: &str = "INFO: cmd_ln.c(702): Parsing command line:\n\
        INFO: continuous.c(307): pocketsphinx_continuous COMPILED ON: Jan 1 2016\n\
        <s> 0.000 0.160 1.000000\n\
        would 0.170 0.320 0.992\n\
        you(2) 0.330 0.440 0.981\n\
        ++NOISE++ 0.450 0.500 1.000000\n\
        like 0.510 0.730 0.975\n\
        [NOISE] 0.740 0.800 1.000000\n\
        </s> 0.810 0.960 1.000000\n\
        would you like\n\
        INFO: ngram_search.c(874): bestpath 0.00 CPU 0.000 xRT\n";

    const PHONES: &str = "SIL 0.000 0.160 1.000000\nW 0.170 0.230 0.5\nUH 0.240 0.280 0.5\n\
                          D 0.290 0.330 0.5\nSIL 0.340 0.500 1.000000\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Sphinx, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn word_segmentation_goes_to_words() {
        let cuts = read(WORDS).expect("reads");
        assert!(cuts.phones.is_empty());
        let words: Vec<_> = cuts
            .words
            .iter()
            .map(|w| (w.word.as_str(), w.start, w.end))
            .collect();
        // Ends are a frame later than printed.
        assert_eq!(
            words,
            [
                ("would", 0.17, 0.33),
                ("you", 0.33, 0.45),
                ("like", 0.51, 0.74)
            ]
        );
        assert!(Sphinx.sniff(WORDS));
    }

    #[test]
    fn a_missing_label_is_named() {
        let e = err("<s> 0.000 0.165 1.0\n 0.175 0.250 1.000000\n");
        assert!(e.contains("line 2") && e.contains("is a number"), "{e}");
    }

    #[test]
    fn allphone_output_is_phones() {
        let cuts = read(PHONES).expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::Arpabet);
        let names: Vec<_> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "w", "uh", "d", "pau"]);
        // Contiguous once the frame is added back.
        for pair in cuts.phones.windows(2) {
            assert_eq!(pair[0].end, pair[1].start);
        }
        assert!(Sphinx.sniff(PHONES));
    }

    #[test]
    fn round_trips() {
        for text in [PHONES, WORDS] {
            let first = read(text).expect("reads");
            let mut buf = Vec::new();
            Sphinx.write(&first, &mut buf).expect("writes");
            let written = String::from_utf8(buf).expect("utf8");
            let second = read(&written).expect("reads back");
            assert_eq!(first, second, "{written}");
        }
        let mut buf = Vec::new();
        Sphinx
            .write(&read(PHONES).expect("reads"), &mut buf)
            .expect("writes");
        assert_eq!(
            String::from_utf8(buf).expect("utf8"),
            PHONES.replace(" 0.5\n", " 1.000000\n")
        );
    }

    #[test]
    fn short_phones_still_round_trip() {
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::T, 0.0, 0.005),
                PhoneCut::new(Phone::Aa, 0.005, 0.1),
            ],
            ..Cuts::default()
        };
        let mut buf = Vec::new();
        Sphinx.write(&cuts, &mut buf).expect("writes");
        let back = read(&String::from_utf8(buf).expect("utf8")).expect("reads back");
        assert_eq!(back, cuts);
    }

    #[test]
    fn alternates_are_stripped() {
        assert_eq!(strip_alternate("the(2)"), "the");
        assert_eq!(strip_alternate("the(12)"), "the");
        assert_eq!(strip_alternate("the()"), "the()");
        assert_eq!(strip_alternate("(2)"), "(2)");
        assert_eq!(strip_alternate("a(b)"), "a(b)");
        assert_eq!(strip_alternate("é(2"), "é(2");
    }

    #[test]
    fn bad_input_names_line_and_problem() {
        assert!(err("").contains("no 'label start end'"));
        assert!(err("INFO: nothing\nREADY....\n").contains("no 'label start end'"));
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170\n");
        assert!(e.contains("line 2") && e.contains("truncated"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170 x 0.9\n");
        assert!(e.contains("line 2") && e.contains("not a number"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170 0.3 0.9 5\n");
        assert!(e.contains("line 2") && e.contains("5 fields"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170 0.3 x\n");
        assert!(e.contains("line 2") && e.contains("confidence"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170 1e308\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.170 inf\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould nan 0.3\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.17 99999999999999999999\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould -0.5 0.3\n");
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        let e = err("<s> 0.000 0.160 1.0\nwould 0.5 0.3\n");
        assert!(
            e.contains("line 2") && e.contains("before it starts"),
            "{e}"
        );
        // Overlap and order, in both modes.
        let e = err("would 0.1 0.3\nyou 0.2 0.4\n");
        assert!(e.contains("line 2") && e.contains("overlap"), "{e}");
        let e = err("would 0.5 0.6\nyou 0.1 0.2\n");
        assert!(e.contains("line 2") && e.contains("out of order"), "{e}");
        let e = err("AA 0.1 0.3\nB 0.2 0.4\n");
        assert!(e.contains("line 2") && e.contains("overlap"), "{e}");
        let e = err("AA 0.5 0.6\nB 0.1 0.2\n");
        assert!(e.contains("line 2") && e.contains("out of order"), "{e}");
        let e = err("\u{1}\u{2} 0.5\n");
        assert!(e.contains("line 1"), "{e}");
    }
}
