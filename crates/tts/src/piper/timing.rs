//! The text as sentences of phoneme ids, and the voice's durations as the timeline of cuts.

use xsheet_core::phoneset::{self, LabelSpan, MapOptions};
use xsheet_core::{Alphabet, Cuts, Error, Phone, PhoneCut, WordCut};

use super::config::Config;
use super::ipa::{align_labels, clauses, group_phones, pieces, Owner};
use super::{Piper, GAP_PAUSE, HOP};

/// One sentence, ready for the voice: its ids, what owns each, and its groups.
#[derive(Debug, Default)]
pub(super) struct Sentence {
    pub(super) ids: Vec<i64>,
    owners: Vec<Owner>,
    /// Per group: its characters, and the text word it belongs to.
    groups: Vec<(Vec<char>, Option<usize>)>,
}

impl Sentence {
    fn push(&mut self, config: &Config, c: char, owner: Owner, warnings: &mut Vec<String>) {
        let Some(ids) = config.ids.get(&c) else {
            let w = format!(
                "piper: the voice has no phoneme '{c}' (U+{:04X}); left out",
                c as u32
            );
            if !warnings.contains(&w) {
                warnings.push(w);
            }
            return;
        };
        // Every symbol but the last, `$`, is followed by the pad.
        let pad: &[i64] = if c == '$' { &[] } else { &config.ids[&'_'] };
        for &id in ids.iter().chain(pad) {
            self.ids.push(id);
            self.owners.push(owner);
        }
    }
}

/// A stretch of the timeline, before mapping: a phoneme group's piece or a silence.
#[derive(Debug, Clone)]
pub(super) struct Stretch {
    label: String,
    start: f64,
    end: f64,
    word: Option<usize>,
    space: bool,
}

impl Piper {
    /// The text as sentences of ids, each group of each clause given its text word.
    pub(super) fn sentences(
        &mut self,
        words: &[&str],
        config: &Config,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<Sentence>, Error> {
        let mut out = Vec::new();
        let mut sentence = Sentence::default();
        let mut open = false;
        for clause in clauses(words) {
            if !open {
                sentence.push(config, '^', Owner::Silence, warnings);
                open = true;
            }
            let text = words[clause.words.clone()].join(" ");
            let spoken = self.ipa(&text, &config.espeak_voice)?;
            // The clause's phones, each with its group; the words' phones, each with its word.
            let mut mine: Vec<Phone> = Vec::new();
            let mut owner_of: Vec<usize> = Vec::new();
            let first_group = sentence.groups.len();
            for (k, w) in spoken.iter().enumerate() {
                if k > 0 {
                    sentence.push(config, ' ', Owner::Space, warnings);
                }
                for g in w {
                    let index = sentence.groups.len();
                    for p in group_phones(g) {
                        mine.push(p);
                        owner_of.push(index);
                    }
                    for (ci, c) in g.chars().enumerate() {
                        sentence.push(config, c, Owner::Group(index, ci), warnings);
                    }
                    sentence.groups.push((g.chars().collect(), None));
                }
            }
            let mut theirs: Vec<(Phone, usize)> = Vec::new();
            for w in clause.words.clone() {
                for p in self.word_phones(words[w], &config.espeak_voice)? {
                    theirs.push((p, w));
                }
            }
            let labels = align_labels(&mine, &theirs);
            for (&group, label) in owner_of.iter().zip(&labels) {
                let slot = &mut sentence.groups[group].1;
                if slot.is_none() {
                    *slot = *label;
                }
            }
            // Groups without phones take the word of the group before them (after them, first).
            let mine = &mut sentence.groups[first_group..];
            for k in 1..mine.len() {
                if mine[k].1.is_none() {
                    mine[k].1 = mine[k - 1].1;
                }
            }
            for k in (0..mine.len().saturating_sub(1)).rev() {
                if mine[k].1.is_none() {
                    mine[k].1 = mine[k + 1].1;
                }
            }
            if let Some(m) = clause.mark {
                sentence.push(config, m, Owner::Silence, warnings);
                if !clause.ends_sentence {
                    sentence.push(config, ' ', Owner::Space, warnings);
                }
            }
            if clause.ends_sentence {
                sentence.push(config, '$', Owner::Silence, warnings);
                out.push(std::mem::take(&mut sentence));
                open = false;
            }
        }
        Ok(out)
    }

    /// The sentence's timeline: each group's pieces and each silence, in seconds from `offset`.
    pub(super) fn stretches(
        &self,
        sentence: &Sentence,
        frames: &[u32],
        offset: f64,
        rate: f64,
        out: &mut Vec<Stretch>,
    ) {
        let hop = f64::from(HOP);
        let mut at = 0u64;
        let mut k = 0;
        let time = |frame: u64| offset + frame as f64 * hop / rate;
        while k < frames.len() {
            let owner = sentence.owners[k];
            match owner {
                Owner::Silence | Owner::Space => {
                    let start = at;
                    while k < frames.len() && sentence.owners[k] == owner {
                        at += u64::from(frames[k]);
                        k += 1;
                    }
                    out.push(Stretch {
                        label: "_".to_string(),
                        start: time(start),
                        end: time(at),
                        word: None,
                        space: owner == Owner::Space,
                    });
                }
                Owner::Group(g, _) => {
                    let (chars, word) = &sentence.groups[g];
                    // Where each character ends (its ids and the pad after it).
                    let mut char_end = vec![at; chars.len()];
                    let mut t = at;
                    while k < frames.len() {
                        let Owner::Group(h, ci) = sentence.owners[k] else {
                            break;
                        };
                        if h != g {
                            break;
                        }
                        t += u64::from(frames[k]);
                        if let Some(e) = char_end.get_mut(ci) {
                            *e = t;
                        }
                        k += 1;
                    }
                    // A character left out (not in the voice's map) ends where the one before it does.
                    for ci in 1..char_end.len() {
                        char_end[ci] = char_end[ci].max(char_end[ci - 1]);
                    }
                    let char_start = |i: usize| if i == 0 { at } else { char_end[i - 1] };
                    let pieces = pieces(chars)
                        .unwrap_or_else(|| vec![(0, chars.len(), chars.iter().collect())]);
                    for (i, j, label) in pieces {
                        let end = if j == chars.len() { t } else { char_end[j - 1] };
                        out.push(Stretch {
                            label,
                            start: time(char_start(i)),
                            end: time(end),
                            word: *word,
                            space: false,
                        });
                    }
                    at = t;
                }
            }
        }
    }
}

/// The stretches as cuts: short spaces split between their neighbours, the labels mapped by the
/// IPA phone set, neighbouring pauses joined; each word spanning its groups.
pub(super) fn cuts_of(
    stretches: &[Stretch],
    words: &[&str],
    end: f64,
    warnings: &mut Vec<String>,
) -> Result<Cuts, Error> {
    let mut line: Vec<Stretch> = Vec::with_capacity(stretches.len());
    let mut moved_start: Option<f64> = None;
    for (i, s) in stretches.iter().enumerate() {
        let between_phones = i > 0
            && stretches[i - 1].label != "_"
            && stretches.get(i + 1).is_some_and(|n| n.label != "_");
        if s.space && between_phones && s.end - s.start < GAP_PAUSE {
            let middle = (s.start + s.end) / 2.0;
            if let Some(prev) = line.last_mut() {
                prev.end = middle;
            }
            moved_start = Some(middle);
            continue;
        }
        let mut s = s.clone();
        if let Some(start) = moved_start.take() {
            s.start = start;
        }
        line.push(s);
    }
    line.retain(|s| !s.label.is_empty() && s.end > s.start);
    let spans: Vec<LabelSpan> = line
        .iter()
        .map(|s| LabelSpan {
            label: s.label.clone(),
            start: s.start,
            end: s.end,
            line: 0,
        })
        .collect();
    let mapping = phoneset::convert(
        &spans,
        MapOptions {
            alphabet: Some(Alphabet::Ipa),
            lenient: true,
        },
    )?;
    for w in &mapping.warnings {
        warnings.push(format!("piper: {}", w.message));
    }
    let mut phones: Vec<PhoneCut> = Vec::with_capacity(mapping.phones.len());
    for (cut, _) in mapping.phones {
        match phones.last_mut() {
            Some(last) if last.phone == Phone::Pau && cut.phone == Phone::Pau => last.end = cut.end,
            _ => phones.push(cut),
        }
    }
    if let Some(last) = phones.last_mut() {
        last.end = last.end.max(end);
    }
    let mut cuts = Cuts {
        phones,
        words: Vec::new(),
        alphabet: Alphabet::Ipa,
    };
    for (w, word) in words.iter().enumerate() {
        let mine = line.iter().filter(|s| s.word == Some(w));
        let (start, stop) = mine.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.start), b.max(s.end))
        });
        let name = word.trim_matches(|c: char| !c.is_alphanumeric());
        if name.is_empty() {
            continue;
        }
        if start.is_finite() && stop > start {
            cuts.words.push(WordCut::new(name, start, stop));
        } else {
            warnings.push(format!(
                "piper: no phones of the word '{name}' could be told apart; it is given no time"
            ));
        }
    }
    Ok(cuts)
}

/// The voice's audio at 16 kHz, as 16-bit samples.
pub(super) fn to_16k(audio: &[f32], rate: u32) -> Result<Vec<i16>, Error> {
    let mut resampler = xsheet_decode::Resampler16k::new(rate, 1)?;
    let mut out =
        Vec::with_capacity(resampler.max_output_len(audio.len()) + resampler.max_finish_len());
    resampler.process(audio, &mut out)?;
    resampler.finish(&mut out)?;
    Ok(xsheet_decode::to_i16(&out))
}
