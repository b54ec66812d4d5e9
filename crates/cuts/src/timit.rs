//! TIMIT `.phn` and `.wrd` files: one `start end label` per line.
//!
//! ```text
//! 0 2400 h#
//! 2400 3360 w
//! 3360 4080 uh
//! ```
//!
//! - Times are sample numbers at [`ReadOptions::sample_rate`] (default 16 kHz), or seconds when any
//!   time field of the file has a decimal point. The choice is made once for the whole file, never
//!   per line, so one stray `0.5` among sample numbers cannot be read as half a sample.
//! - Sample numbers must be whole, non-negative and fit in 64 bits; anything else is an error that
//!   names the line.
//! - Phone labels are TIMIT's 61 ([`RawCuts::alphabet`] is TIMIT); closures join their stops when the
//!   labels are mapped.
//!
//! **Words.** A `.wrd` file has exactly the same shape, with words for labels, and nothing in the
//! text says which of the two a file is. The reader therefore always returns the spans in
//! [`RawCuts::phones`]. A caller reading a words file calls [`CutReader::read`] (not
//! [`crate::read_str`], which would map the words as phones) and takes the spans from
//! `phones` as words.
//!
//! **Writing.** [`Timit`] writes the phones as a `.phn` at 16 kHz, whatever rate the input had. The
//! internal ARPAbet names are all TIMIT labels; a pause is written `pau`, except a pause that opens
//! or closes the file, which is TIMIT's `h#`. Gaps between phones stay gaps. [`write_words`] writes a
//! `.wrd`.

use std::io::Write;

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Alphabet, Cuts, Error, Location, WordCut};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// The TIMIT `.phn` / `.wrd` format.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timit;

/// The sample rate of TIMIT, used when [`ReadOptions::sample_rate`] is not set, and always by the
/// writer.
pub const SAMPLE_RATE: f64 = 16_000.0;

/// One line split into its three fields.
struct Fields<'a> {
    line: usize,
    start: &'a str,
    end: &'a str,
    label: &'a str,
}

fn split(text: &str) -> Result<Vec<Fields<'_>>, Error> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let fields: Vec<&str> = raw.split_whitespace().collect();
        match fields.as_slice() {
            [] => continue,
            [start, end, label] => out.push(Fields {
                line,
                start,
                end,
                label,
            }),
            _ => {
                return Err(Error::parse(
                    line,
                    format!(
                        "expected 'start end label', found {} field{}{}",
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
    Ok(out)
}

/// Parses a whole, non-negative sample number and turns it into seconds.
fn samples(field: &str, what: &str, line: usize, rate: f64) -> Result<f64, Error> {
    if field.is_empty() || !field.bytes().all(|b| b.is_ascii_digit()) {
        let why = if field.starts_with('-') && field.len() > 1 {
            "is negative"
        } else {
            "is not a whole number of samples"
        };
        return Err(Error::parse(line, format!("{what} '{field}' {why}")));
    }
    let n: u64 = field.parse().map_err(|_| {
        Error::parse(
            line,
            format!("{what} '{field}' is too large a sample number"),
        )
    })?;
    // Exact for any count below 2^53, and never overflows: the largest u64 is about 1.8e19.
    Ok(n as f64 / rate)
}

/// The sample rate to read with: the option, checked, or 16 kHz.
fn sample_rate(options: &ReadOptions) -> Result<f64, Error> {
    match options.sample_rate {
        None => Ok(SAMPLE_RATE),
        Some(rate) if rate.is_finite() && rate > 0.0 => Ok(rate),
        Some(rate) => Err(Error::Config(format!(
            "sample rate must be a positive number of samples per second, not {rate}"
        ))),
    }
}

fn read_spans(text: &str, options: &ReadOptions) -> Result<Vec<LabelSpan>, Error> {
    let rate = sample_rate(options)?;
    let lines = split(text)?;
    if lines.is_empty() {
        return Err(Error::parse(
            1,
            "no 'start end label' lines: the file is empty",
        ));
    }
    let seconds = lines
        .iter()
        .any(|f| f.start.contains('.') || f.end.contains('.'));
    let time = |field: &str, what: &str, line: usize| {
        if seconds {
            number(field, what, line)
        } else {
            samples(field, what, line, rate)
        }
    };
    let mut spans = Vec::with_capacity(lines.len());
    for f in lines {
        let start = time(f.start, "start", f.line)?;
        let end = time(f.end, "end", f.line)?;
        check_span(start, end, || Location::line(f.line))?;
        spans.push(LabelSpan {
            label: f.label.to_string(),
            start,
            end,
            line: f.line,
        });
    }
    Ok(spans)
}

impl CutReader for Timit {
    fn name(&self) -> &'static str {
        "timit"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["phn", "wrd"]
    }

    /// Three fields a line, two whole sample numbers, and TIMIT's `h#` somewhere (every TIMIT
    /// `.phn` opens and closes with it).
    fn sniff(&self, text: &str) -> bool {
        let Ok(lines) = split(text) else {
            return false;
        };
        let whole = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        !lines.is_empty()
            && lines.iter().all(|f| whole(f.start) && whole(f.end))
            && lines.iter().any(|f| f.label == "h#")
    }

    fn read(&self, text: &str, options: &ReadOptions) -> Result<RawCuts, Error> {
        Ok(RawCuts {
            phones: read_spans(text, options)?,
            words: Vec::new(),
            alphabet: Some(Alphabet::Timit),
            word_marks: Vec::new(),
        })
    }
}

/// Seconds to a sample number at 16 kHz (the times are checked finite and in range first).
fn to_samples(t: f64) -> u64 {
    (t * SAMPLE_RATE).round() as u64
}

impl CutWriter for Timit {
    fn name(&self) -> &'static str {
        "timit"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn Write) -> Result<(), Error> {
        cuts.validate()?;
        let last = cuts.phones.len().saturating_sub(1);
        for (i, cut) in cuts.phones.iter().enumerate() {
            let label = if cut.phone.is_pause() && (i == 0 || i == last) {
                "h#"
            } else {
                cut.phone.name()
            };
            writeln!(
                out,
                "{} {} {label}",
                to_samples(cut.start),
                to_samples(cut.end)
            )?;
        }
        Ok(())
    }
}

/// Writes words as a TIMIT `.wrd` file (`start end word`, samples at 16 kHz).
pub fn write_words(words: &[WordCut], out: &mut dyn Write) -> Result<(), Error> {
    for (i, w) in words.iter().enumerate() {
        check_span(w.start, w.end, Location::default)?;
        if w.word.is_empty() || w.word.chars().any(char::is_whitespace) {
            return Err(Error::InvalidCuts {
                at: Location::default(),
                message: format!(
                    "word {} '{}' is empty or holds white space, which a .wrd line cannot",
                    i + 1,
                    w.word
                ),
            });
        }
        writeln!(
            out,
            "{} {} {}",
            to_samples(w.start),
            to_samples(w.end),
            w.word
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::Phone;

    const PHN: &str = "0 3050 h#\n3050 4559 sh\n4559 5723 ix\n5723 6642 hv\n6642 8772 eh\n\
                       8772 9190 dcl\n9190 10337 jh\n10337 11517 ih\n11517 12500 h#\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Timit, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn reads_samples_and_folds_closures() {
        let cuts = read(PHN).expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::Timit);
        let names: Vec<_> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "sh", "ih", "hh", "eh", "jh", "ih", "pau"]);
        // dcl joins jh: jh starts where the closure starts.
        assert!((cuts.phones[5].start - 8772.0 / 16000.0).abs() < 1e-12);
        assert!((cuts.phones[7].end - 12500.0 / 16000.0).abs() < 1e-12);
    }

    #[test]
    fn seconds_when_any_field_has_a_point() {
        let cuts = read("0 0.5 h#\n0.5 1 aa\n").expect("reads");
        assert_eq!(cuts.phones[1].end, 1.0);
        // The same numbers without a point are samples.
        let cuts = read("0 8000 h#\n8000 16000 aa\n").expect("reads");
        assert_eq!(cuts.phones[1].end, 1.0);
    }

    #[test]
    fn sample_rate_option() {
        let options = ReadOptions {
            sample_rate: Some(8000.0),
            ..ReadOptions::default()
        };
        let cuts = read_str(&Timit, "0 8000 h#\n", &options)
            .expect("reads")
            .cuts;
        assert_eq!(cuts.phones[0].end, 1.0);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let options = ReadOptions {
                sample_rate: Some(bad),
                ..ReadOptions::default()
            };
            let e = read_str(&Timit, "0 8000 h#\n", &options).expect_err("bad rate");
            assert!(e.to_string().contains("sample rate"), "{e}");
        }
    }

    #[test]
    fn round_trip() {
        let first = read(PHN).expect("reads");
        let mut buf = Vec::new();
        Timit.write(&first, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert!(text.starts_with("0 3050 h#\n"), "{text}");
        assert!(text.ends_with(" h#\n"), "{text}");
        let second = read(&text).expect("reads back");
        assert_eq!(first, second);
    }

    #[test]
    fn inner_pause_is_pau_and_gaps_stay() {
        let cuts = Cuts {
            phones: vec![
                xsheet_core::PhoneCut::new(Phone::Aa, 0.1, 0.2),
                xsheet_core::PhoneCut::new(Phone::Pau, 0.2, 0.3),
                xsheet_core::PhoneCut::new(Phone::B, 0.4, 0.5),
            ],
            words: Vec::new(),
            alphabet: Alphabet::Timit,
        };
        let mut buf = Vec::new();
        Timit.write(&cuts, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(text, "1600 3200 aa\n3200 4800 pau\n6400 8000 b\n");
        assert_eq!(read(&text).expect("reads back"), cuts);
    }

    #[test]
    fn words_come_back_as_spans() {
        let raw = Timit
            .read("2400 5360 would\n5360 8000 you\n", &ReadOptions::default())
            .expect("reads");
        assert_eq!(raw.phones[0].label, "would");
        let words: Vec<WordCut> = raw
            .phones
            .iter()
            .map(|s| WordCut::new(s.label.clone(), s.start, s.end))
            .collect();
        let mut buf = Vec::new();
        write_words(&words, &mut buf).expect("writes");
        assert_eq!(
            String::from_utf8(buf).expect("utf8"),
            "2400 5360 would\n5360 8000 you\n"
        );
        let e = write_words(&[WordCut::new("new york", 0.0, 1.0)], &mut Vec::new())
            .expect_err("white space");
        assert!(e.to_string().contains("white space"), "{e}");
    }

    #[test]
    fn bad_input_names_line_and_problem() {
        assert!(err("").contains("empty"));
        assert!(err("\n  \n").contains("empty"));
        let e = err("0 3050 h#\n3050 4559\n");
        assert!(e.contains("line 2") && e.contains("truncated"), "{e}");
        let e = err("0 3050 h# extra\n");
        assert!(e.contains("line 1") && e.contains("4 fields"), "{e}");
        let e = err("0 3050 h#\n3050 1e308 aa\n");
        assert!(e.contains("line 2") && e.contains("whole number"), "{e}");
        let e = err("0 3050 h#\n3050 inf aa\n");
        assert!(e.contains("line 2") && e.contains("whole number"), "{e}");
        let e = err("0 3050 h#\n3050 nan aa\n");
        assert!(e.contains("line 2"), "{e}");
        let e = err("0 3050 h#\n3050 99999999999999999999 aa\n");
        assert!(e.contains("line 2") && e.contains("too large"), "{e}");
        let e = err("0 3050 h#\n3050 18446744073709551615 aa\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("0 3050 h#\n-5 10 aa\n");
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        // Seconds mode: the number parser sees these.
        let e = err("0 0.5 h#\n0.5 inf aa\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("0 0.5 h#\n0.5 1e308 aa\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("0 0.5 h#\n0.5 NaN aa\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        // Overlap and order are named by line.
        let e = err("0 3050 h#\n3000 4000 aa\n");
        assert!(e.contains("line 2") && e.contains("overlap"), "{e}");
        let e = err("3050 4000 aa\n0 3050 h#\n");
        assert!(e.contains("line 2") && e.contains("order"), "{e}");
        let e = err("0 3050 h#\n4000 3500 aa\n");
        assert!(
            e.contains("line 2") && e.contains("before it starts"),
            "{e}"
        );
        // Garbage.
        let e = err("\u{1}\u{2}\u{3} \u{fffd}\u{fffd} x\n");
        assert!(e.contains("line 1"), "{e}");
        let e = err("0 3050 qq\n");
        assert!(e.contains("line 1") && e.contains("qq"), "{e}");
    }

    #[test]
    fn sniffs_timit_only() {
        assert!(Timit.sniff(PHN));
        assert!(!Timit.sniff("0 0.5 h#\n"));
        assert!(!Timit.sniff("0 100000 sil\n"));
        assert!(!Timit.sniff(""));
    }
}
