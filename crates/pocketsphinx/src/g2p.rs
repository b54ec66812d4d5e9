//! Pronunciations for words the dictionary lacks, from eSpeak NG's letter-to-sound rules.
//!
//! eSpeak NG is GPL, so it is run as a program (`espeak-ng -q -x --sep=|`), never linked. Its
//! mnemonics are read with the eSpeak table of `xsheet_core::phoneset`. `--sep=|` puts a `|`
//! between every two phonemes of a word: `-x` alone writes them with nothing between, and some
//! runs read two ways (`tS` is one phoneme or `t` and `S`, `aU@` one or `aU` and `@`).

use std::process::Command;

use xsheet_core::phoneset::transcribe;
use xsheet_core::{Alphabet, Error, Phone};

/// The pronunciation eSpeak NG gives a word (US English voice).
pub fn espeak(word: &str) -> Result<Vec<Phone>, Error> {
    let out = Command::new("espeak-ng")
        .args(["-q", "-x", "--sep=|", "-v", "en-us", "--"])
        .arg(word)
        .output()
        .map_err(|e| {
            Error::engine_message(format!(
                "'{word}' is not in the dictionary, and eSpeak NG (espeak-ng) could not be run for its pronunciation: {e} (Debian: apt-get install espeak-ng)"
            ))
        })?;
    if !out.status.success() {
        return Err(Error::engine_message(format!(
            "espeak-ng failed on '{word}': {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let phones: Vec<Phone> = transcribe(Alphabet::Espeak, &text)
        .map_err(|e| {
            Error::engine_message(format!(
                "'{word}' is not in the dictionary, and eSpeak NG's pronunciation of it ({}) \
                 could not be read: {e}",
                text.split_whitespace().collect::<Vec<_>>().join(" ")
            ))
        })?
        .into_iter()
        .flatten()
        .collect();
    if phones.is_empty() {
        return Err(Error::engine_message(format!(
            "espeak-ng gave no phones for '{word}'"
        )));
    }
    Ok(phones)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn installed() -> bool {
        let ok = Command::new("espeak-ng").arg("--version").output().is_ok();
        if !ok {
            eprintln!("skipped: espeak-ng is not installed");
        }
        ok
    }

    fn names(phones: &[Phone]) -> String {
        phones
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(" ")
    }

    #[test]
    fn espeak_spells_unknown_words() {
        if !installed() {
            return;
        }
        let p = espeak("xsheet").expect("pronounced");
        assert!(p.contains(&Phone::S) && p.contains(&Phone::Iy), "{p:?}");
    }

    #[test]
    fn espeak_spells_hyphenated_words_numbers_and_abbreviations() {
        if !installed() {
            return;
        }
        // The pronunciations, in ARPAbet, as eSpeak NG 1.51 (en-us) says them. "co-educational"
        // stopped `xsheet cuts` with "no eSpeak phone at '-n@L'": its `@-` is a short schwa.
        for (word, want) in [
            ("co-educational", "k ow eh jh uw k ey sh ax n ax l"),
            ("coeducational", "k ow eh jh uw k ey sh ax n ax l"),
            ("twenty-one", "t w eh n t iy w ah n"),
            ("twenty-first", "t w eh n t iy f er s t"),
            ("1984", "n ay n t iy n hh ah n d r ih d ey t iy f ao r"),
            ("U.S.A.", "y uw eh s ey"),
            ("mother-in-law", "m ah dh er r ih n l ao"),
            // Two phonemes, t and S, that `-x` alone writes as `tS`, the one of "church".
            ("cutshaw", "k ah t sh ao"),
        ] {
            match espeak(word) {
                Ok(p) => assert_eq!(names(&p), want, "{word}"),
                Err(e) => panic!("{word}: {e}"),
            }
        }
    }
}
