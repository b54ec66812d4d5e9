//! A phoneme source that reads cuts from a file written by any other tool.

use std::path::PathBuf;

use xsheet_core::source::{Audio, PhonemeSource};
use xsheet_core::{Cuts, Error};

use crate::{read_file, ReadOptions};

/// Cuts from a file, in any format `xsheet_cuts` reads. The audio is not looked at.
#[derive(Debug, Clone)]
pub struct CutFile {
    /// The cut file.
    pub path: PathBuf,
    /// Its format, or `None` to detect it.
    pub format: Option<String>,
    /// How to read it.
    pub options: ReadOptions,
}

impl PhonemeSource for CutFile {
    fn name(&self) -> &str {
        "file"
    }

    fn cuts(&mut self, _audio: Audio<'_>, transcript: Option<&str>) -> Result<Cuts, Error> {
        let mut cuts = read_file(&self.path, self.format.as_deref(), &self.options)?.cuts;
        if let Some(text) = transcript {
            if !cuts.words.is_empty() {
                crate::transcript::apply_transcript(&mut cuts.words, text)?;
            }
        }
        Ok(cuts)
    }
}
