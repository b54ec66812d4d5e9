//! Converts cuts between formats with the crate's own readers and writers. `tools/make-fixtures`
//! uses it to make every format's sample from the same Festival timings.
//!
//! ```text
//! convert PHONES [--words WORDS] --to FORMAT
//! ```
//!
//! PHONES is any cut file (the format from its extension or content). WORDS is a words file
//! (a Festival `.words`, a TIMIT `.wrd`, ...); each word's start is moved past the pauses at its
//! beginning (a Festival `.words` gives only ends). FORMAT is a writer's name, or `timit-words`,
//! `festival-words`, `sphinx-words` for the words alone. The result goes to standard output.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use xsheet_cuts::{festival, read_file, read_words_file, sphinx, timit, writer_for, ReadOptions};

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut phones: Option<PathBuf> = None;
    let mut words: Option<PathBuf> = None;
    let mut to: Option<String> = None;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--words" => words = args.next().map(PathBuf::from),
            "--to" => to = args.next(),
            _ if phones.is_none() => phones = Some(PathBuf::from(arg)),
            _ => return Err(format!("unexpected argument '{arg}'")),
        }
    }
    let (Some(phones), Some(to)) = (phones, to) else {
        return Err("usage: convert PHONES [--words WORDS] --to FORMAT".into());
    };
    let mut cuts = read_file(&phones, None, &ReadOptions::default())
        .map_err(|e| e.to_string())?
        .cuts;
    if let Some(words) = words {
        let mut list = read_words_file(&words, None).map_err(|e| e.to_string())?;
        festival::snap_word_starts(&mut list, &cuts.phones);
        cuts.words = list;
    }
    let mut out = Vec::new();
    let written = match to.as_str() {
        "timit-words" => timit::write_words(&cuts.words, &mut out),
        "festival-words" => festival::write_words(&cuts.words, &mut out),
        "sphinx-words" => sphinx::write_words(&cuts.words, &mut out),
        name => writer_for(name)
            .map_err(|e| e.to_string())?
            .write(&cuts, &mut out),
    };
    written.map_err(|e| e.to_string())?;
    std::io::stdout().write_all(&out).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("convert: {e}");
            ExitCode::FAILURE
        }
    }
}
