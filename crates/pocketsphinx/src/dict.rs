//! The pronouncing dictionary: CMUdict as PocketSphinx ships it (`word PH ON ES`, alternatives as
//! `word(2)`), read into a map from word to its pronunciations.

use std::collections::HashMap;
use std::path::Path;

use xsheet_core::{Error, Location, Phone};

/// Word → pronunciations, in the dictionary's order (the first is the most common).
#[derive(Debug, Clone, Default)]
pub struct Dictionary {
    words: HashMap<String, Vec<Vec<Phone>>>,
}

pub use xsheet_core::words::normalize;

impl Dictionary {
    /// Reads a dictionary file. Lines that do not parse are errors naming the line.
    pub fn load(path: &Path) -> Result<Dictionary, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::from(e).in_file(path))?;
        Self::parse(&text).map_err(|e| e.in_file(path))
    }

    /// Parses dictionary text.
    pub fn parse(text: &str) -> Result<Dictionary, Error> {
        let mut words: HashMap<String, Vec<Vec<Phone>>> = HashMap::with_capacity(140_000);
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with(";;;") {
                continue;
            }
            let mut fields = line.split_whitespace();
            let Some(head) = fields.next() else { continue };
            let word = match head.rfind('(') {
                Some(open) if head.ends_with(')') => &head[..open],
                _ => head,
            };
            let mut pron = Vec::new();
            for label in fields {
                if label.starts_with('#') {
                    break; // a comment after the pronunciation
                }
                let phone = Phone::from_arpabet(label).ok_or_else(|| Error::UnknownPhone {
                    label: label.to_string(),
                    alphabet: "ARPAbet",
                    at: Location::line(i + 1),
                })?;
                pron.push(phone);
            }
            if pron.is_empty() {
                return Err(Error::parse(
                    i + 1,
                    format!("'{word}' has no pronunciation"),
                ));
            }
            words.entry(word.to_lowercase()).or_default().push(pron);
        }
        Ok(Dictionary { words })
    }

    /// The pronunciations of a word (normalised first), if the dictionary has it.
    pub fn get(&self, word: &str) -> Option<&[Vec<Phone>]> {
        self.words.get(&normalize(word)).map(Vec::as_slice)
    }

    /// Adds a pronunciation.
    pub fn insert(&mut self, word: &str, pron: Vec<Phone>) {
        self.words.entry(normalize(word)).or_default().push(pron);
    }

    /// How many words.
    pub fn len(&self) -> usize {
        self.words.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_alternatives() {
        let d = Dictionary::parse("a AH\na(2) EY\nhide HH AY D\n").expect("parses");
        assert_eq!(d.get("A").map(<[_]>::len), Some(2));
        assert_eq!(
            d.get("hide,"),
            Some(&[vec![Phone::Hh, Phone::Ay, Phone::D]][..])
        );
        assert!(Dictionary::parse("x QQ\n").is_err());
    }
}
