//! Pronunciations for words the dictionary lacks, from eSpeak NG's letter-to-sound rules.
//!
//! eSpeak NG is GPL, so it is run as a program (`espeak-ng -q -x`), never linked. Its mnemonics
//! are read with the eSpeak table of `xsheet_core::phoneset`.

use std::process::Command;

use xsheet_core::phoneset::transcribe;
use xsheet_core::{Alphabet, Error, Phone};

/// The pronunciation eSpeak NG gives a word (US English voice).
pub fn espeak(word: &str) -> Result<Vec<Phone>, Error> {
    let out = Command::new("espeak-ng")
        .args(["-q", "-x", "-v", "en-us", "--"])
        .arg(word)
        .output()
        .map_err(|e| {
            Error::Config(format!(
                "'{word}' is not in the dictionary, and eSpeak NG (espeak-ng) could not be run for its pronunciation: {e} (Debian: apt-get install espeak-ng)"
            ))
        })?;
    if !out.status.success() {
        return Err(Error::Config(format!(
            "espeak-ng failed on '{word}': {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let phones: Vec<Phone> = transcribe(Alphabet::Espeak, &text)?
        .into_iter()
        .flatten()
        .collect();
    if phones.is_empty() {
        return Err(Error::Config(format!(
            "espeak-ng gave no phones for '{word}'"
        )));
    }
    Ok(phones)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn espeak_spells_unknown_words() {
        if Command::new("espeak-ng").arg("--version").output().is_err() {
            eprintln!("skipped: espeak-ng is not installed");
            return;
        }
        let p = espeak("xsheet").expect("pronounced");
        assert!(p.contains(&Phone::S) && p.contains(&Phone::Iy), "{p:?}");
    }
}
