//! Readers and writers of phoneme cuts.
//!
//! Every format is one module holding one [`CutReader`] and one [`CutWriter`]. A reader only
//! splits its text into labelled spans ([`RawCuts`]); mapping the labels into the internal phone
//! set and checking order and overlap is shared ([`finish`]), so every format reports errors the
//! same way, naming the file, the line and what was wrong.

use std::path::Path;

use xsheet_core::phoneset::{self, LabelSpan, MapOptions, Warning};
use xsheet_core::{Alphabet, Cuts, Emotion, EmotionScope, Error, PhoneCut, WordCut};

// One module per format. Each defines a unit struct implementing both traits. `source`
// holds [`source::CutFile`], the phoneme source that reads cuts from a file.
// (Modules are added here by the files that implement them.)
pub mod festival;
pub mod htk;
pub mod json;
pub mod mbrola;
pub mod source;
pub mod sphinx;
pub mod textgrid;
pub mod timit;
pub mod transcript;
pub mod tsv;

/// What a reader found, before labels are mapped to phones.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawCuts {
    /// Labelled phone spans, in file order, with their lines.
    pub phones: Vec<LabelSpan>,
    /// Word spans, where the format carries words; the label is the word's text.
    pub words: Vec<LabelSpan>,
    /// The alphabet the format implies (TIMIT for `.phn`), or `None` to detect it.
    pub alphabet: Option<Alphabet>,
    /// For formats that carry them (our JSON): each word's emotion tag and whether it ends a
    /// sentence, in the order of `words`. Empty when the format has none.
    pub word_marks: Vec<WordMarks>,
}

/// What a file says about one word beyond its span: its emotion tag, whether it ends a
/// sentence, and the recogniser's confidence in it.
pub type WordMarks = (Option<(Emotion, EmotionScope)>, bool, Option<f32>);

/// How to read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    /// Alphabet and leniency of label mapping.
    pub map: MapOptions,
    /// For TextGrid: the name of the phone tier (default: the first of `phones`, `phone`,
    /// `phonemes`, `segments`, `MAU`, else the first interval tier).
    pub tier: Option<String>,
    /// For TextGrid: the name of the word tier (default: `words`, `word`, `ORT`).
    pub word_tier: Option<String>,
    /// For sample-based formats (TIMIT): samples per second; default 16000.
    pub sample_rate: Option<f64>,
}

/// A format's reader: text in, labelled spans out.
pub trait CutReader: Sync {
    /// The format's name, as `--format` and error messages say it (`"textgrid"`).
    fn name(&self) -> &'static str;
    /// File extensions, lower case without the dot.
    fn extensions(&self) -> &'static [&'static str];
    /// True when `text` looks like this format (used when the extension does not decide).
    fn sniff(&self, text: &str) -> bool;
    /// Splits the text into labelled spans. Errors name the line.
    fn read(&self, text: &str, options: &ReadOptions) -> Result<RawCuts, Error>;
}

/// A format's writer.
pub trait CutWriter: Sync {
    /// The format's name.
    fn name(&self) -> &'static str;
    /// Writes the cuts. Phones are written in ARPAbet (lower case) unless the format has its own
    /// alphabet (TIMIT writes TIMIT labels, MBROLA X-SAMPA).
    fn write(&self, cuts: &Cuts, out: &mut dyn std::io::Write) -> Result<(), Error>;
}

/// Cuts read from a file, and what `--lenient` had to map.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadResult {
    /// The cuts.
    pub cuts: Cuts,
    /// Warnings, each naming its line.
    pub warnings: Vec<Warning>,
}

/// Maps a reader's raw spans to phones and checks them: the step every reader shares.
pub fn finish(raw: RawCuts, options: &ReadOptions) -> Result<ReadResult, Error> {
    let map = MapOptions {
        alphabet: options.map.alphabet.or(raw.alphabet),
        lenient: options.map.lenient,
    };
    let mapping = phoneset::convert(&raw.phones, map)?;
    let lines: Vec<usize> = mapping.phones.iter().map(|(_, line)| *line).collect();
    let phones: Vec<PhoneCut> = mapping.phones.into_iter().map(|(cut, _)| cut).collect();
    transcript::check_word_spans(&raw.words)?;
    let mut marks = raw.word_marks.into_iter();
    let words = raw
        .words
        .into_iter()
        .map(|w| (marks.next().unwrap_or_default(), w))
        .filter(|(_, w)| !w.label.trim().is_empty())
        .map(|((emotion, sentence_end, confidence), w)| WordCut {
            emotion,
            sentence_end,
            confidence,
            ..WordCut::new(w.label, w.start, w.end)
        })
        .collect();
    let cuts = Cuts {
        phones,
        words,
        alphabet: mapping.alphabet,
    };
    cuts.validate_with(|i| lines.get(i).copied().filter(|&l| l > 0))?;
    Ok(ReadResult {
        cuts,
        warnings: mapping.warnings,
    })
}

/// Every reader, in the order detection tries them.
pub fn readers() -> Vec<&'static dyn CutReader> {
    READERS.to_vec()
}

/// Every writer.
pub fn writers() -> Vec<&'static dyn CutWriter> {
    WRITERS.to_vec()
}

/// The reader with this name, or for this file's extension, or whose sniff accepts the text.
pub fn reader_for(
    format: Option<&str>,
    path: Option<&Path>,
    text: &str,
) -> Result<&'static dyn CutReader, Error> {
    if let Some(name) = format {
        return by_name(READERS, name, |r| r.name());
    }
    let ext = path
        .and_then(|p| p.extension())
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let by_ext: Vec<&'static dyn CutReader> = READERS
        .iter()
        .copied()
        .filter(|r| ext.as_deref().is_some_and(|e| r.extensions().contains(&e)))
        .collect();
    if let [only] = by_ext.as_slice() {
        return Ok(*only);
    }
    let candidates = if by_ext.is_empty() {
        READERS.to_vec()
    } else {
        by_ext
    };
    candidates
        .into_iter()
        .find(|r| r.sniff(text))
        .ok_or_else(|| Error::Parse {
            at: xsheet_core::Location::default(),
            message: "cannot tell the cut format from the name or the content; give --cut-format"
                .into(),
        })
}

/// The writer with this name.
pub fn writer_for(name: &str) -> Result<&'static dyn CutWriter, Error> {
    by_name(WRITERS, name, |w| w.name())
}

/// The usual file extension of each cut format a writer writes (`textgrid` → `TextGrid`): the
/// one table of them.
pub const EXTENSIONS: &[(&str, &str)] = &[
    ("tsv", "tsv"),
    ("json", "json"),
    ("textgrid", "TextGrid"),
    ("timit", "phn"),
    ("htk", "lab"),
    ("festival", "segs"),
    ("mbrola", "pho"),
    ("sphinx", "sphinx"),
];

/// The usual extension of the format `name` writes (`txt` for one not in [`EXTENSIONS`]).
pub fn extension_for(name: &str) -> &'static str {
    EXTENSIONS
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map_or("txt", |(_, e)| e)
}

/// The entry of a registry with this name (any case), or an error listing the names known.
fn by_name<T: ?Sized>(
    list: &[&'static T],
    name: &str,
    name_of: impl Fn(&T) -> &'static str,
) -> Result<&'static T, Error> {
    list.iter()
        .copied()
        .find(|x| name_of(x).eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            let known: Vec<&str> = list.iter().map(|x| name_of(x)).collect();
            Error::Config(format!(
                "unknown cut format '{name}' (known: {})",
                known.join(", ")
            ))
        })
}

/// Reads a cut file: detects the format, reads, maps and checks. Errors name the file.
pub fn read_file(
    path: &Path,
    format: Option<&str>,
    options: &ReadOptions,
) -> Result<ReadResult, Error> {
    let (reader, text) = open_text(path, format)?;
    read_str(reader, &text, options).map_err(|e| e.in_file(path))
}

/// A file's text and the reader for it. Errors name the file.
fn open_text(path: &Path, format: Option<&str>) -> Result<(&'static dyn CutReader, String), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::from(e).in_file(path))?;
    let text = decode_text(&bytes).map_err(|e| e.in_file(path))?;
    let reader = reader_for(format, Some(path), &text).map_err(|e| e.in_file(path))?;
    Ok((reader, text))
}

/// Reads cuts from text with one reader.
pub fn read_str(
    reader: &dyn CutReader,
    text: &str,
    options: &ReadOptions,
) -> Result<ReadResult, Error> {
    let raw = reader.read(text, options)?;
    finish(raw, options)
}

/// Reads a file of word timings (`--words`): any format's word spans, or, for a file with only
/// one kind of span (a TIMIT `.wrd`, a Festival word file, the thesis's end-time list), its spans
/// taken as words. Silence labels are dropped. Errors name the file and line.
pub fn read_words_file(path: &Path, format: Option<&str>) -> Result<Vec<WordCut>, Error> {
    let (reader, text) = open_text(path, format)?;
    let raw = reader
        .read(&text, &ReadOptions::default())
        .map_err(|e| e.in_file(path))?;
    let spans = if raw.words.is_empty() {
        raw.phones
    } else {
        raw.words
    };
    let words: Vec<WordCut> = spans
        .into_iter()
        .filter(|s| {
            !matches!(
                phoneset::lookup(Alphabet::Arpabet, &s.label),
                Some(phoneset::Mapped::Phones([xsheet_core::Phone::Pau]))
            )
        })
        .map(|s| WordCut::new(s.label, s.start, s.end))
        .collect();
    // Hand-labelled word files (TIMIT's) let neighbours share a phone: the shared part goes to
    // the first word. A word wholly inside the one before is still an error.
    let mut words = words;
    for i in 1..words.len() {
        let prev_end = words[i - 1].end;
        let w = &mut words[i];
        if w.start < prev_end && w.end > prev_end {
            w.start = prev_end;
        }
    }
    let cuts = Cuts {
        words,
        ..Cuts::default()
    };
    cuts.validate().map_err(|e| e.in_file(path))?;
    Ok(cuts.words)
}

/// Decodes a text file: UTF-8 (with or without BOM) or UTF-16 with a BOM (Praat writes both).
/// Binary data is an error, not a guess.
pub fn decode_text(bytes: &[u8]) -> Result<String, Error> {
    let utf16 = |le: bool| {
        let units: Vec<u16> = bytes[2..]
            .chunks_exact(2)
            .map(|c| {
                if le {
                    u16::from_le_bytes([c[0], c[1]])
                } else {
                    u16::from_be_bytes([c[0], c[1]])
                }
            })
            .collect();
        String::from_utf16(&units).map_err(|_| Error::Parse {
            at: xsheet_core::Location::default(),
            message: "not valid UTF-16 text".into(),
        })
    };
    let text = match bytes {
        [0xFF, 0xFE, ..] => utf16(true)?,
        [0xFE, 0xFF, ..] => utf16(false)?,
        [0xEF, 0xBB, 0xBF, rest @ ..] => std::str::from_utf8(rest)
            .map_err(|e| not_text(bytes, e.valid_up_to() + 3))?
            .to_string(),
        _ => std::str::from_utf8(bytes)
            .map_err(|e| not_text(bytes, e.valid_up_to()))?
            .to_string(),
    };
    if let Some(pos) = text.find('\0') {
        let line = text[..pos].matches('\n').count() + 1;
        return Err(Error::parse(
            line,
            "binary data (a NUL byte) in a text file",
        ));
    }
    Ok(text)
}

fn not_text(bytes: &[u8], valid: usize) -> Error {
    let line = bytes[..valid].iter().filter(|&&b| b == b'\n').count() + 1;
    Error::parse(line, "not UTF-8 text (binary data?)")
}

/// Parses a time or number field, naming the line and the field on failure.
pub fn number(field: &str, what: &str, line: usize) -> Result<f64, Error> {
    let v: f64 = field
        .trim()
        .parse()
        .map_err(|_| Error::parse(line, format!("{what} '{field}' is not a number")))?;
    if !v.is_finite() {
        return Err(Error::parse(
            line,
            format!("{what} '{field}' is not finite"),
        ));
    }
    Ok(v)
}

// The registries. Each format module adds itself here.
static READERS: &[&dyn CutReader] = &[
    &textgrid::TextGrid,
    &json::Json,
    &timit::Timit,
    &festival::Festival,
    &htk::Htk,
    &sphinx::Sphinx,
    &mbrola::Mbrola,
    &tsv::Tsv,
];
static WRITERS: &[&dyn CutWriter] = &[
    &textgrid::TextGrid,
    &json::Json,
    &timit::Timit,
    &festival::Festival,
    &htk::Htk,
    &sphinx::Sphinx,
    &mbrola::Mbrola,
    &tsv::Tsv,
];
