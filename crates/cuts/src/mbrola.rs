//! MBROLA `.pho` files: one phone a line, its duration in milliseconds, then pitch points.
//!
//! ```text
//! ; "I love you"
//! _ 175
//! aI 85 50 120
//! l 75
//! ```
//!
//! - A line is `phone duration [position% pitch-Hz]...`. Durations are milliseconds (any
//!   non-negative number); pitch points come in pairs and are checked to be numbers, then ignored.
//! - `;` starts a comment, to the end of the line (MBROLA's `;;` commands included). A line holding
//!   only `#` (MBROLA's flush) is skipped.
//! - Phones follow each other with no gaps: each starts where the one before it ends, the first at
//!   0. `_` is silence.
//! - MBROLA's English voices write SAMPA. When every label of the file is an X-SAMPA label, the
//!   file is read as X-SAMPA (so `D` is `dh`, not ARPAbet `d`); otherwise the alphabet is left to
//!   detection.
//!
//! **Writing.** [`Mbrola`] writes X-SAMPA labels ([`XSAMPA`]), durations in whole milliseconds and a
//! flat pitch point `50 120` on every phone that is not silence. Durations are differences of
//! rounded boundaries, so no phone boundary moves by more than 0.5 ms however long the file.
//! The form has no gaps: a gap between phones, or before the first, is written as `_`.

use std::io::Write;

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::{lookup, LabelSpan};
use xsheet_core::{Alphabet, Cuts, Error, Location, Phone, TIME_EPSILON};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// The MBROLA `.pho` format.
#[derive(Debug, Clone, Copy, Default)]
pub struct Mbrola;

/// The X-SAMPA label written for each phone of the internal set, one row a phone. Every label
/// reads back, through the X-SAMPA table of `xsheet-core`, as the phone it was written for.
pub const XSAMPA: [(Phone, &str); 41] = {
    use Phone::*;
    [
        (Aa, "A"),
        (Ae, "{"),
        (Ah, "V"),
        (Ao, "O"),
        (Aw, "aU"),
        (Ax, "@"),
        (Ay, "aI"),
        (B, "b"),
        (Ch, "tS"),
        (D, "d"),
        (Dh, "D"),
        (Eh, "E"),
        (Er, "3`"),
        (Ey, "eI"),
        (F, "f"),
        (G, "g"),
        (Hh, "h"),
        (Ih, "I"),
        (Iy, "i"),
        (Jh, "dZ"),
        (K, "k"),
        (L, "l"),
        (M, "m"),
        (N, "n"),
        (Ng, "N"),
        (Ow, "oU"),
        (Oy, "OI"),
        (P, "p"),
        (R, "r\\"),
        (S, "s"),
        (Sh, "S"),
        (T, "t"),
        (Th, "T"),
        (Uh, "U"),
        (Uw, "u"),
        (V, "v"),
        (W, "w"),
        (Y, "j"),
        (Z, "z"),
        (Zh, "Z"),
        (Pau, "_"),
    ]
};

/// The X-SAMPA label of a phone.
pub fn xsampa(phone: Phone) -> &'static str {
    XSAMPA
        .iter()
        .find(|row| row.0 == phone)
        .map_or("_", |row| row.1)
}

fn read_spans(text: &str) -> Result<Vec<LabelSpan>, Error> {
    let mut spans = Vec::new();
    let mut at = 0.0f64;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split(';').next().unwrap_or("");
        let fields: Vec<&str> = content.split_whitespace().collect();
        let (label, duration, pitch) = match fields.as_slice() {
            [] | ["#"] => continue,
            [label] => {
                return Err(Error::parse(
                    line,
                    format!("phone '{label}' has no duration (truncated line?)"),
                ))
            }
            [label, duration, pitch @ ..] => (*label, *duration, pitch),
        };
        let ms = number(duration, "duration", line)?;
        if ms < 0.0 {
            return Err(Error::parse(
                line,
                format!("duration '{duration}' of '{label}' is negative"),
            ));
        }
        if pitch.len() % 2 == 1 {
            return Err(Error::parse(
                line,
                "pitch points come in pairs (position % and Hz): the last has no pitch",
            ));
        }
        for pair in pitch.chunks(2) {
            number(pair[0], "pitch position", line)?;
            number(pair[1], "pitch", line)?;
        }
        let start = at;
        let end = start + ms / 1000.0;
        check_span(start, end, || Location::line(line))?;
        spans.push(LabelSpan {
            label: label.to_string(),
            start,
            end,
            line,
        });
        at = end;
    }
    if spans.is_empty() {
        return Err(Error::parse(
            1,
            "no 'phone duration' lines: the file is empty",
        ));
    }
    Ok(spans)
}

impl CutReader for Mbrola {
    fn name(&self) -> &'static str {
        "mbrola"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["pho"]
    }

    /// `phone duration [pitch pairs]` lines with whole-millisecond durations, or `;` comments.
    fn sniff(&self, text: &str) -> bool {
        let Ok(spans) = read_spans(text) else {
            return false;
        };
        let has_comment = text.lines().any(|l| l.trim_start().starts_with(';'));
        let whole_ms = text
            .lines()
            .filter_map(|l| l.split(';').next()?.split_whitespace().nth(1))
            .all(|d| d.bytes().all(|b| b.is_ascii_digit()));
        let first_is_label = spans.first().is_some_and(|s| !is_number(&s.label));
        first_is_label && (has_comment || whole_ms)
    }

    fn read(&self, text: &str, _options: &ReadOptions) -> Result<RawCuts, Error> {
        let spans = read_spans(text)?;
        let sampa = spans
            .iter()
            .all(|s| lookup(Alphabet::XSampa, &s.label).is_some());
        Ok(RawCuts {
            phones: spans,
            words: Vec::new(),
            alphabet: sampa.then_some(Alphabet::XSampa),
            word_marks: Vec::new(),
        })
    }
}

fn is_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

/// Seconds to whole milliseconds (the times are checked finite and in range first).
fn to_ms(t: f64) -> u64 {
    (t * 1000.0).round() as u64
}

impl CutWriter for Mbrola {
    fn name(&self) -> &'static str {
        "mbrola"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn Write) -> Result<(), Error> {
        cuts.validate()?;
        writeln!(out, "; written by xsheet: X-SAMPA phones, durations in ms")?;
        let mut at = 0.0f64;
        let mut at_ms = 0u64;
        for cut in &cuts.phones {
            if cut.start > at + TIME_EPSILON {
                let start_ms = to_ms(cut.start);
                writeln!(out, "_ {}", start_ms.saturating_sub(at_ms))?;
                at_ms = start_ms;
            }
            let end_ms = to_ms(cut.end).max(at_ms);
            let label = xsampa(cut.phone);
            let duration = end_ms - at_ms;
            if cut.phone.is_pause() {
                writeln!(out, "{label} {duration}")?;
            } else {
                writeln!(out, "{label} {duration} 50 120")?;
            }
            at_ms = end_ms;
            at = cut.end;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::PhoneCut;

    const PHO: &str = "; I love you\n_ 175\naI 85 50 120\nl 75\nV 90 0 110 100 105\nv 70\n\
                       j 115\nu 175 ;; comment\n_ 185\n#\n";

    fn read(text: &str) -> Result<Cuts, Error> {
        read_str(&Mbrola, text, &ReadOptions::default()).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(c) => panic!("expected an error for {text:?}, got {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn every_phone_has_a_row_that_reads_back() {
        for (i, phone) in Phone::all().enumerate() {
            assert_eq!(XSAMPA[i].0, phone);
            let label = xsampa(phone);
            assert_eq!(
                lookup(Alphabet::XSampa, label),
                lookup(Alphabet::Arpabet, phone.name()),
                "{phone} as '{label}'"
            );
        }
    }

    #[test]
    fn reads_durations_cumulatively() {
        let cuts = read(PHO).expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::XSampa);
        let names: Vec<_> = cuts.phones.iter().map(|c| c.phone.name()).collect();
        assert_eq!(names, ["pau", "ay", "l", "ah", "v", "y", "uw", "pau"]);
        assert_eq!(cuts.phones[1].start, 0.175);
        assert!((cuts.phones[7].end - 0.97).abs() < 1e-9);
    }

    #[test]
    fn sampa_decides_d_and_t() {
        // All X-SAMPA: D is dh, T is th.
        let cuts = read("D 50\nT 50\n").expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::XSampa);
        assert_eq!(cuts.phones[0].phone, Phone::Dh);
        // ARPAbet labels: detected.
        let cuts = read("hh 50\nay 100\n").expect("reads");
        assert_eq!(cuts.alphabet, Alphabet::Arpabet);
    }

    #[test]
    fn round_trip_within_half_a_millisecond() {
        let first = read(PHO).expect("reads");
        let mut buf = Vec::new();
        Mbrola.write(&first, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        let second = read(&text).expect("reads back");
        assert_eq!(second.alphabet, first.alphabet);
        assert_eq!(second.phones.len(), first.phones.len());
        for (a, b) in first.phones.iter().zip(&second.phones) {
            assert_eq!(a.phone, b.phone);
            assert!((a.start - b.start).abs() < 5e-4 && (a.end - b.end).abs() < 5e-4);
        }
        // And times that are not whole milliseconds drift by no more than 0.5 ms anywhere.
        let phones: Vec<PhoneCut> = (0..1000)
            .map(|i| PhoneCut::new(Phone::Aa, i as f64 * 0.0334, (i + 1) as f64 * 0.0334))
            .collect();
        let cuts = Cuts {
            phones,
            alphabet: Alphabet::XSampa,
            ..Cuts::default()
        };
        let mut buf = Vec::new();
        Mbrola.write(&cuts, &mut buf).expect("writes");
        let back = read(&String::from_utf8(buf).expect("utf8")).expect("reads back");
        for (a, b) in cuts.phones.iter().zip(&back.phones) {
            assert!(
                (a.end - b.end).abs() <= 5e-4 + 1e-9,
                "{} vs {}",
                a.end,
                b.end
            );
        }
    }

    #[test]
    fn gaps_become_silence() {
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::Dh, 0.1, 0.2),
                PhoneCut::new(Phone::Ax, 0.3, 0.35),
            ],
            ..Cuts::default()
        };
        let mut buf = Vec::new();
        Mbrola.write(&cuts, &mut buf).expect("writes");
        let text = String::from_utf8(buf).expect("utf8");
        assert!(
            text.ends_with("_ 100\nD 100 50 120\n_ 100\n@ 50 50 120\n"),
            "{text}"
        );
    }

    #[test]
    fn bad_input_names_line_and_problem() {
        assert!(err("").contains("empty"));
        assert!(err("; only a comment\n\n").contains("empty"));
        let e = err("_ 100\naI\n");
        assert!(e.contains("line 2") && e.contains("no duration"), "{e}");
        let e = err("_ 100\naI x\n");
        assert!(e.contains("line 2") && e.contains("not a number"), "{e}");
        let e = err("_ 100\naI 50 20\n");
        assert!(e.contains("line 2") && e.contains("pairs"), "{e}");
        let e = err("_ 100\naI 50 20 q\n");
        assert!(e.contains("line 2") && e.contains("pitch"), "{e}");
        let e = err("_ 100\naI -5\n");
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        let e = err("_ 100\naI 1e308\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("_ 1e308\naI 1e308\n");
        assert!(e.contains("line 1") && e.contains("longest"), "{e}");
        let e = err("_ 100\naI inf\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("_ 100\naI nan\n");
        assert!(e.contains("line 2") && e.contains("finite"), "{e}");
        let e = err("_ 100\naI 99999999999999999999\n");
        assert!(e.contains("line 2") && e.contains("longest"), "{e}");
        let e = err("_ 100\nqq 10\n");
        assert!(e.contains("line 2") && e.contains("qq"), "{e}");
        let e = err("\u{1}\u{2}\u{3}\n");
        assert!(e.contains("line 1"), "{e}");
    }
}
