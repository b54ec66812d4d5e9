//! What the rules produce: frames, and the phone and word records that index them.

use crate::{Emotion, Key, Phone};
use std::fmt;

/// The number of images in a strip file: the two keyframes and four in-betweens (METHOD.md 4).
pub const STRIP_LEN: u8 = 6;

/// The eyes layer of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Eyes {
    /// Open.
    #[default]
    Open,
    /// Half closed: the lids on their way down or up during a blink.
    Half,
    /// Closed: the middle of a blink.
    Blink,
}

impl Eyes {
    /// The name as the exports write it.
    pub fn name(self) -> &'static str {
        match self {
            Eyes::Open => "open",
            Eyes::Half => "half",
            Eyes::Blink => "blink",
        }
    }
}

impl fmt::Display for Eyes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One video frame: which strip it shows and where in it, and the overlay layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Frame number from 0; its time is `index / fps`.
    pub index: u32,
    /// The key blended from.
    pub from: Key,
    /// The key blended toward (equal to `from` for a hold).
    pub to: Key,
    /// The position in the strip from `from` to `to`, 0 to 4. Index 0 is `from` itself.
    pub offset: u8,
    /// The phone this frame belongs to.
    pub phone: Phone,
    /// The index of that phone in the engine's phone sequence (pauses filled into gaps count).
    pub phone_index: u32,
    /// The eyes layer.
    pub eyes: Eyes,
    /// The emotion overlay, if one plays.
    pub emotion: Option<Emotion>,
}

impl Frame {
    /// The time of the frame's start, in seconds.
    pub fn time(&self, fps: f64) -> f64 {
        f64::from(self.index) / fps
    }

    /// The strip file and the image in it that this frame shows. Strips are stored once per
    /// unordered pair, low key first; going from the high key to the low one reads the strip
    /// backwards (METHOD.md 4). A hold shows the keyframe itself.
    pub fn image(&self) -> Image {
        strip_image(self.from, self.to, self.offset)
    }

    /// The keyframe nearest to what this frame shows: `from` for offsets 0 to 2, `to` for 3 and 4.
    pub fn nearest_key(&self) -> Key {
        if self.offset * 2 < STRIP_LEN - 1 {
            self.from
        } else {
            self.to
        }
    }
}

/// An image to show: a keyframe, or an in-between of a strip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Image {
    /// A keyframe.
    Key(Key),
    /// Image `index` (1 to 4) of the strip between `low` and `high` (`low < high`).
    Strip {
        /// The lower key of the pair.
        low: Key,
        /// The higher key of the pair.
        high: Key,
        /// 1 to 4.
        index: u8,
    },
}

/// The image shown at `offset` of the blend from `from` to `to`.
pub fn strip_image(from: Key, to: Key, offset: u8) -> Image {
    let last = STRIP_LEN - 1;
    let offset = offset.min(last);
    if from == to || offset == 0 {
        return Image::Key(from);
    }
    if offset == last {
        return Image::Key(to);
    }
    if from < to {
        Image::Strip {
            low: from,
            high: to,
            index: offset,
        }
    } else {
        Image::Strip {
            low: to,
            high: from,
            index: last - offset,
        }
    }
}

/// The keys a phone showed: one, or a diphthong's two.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keys {
    /// One key.
    One(Key),
    /// Both keys of a diphthong.
    Two(Key, Key),
}

impl Keys {
    /// The first key.
    pub fn first(self) -> Key {
        match self {
            Keys::One(k) | Keys::Two(k, _) => k,
        }
    }

    /// The key the phone ends on, which it blends away from.
    pub fn last(self) -> Key {
        match self {
            Keys::One(k) | Keys::Two(_, k) => k,
        }
    }
}

impl fmt::Display for Keys {
    /// `8`, or `8>3` for a diphthong that used both keys.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Keys::One(k) => write!(f, "{k}"),
            Keys::Two(a, b) => write!(f, "{a}>{b}"),
        }
    }
}

/// One phone as the rules placed it: a row of X-sheet 1 plus its range of frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhoneRecord {
    /// Index in the engine's phone sequence.
    pub index: u32,
    /// The phone.
    pub phone: Phone,
    /// Start, in seconds, as the cut said.
    pub start: f64,
    /// End, in seconds, as the cut said.
    pub end: f64,
    /// The frames the X-sheet gave it, before any rule moved a boundary.
    pub sheet_frames: u32,
    /// The first frame it shows, after the rules.
    pub first_frame: u32,
    /// How many frames it shows, after the rules (0 only when no neighbour could spare one).
    pub frames: u32,
    /// The keys it showed.
    pub keys: Keys,
    /// The word it belongs to, as an index into the words given to the engine.
    pub word: Option<u32>,
}

/// One word as the rules placed it: a row of X-sheet 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WordRecord {
    /// Index into the words given to the engine.
    pub index: u32,
    /// Start, in seconds, as the cut said.
    pub start: f64,
    /// End, in seconds, as the cut said.
    pub end: f64,
    /// The index of its first phone, when it has phones.
    pub first_phone: Option<u32>,
    /// How many phones it has.
    pub phones: u32,
    /// Its first frame. The first word starts at frame 0, taking the pause before it.
    pub first_frame: u32,
    /// Its frames. The last word takes the pause after it (thesis Table 5.2).
    pub frames: u32,
    /// The emotion tagged on it.
    pub emotion: Option<Emotion>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(n: u8) -> Key {
        Key::new(n).expect("key")
    }

    #[test]
    fn strips_read_backwards_from_the_high_key() {
        assert_eq!(strip_image(key(2), key(8), 0), Image::Key(key(2)));
        assert_eq!(
            strip_image(key(2), key(8), 1),
            Image::Strip {
                low: key(2),
                high: key(8),
                index: 1
            }
        );
        // 8 -> 2 at offset 1 is image 4 of the 2-8 strip (5 - k).
        assert_eq!(
            strip_image(key(8), key(2), 1),
            Image::Strip {
                low: key(2),
                high: key(8),
                index: 4
            }
        );
        assert_eq!(strip_image(key(3), key(3), 4), Image::Key(key(3)));
    }

    #[test]
    fn keys_display_as_in_xsheet_1() {
        assert_eq!(Keys::One(key(8)).to_string(), "8");
        assert_eq!(Keys::Two(key(8), key(3)).to_string(), "8>3");
    }
}

/// A whole animation, as a batch run of the engine leaves it: what every file exporter reads.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Animation {
    /// Frames per second.
    pub fps: f64,
    /// Length in seconds: the end of the last cut.
    pub duration: f64,
    /// The alphabet the cuts were read in (X-sheet 1's first column).
    pub alphabet: crate::Alphabet,
    /// Every frame, in order, numbered from 0 without gaps.
    pub frames: Vec<Frame>,
    /// Every phone, in order, including pauses filled into gaps between cuts.
    pub phones: Vec<PhoneRecord>,
    /// The words as given, with their text and tags.
    pub words: Vec<crate::WordCut>,
    /// Where each word landed; `word_records[i]` belongs to `words[i]`.
    pub word_records: Vec<WordRecord>,
}
