//! The two X-sheets of METHOD.md section 5 as tab-separated values, X-sheet 1 (one row per phone)
//! then a blank line then X-sheet 2 (one row per word). Numbers print as in the thesis's Table 5.1:
//! up to 4 decimals, no trailing zeros.

use std::io::Write;

use xsheet_core::{Animation, Error, PhoneRecord};

use crate::util::{self, dec4, Field};
use crate::{ExportOptions, Exporter};

/// X-sheet 1's header.
pub const XSHEET1_HEADER: &str = "alphabet\tphone\tend\tduration\tframes\tkeyframe";
/// X-sheet 2's header.
pub const XSHEET2_HEADER: &str = "word\tend\tduration\tframes\temotion";
/// X-sheet 2's emotion column for a word without one.
pub const NO_EMOTION: &str = "-";

/// `xsheet`: X-sheet 1 and X-sheet 2 as TSV.
#[derive(Debug, Clone, Copy, Default)]
pub struct XsheetExporter;

impl Exporter for XsheetExporter {
    fn name(&self) -> &'static str {
        "xsheet"
    }

    fn description(&self) -> &'static str {
        "the thesis's X-sheets as TSV: one row per phone, a blank line, one row per word"
    }

    fn write(
        &self,
        animation: &Animation,
        _options: &ExportOptions,
        out: &mut dyn Write,
    ) -> Result<(), Error> {
        let mut w = util::buffered(out);
        let alphabet = animation.alphabet.name();
        writeln!(w, "{XSHEET1_HEADER}")?;
        for phone in &animation.phones {
            writeln!(
                w,
                "{alphabet}\t{}\t{}\t{}\t{}\t{}",
                phone.phone,
                dec4(phone.end),
                dec4(phone.end - phone.start),
                phone.sheet_frames,
                Keyframe(phone),
            )?;
        }
        writeln!(w)?;
        writeln!(w, "{XSHEET2_HEADER}")?;
        for record in &animation.word_records {
            let word = util::word_of(animation, record)?;
            writeln!(
                w,
                "{}\t{}\t{}\t{}\t{}",
                Field(&word.word),
                dec4(record.end),
                dec4(record.end - record.start),
                record.frames,
                record.emotion.map_or(NO_EMOTION, |e| e.name()),
            )?;
        }
        util::finish(w)
    }
}

/// X-sheet 1's keyframe column: `8`, `8>3` for a diphthong that used both keys, `blink` for a
/// pause (keyframe 1 with the blink overlay, as Table 5.1 writes it).
struct Keyframe<'a>(&'a PhoneRecord);

impl std::fmt::Display for Keyframe<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.phone.is_pause() {
            f.write_str("blink")
        } else {
            write!(f, "{}", self.0.keys)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture;
    use xsheet_core::{Alphabet, Keys, Phone};

    fn export(animation: &Animation) -> String {
        let mut out = Vec::new();
        XsheetExporter
            .write(animation, &ExportOptions::default(), &mut out)
            .expect("write");
        String::from_utf8(out).expect("utf-8")
    }

    /// Splits the export into its two sheets, each a header and rows of fields.
    fn sheets(text: &str) -> (Vec<Vec<&str>>, Vec<Vec<&str>>) {
        let (one, two) = text
            .split_once("\n\n")
            .expect("a blank line between the sheets");
        (rows(one), rows(two))
    }

    fn rows(s: &str) -> Vec<Vec<&str>> {
        s.lines().map(|l| l.split('\t').collect()).collect()
    }

    #[test]
    fn one_row_per_phone_then_per_word() {
        let animation = fixture::animation();
        let text = export(&animation);
        assert!(text.ends_with('\n'));
        let (one, two) = sheets(&text);
        assert_eq!(one[0].join("\t"), XSHEET1_HEADER);
        assert_eq!(one.len(), 1 + animation.phones.len());
        assert!(one.iter().all(|r| r.len() == 6), "{one:?}");
        assert_eq!(two[0].join("\t"), XSHEET2_HEADER);
        assert_eq!(two.len(), 1 + animation.word_records.len());
        assert!(two.iter().all(|r| r.len() == 5), "{two:?}");

        assert_eq!(one[1], ["ARPAbet", "pau", "0.1", "0.1", "3", "blink"]);
        assert_eq!(one[2], ["ARPAbet", "hh", "0.1667", "0.0667", "2", "3"]);
        assert_eq!(one[3], ["ARPAbet", "ay", "0.2667", "0.1", "3", "8>3"]);
        assert_eq!(one[5][5], "6");
        assert_eq!(two[1], ["hi", "0.2667", "0.1667", "8", "-"]);
        assert_eq!(two[2], ["you", "0.5333", "0.2666", "12", "love"]);
    }

    /// The last rows of the thesis's Table 5.1, rebuilt as phone records.
    #[test]
    fn rows_print_like_table_5_1() {
        let key = fixture::key;
        let row = |phone, start, end, frames, keys| PhoneRecord {
            index: 0,
            phone,
            start,
            end,
            sheet_frames: frames,
            first_frame: 0,
            frames,
            keys,
            word: None,
        };
        let animation = Animation {
            alphabet: Alphabet::Arpabet,
            phones: vec![
                row(Phone::W, 1.5993, 1.6576, 2, Keys::One(key(3))),
                row(Phone::Ax, 1.6576, 1.701, 1, Keys::One(key(6))),
                row(Phone::Iy, 1.8064, 2.0172, 6, Keys::One(key(4))),
                row(Phone::Pau, 2.0172, 2.466, 14, Keys::One(key(1))),
            ],
            ..Animation::default()
        };
        let text = export(&animation);
        let expected = "ARPAbet\tw\t1.6576\t0.0583\t2\t3\n\
                        ARPAbet\tax\t1.701\t0.0434\t1\t6\n\
                        ARPAbet\tiy\t2.0172\t0.2108\t6\t4\n\
                        ARPAbet\tpau\t2.466\t0.4488\t14\tblink\n";
        assert!(text.contains(expected), "{text}");
    }

    #[test]
    fn sheet_frames_not_frames_and_other_alphabets() {
        let mut animation = fixture::animation();
        animation.alphabet = Alphabet::Timit;
        animation.phones[1].frames = 1;
        animation.phones[1].sheet_frames = 2;
        let text = export(&animation);
        let (one, _) = sheets(&text);
        assert_eq!(one[2][0], "TIMIT");
        assert_eq!(one[2][4], "2");
    }

    #[test]
    fn words_with_tabs_stay_in_their_column() {
        let mut animation = fixture::animation();
        animation.words[0].word = "h\ti\n".into();
        let text = export(&animation);
        let (_, two) = sheets(&text);
        assert_eq!(two[1][0], "h i ");
        assert_eq!(two.len(), 3);
    }

    #[test]
    fn empty_animation_has_both_headers() {
        assert_eq!(
            export(&Animation::default()),
            format!("{XSHEET1_HEADER}\n\n{XSHEET2_HEADER}\n")
        );
    }
}
