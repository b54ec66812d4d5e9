//! The internal phone set: ARPAbet's 39 phones, the schwa `ax` that the thesis maps, and `pau`.

use std::fmt;
use std::str::FromStr;

/// One phone of the internal set.
///
/// This is ARPAbet as CMUdict uses it (39 phones), plus `ax` (schwa, which TIMIT, Festival and the
/// thesis's Table 4.3 all use) and `pau` (silence). Every other alphabet maps into it through the
/// tables in [`crate::phoneset`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Phone {
    Aa,
    Ae,
    Ah,
    Ao,
    Aw,
    Ax,
    Ay,
    B,
    Ch,
    D,
    Dh,
    Eh,
    Er,
    Ey,
    F,
    G,
    Hh,
    Ih,
    Iy,
    Jh,
    K,
    L,
    M,
    N,
    Ng,
    Ow,
    Oy,
    P,
    R,
    S,
    Sh,
    T,
    Th,
    Uh,
    Uw,
    V,
    W,
    Y,
    Z,
    Zh,
    Pau,
}

/// The phonetic class of a phone, as the rules see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Manner {
    /// A vowel, including diphthongs and r-coloured vowels.
    Vowel,
    /// A consonant.
    Consonant,
    /// Silence.
    Pause,
}

/// Every phone with its lower-case ARPAbet name and its manner. This table is the one place where
/// the internal phone set is listed.
const PHONES: [(Phone, &str, Manner); 41] = {
    use Manner::{Consonant as Cons, Pause as Sil, Vowel as Vow};
    use Phone::*;
    [
        (Aa, "aa", Vow),
        (Ae, "ae", Vow),
        (Ah, "ah", Vow),
        (Ao, "ao", Vow),
        (Aw, "aw", Vow),
        (Ax, "ax", Vow),
        (Ay, "ay", Vow),
        (B, "b", Cons),
        (Ch, "ch", Cons),
        (D, "d", Cons),
        (Dh, "dh", Cons),
        (Eh, "eh", Vow),
        (Er, "er", Vow),
        (Ey, "ey", Vow),
        (F, "f", Cons),
        (G, "g", Cons),
        (Hh, "hh", Cons),
        (Ih, "ih", Vow),
        (Iy, "iy", Vow),
        (Jh, "jh", Cons),
        (K, "k", Cons),
        (L, "l", Cons),
        (M, "m", Cons),
        (N, "n", Cons),
        (Ng, "ng", Cons),
        (Ow, "ow", Vow),
        (Oy, "oy", Vow),
        (P, "p", Cons),
        (R, "r", Cons),
        (S, "s", Cons),
        (Sh, "sh", Cons),
        (T, "t", Cons),
        (Th, "th", Cons),
        (Uh, "uh", Vow),
        (Uw, "uw", Vow),
        (V, "v", Cons),
        (W, "w", Cons),
        (Y, "y", Cons),
        (Z, "z", Cons),
        (Zh, "zh", Cons),
        (Pau, "pau", Sil),
    ]
};

impl Phone {
    /// All 41 phones, in table order.
    pub fn all() -> impl Iterator<Item = Phone> {
        PHONES.iter().map(|row| row.0)
    }

    /// The lower-case ARPAbet name (`"ay"`, `"pau"`).
    pub fn name(self) -> &'static str {
        PHONES[self as usize].1
    }

    /// The phonetic class.
    pub fn manner(self) -> Manner {
        PHONES[self as usize].2
    }

    /// True for vowels and diphthongs (the nuclei that the allophone and b/p/m rules look for).
    pub fn is_vowel(self) -> bool {
        self.manner() == Manner::Vowel
    }

    /// True for `pau`.
    pub fn is_pause(self) -> bool {
        self == Phone::Pau
    }

    /// True for the stops and affricates that a TIMIT closure joins.
    pub fn is_stop_or_affricate(self) -> bool {
        matches!(
            self,
            Phone::B | Phone::D | Phone::G | Phone::P | Phone::T | Phone::K | Phone::Ch | Phone::Jh
        )
    }

    /// Parses an ARPAbet name, case-insensitively, with CMUdict stress digits (`AY1`) accepted and
    /// stripped. Returns `None` for anything else.
    pub fn from_arpabet(label: &str) -> Option<Phone> {
        let trimmed = label.trim_end_matches(['0', '1', '2']);
        if trimmed.is_empty() || trimmed.len() > 3 {
            return None;
        }
        let mut buf = [0u8; 3];
        for (dst, src) in buf.iter_mut().zip(trimmed.bytes()) {
            *dst = src.to_ascii_lowercase();
        }
        let lower = std::str::from_utf8(&buf[..trimmed.len()]).ok()?;
        PHONES.iter().find(|row| row.1 == lower).map(|row| row.0)
    }

    /// The phone from its index in [`Phone::all`], for compact storage.
    pub fn from_index(index: u8) -> Option<Phone> {
        PHONES.get(usize::from(index)).map(|row| row.0)
    }
}

impl fmt::Display for Phone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Phone {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Phone::from_arpabet(s).ok_or_else(|| crate::Error::UnknownPhone {
            label: s.to_string(),
            alphabet: "ARPAbet",
            at: crate::Location::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_order_matches_discriminants() {
        for (i, row) in PHONES.iter().enumerate() {
            assert_eq!(row.0 as usize, i, "{}", row.1);
        }
    }

    #[test]
    fn arpabet_set_is_39_plus_ax_plus_pau() {
        let consonants = Phone::all()
            .filter(|p| p.manner() == Manner::Consonant)
            .count();
        let vowels = Phone::all().filter(|p| p.is_vowel()).count();
        // CMUdict: 24 consonants and 15 vowels; the thesis adds ax.
        assert_eq!(consonants, 24);
        assert_eq!(vowels, 16);
    }

    #[test]
    fn cmudict_stress_is_stripped() {
        assert_eq!(Phone::from_arpabet("AY1"), Some(Phone::Ay));
        assert_eq!(Phone::from_arpabet("ah0"), Some(Phone::Ah));
        assert_eq!(Phone::from_arpabet("ER2"), Some(Phone::Er));
        assert_eq!(Phone::from_arpabet("PAU"), Some(Phone::Pau));
        assert_eq!(Phone::from_arpabet("xx"), None);
        assert_eq!(Phone::from_arpabet("1"), None);
        assert_eq!(Phone::from_arpabet("ayyy"), None);
    }
}
