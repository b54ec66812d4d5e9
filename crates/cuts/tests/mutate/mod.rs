//! Shared pieces of the `fuzz_<format>` harnesses: strategies that make hostile text (arbitrary
//! strings, soups of the tokens these formats use, damaged copies of valid files) and the check
//! that every reader and writer must pass on it.

#![allow(dead_code)]

use proptest::prelude::*;
use xsheet_core::Error;
use xsheet_cuts::{read_str, CutReader, CutWriter, ReadOptions};

/// Tokens that the line formats are made of, and the numbers that break naive parsers.
pub const TOKENS: &[&str] = &[
    "0",
    "1",
    "100",
    "2400",
    "1750000",
    "0.175",
    "0.000",
    "2.466",
    "-1",
    "-0.5",
    "1e308",
    "-1e308",
    "1e-320",
    "inf",
    "-inf",
    "NaN",
    "99999999999999999999",
    "18446744073709551615",
    "18446744073709551616",
    "604800",
    "6048000000000",
    "pau",
    "aa",
    "AY1",
    "h#",
    "bcl",
    "ax-h",
    "x^pau-w+uh=d@1_2/A:0",
    "a-+",
    "-",
    "+",
    "<s>",
    "</s>",
    "<sil>",
    "SIL",
    "the(2)",
    "(2)",
    "++NOISE++",
    "[NOISE]",
    "_",
    "@",
    "aI",
    "3`",
    "r\\",
    "#",
    "# 0.22",
    ";",
    ";;",
    ".",
    "///",
    "#!MLF!#",
    "\"*/a.lab\"",
    "INFO:",
    "000000000:",
    "Would",
    "é",
    "\u{200b}",
    "\u{feff}",
];

/// Whitespace that may stand between tokens.
const GAPS: &[&str] = &[" ", "  ", "\t", "\n", "\r\n", "\n\n", " \u{a0}"];

/// Text made of the formats' tokens in random order.
pub fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(
        (prop::sample::select(TOKENS), prop::sample::select(GAPS)),
        0..60,
    )
    .prop_map(|parts| parts.into_iter().flat_map(|(t, g)| [t, g]).collect())
}

/// One damage done to a valid file.
#[derive(Debug, Clone)]
pub enum Op {
    /// Cut the text off at a character.
    Truncate(usize),
    /// Remove some characters.
    Delete(usize, usize),
    /// Insert a token (with a space before it).
    Insert(usize, &'static str),
    /// Insert an arbitrary character.
    InsertChar(usize, char),
    /// Replace one whitespace-separated token.
    Replace(usize, &'static str),
    /// Swap two lines.
    Swap(usize, usize),
    /// Repeat a line.
    Duplicate(usize),
}

fn op() -> impl Strategy<Value = Op> {
    let n = any::<usize>();
    prop_oneof![
        n.prop_map(Op::Truncate),
        (any::<usize>(), 1usize..8).prop_map(|(a, b)| Op::Delete(a, b)),
        (any::<usize>(), prop::sample::select(TOKENS)).prop_map(|(a, t)| Op::Insert(a, t)),
        (any::<usize>(), any::<char>()).prop_map(|(a, c)| Op::InsertChar(a, c)),
        (any::<usize>(), prop::sample::select(TOKENS)).prop_map(|(a, t)| Op::Replace(a, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Op::Swap(a, b)),
        any::<usize>().prop_map(Op::Duplicate),
    ]
}

fn apply(text: &str, op: &Op) -> String {
    let chars: Vec<char> = text.chars().collect();
    let at = |i: usize| {
        if chars.is_empty() {
            0
        } else {
            i % (chars.len() + 1)
        }
    };
    match op {
        Op::Truncate(i) => chars[..at(*i)].iter().collect(),
        Op::Delete(i, n) => {
            let a = at(*i);
            let b = (a + n).min(chars.len());
            chars[..a].iter().chain(&chars[b..]).collect()
        }
        Op::Insert(i, t) => {
            let a = at(*i);
            let mut s: String = chars[..a].iter().collect();
            s.push(' ');
            s.push_str(t);
            s.extend(&chars[a..]);
            s
        }
        Op::InsertChar(i, c) => {
            let a = at(*i);
            let mut s: String = chars[..a].iter().collect();
            s.push(*c);
            s.extend(&chars[a..]);
            s
        }
        Op::Replace(i, t) => {
            let mut tokens: Vec<&str> = text.split(' ').collect();
            let n = tokens.len();
            if n > 0 {
                tokens[i % n] = t;
            }
            tokens.join(" ")
        }
        Op::Swap(a, b) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let n = lines.len();
            if n > 1 {
                lines.swap(a % n, b % n);
            }
            lines.join("\n") + "\n"
        }
        Op::Duplicate(a) => {
            let mut lines: Vec<&str> = text.lines().collect();
            let n = lines.len();
            if n > 0 {
                let line = lines[a % n];
                lines.insert(a % n, line);
            }
            lines.join("\n") + "\n"
        }
    }
}

/// A valid file with a few damages done to it.
pub fn mutated(seeds: &'static [&'static str]) -> impl Strategy<Value = String> {
    (
        prop::sample::select(seeds),
        prop::collection::vec(op(), 1..5),
    )
        .prop_map(|(seed, ops)| ops.iter().fold(seed.to_string(), |t, op| apply(&t, op)))
}

/// What every reader and writer must do with any text: never panic; fail only with an error that
/// says where; and, when the text reads, write cuts that read back.
pub fn check(reader: &dyn CutReader, writer: &dyn CutWriter, text: &str) {
    let _ = reader.sniff(text);
    let options = ReadOptions::default();
    let _ = reader.read(text, &options);
    match read_str(reader, text, &options) {
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty());
            if matches!(e, Error::Parse { .. } | Error::UnknownPhone { .. }) {
                assert!(
                    e.location().and_then(|l| l.line).is_some(),
                    "no line in '{message}' for {text:?}"
                );
            }
        }
        Ok(read) => {
            let mut out = Vec::new();
            if writer.write(&read.cuts, &mut out).is_ok() {
                let written = String::from_utf8(out).expect("writers write UTF-8");
                if !written.trim().is_empty() {
                    if let Err(e) = read_str(reader, &written, &options) {
                        panic!(
                            "{} wrote what it cannot read back: {e}\n{written}",
                            writer.name()
                        );
                    }
                }
            }
        }
    }
}

/// 512 cases (or `PROPTEST_CASES`), and no files of failures left behind.
pub fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(512),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
