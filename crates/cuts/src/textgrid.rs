//! Praat TextGrid files, in the long ("ooTextFile" with `item [1]:`, `xmin = ...`) and the short
//! (values only) text forms.
//!
//! Reading follows Praat's own text reader: the file is a stream of numbers, quoted strings
//! (`"` inside a string is written `""`, and a string may span lines) and flags (`<exists>`); the
//! labels of the long form (`xmin =`, `intervals: size =`), indices in brackets (`[3]`) and
//! comments after `!` are skipped. Both forms therefore read the same way.
//!
//! - Phones come from one interval tier: [`ReadOptions::tier`] by name, else the first of
//!   `phones`, `phone`, `phonemes`, `segments`, `MAU` (case-insensitive), else a tier named
//!   `... - phones` (Montreal Forced Aligner with speakers), else the first interval tier that is
//!   not the word tier.
//! - Words come from [`ReadOptions::word_tier`], else the first of `words`, `word`, `ORT`,
//!   `ORT-MAU`, `... - words`; a file without one has no words.
//! - Point tiers (`TextTier`) are read past and never used; naming one as the phone or word tier
//!   is an error, as is naming a tier that the file does not have (the error lists the tiers).
//! - Empty intervals are silence: their empty label reaches the phone mapping, which reads `""`
//!   as `pau`. Empty intervals of the word tier are gaps between words, not words.
//!
//! Writing gives the long form with a `phones` tier and, when there are words, a `words` tier.
//! Praat wants the intervals of a tier to cover it without gaps, so gaps are written as empty
//! intervals (a gap in the phones reads back as a `pau`).

use std::fmt::Write as _;

use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Cuts, Error, Location};

use crate::{number, CutReader, CutWriter, RawCuts, ReadOptions};

/// Praat TextGrid, long and short text forms.
#[derive(Debug, Clone, Copy, Default)]
pub struct TextGrid;

/// Default phone tier names, in order of preference.
const PHONE_TIERS: [&str; 5] = ["phones", "phone", "phonemes", "segments", "MAU"];
/// Default word tier names, in order of preference.
const WORD_TIERS: [&str; 4] = ["words", "word", "ORT", "ORT-MAU"];

/// Gaps shorter than this (a microsecond) are closed instead of written as empty intervals.
const GAP: f64 = 1e-6;

impl CutReader for TextGrid {
    fn name(&self) -> &'static str {
        "textgrid"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["textgrid"]
    }

    fn sniff(&self, text: &str) -> bool {
        let text = text.trim_start_matches('\u{feff}').trim_start();
        text.starts_with("File type") || text.lines().take(3).any(|l| l.contains("ooTextFile"))
    }

    fn read(&self, text: &str, options: &ReadOptions) -> Result<RawCuts, Error> {
        let tiers = parse(text)?;
        let word_tier = pick_word_tier(&tiers, options.word_tier.as_deref())?;
        let phone_tier = pick_phone_tier(&tiers, options.tier.as_deref(), word_tier)?;
        let phones = tiers[phone_tier].intervals.clone();
        let words = match word_tier {
            Some(w) if w != phone_tier => tiers[w].intervals.clone(),
            _ => Vec::new(),
        };
        crate::transcript::check_word_spans(&words)?;
        Ok(RawCuts {
            phones,
            words,
            alphabet: None,
            word_marks: Vec::new(),
        })
    }
}

/// One tier as read.
#[derive(Debug)]
struct Tier {
    name: String,
    /// `IntervalTier` or `TextTier`.
    class: String,
    /// The intervals (empty for a point tier).
    intervals: Vec<LabelSpan>,
}

impl Tier {
    fn is_interval(&self) -> bool {
        self.class == "IntervalTier"
    }
}

fn tier_list(tiers: &[Tier]) -> String {
    if tiers.is_empty() {
        return "the file has no tiers".into();
    }
    let names: Vec<String> = tiers
        .iter()
        .map(|t| format!("\"{}\" ({})", t.name, t.class))
        .collect();
    format!("tiers in the file: {}", names.join(", "))
}

fn find_named(tiers: &[Tier], name: &str) -> Option<usize> {
    tiers
        .iter()
        .position(|t| t.name == name)
        .or_else(|| tiers.iter().position(|t| t.name.eq_ignore_ascii_case(name)))
}

fn find_interval(tiers: &[Tier], names: &[&str], suffix: &str) -> Option<usize> {
    names
        .iter()
        .find_map(|n| {
            tiers
                .iter()
                .position(|t| t.is_interval() && t.name.trim().eq_ignore_ascii_case(n))
        })
        .or_else(|| {
            tiers.iter().position(|t| {
                t.is_interval()
                    && t.name
                        .trim()
                        .to_ascii_lowercase()
                        .ends_with(&format!(" - {suffix}"))
            })
        })
}

fn no_tier(message: String) -> Error {
    Error::Parse {
        at: Location::default(),
        message,
    }
}

/// A tier named by the user: it must exist and hold intervals.
fn named_tier(tiers: &[Tier], name: &str, role: &str) -> Result<usize, Error> {
    let i = find_named(tiers, name).ok_or_else(|| {
        no_tier(format!(
            "no tier named \"{name}\" for the {role} ({})",
            tier_list(tiers)
        ))
    })?;
    if !tiers[i].is_interval() {
        return Err(no_tier(format!(
            "tier \"{name}\" is a {} (a point tier); the {role} need an interval tier ({})",
            tiers[i].class,
            tier_list(tiers)
        )));
    }
    Ok(i)
}

fn pick_word_tier(tiers: &[Tier], name: Option<&str>) -> Result<Option<usize>, Error> {
    match name {
        Some(name) => named_tier(tiers, name, "words").map(Some),
        None => Ok(find_interval(tiers, &WORD_TIERS, "words")),
    }
}

fn pick_phone_tier(
    tiers: &[Tier],
    name: Option<&str>,
    word_tier: Option<usize>,
) -> Result<usize, Error> {
    if let Some(name) = name {
        return named_tier(tiers, name, "phones");
    }
    find_interval(tiers, &PHONE_TIERS, "phones")
        .or_else(|| {
            tiers
                .iter()
                .enumerate()
                .position(|(i, t)| t.is_interval() && Some(i) != word_tier)
        })
        .or_else(|| tiers.iter().position(Tier::is_interval))
        .ok_or_else(|| {
            no_tier(format!(
                "no interval tier to read phones from ({})",
                tier_list(tiers)
            ))
        })
}

/// A token of Praat's text format.
#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    /// Something that starts like a number (or `inf`/`nan`), unparsed.
    Num(&'a str),
    /// A quoted string, with `""` undone.
    Str(String),
    /// A flag in angle brackets (`exists`, `absent`).
    Flag(&'a str),
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match self {
            Tok::Num(n) => format!("the number {n}"),
            Tok::Str(s) => format!("the string \"{}\"", shorten(s)),
            Tok::Flag(f) => format!("the flag <{f}>"),
        }
    }
}

fn shorten(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if out.len() < s.len() {
        out.push('…');
    }
    out
}

/// Splits Praat text into tokens, skipping labels, `[index]` and `!` comments.
struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | b'\x0b' | b'\x0c')
}

/// Bytes that end a bare word.
fn is_stop(b: u8) -> bool {
    is_space(b) || matches!(b, b'"' | b'<' | b'[' | b'!')
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Self {
        Lexer {
            text,
            pos: 0,
            line: 1,
        }
    }

    fn bytes(&self) -> &'a [u8] {
        self.text.as_bytes()
    }

    fn peek_byte(&self) -> Option<u8> {
        self.bytes().get(self.pos).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let b = self.peek_byte()?;
        self.pos += 1;
        if b == b'\n' {
            self.line += 1;
        }
        Some(b)
    }

    /// The next token and its line, or `None` at the end.
    fn next_token(&mut self) -> Result<Option<(Tok<'a>, usize)>, Error> {
        while let Some(b) = self.peek_byte() {
            let line = self.line;
            match b {
                _ if is_space(b) => {
                    self.bump();
                }
                b'!' => {
                    while let Some(c) = self.peek_byte() {
                        if c == b'\n' {
                            break;
                        }
                        self.bump();
                    }
                }
                b'[' => {
                    self.bump();
                    loop {
                        match self.bump() {
                            Some(b']') => break,
                            Some(_) => {}
                            None => {
                                return Err(Error::parse(
                                    line,
                                    "'[' is never closed by ']' (file truncated?)",
                                ))
                            }
                        }
                    }
                }
                b'"' => {
                    self.bump();
                    return self.string(line).map(|s| Some((Tok::Str(s), line)));
                }
                b'<' => {
                    self.bump();
                    let start = self.pos;
                    loop {
                        match self.peek_byte() {
                            Some(b'>') => break,
                            Some(c) if !is_space(c) => {
                                self.bump();
                            }
                            _ => {
                                return Err(Error::parse(
                                    line,
                                    "'<' of a flag such as <exists> is never closed by '>'",
                                ))
                            }
                        }
                    }
                    let flag = &self.text[start..self.pos];
                    self.bump();
                    return Ok(Some((Tok::Flag(flag), line)));
                }
                _ => {
                    let start = self.pos;
                    while self.peek_byte().is_some_and(|c| !is_stop(c)) {
                        self.bump();
                    }
                    let word = &self.text[start..self.pos];
                    let numeric = matches!(b, b'0'..=b'9' | b'+' | b'-' | b'.')
                        || ["inf", "infinity", "nan"]
                            .iter()
                            .any(|w| word.eq_ignore_ascii_case(w));
                    if numeric {
                        return Ok(Some((Tok::Num(word), line)));
                    }
                    // A label such as `xmin`, `=`, `intervals:`: skipped.
                }
            }
        }
        Ok(None)
    }

    /// The rest of a quoted string, whose opening quote is already read.
    fn string(&mut self, line: usize) -> Result<String, Error> {
        let mut out = String::new();
        let mut start = self.pos;
        loop {
            match self.bump() {
                Some(b'"') => {
                    out.push_str(&self.text[start..self.pos - 1]);
                    if self.peek_byte() == Some(b'"') {
                        self.bump();
                        out.push('"');
                        start = self.pos;
                    } else {
                        return Ok(out);
                    }
                }
                Some(_) => {}
                None => {
                    return Err(Error::parse(
                        line,
                        "a string starting on this line is never closed by '\"' (file truncated?)",
                    ))
                }
            }
        }
    }
}

/// Reads values in order, naming what it expected when the file disagrees.
struct Parser<'a> {
    lex: Lexer<'a>,
}

impl<'a> Parser<'a> {
    fn next(&mut self, what: &dyn Fn() -> String) -> Result<(Tok<'a>, usize), Error> {
        match self.lex.next_token()? {
            Some(t) => Ok(t),
            None => Err(Error::parse(
                self.lex.line,
                format!("the file ends early (truncated?) while reading {}", what()),
            )),
        }
    }

    fn number(&mut self, what: &dyn Fn() -> String) -> Result<(f64, usize), Error> {
        match self.next(what)? {
            (Tok::Num(n), line) => {
                if n.eq_ignore_ascii_case("--undefined--") {
                    return Err(Error::parse(line, format!("{} is --undefined--", what())));
                }
                Ok((number(n, &what(), line)?, line))
            }
            (tok, line) => Err(Error::parse(
                line,
                format!("expected a number for {}, found {}", what(), tok.describe()),
            )),
        }
    }

    fn string(&mut self, what: &dyn Fn() -> String) -> Result<(String, usize), Error> {
        match self.next(what)? {
            (Tok::Str(s), line) => Ok((s, line)),
            (tok, line) => Err(Error::parse(
                line,
                format!("expected a string for {}, found {}", what(), tok.describe()),
            )),
        }
    }

    fn count(&mut self, what: &dyn Fn() -> String) -> Result<u64, Error> {
        match self.next(what)? {
            (Tok::Num(n), line) => n.parse::<u64>().map_err(|_| {
                Error::parse(
                    line,
                    format!("{} '{}' is not a whole number", what(), shorten(n)),
                )
            }),
            (tok, line) => Err(Error::parse(
                line,
                format!("expected a number for {}, found {}", what(), tok.describe()),
            )),
        }
    }
}

/// Parses every tier of a TextGrid.
fn parse(text: &str) -> Result<Vec<Tier>, Error> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(Error::parse(1, "empty input: not a TextGrid"));
    }
    let mut p = Parser {
        lex: Lexer::new(text),
    };
    let not_textgrid = |line: usize, found: &str| {
        Error::parse(
            line,
            format!(
                "not a Praat TextGrid: expected 'File type = \"ooTextFile\"' and 'Object class = \
                 \"TextGrid\"', found {found}"
            ),
        )
    };
    let file_type = match p.lex.next_token()? {
        Some((Tok::Str(s), _)) => s,
        Some((tok, line)) => return Err(not_textgrid(line, &tok.describe())),
        None => return Err(not_textgrid(p.lex.line, "no header")),
    };
    if file_type.starts_with("ooBinaryFile") {
        return Err(Error::parse(
            1,
            "binary TextGrids are not supported; save the TextGrid as a text file in Praat",
        ));
    }
    if !file_type.starts_with("ooTextFile") {
        return Err(not_textgrid(
            1,
            &format!("file type \"{}\"", shorten(&file_type)),
        ));
    }
    let (class, line) = p.string(&|| "the object class".into())?;
    if class.trim() != "TextGrid" {
        return Err(Error::parse(
            line,
            format!(
                "this Praat file holds a \"{}\", not a TextGrid",
                shorten(&class)
            ),
        ));
    }
    p.number(&|| "the start time (xmin) of the TextGrid".into())?;
    p.number(&|| "the end time (xmax) of the TextGrid".into())?;
    let what_size = || "the number of tiers".to_string();
    let size = match p.next(&what_size)? {
        (Tok::Flag("exists"), _) => p.count(&what_size)?,
        (Tok::Flag("absent"), _) => 0,
        (Tok::Num(n), line) => n.parse::<u64>().map_err(|_| {
            Error::parse(
                line,
                format!("{} '{}' is not a whole number", what_size(), shorten(n)),
            )
        })?,
        (tok, line) => {
            return Err(Error::parse(
                line,
                format!(
                    "expected <exists> and the number of tiers, found {}",
                    tok.describe()
                ),
            ))
        }
    };
    let mut tiers = Vec::new();
    for t in 1..=size {
        tiers.push(parse_tier(&mut p, t)?);
    }
    if let Some((tok, line)) = p.lex.next_token()? {
        return Err(Error::parse(
            line,
            format!(
                "{} after the last tier: the file says it has {size} tier(s); is a count wrong?",
                tok.describe()
            ),
        ));
    }
    Ok(tiers)
}

fn parse_tier(p: &mut Parser<'_>, t: u64) -> Result<Tier, Error> {
    let (class, line) = p.string(&|| format!("the class of tier {t}"))?;
    let (name, _) = p.string(&|| format!("the name of tier {t}"))?;
    let tier = |what: &str| format!("{what} of tier {t} (\"{}\")", shorten(&name));
    p.number(&|| tier("the start time (xmin)"))?;
    p.number(&|| tier("the end time (xmax)"))?;
    let mut intervals = Vec::new();
    match class.as_str() {
        "IntervalTier" => {
            let count = p.count(&|| tier("the number of intervals"))?;
            for i in 1..=count {
                let what = |field: &str| tier(&format!("the {field} of interval {i}/{count}"));
                let (start, line) = p.number(&|| what("start time (xmin)"))?;
                let (end, _) = p.number(&|| what("end time (xmax)"))?;
                let (label, _) = p.string(&|| what("text"))?;
                intervals.push(LabelSpan {
                    label: label.trim().to_string(),
                    start,
                    end,
                    line,
                });
            }
        }
        "TextTier" => {
            let count = p.count(&|| tier("the number of points"))?;
            for i in 1..=count {
                let what = |field: &str| tier(&format!("the {field} of point {i}/{count}"));
                p.number(&|| what("time"))?;
                p.string(&|| what("mark"))?;
            }
        }
        other => {
            return Err(Error::parse(
                line,
                format!(
                    "tier {t} has class \"{}\"; expected \"IntervalTier\" or \"TextTier\" (is a count wrong?)",
                    shorten(other)
                ),
            ))
        }
    }
    Ok(Tier {
        name,
        class,
        intervals,
    })
}

impl CutWriter for TextGrid {
    fn name(&self) -> &'static str {
        "textgrid"
    }

    fn write(&self, cuts: &Cuts, out: &mut dyn std::io::Write) -> Result<(), Error> {
        cuts.validate()?;
        let xmax = cuts.duration();
        let phones: Vec<(f64, f64, &str)> = cuts
            .phones
            .iter()
            .map(|c| (c.start, c.end, c.phone.name()))
            .collect();
        let words: Vec<(f64, f64, &str)> = cuts
            .words
            .iter()
            .map(|w| (w.start, w.end, w.word.as_str()))
            .collect();
        let mut tiers = vec![("phones", fill_gaps(&phones, xmax))];
        if !words.is_empty() {
            tiers.push(("words", fill_gaps(&words, xmax)));
        }
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = write_grid(&mut s, xmax, &tiers);
        out.write_all(s.as_bytes())?;
        Ok(())
    }
}

/// Intervals as `(start, end, label)`.
type Intervals<'a> = Vec<(f64, f64, &'a str)>;

/// Intervals covering `0..xmax` without gaps: the spans, with empty intervals in the gaps.
fn fill_gaps<'a>(spans: &[(f64, f64, &'a str)], xmax: f64) -> Intervals<'a> {
    let mut out = Vec::with_capacity(spans.len() + 2);
    let mut cursor = 0.0f64;
    for &(start, end, label) in spans {
        let start = if start > cursor + GAP {
            out.push((cursor, start, ""));
            start
        } else {
            cursor
        };
        let end = end.max(start);
        out.push((start, end, label));
        cursor = end;
    }
    if xmax > cursor + GAP {
        out.push((cursor, xmax, ""));
    }
    out
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

fn write_grid(s: &mut String, xmax: f64, tiers: &[(&str, Intervals<'_>)]) -> std::fmt::Result {
    writeln!(s, "File type = \"ooTextFile\"")?;
    writeln!(s, "Object class = \"TextGrid\"")?;
    writeln!(s)?;
    writeln!(s, "xmin = 0")?;
    writeln!(s, "xmax = {xmax}")?;
    writeln!(s, "tiers? <exists>")?;
    writeln!(s, "size = {}", tiers.len())?;
    writeln!(s, "item []:")?;
    for (t, (name, intervals)) in tiers.iter().enumerate() {
        writeln!(s, "    item [{}]:", t + 1)?;
        writeln!(s, "        class = \"IntervalTier\"")?;
        writeln!(s, "        name = {}", quote(name))?;
        writeln!(s, "        xmin = 0")?;
        writeln!(s, "        xmax = {xmax}")?;
        writeln!(s, "        intervals: size = {}", intervals.len())?;
        for (i, (start, end, label)) in intervals.iter().enumerate() {
            writeln!(s, "        intervals [{}]:", i + 1)?;
            writeln!(s, "            xmin = {start}")?;
            writeln!(s, "            xmax = {end}")?;
            writeln!(s, "            text = {}", quote(label))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_str;
    use xsheet_core::{Phone, PhoneCut, WordCut};

    const LONG: &str = r#"File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0 
xmax = 0.8 
tiers? <exists> 
size = 3 
item []: 
    item [1]:
        class = "IntervalTier" 
        name = "words" 
        xmin = 0 
        xmax = 0.8 
        intervals: size = 3 
        intervals [1]:
            xmin = 0 
            xmax = 0.1 
            text = "" 
        intervals [2]:
            xmin = 0.1 
            xmax = 0.5 
            text = "say ""hi""" 
        intervals [3]:
            xmin = 0.5 
            xmax = 0.8 
            text = "" 
    item [2]:
        class = "TextTier" 
        name = "events" 
        xmin = 0 
        xmax = 0.8 
        points: size = 1 
        points [1]:
            number = 0.3 
            mark = "click" 
    item [3]:
        class = "IntervalTier" 
        name = "phones" 
        xmin = 0 
        xmax = 0.8 
        intervals: size = 4 
        intervals [1]:
            xmin = 0 
            xmax = 0.1 
            text = "" 
        intervals [2]:
            xmin = 0.1 
            xmax = 0.3 
            text = "HH" 
        intervals [3]:
            xmin = 0.3 
            xmax = 0.5 
            text = "AY1" 
        intervals [4]:
            xmin = 0.5 
            xmax = 0.8 
            text = "SIL" 
"#;

    const SHORT: &str = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n0.8\n<exists>\n1\n\"IntervalTier\"\n\"Phone\"\n0\n0.8\n3\n0\n0.1\n\"\"\n0.1\n0.3\n\"hh\"\n0.3\n0.8\n\"ay\"\n";

    fn read(text: &str) -> Result<crate::ReadResult, Error> {
        read_str(&TextGrid, text, &ReadOptions::default())
    }

    fn read_with(text: &str, tier: Option<&str>, word: Option<&str>) -> Result<Cuts, Error> {
        let options = ReadOptions {
            tier: tier.map(str::to_string),
            word_tier: word.map(str::to_string),
            ..ReadOptions::default()
        };
        read_str(&TextGrid, text, &options).map(|r| r.cuts)
    }

    fn err(text: &str) -> String {
        match read(text) {
            Ok(r) => panic!("expected an error, got {:?}", r.cuts),
            Err(e) => e.to_string(),
        }
    }

    fn names(cuts: &Cuts) -> Vec<&'static str> {
        cuts.phones.iter().map(|c| c.phone.name()).collect()
    }

    #[test]
    fn long_form_picks_phones_and_words_by_name() {
        let cuts = read(LONG).expect("reads").cuts;
        assert_eq!(names(&cuts), ["pau", "hh", "ay", "pau"]);
        assert_eq!(cuts.words, vec![WordCut::new("say \"hi\"", 0.1, 0.5)]);
        assert_eq!(cuts.phones[2], PhoneCut::new(Phone::Ay, 0.3, 0.5));
    }

    #[test]
    fn short_form_reads_the_same() {
        let cuts = read(SHORT).expect("reads").cuts;
        assert_eq!(names(&cuts), ["pau", "hh", "ay"]);
        assert!(cuts.words.is_empty());
    }

    #[test]
    fn utf16_and_bom() {
        let mut bytes = vec![0xFF, 0xFE];
        for u in SHORT.encode_utf16() {
            bytes.extend_from_slice(&u.to_le_bytes());
        }
        let text = crate::decode_text(&bytes).expect("utf-16");
        assert!(TextGrid.sniff(&text));
        assert_eq!(
            names(&read(&text).expect("reads").cuts),
            ["pau", "hh", "ay"]
        );
        let with_bom = format!("\u{feff}{SHORT}");
        assert!(TextGrid.sniff(&with_bom));
        assert!(read(&with_bom).is_ok());
    }

    #[test]
    fn tiers_by_option() {
        // The word tier read as phones fails on its label, naming the line.
        let e = read_with(LONG, Some("WORDS"), Some("phones")).expect_err("fails");
        assert!(e.to_string().contains("line 20"), "{e}");
        let e = read_with(LONG, Some("nope"), None)
            .expect_err("fails")
            .to_string();
        assert!(e.contains("no tier named \"nope\""), "{e}");
        assert!(
            e.contains(
                "\"words\" (IntervalTier), \"events\" (TextTier), \"phones\" (IntervalTier)"
            ),
            "{e}"
        );
        let e = read_with(LONG, Some("events"), None)
            .expect_err("fails")
            .to_string();
        assert!(e.contains("point tier"), "{e}");
        let e = read_with(LONG, None, Some("ort"))
            .expect_err("fails")
            .to_string();
        assert!(e.contains("no tier named \"ort\" for the words"), "{e}");
    }

    #[test]
    fn first_interval_tier_that_is_not_words_is_the_fallback() {
        let text = LONG.replace("\"phones\"", "\"segs\"");
        let cuts = read(&text).expect("reads").cuts;
        assert_eq!(names(&cuts), ["pau", "hh", "ay", "pau"]);
        assert_eq!(cuts.words.len(), 1);
        let mfa = LONG
            .replace("\"phones\"", "\"spk1 - phones\"")
            .replace("\"words\"", "\"spk1 - words\"");
        let cuts = read(&mfa).expect("reads").cuts;
        assert_eq!(names(&cuts), ["pau", "hh", "ay", "pau"]);
        assert_eq!(cuts.words.len(), 1);
    }

    fn sample() -> Cuts {
        Cuts {
            phones: vec![
                PhoneCut::new(Phone::Pau, 0.0, 0.22),
                PhoneCut::new(Phone::W, 0.22, 0.3),
                PhoneCut::new(Phone::Uh, 0.3, 0.35),
                PhoneCut::new(Phone::D, 0.35, 0.39),
                PhoneCut::new(Phone::Pau, 0.39, 0.6),
                PhoneCut::new(Phone::M, 0.6, 0.7),
                PhoneCut::new(Phone::Iy, 0.7, 0.9123456789),
            ],
            words: vec![
                WordCut::new("would", 0.22, 0.39),
                WordCut::new("\"me\"", 0.6, 0.9123456789),
            ],
            alphabet: xsheet_core::Alphabet::Arpabet,
        }
    }

    fn write(cuts: &Cuts) -> String {
        let mut out = Vec::new();
        TextGrid.write(cuts, &mut out).expect("writes");
        String::from_utf8(out).expect("utf-8")
    }

    #[test]
    fn round_trip() {
        let cuts = sample();
        let text = write(&cuts);
        assert!(TextGrid.sniff(&text));
        let back = read(&text).expect("reads back").cuts;
        assert_eq!(back, cuts);
        // And read → write → read of a Praat file.
        let first = read(LONG).expect("reads").cuts;
        let again = read(&write(&first)).expect("reads").cuts;
        assert_eq!(again, first);
        let first = read(SHORT).expect("reads").cuts;
        assert_eq!(read(&write(&first)).expect("reads").cuts, first);
    }

    #[test]
    fn gaps_are_written_as_empty_intervals() {
        let cuts = Cuts {
            phones: vec![
                PhoneCut::new(Phone::M, 0.1, 0.2),
                PhoneCut::new(Phone::Iy, 0.3, 0.4),
            ],
            ..Cuts::default()
        };
        let text = write(&cuts);
        assert!(text.contains("intervals: size = 4"), "{text}");
        let back = read(&text).expect("reads").cuts;
        assert_eq!(names(&back), ["pau", "m", "pau", "iy"]);
        // Empty cuts write and read back as empty.
        let back = read(&write(&Cuts::default())).expect("reads").cuts;
        assert_eq!(back, Cuts::default());
    }

    #[test]
    fn bad_input_is_named() {
        assert!(err("").contains("empty input"));
        assert!(err("   \n").contains("empty input"));
        assert!(err("hello world").contains("not a Praat TextGrid"));
        let e = err("File type = \"ooTextFile\"\nObject class = \"Pitch 1\"\n");
        assert!(e.contains("line 2") && e.contains("not a TextGrid"), "{e}");
        let e = err("File type = \"ooBinaryFile\"\n");
        assert!(e.contains("binary"), "{e}");
        // Truncated anywhere: never a panic, always "ends early" or an unclosed string.
        for cut in 0..LONG.len() {
            if !LONG.is_char_boundary(cut) {
                continue;
            }
            let text = &LONG[..cut];
            if let Err(e) = read(text) {
                let e = e.to_string();
                assert!(
                    e.contains("ends early")
                        || e.contains("never closed")
                        || e.contains("empty input")
                        || e.contains("not a")
                        || e.contains("not a whole number")
                        || e.contains("is not a number"),
                    "cut at {cut}: {e}"
                );
            }
        }
        let e = err(&LONG[..LONG.len() - 60]);
        assert!(
            e.contains("ends early") && e.contains("interval 4/4"),
            "{e}"
        );
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = inf"));
        assert!(e.contains("line 48") && e.contains("not finite"), "{e}");
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = nan"));
        assert!(e.contains("line 48") && e.contains("not finite"), "{e}");
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = --undefined--"));
        assert!(e.contains("line 48") && e.contains("undefined"), "{e}");
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = 1e308"));
        assert!(e.contains("line 47") && e.contains("longest"), "{e}");
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = 1e999"));
        assert!(e.contains("line 48") && e.contains("not finite"), "{e}");
        let e = err(&LONG.replace("xmax = 0.3 ", "xmax = abc\"x\""));
        assert!(
            e.contains("line 48") && e.contains("expected a number"),
            "{e}"
        );
    }

    #[test]
    fn huge_counts_do_not_allocate() {
        let e = err(&LONG.replace("intervals: size = 4", "intervals: size = 999999999999"));
        assert!(e.contains("ends early"), "{e}");
        let e = err(&LONG.replacen("size = 3 ", "size = 18446744073709551615", 1));
        assert!(e.contains("ends early"), "{e}");
        let e = err(&LONG.replacen("size = 3 ", "size = 99999999999999999999999", 1));
        assert!(e.contains("not a whole number"), "{e}");
        let e = err(&LONG.replace("intervals: size = 4", "intervals: size = -4"));
        assert!(e.contains("not a whole number"), "{e}");
        let e = err(&LONG.replace("intervals: size = 4", "intervals: size = 3"));
        assert!(
            e.contains("line 55") && e.contains("after the last tier"),
            "{e}"
        );
        let e = err(&LONG.replace("points: size = 1", "points: size = 2"));
        assert!(
            e.contains("expected a number") || e.contains("expected a string"),
            "{e}"
        );
    }

    #[test]
    fn overlapping_and_unsorted_intervals_are_named() {
        let e = err(&LONG.replace(
            "            xmin = 0.3 \n            xmax = 0.5 \n            text = \"AY1\"",
            "            xmin = 0.2 \n            xmax = 0.5 \n            text = \"AY1\"",
        ));
        assert!(e.contains("line 51") && e.contains("overlap"), "{e}");
        let e = err(&LONG.replace(
            "            xmin = 0.3 \n            xmax = 0.5 \n            text = \"AY1\"",
            "            xmin = 0.0 \n            xmax = 0.05 \n            text = \"AY1\"",
        ));
        assert!(e.contains("line 51") && e.contains("out of order"), "{e}");
        let e = err(&LONG.replace(
            "            xmin = 0.3 \n            xmax = 0.5 \n            text = \"AY1\"",
            "            xmin = 0.3 \n            xmax = 0.25 \n            text = \"AY1\"",
        ));
        assert!(
            e.contains("line 51") && e.contains("before it starts"),
            "{e}"
        );
        let e = err(&LONG.replace(
            "            xmin = 0.1 \n            xmax = 0.5 \n            text = \"say",
            "            xmin = 0.6 \n            xmax = 0.5 \n            text = \"say",
        ));
        assert!(e.contains("line 20") && e.contains("word"), "{e}");
    }

    #[test]
    fn binary_garbage_is_an_error() {
        let garbage: Vec<u8> = (0..=255u8).cycle().take(2000).collect();
        let text = String::from_utf8_lossy(&garbage);
        assert!(read(&text).is_err());
        assert!(crate::decode_text(&garbage).is_err());
        let e = err("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1\n<exis");
        assert!(e.contains("line 6") && e.contains("never closed"), "{e}");
        let e = err("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1\n[");
        assert!(e.contains("line 6") && e.contains("never closed"), "{e}");
        let e = err("File type = \"ooTextFile");
        assert!(e.contains("line 1") && e.contains("never closed"), "{e}");
    }
}
