//! Transcripts with emotion tags (METHOD.md section 7), and putting them onto timed words.
//!
//! The chat application of the thesis lets the user type tags such as `<love>` or `<question>`
//! "on words, at the end of sentences, or both". The tags are stripped before speech
//! ([`strip_tags`]), and what they say is copied onto the words that an engine or aligner timed
//! ([`apply_transcript`]).
//!
//! # Tags
//!
//! The tags are the eight of [`Emotion::ALL`], case-insensitive: `<love>`, `<confused>`,
//! `<question>`, `<shrug>`, `<angry>`, `<bored>`, `<suspicious>`, `<scared>`. A `<` followed by a
//! letter or `/` starts a tag, which must close with `>` before any space; anything else in angle
//! brackets (`<happy>`, `</love>`) is an error that names the line and lists the known tags.
//!
//! # Where a tag goes
//!
//! 1. A tag after a word, touching it (`me<love>`) or not (`me <love>`), belongs to that word,
//!    with [`EmotionScope::Word`]: it plays while the word is spoken.
//! 2. Except: when nothing but sentence-final punctuation (`.`, `!`, `?`) and other tags stands
//!    between the tag and the end of the sentence or of the text, it is a sentence-end tag
//!    ([`EmotionScope::SentenceEnd`]) on the sentence's last word: `movie with me <question>?`.
//! 3. A tag after sentence-final punctuation (`Hi. <love> You ...`) ends the sentence it follows:
//!    sentence-end tag on that sentence's last word.
//! 4. A tag before the first word of the text belongs to the word after it (scope `Word`).
//! 5. A word takes one tag: a second tag on the same word is an error, as is a tag with no word
//!    at all to go on.
//!
//! Other punctuation (commas, quotes) is ignored for these rules, so `me <love>, you` puts
//! `<love>` on `me` as a word tag.
//!
//! # Words and sentences
//!
//! Words are runs of letters and digits, with `'`, `’` and `-` kept between letters (`don't`,
//! `well-known`) and `.` and `,` kept between digits (`3.5`); all other punctuation separates
//! words and is not part of them. A word followed by `.`, `!` or `?` ends a sentence, and so does
//! the last word of the text. (So an abbreviation such as `Mr.` ends a sentence too.)

use xsheet_core::cut::check_span;
use xsheet_core::phoneset::{LabelSpan, Warning};
use xsheet_core::{Emotion, EmotionScope, Error, Location, WordCut, TIME_EPSILON};

/// One word of a transcript.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TranscriptWord {
    /// The word, without punctuation (`"don't"`, `"me"`).
    pub word: String,
    /// The emotion tag on it, and where the tag stood.
    pub emotion: Option<(Emotion, EmotionScope)>,
    /// True when the word ends a sentence.
    pub sentence_end: bool,
    /// The 1-based line of the transcript it is on.
    pub line: usize,
}

/// What the tokenizer sees.
#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    /// One or more of `.`, `!`, `?`.
    Final,
    Tag(Emotion),
}

fn known_tags() -> String {
    Emotion::ALL
        .iter()
        .map(|e| format!("<{}>", e.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn is_final(c: char) -> bool {
    matches!(c, '.' | '!' | '?')
}

/// Splits the transcript into words, sentence ends and tags, each with its line.
fn tokenize(text: &str) -> Result<Vec<(Tok, usize)>, Error> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut line = 1usize;
    let mut i = 0usize;
    let mut word = String::new();
    let mut word_line = 1usize;
    let flush = |word: &mut String, out: &mut Vec<(Tok, usize)>, at: usize| {
        if !word.is_empty() {
            out.push((Tok::Word(std::mem::take(word)), at));
        }
    };
    while let Some(&c) = chars.get(i) {
        let prev = i.checked_sub(1).and_then(|p| chars.get(p)).copied();
        let next = chars.get(i + 1).copied();
        if c.is_alphanumeric() {
            if word.is_empty() {
                word_line = line;
            }
            word.push(c);
            i += 1;
            continue;
        }
        let joins = !word.is_empty()
            && match c {
                '\'' | '’' | '-' => next.is_some_and(char::is_alphanumeric),
                '.' | ',' => {
                    prev.is_some_and(|p| p.is_ascii_digit())
                        && next.is_some_and(|n| n.is_ascii_digit())
                }
                _ => false,
            };
        if joins {
            word.push(c);
            i += 1;
            continue;
        }
        flush(&mut word, &mut out, word_line);
        if c == '<' && next.is_some_and(|n| n.is_alphabetic() || n == '/') {
            let start = i + 1;
            let mut end = start;
            while chars
                .get(end)
                .is_some_and(|&d| d != '>' && !d.is_whitespace())
            {
                end += 1;
            }
            let name: String = chars.get(start..end).unwrap_or_default().iter().collect();
            if chars.get(end) != Some(&'>') {
                return Err(Error::parse(
                    line,
                    format!(
                        "tag '<{name}' is not closed by '>' (known tags: {})",
                        known_tags()
                    ),
                ));
            }
            let emotion = Emotion::ALL
                .into_iter()
                .find(|e| e.name().eq_ignore_ascii_case(&name))
                .ok_or_else(|| {
                    Error::parse(
                        line,
                        format!(
                            "unknown emotion tag <{name}> (known tags: {})",
                            known_tags()
                        ),
                    )
                })?;
            out.push((Tok::Tag(emotion), line));
            i = end + 1;
            continue;
        }
        if is_final(c) {
            if !matches!(out.last(), Some((Tok::Final, _))) {
                out.push((Tok::Final, line));
            }
        } else if c == '\n' {
            line += 1;
        }
        i += 1;
    }
    flush(&mut word, &mut out, word_line);
    Ok(out)
}

/// Parses a transcript with emotion tags into its words (see the module's documentation for the
/// rules). Errors name the line.
pub fn parse_transcript(text: &str) -> Result<Vec<TranscriptWord>, Error> {
    let tokens = tokenize(text)?;
    let mut words: Vec<TranscriptWord> = Vec::new();
    // A tag before the first word, waiting for it.
    let mut leading: Option<(Emotion, usize)> = None;
    // Whether a sentence end stands between the last word and here.
    let mut after_final = false;
    for (k, (tok, line)) in tokens.iter().enumerate() {
        let line = *line;
        match tok {
            Tok::Word(w) => {
                let mut word = TranscriptWord {
                    word: w.clone(),
                    emotion: None,
                    sentence_end: false,
                    line,
                };
                if let Some((e, _)) = leading.take() {
                    word.emotion = Some((e, EmotionScope::Word));
                }
                words.push(word);
                after_final = false;
            }
            Tok::Final => {
                if let Some(last) = words.last_mut() {
                    last.sentence_end = true;
                }
                after_final = true;
            }
            Tok::Tag(e) => {
                let Some(last) = words.last_mut() else {
                    if let Some((first, _)) = leading {
                        return Err(Error::parse(
                            line,
                            format!(
                                "two tags, <{first}> and <{e}>, before the first word; a word \
                                 takes one tag"
                            ),
                        ));
                    }
                    leading = Some((*e, line));
                    continue;
                };
                let ends_sentence = after_final
                    || !matches!(
                        tokens
                            .iter()
                            .skip(k + 1)
                            .find(|(t, _)| !matches!(t, Tok::Tag(_))),
                        Some((Tok::Word(_), _))
                    );
                let scope = if ends_sentence {
                    EmotionScope::SentenceEnd
                } else {
                    EmotionScope::Word
                };
                if let Some((had, _)) = last.emotion {
                    return Err(Error::parse(
                        line,
                        format!(
                            "'{}' already has the tag <{had}>, so <{e}> cannot go on it too; a \
                             word takes one tag",
                            last.word
                        ),
                    ));
                }
                last.emotion = Some((*e, scope));
            }
        }
    }
    if let Some((e, line)) = leading {
        return Err(Error::parse(
            line,
            format!("the tag <{e}> has no word to go on"),
        ));
    }
    if let Some(last) = words.last_mut() {
        last.sentence_end = true;
    }
    Ok(words)
}

/// The transcript with its tags removed: the text to give the speech engine. Fails on the same
/// bad tags as [`parse_transcript`].
pub fn strip_tags(text: &str) -> Result<String, Error> {
    parse_transcript(text)?;
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(pos) = rest.find('<') {
        let (before, after) = rest.split_at(pos);
        out.push_str(before);
        let is_tag = after[1..]
            .chars()
            .next()
            .is_some_and(|n| n.is_alphabetic() || n == '/');
        match after.find('>') {
            // A space, so that `me<love>you` stays two words.
            Some(close) if is_tag => {
                out.push(' ');
                rest = &after[close + 1..];
            }
            _ => {
                out.push('<');
                rest = &after[1..];
            }
        }
    }
    out.push_str(rest);
    // Tidy the spaces that the tags stood between: no double spaces, and none before
    // punctuation that ends a word (`me ?` becomes `me?`).
    let chars: Vec<char> = out.chars().collect();
    let mut tidy = String::with_capacity(out.len());
    for (i, &c) in chars.iter().enumerate() {
        let last = tidy.chars().last();
        if c == ' ' && last == Some(' ') {
            continue;
        }
        let ends_word = chars.get(i + 1).is_none_or(|n| n.is_whitespace());
        if matches!(c, '.' | ',' | '!' | '?' | ';' | ':') && last == Some(' ') && ends_word {
            tidy.pop();
        }
        tidy.push(c);
    }
    Ok(tidy.trim().to_string())
}

/// A word compared by letters and digits only, lower case.
fn normalize(word: &str) -> String {
    word.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_lowercase)
        .collect()
}

/// Timed "words" that are silence or noise markers of aligners and recognizers.
fn is_filler(word: &str) -> bool {
    let w = word.trim();
    w.starts_with(['<', '[', '+'])
        || ["sil", "sp", "pau", "spn", "silence"]
            .iter()
            .any(|f| w.eq_ignore_ascii_case(f))
        || normalize(w).is_empty()
}

/// How many words either side may skip to find the next match.
const LOOKAHEAD: usize = 4;

/// Copies the transcript's emotion tags and sentence ends onto timed words.
///
/// The transcript's words are matched to `words` in order, ignoring case and punctuation; silence
/// and noise markers among the timed words (`<sil>`, `[noise]`, `sp`) are passed over. Where they
/// disagree, up to four words on either side are skipped to find the next match, and a word that
/// is simply different is taken for the timed word in its place; each of these gives a warning
/// naming the transcript's line. A matched timed word gets the transcript word's emotion and
/// sentence end (replacing what it had); timed words that match nothing keep theirs. A
/// sentence end or sentence-end tag on a skipped transcript word moves to the timed word matched
/// last before it.
pub fn apply_transcript(words: &mut [WordCut], transcript: &str) -> Result<Vec<Warning>, Error> {
    let script = parse_transcript(transcript)?;
    let mut warnings = Vec::new();
    let warn = |warnings: &mut Vec<Warning>, line: usize, message: String| {
        warnings.push(Warning {
            at: Location::line(line),
            message,
        })
    };
    let t_norm: Vec<String> = script.iter().map(|w| normalize(&w.word)).collect();
    let timed: Vec<(usize, String)> = words
        .iter()
        .enumerate()
        .filter(|(_, w)| !is_filler(&w.word))
        .map(|(i, w)| (i, normalize(&w.word)))
        .collect();
    if timed.is_empty() {
        if let Some(first) = script.first() {
            warn(
                &mut warnings,
                first.line,
                "there are no timed words to put the transcript on".into(),
            );
        }
        return Ok(warnings);
    }
    let mut last_paired: Option<usize> = None;
    let pair = |words: &mut [WordCut], t: &TranscriptWord, w: usize| {
        if let Some(target) = words.get_mut(w) {
            target.emotion = t.emotion;
            target.sentence_end = t.sentence_end;
        }
    };
    let skip_script = |words: &mut [WordCut],
                       warnings: &mut Vec<Warning>,
                       t: &TranscriptWord,
                       last: Option<usize>| {
        let mut message = format!("transcript word '{}' is not among the timed words", t.word);
        let target = last.and_then(|i| words.get_mut(i));
        match (t.emotion, target) {
            (Some((e, EmotionScope::SentenceEnd)), Some(target)) if target.emotion.is_none() => {
                target.emotion = Some((e, EmotionScope::SentenceEnd));
                target.sentence_end = true;
                message += &format!("; its sentence-end tag <{e}> goes on '{}'", target.word);
            }
            (Some((e, _)), _) => message += &format!("; its tag <{e}> is dropped"),
            (None, Some(target)) if t.sentence_end => {
                target.sentence_end = true;
                message += &format!("; its sentence end goes to '{}'", target.word);
            }
            _ => {}
        }
        warn(warnings, t.line, message);
    };
    let (mut i, mut j) = (0usize, 0usize);
    while let (Some(t), Some(&(w, ref wn))) = (script.get(i), timed.get(j)) {
        if t_norm.get(i) == Some(wn) {
            pair(words, t, w);
            last_paired = Some(w);
            i += 1;
            j += 1;
            continue;
        }
        // The nearest later match, skipping `a` transcript and `b` timed words.
        let found = (1..=2 * LOOKAHEAD).find_map(|d| {
            (0..=d.min(LOOKAHEAD)).find_map(|a| {
                let b = d - a;
                let hit = b <= LOOKAHEAD
                    && matches!(
                        (t_norm.get(i + a), timed.get(j + b)),
                        (Some(x), Some((_, y))) if x == y
                    );
                hit.then_some((a, b))
            })
        });
        // No match near: take this word for that one.
        let (a, b) = found.unwrap_or((1, 1));
        let subs = a.min(b);
        for k in 0..subs {
            if let (Some(t), Some((w, _))) = (script.get(i + k), timed.get(j + k)) {
                let timed_word = words.get(*w).map(|x| x.word.clone()).unwrap_or_default();
                warn(
                    &mut warnings,
                    t.line,
                    format!(
                        "transcript word '{}' taken for timed word '{timed_word}'",
                        t.word
                    ),
                );
                pair(words, t, *w);
                last_paired = Some(*w);
            }
        }
        for k in subs..a {
            if let Some(t) = script.get(i + k) {
                skip_script(words, &mut warnings, t, last_paired);
            }
        }
        for k in subs..b {
            if let Some((w, _)) = timed.get(j + k) {
                if let Some(x) = words.get(*w) {
                    let message = format!(
                        "timed word '{}' (at {} s) is not in the transcript",
                        x.word, x.start
                    );
                    warn(&mut warnings, t.line, message);
                }
            }
        }
        i += a;
        j += b;
    }
    for t in script.iter().skip(i) {
        skip_script(words, &mut warnings, t, last_paired);
    }
    let end_line = script.last().map_or(1, |t| t.line);
    for (w, _) in timed.iter().skip(j) {
        if let Some(x) = words.get(*w) {
            let message = format!(
                "timed word '{}' (at {} s) is not in the transcript",
                x.word, x.start
            );
            warn(&mut warnings, end_line, message);
        }
    }
    Ok(warnings)
}

/// Checks word spans as a reader found them, naming the line: each finite, in order and not
/// overlapping the one before (within [`TIME_EPSILON`]). Empty labels (the gaps between words in
/// a TextGrid) are not words and are passed over.
pub fn check_word_spans(words: &[LabelSpan]) -> Result<(), Error> {
    let mut prev_start: Option<f64> = None;
    let mut last_end = 0.0f64;
    for w in words.iter().filter(|w| !w.label.trim().is_empty()) {
        let at = || Location {
            file: None,
            line: (w.line > 0).then_some(w.line),
        };
        check_span(w.start, w.end, at).map_err(|e| match e {
            Error::InvalidCuts { at, message } => Error::InvalidCuts {
                at,
                message: format!("word '{}': {message}", w.label),
            },
            other => other,
        })?;
        if let Some(prev) = prev_start.filter(|&p| w.start + TIME_EPSILON < p) {
            return Err(Error::InvalidCuts {
                at: at(),
                message: format!(
                    "word '{}' at {} s is out of order: the word before it starts at {prev} s",
                    w.label, w.start
                ),
            });
        }
        if w.start + TIME_EPSILON < last_end {
            return Err(Error::InvalidCuts {
                at: at(),
                message: format!(
                    "word '{}' starts at {} s, before the word before it ends ({last_end} s): \
                     words overlap",
                    w.label, w.start
                ),
            });
        }
        prev_start = Some(w.start);
        last_end = last_end.max(w.end);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use EmotionScope::{SentenceEnd, Word};

    type Row = (String, Option<(Emotion, EmotionScope)>, bool);

    fn words(text: &str) -> Vec<Row> {
        parse_transcript(text)
            .expect("parses")
            .into_iter()
            .map(|w| (w.word, w.emotion, w.sentence_end))
            .collect()
    }

    fn w(word: &str, emotion: Option<(Emotion, EmotionScope)>, end: bool) -> Row {
        (word.to_string(), emotion, end)
    }

    #[test]
    fn thesis_question() {
        let got = words("Would you like to see a movie with me <question>?");
        assert_eq!(got.len(), 9);
        assert_eq!(got[0], w("Would", None, false));
        assert_eq!(
            got[8],
            w("me", Some((Emotion::Question, SentenceEnd)), true)
        );
        assert!(got[..8].iter().all(|x| x.1.is_none() && !x.2));
    }

    #[test]
    fn thesis_angry() {
        let got = words("I am not pleased with you right now <angry>.");
        assert_eq!(got.len(), 8);
        assert_eq!(got[7], w("now", Some((Emotion::Angry, SentenceEnd)), true));
    }

    #[test]
    fn thesis_love_on_a_word() {
        assert_eq!(
            words("I <love> you."),
            [
                w("I", Some((Emotion::Love, Word)), false),
                w("you", None, true)
            ]
        );
        assert_eq!(
            words("I<LOVE> you."),
            [
                w("I", Some((Emotion::Love, Word)), false),
                w("you", None, true)
            ]
        );
    }

    #[test]
    fn placement_rules() {
        // End of text without punctuation: a sentence-end tag.
        assert_eq!(
            words("see you <bored>"),
            [
                w("see", None, false),
                w("you", Some((Emotion::Bored, SentenceEnd)), true)
            ]
        );
        // Before the first word: on that word.
        assert_eq!(
            words("<shrug> whatever, man."),
            [
                w("whatever", Some((Emotion::Shrug, Word)), false),
                w("man", None, true)
            ]
        );
        // After a sentence's punctuation: the sentence it follows.
        assert_eq!(
            words("Hi. <love> You there!"),
            [
                w("Hi", Some((Emotion::Love, SentenceEnd)), true),
                w("You", None, false),
                w("there", None, true)
            ]
        );
        // A comma does not end a sentence.
        assert_eq!(
            words("me <scared>, you"),
            [
                w("me", Some((Emotion::Scared, Word)), false),
                w("you", None, true)
            ]
        );
        // Word and sentence-end tags in one sentence, across lines.
        let got = parse_transcript("I <love>\nyou <question>?!").expect("parses");
        assert_eq!(got[0].emotion, Some((Emotion::Love, Word)));
        assert_eq!(got[1].emotion, Some((Emotion::Question, SentenceEnd)));
        assert_eq!(got[1].line, 2);
        // Punctuation is not part of words; inner apostrophes, hyphens and decimals are.
        assert_eq!(
            words("\"Don't\" say well-known 3.5 things... ok"),
            [
                w("Don't", None, false),
                w("say", None, false),
                w("well-known", None, false),
                w("3.5", None, false),
                w("things", None, true),
                w("ok", None, true)
            ]
        );
        assert!(parse_transcript("").expect("empty is fine").is_empty());
        assert!(parse_transcript("?!. ,").expect("no words").is_empty());
    }

    #[test]
    fn bad_tags_are_named() {
        let e = parse_transcript("fine\nI am <happy> today")
            .expect_err("fails")
            .to_string();
        assert!(e.starts_with("line 2: unknown emotion tag <happy>"), "{e}");
        assert!(
            e.contains(
                "<love>, <confused>, <question>, <shrug>, <angry>, <bored>, <suspicious>, <scared>"
            ),
            "{e}"
        );
        let e = parse_transcript("hi </love>")
            .expect_err("fails")
            .to_string();
        assert!(e.contains("</love>"), "{e}");
        let e = parse_transcript("hi <love").expect_err("fails").to_string();
        assert!(e.contains("line 1") && e.contains("not closed"), "{e}");
        let e = parse_transcript("hi <love><angry>.")
            .expect_err("fails")
            .to_string();
        assert!(e.contains("already has the tag <love>"), "{e}");
        let e = parse_transcript("<love>").expect_err("fails").to_string();
        assert!(e.contains("no word"), "{e}");
        let e = parse_transcript("<love> <angry> hi")
            .expect_err("fails")
            .to_string();
        assert!(e.contains("two tags"), "{e}");
        // Not a tag: a heart, a comparison.
        assert_eq!(words("I <3 you, a < b"), words("I 3 you a b"));
    }

    #[test]
    fn strip_tags_gives_speech_text() {
        assert_eq!(
            strip_tags("Would you like to see a movie with me <question>?").expect("ok"),
            "Would you like to see a movie with me?"
        );
        assert_eq!(strip_tags("I <love> you.").expect("ok"), "I you.");
        assert_eq!(strip_tags("I<3 you").expect("ok"), "I<3 you");
        assert!(strip_tags("<happy>").is_err());
    }

    fn timed(list: &[&str]) -> Vec<WordCut> {
        list.iter()
            .enumerate()
            .map(|(i, w)| WordCut::new(*w, i as f64 * 0.3, i as f64 * 0.3 + 0.25))
            .collect()
    }

    #[test]
    fn applies_to_timed_words() {
        let mut ws = timed(&[
            "WOULD", "YOU", "LIKE", "TO", "SEE", "A", "MOVIE", "WITH", "ME",
        ]);
        let warnings =
            apply_transcript(&mut ws, "Would you like to see a movie with me <question>?")
                .expect("applies");
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(ws[8].emotion, Some((Emotion::Question, SentenceEnd)));
        assert!(ws[8].sentence_end);
        assert!(ws[..8]
            .iter()
            .all(|w| w.emotion.is_none() && !w.sentence_end));

        let mut ws = timed(&["<s>", "i", "<sil>", "you", "</s>"]);
        let warnings = apply_transcript(&mut ws, "I <love> you.").expect("applies");
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(ws[1].emotion, Some((Emotion::Love, Word)));
        assert!(ws[3].sentence_end);
    }

    #[test]
    fn skips_on_either_side_with_warnings() {
        // A timed word the transcript lacks, and a transcript word the timing lacks.
        let mut ws = timed(&["i", "am", "uh", "not", "pleased", "with", "you", "now"]);
        let warnings = apply_transcript(&mut ws, "I am not pleased with you right now <angry>.")
            .expect("applies");
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(
            warnings[0].message.contains("timed word 'uh'"),
            "{warnings:?}"
        );
        assert!(warnings[1].message.contains("'right'"), "{warnings:?}");
        assert_eq!(ws[7].emotion, Some((Emotion::Angry, SentenceEnd)));
        assert!(ws[7].sentence_end);

        // A different word in the same place is taken for it.
        let mut ws = timed(&["i", "luv", "you"]);
        let warnings = apply_transcript(&mut ws, "I love <love> you").expect("applies");
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].message.contains("taken for timed word 'luv'"));
        assert_eq!(ws[1].emotion, Some((Emotion::Love, Word)));

        // A missing last word hands its sentence-end tag back.
        let mut ws = timed(&["see", "a", "movie"]);
        let warnings = apply_transcript(&mut ws, "see a movie tonight <question>?").expect("ok");
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].message.contains("goes on 'movie'"),
            "{warnings:?}"
        );
        assert_eq!(ws[2].emotion, Some((Emotion::Question, SentenceEnd)));

        // Nothing timed: one warning.
        let warnings = apply_transcript(&mut [], "hello there").expect("ok");
        assert_eq!(warnings.len(), 1);
        // Bad tags fail before anything is changed.
        let mut ws = timed(&["hi"]);
        assert!(apply_transcript(&mut ws, "hi <happy>").is_err());
        assert_eq!(ws, timed(&["hi"]));
    }

    fn span(label: &str, start: f64, end: f64, line: usize) -> LabelSpan {
        LabelSpan {
            label: label.into(),
            start,
            end,
            line,
        }
    }

    #[test]
    fn word_spans_are_checked_with_lines() {
        assert!(check_word_spans(&[
            span("a", 0.0, 0.5, 1),
            span("", 0.5, 0.6, 2),
            span("b", 0.6, 0.9, 3)
        ])
        .is_ok());
        let e = check_word_spans(&[span("a", 0.0, 0.5, 1), span("b", 0.4, 0.9, 7)])
            .expect_err("fails")
            .to_string();
        assert!(e.starts_with("line 7:") && e.contains("overlap"), "{e}");
        let e = check_word_spans(&[span("a", 0.5, 0.6, 1), span("b", 0.1, 0.2, 4)])
            .expect_err("fails")
            .to_string();
        assert!(
            e.starts_with("line 4:") && e.contains("out of order"),
            "{e}"
        );
        let e = check_word_spans(&[span("a", 0.0, f64::INFINITY, 3)])
            .expect_err("fails")
            .to_string();
        assert!(
            e.starts_with("line 3: word 'a'") && e.contains("finite"),
            "{e}"
        );
    }
}
