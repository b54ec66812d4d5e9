//! Moho switch data (`.dat`), as Papagayo and Rhubarb write it for Moho's and OpenToonz's switch
//! layers: the line `MohoSwitch1`, then `frame name` lines, frames counted from 1, one line where
//! the shown mouth changes.
//!
//! The mouth of a frame is its nearest keyframe ([`Frame::nearest_key`]). By default a mouth is
//! named by the keyframe's number, `1` to `8`: the names of the avatar's keyframe images and of
//! X-sheet 1's keyframe column, so a switch layer whose children are the avatar's 8 keyframes,
//! named by number, plays the file without renaming anything. With
//! [`ExportOptions::preston_blair`] the names are Preston Blair's (`rest`, `MBP`, `AI`...) through
//! [`PRESTON_BLAIR`], for rigs drawn to that chart and for OpenToonz, which knows only those.
//!
//! The first frame always has a line. After the last frame, if the mouth is not at rest, one more
//! line sets the rest mouth, as Papagayo and Rhubarb close their files, so that a longer scene
//! does not hold a stray mouth.
//!
//! [`Frame::nearest_key`]: xsheet_core::Frame::nearest_key

use std::io::Write;

use xsheet_core::{Animation, Error, Key};

use crate::util;
use crate::{ExportOptions, Exporter};

/// The first line of every switch data file.
pub const HEADER: &str = "MohoSwitch1";

/// The default names: keyframe numbers.
pub const KEY_NAMES: [(u8, &str); 8] = [
    (1, "1"),
    (2, "2"),
    (3, "3"),
    (4, "4"),
    (5, "5"),
    (6, "6"),
    (7, "7"),
    (8, "8"),
];

/// Keyframe → Preston Blair name, one row per keyframe in order.
///
/// This is [`crate::rhubarb::KEY_SHAPES`] followed by Rhubarb's own `--datUsePrestonBlair` table
/// (A MBP, B etc, C E, D AI, E O, F U, G FV, H L, X rest), so that the names mean the same drawing
/// here as in the `.dat` files that Rhubarb writes, and the 8 keyframes get 8 different names.
/// WQ and FV go unused: no keyframe of the thesis's avatar is a tight pucker or teeth on the lip.
pub const PRESTON_BLAIR: [(u8, &str); 8] = [
    // Rest: the closed, relaxed mouth between phrases.
    (1, "rest"),
    // Lips together: the closed mouth of m, b, p.
    (2, "MBP"),
    // The versatile mid shape, lips a little rounded (er, r, w, sh, the start of ow): O, which is
    // what Rhubarb calls its slightly rounded shape E.
    (3, "O"),
    // Teeth close, lips spread (k, g, s, z, iy): etc, Blair's chart for C D G K N R S TH Y Z.
    (4, "etc"),
    // Mid-open (eh, ih, ah): E, as Rhubarb names its open shape C (EH, AE).
    (5, "E"),
    // Rounded (uw): U.
    (6, "U"),
    // Tongue visible (l, dh): L.
    (7, "L"),
    // Wide open (aa, ae, ay): AI.
    (8, "AI"),
];

/// `dat`: Moho / Papagayo switch data.
#[derive(Debug, Clone, Copy, Default)]
pub struct DatExporter;

impl Exporter for DatExporter {
    fn name(&self) -> &'static str {
        "dat"
    }

    fn description(&self) -> &'static str {
        "Moho / Papagayo switch data (MohoSwitch1), keyframe numbers or, with --preston-blair, \
         Preston Blair names"
    }

    fn write(
        &self,
        animation: &Animation,
        options: &ExportOptions,
        out: &mut dyn Write,
    ) -> Result<(), Error> {
        let table = if options.preston_blair {
            &PRESTON_BLAIR
        } else {
            &KEY_NAMES
        };
        // Keys are 1 to 8, and the tables list the 8 keys in order (tested below).
        let name = |key: Key| table[usize::from(key.get() - 1)].1;
        let rest = name(Key::REST);
        let mut w = util::buffered(out);
        writeln!(w, "{HEADER}")?;
        let mut last: Option<&str> = None;
        for (i, frame) in animation.frames.iter().enumerate() {
            let shown = name(frame.nearest_key());
            if last != Some(shown) {
                writeln!(w, "{} {shown}", i + 1)?;
                last = Some(shown);
            }
        }
        match last {
            None => writeln!(w, "1 {rest}")?,
            Some(shown) if shown != rest => writeln!(w, "{} {rest}", animation.frames.len() + 1)?,
            Some(_) => {}
        }
        util::finish(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture;
    use crate::rhubarb::{shape_of, Shape};

    fn export(animation: &Animation, preston_blair: bool) -> String {
        let options = ExportOptions {
            preston_blair,
            ..ExportOptions::default()
        };
        let mut out = Vec::new();
        DatExporter
            .write(animation, &options, &mut out)
            .expect("write");
        String::from_utf8(out).expect("utf-8")
    }

    /// The (1-based frame, name) lines after the header.
    fn lines(text: &str) -> Vec<(usize, String)> {
        let mut it = text.lines();
        assert_eq!(it.next(), Some(HEADER));
        it.map(|l| {
            let (frame, name) = l.split_once(' ').expect("frame and name");
            (frame.parse().expect("frame"), name.to_string())
        })
        .collect()
    }

    #[test]
    fn tables_list_every_key_once_in_order() {
        for table in [&KEY_NAMES, &PRESTON_BLAIR] {
            for (i, (n, _)) in table.iter().enumerate() {
                assert_eq!(usize::from(*n), i + 1);
            }
            let mut names: Vec<&str> = table.iter().map(|r| r.1).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), 8);
        }
    }

    /// The Preston Blair table agrees with Rhubarb's: the shape of each key, renamed by the table
    /// that Rhubarb's README gives for `--datUsePrestonBlair`. Change both tables together, or
    /// drop this test when they are meant to part.
    #[test]
    fn preston_blair_names_agree_with_rhubarb() {
        let rhubarb = |shape: Shape| match shape {
            Shape::A => "MBP",
            Shape::B => "etc",
            Shape::C => "E",
            Shape::D => "AI",
            Shape::E => "O",
            Shape::F => "U",
            Shape::G => "FV",
            Shape::H => "L",
            Shape::X => "rest",
        };
        for key in Key::all() {
            assert_eq!(
                PRESTON_BLAIR[usize::from(key.get() - 1)].1,
                rhubarb(shape_of(key)),
                "key {key}"
            );
        }
    }

    #[test]
    fn one_based_lines_where_the_mouth_changes() {
        let animation = fixture::animation();
        let got = lines(&export(&animation, false));
        // Independently: 1-based numbers of the frames whose nearest key differs from the frame
        // before, and the first.
        let mut expected = vec![(1, "1".to_string())];
        for pair in animation.frames.windows(2) {
            if pair[0].nearest_key() != pair[1].nearest_key() {
                let frame = pair[1].index as usize + 1;
                expected.push((frame, pair[1].nearest_key().to_string()));
            }
        }
        assert_eq!(got, expected);
        assert_eq!(
            got,
            [(1, "1"), (4, "3"), (5, "8"), (7, "3"), (11, "6"), (15, "1")]
                .map(|(f, n)| (f, n.to_string()))
        );
    }

    #[test]
    fn preston_blair_names() {
        let got = lines(&export(&fixture::animation(), true));
        let names: Vec<&str> = got.iter().map(|l| l.1.as_str()).collect();
        assert_eq!(names, ["rest", "O", "AI", "O", "U", "rest"]);
        assert_eq!(got[0].0, 1);
    }

    #[test]
    fn a_mouth_left_open_is_closed_after_the_last_frame() {
        let mut animation = fixture::animation();
        animation.frames.truncate(12);
        let got = lines(&export(&animation, false));
        assert_eq!(got.last(), Some(&(13, "1".to_string())));
        assert_eq!(got[got.len() - 2], (11, "6".to_string()));
    }

    #[test]
    fn empty_animation_rests() {
        assert_eq!(export(&Animation::default(), false), "MohoSwitch1\n1 1\n");
        assert_eq!(export(&Animation::default(), true), "MohoSwitch1\n1 rest\n");
    }
}
