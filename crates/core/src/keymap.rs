//! Keyframes and the phone→keyframe table (METHOD.md section 3, thesis Table 4.3).

use crate::{Error, Phone};
use std::fmt;

/// One of the 8 keyframes of an avatar, 1 to 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Key(u8);

impl Key {
    /// Keyframe 1: neutral, closed (rest).
    pub const REST: Key = Key(1);
    /// Keyframe 2: lips together or nearly (bilabials).
    pub const LIPS: Key = Key(2);
    /// The number of keyframes an avatar has.
    pub const COUNT: u8 = 8;

    /// A keyframe from its number, if it is 1 to 8.
    pub const fn new(n: u8) -> Option<Key> {
        if n >= 1 && n <= Self::COUNT {
            Some(Key(n))
        } else {
            None
        }
    }

    /// The keyframe's number, 1 to 8.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// All 8 keyframes in order.
    pub fn all() -> impl Iterator<Item = Key> {
        (1..=Self::COUNT).map(Key)
    }

    /// What the keyframe shows, as METHOD.md section 3 describes it.
    pub fn description(self) -> &'static str {
        match self.0 {
            1 => "rest: neutral, closed",
            2 => "lips together or nearly",
            3 => "versatile mid",
            4 => "teeth close, lips spread",
            5 => "mid-open",
            6 => "rounded",
            7 => "tongue visible",
            _ => "wide open",
        }
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// How a phone maps to keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeySpec {
    /// One keyframe.
    Single(Key),
    /// A diphthong: its first key, then its second when the phone has frames enough.
    Diphthong(Key, Key),
    /// An allophone: one key at the start of a word, another elsewhere.
    Allophone {
        /// The key before the first vowel of a word.
        at_start: Key,
        /// The key elsewhere.
        elsewhere: Key,
    },
}

impl KeySpec {
    /// The key shown first, or alone: a diphthong's first key, an allophone's form chosen by
    /// `at_start`.
    pub fn first(self, at_start: bool) -> Key {
        match self {
            KeySpec::Single(k) | KeySpec::Diphthong(k, _) => k,
            KeySpec::Allophone {
                at_start: s,
                elsewhere: e,
            } => {
                if at_start {
                    s
                } else {
                    e
                }
            }
        }
    }
}

const fn k(n: u8) -> Key {
    Key(n)
}

const fn one(n: u8) -> KeySpec {
    KeySpec::Single(Key(n))
}

const fn two(a: u8, b: u8) -> KeySpec {
    KeySpec::Diphthong(Key(a), Key(b))
}

const fn allo(at_start: u8, elsewhere: u8) -> KeySpec {
    KeySpec::Allophone {
        at_start: k(at_start),
        elsewhere: k(elsewhere),
    }
}

/// The default avatar's table: thesis Table 4.3 as METHOD.md section 3 settles it. Indexed by
/// [`Phone`] discriminant, so it must list every phone in [`Phone::all`] order.
const DEFAULT_TABLE: [(Phone, KeySpec); 41] = {
    use Phone::*;
    [
        (Aa, one(8)),
        (Ae, one(8)),
        (Ah, one(5)),
        (Ao, one(8)),
        (Aw, two(6, 3)),
        (Ax, two(6, 3)),
        (Ay, two(8, 3)),
        (B, one(2)),
        (Ch, one(3)),
        (D, allo(2, 4)),
        (Dh, one(7)),
        (Eh, one(5)),
        (Er, one(3)),
        (Ey, two(8, 5)),
        (F, one(2)),
        (G, one(4)),
        (Hh, one(3)),
        (Ih, one(5)),
        (Iy, one(4)),
        (Jh, one(3)),
        (K, one(4)),
        (L, allo(7, 3)),
        (M, one(2)),
        (N, one(2)),
        (Ng, one(4)),
        (Ow, two(3, 1)),
        (Oy, two(3, 1)),
        (P, one(2)),
        (R, one(3)),
        (S, one(4)),
        (Sh, one(3)),
        (T, one(2)),
        (Th, one(2)),
        (Uh, one(3)),
        (Uw, one(6)),
        (V, allo(2, 4)),
        (W, one(3)),
        (Y, one(3)),
        (Z, one(4)),
        (Zh, one(4)),
        (Pau, one(1)),
    ]
};

/// A phone→keyframe table. The default is the thesis's; an avatar may override any row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyMap {
    specs: [KeySpec; 41],
}

impl Default for KeyMap {
    fn default() -> Self {
        let mut specs = [KeySpec::Single(Key::REST); 41];
        for (phone, spec) in DEFAULT_TABLE {
            specs[phone as usize] = spec;
        }
        KeyMap { specs }
    }
}

impl KeyMap {
    /// The mapping of one phone.
    pub fn spec(&self, phone: Phone) -> KeySpec {
        self.specs[phone as usize]
    }

    /// Replaces the mapping of one phone. `pau` always stays keyframe 1: the rest pose is what the
    /// pause rules and blinks are built on.
    pub fn set(&mut self, phone: Phone, spec: KeySpec) -> Result<(), Error> {
        if phone == Phone::Pau && spec != KeySpec::Single(Key::REST) {
            return Err(Error::Config("pau must map to keyframe 1".into()));
        }
        self.specs[phone as usize] = spec;
        Ok(())
    }

    /// Parses a mapping written as `8`, `8>3` (diphthong) or `7/3` (allophone: at start / elsewhere).
    pub fn parse_spec(text: &str) -> Result<KeySpec, Error> {
        let key = |s: &str| {
            s.trim()
                .parse::<u8>()
                .ok()
                .and_then(Key::new)
                .ok_or_else(|| Error::Config(format!("'{s}' is not a keyframe 1 to 8")))
        };
        if let Some((a, b)) = text.split_once('>') {
            Ok(KeySpec::Diphthong(key(a)?, key(b)?))
        } else if let Some((a, b)) = text.split_once('/') {
            Ok(KeySpec::Allophone {
                at_start: key(a)?,
                elsewhere: key(b)?,
            })
        } else {
            Ok(KeySpec::Single(key(text)?))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_table_is_in_phone_order() {
        for (i, (phone, _)) in DEFAULT_TABLE.iter().enumerate() {
            assert_eq!(*phone as usize, i);
        }
    }

    /// Thesis Table 4.3, transcribed independently of the table above (one-key forms; the
    /// allophones' at-start form first).
    #[test]
    fn matches_thesis_table_4_3() {
        let table = "aa 8 ae 8 ah 5 ao 8 aw 6>3 ax 6>3 ay 8>3 b 2 ch 3 d 2/4 dh 7 eh 5 er 3 \
                     ey 8>5 f 2 g 4 hh 3 ih 5 iy 4 jh 3 k 4 l 7/3 m 2 n 2 ng 4 ow 3>1 oy 3>1 \
                     p 2 r 3 s 4 sh 3 t 2 th 2 uh 3 uw 6 v 2/4 w 3 y 3 z 4 zh 4 pau 1";
        let map = KeyMap::default();
        let words: Vec<&str> = table.split_whitespace().collect();
        assert_eq!(words.len(), 82);
        for pair in words.chunks(2) {
            let phone = Phone::from_arpabet(pair[0]).expect("phone");
            let spec = KeyMap::parse_spec(pair[1]).expect("spec");
            assert_eq!(map.spec(phone), spec, "{}", pair[0]);
        }
    }

    #[test]
    fn bad_specs_are_errors() {
        assert!(KeyMap::parse_spec("9").is_err());
        assert!(KeyMap::parse_spec("0").is_err());
        assert!(KeyMap::parse_spec("3>").is_err());
        assert!(KeyMap::parse_spec("x/1").is_err());
        let mut map = KeyMap::default();
        assert!(map.set(Phone::Pau, KeySpec::Single(Key::LIPS)).is_err());
    }
}
