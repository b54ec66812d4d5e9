//! Hearing and recognising utterances: the words heard in each (the transcriber, or
//! PocketSphinx's word decoder), aligned by phone grammar, or the phones decoded instead.

use xsheet_core::{Cuts, Error, Phone, PhoneCut, WordCut};

use super::{PocketSphinx, Recognizer};
use crate::align::Alignment;
use crate::recognize::{PhoneRecognizer, WordRecognizer};
use crate::source::{Heard, Utterance};
use crate::vad;

impl PocketSphinx {
    /// The words heard in each chunk (`None` for allphone: no words), or the error.
    pub(super) fn hear(
        &mut self,
        chunks: &[(usize, usize, Vec<i16>)],
    ) -> Vec<Result<Option<Vec<Heard>>, Error>> {
        if self.recognizer == Recognizer::Phones {
            return chunks.iter().map(|_| Ok(None)).collect();
        }
        // Below -60 dBFS nothing is said; a recognizer would still find words in it.
        let mut speech: Vec<(&[i16], bool)> = Vec::with_capacity(chunks.len());
        let mut before: Option<(usize, usize)> = None;
        for (slot, range, c) in chunks {
            if !is_silent(c) {
                speech.push((c, before == Some((*slot, range.wrapping_sub(1)))));
                before = Some((*slot, *range));
            } else {
                before = None;
            }
        }
        let heard = match self.transcriber.as_mut() {
            Some(t) => {
                let samples: Vec<Vec<f32>> = speech
                    .iter()
                    .map(|(c, _)| xsheet_core::audio::from_i16(c))
                    .collect();
                let utterances: Vec<Utterance<'_>> = samples
                    .iter()
                    .zip(&speech)
                    .map(|(s, (_, joined))| Utterance {
                        samples: s,
                        joined: *joined,
                    })
                    .collect();
                t.transcribe(&utterances)
            }
            None => {
                if self.words.is_none() {
                    match WordRecognizer::new(&self.model, true) {
                        Ok(w) => self.words = Some(w),
                        Err(e) => return chunks.iter().map(|_| Err(clone_error(&e))).collect(),
                    }
                }
                let mut out = Vec::with_capacity(speech.len());
                let mut failed = None;
                if let Some(rec) = self.words.as_mut() {
                    for (c, _) in &speech {
                        match rec.words(c) {
                            Ok(ws) => out.push(
                                ws.into_iter()
                                    .map(|w| Heard {
                                        word: w.word,
                                        confidence: None,
                                    })
                                    .collect(),
                            ),
                            Err(e) => {
                                failed = Some(e);
                                break;
                            }
                        }
                    }
                }
                match failed {
                    Some(e) => Err(e),
                    None => Ok(out),
                }
            }
        };
        match heard {
            Ok(lists) if lists.len() == speech.len() => {
                let mut lists = lists.into_iter();
                chunks
                    .iter()
                    .map(|(_, _, c)| {
                        if is_silent(c) {
                            Ok(Some(Vec::new()))
                        } else {
                            Ok(Some(lists.next().unwrap_or_default()))
                        }
                    })
                    .collect()
            }
            Ok(lists) => {
                let e = Error::Recognizer(format!(
                    "the recogniser gave words for {} utterances of {}",
                    lists.len(),
                    speech.len()
                ));
                chunks.iter().map(|_| Err(clone_error(&e))).collect()
            }
            Err(e) => chunks.iter().map(|_| Err(clone_error(&e))).collect(),
        }
    }

    /// One utterance's cuts from the words heard in it: aligned by phone grammar; if they do not
    /// align (or with allphone), the phones are decoded instead, with a warning.
    pub(super) fn recognize_chunk(
        &mut self,
        chunk: &[i16],
        offset: f64,
        heard: Option<Vec<Heard>>,
    ) -> Result<Alignment, Error> {
        if is_silent(chunk) {
            return Ok(silence(offset, chunk.len()));
        }
        if let Some(heard) = heard {
            let mut words = Vec::with_capacity(heard.len());
            for w in &heard {
                if crate::dict::normalize(&w.word).is_empty() {
                    continue;
                }
                words.push(self.pronounce(&w.word)?);
            }
            if words.is_empty() {
                return Ok(silence(offset, chunk.len()));
            }
            // Words from a transcriber: the default beams, the wide ones on utterances of at
            // most 5 s (their search tables run to 150 MB on a 10 s one), then the same words as
            // a prefix (a recogniser's extra words at the end dropped, with a warning).
            let aligned = if self.transcriber.is_some() {
                let short = chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64
                    <= WIDE_BEAM_MAX_SECONDS;
                let first = if short {
                    self.aligner.align(chunk, &words, offset)?
                } else {
                    self.aligner.align_narrow(chunk, &words, offset)?
                };
                match first {
                    Some(a) => Some(a),
                    None => {
                        let a =
                            self.aligner
                                .align_prefix(chunk, &words, words.len() / 2, offset)?;
                        if let Some(a) = &a {
                            let dropped: Vec<&str> = words[a.words.len()..]
                                .iter()
                                .map(|w| w.word.as_str())
                                .collect();
                            self.warn(format!(
                                "{:.2}-{:.2} s: the last {} words heard (\"{}\") do not fit the \
                                 audio; the first {} are aligned",
                                offset,
                                offset + chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                                dropped.len(),
                                dropped.join(" "),
                                a.words.len()
                            ));
                        }
                        a
                    }
                }
            } else {
                self.aligner.align(chunk, &words, offset)?
            };
            if let Some(mut a) = aligned {
                vad::snap_pauses(&mut a.phones, chunk, offset, SNAP_REACH);
                attach_heard(&mut a.words, &heard);
                return Ok(a);
            }
            self.warn(format!(
                "{:.2}-{:.2} s: the words heard (\"{}\") do not align; its phones are decoded \
                 instead (allphone)",
                offset,
                offset + chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                heard
                    .iter()
                    .map(|h| h.word.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
        // A fallback: one extra acoustic model at a time (the wide-beam aligner's or the
        // allphone decoder's), so that a long file's peak stays that of the models in use.
        let fallback = self.recognizer == Recognizer::Words;
        if fallback {
            self.aligner.release_wide();
        }
        if self.phones.is_none() {
            self.phones = Some(PhoneRecognizer::new(&self.model)?);
        }
        let phones = match self.phones.as_mut() {
            Some(rec) => rec.phones(chunk, offset)?,
            None => Vec::new(),
        };
        if fallback {
            self.phones = None;
        }
        Ok(Alignment {
            phones,
            words: Vec::new(),
        })
    }

    /// The words heard in one utterance, as the transcriber (or PocketSphinx's word decoder)
    /// hears them on their own.
    pub(super) fn hear_one(&mut self, chunk: &[i16]) -> Result<Option<Vec<Heard>>, Error> {
        let chunks = [(0usize, 0usize, chunk.to_vec())];
        self.hear(&chunks)
            .pop()
            .unwrap_or_else(|| Ok(Some(Vec::new())))
    }
}

/// The errors of a batch go to each of its inputs.
fn clone_error(e: &Error) -> Error {
    Error::Recognizer(e.to_string())
}

/// The recogniser's confidence onto the aligned words (same words, same order).
fn attach_heard(words: &mut [WordCut], heard: &[Heard]) {
    let mut heard = heard
        .iter()
        .filter(|h| !crate::dict::normalize(&h.word).is_empty());
    for w in words.iter_mut() {
        let Some(h) = heard.next() else { break };
        w.confidence = h.confidence;
        let t = h.word.trim_end_matches(['"', '\'', ')']);
        w.sentence_end = t.ends_with(['.', '?', '!']);
    }
}

/// The longest utterance whose heard words get the wide-beam retry.
const WIDE_BEAM_MAX_SECONDS: f64 = 5.0;

/// How far a boundary between a pause and speech may move to meet the audio's level (60 ms,
/// measured best on the dev set: none 79.1% keyframe accuracy, 40 ms 79.7%, 60 ms 80.0%).
pub(super) const SNAP_REACH: f64 = 0.060;

/// Peak below -60 dBFS.
fn is_silent(samples: &[i16]) -> bool {
    samples.iter().all(|&s| s.unsigned_abs() < 33)
}

pub(super) fn silence(offset: f64, samples: usize) -> Alignment {
    Alignment {
        phones: vec![PhoneCut::new(
            Phone::Pau,
            offset,
            offset + samples as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
        )],
        words: Vec::new(),
    }
}

/// Appends one utterance's cuts, so that the whole stays contiguous from `start` to `end`.
pub(super) fn append(cuts: &mut Cuts, piece: Alignment, start: f64, end: f64) {
    let mut t = start;
    for mut p in piece.phones {
        p.start = t;
        p.end = p.end.clamp(t, end);
        t = p.end;
        match cuts.phones.last_mut() {
            Some(last) if last.phone == Phone::Pau && p.phone == Phone::Pau => last.end = p.end,
            _ => cuts.phones.push(p),
        }
    }
    if t < end {
        match cuts.phones.last_mut() {
            Some(last) if last.phone == Phone::Pau => last.end = end,
            _ => cuts.phones.push(PhoneCut::new(Phone::Pau, t, end)),
        }
    }
    cuts.words
        .extend(piece.words.into_iter().map(|w: WordCut| w));
}
