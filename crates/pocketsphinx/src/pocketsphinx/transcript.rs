//! Transcript alignment: the transcript's words shared among the utterances in proportion to
//! their speech, each utterance aligned by phone grammar and checked against what the
//! transcriber hears on its own.

use xsheet_core::{Alphabet, Cuts, Error, Phone};

use super::heard::{append, silence, SNAP_REACH};
use super::PocketSphinx;
use crate::samples::Samples;
use crate::source::Audio;
use crate::vad;

/// How many words beyond its share an utterance may take from the transcript.
const SLACK_WORDS: usize = 4;

impl PocketSphinx {
    /// Aligns a transcript (emotion tags allowed; they are kept on the words).
    pub fn align(&mut self, audio: Audio<'_>, transcript: &str) -> Result<Cuts, Error> {
        let samples = xsheet_core::audio::to_i16(audio.samples);
        self.align_samples(&mut Samples::Memory(&samples), transcript)
    }

    /// The cuts of a WAV file, read in chunks: with a transcript aligned, without recognised.
    /// Memory is one utterance (at most 20 s) whatever the file's length.
    pub fn cuts_of_file(
        &mut self,
        path: &std::path::Path,
        transcript: Option<&str>,
    ) -> Result<Cuts, Error> {
        let mut samples = Samples::file(path)?;
        match transcript {
            Some(text) if !text.trim().is_empty() => self.align_samples(&mut samples, text),
            _ => self.recognize_samples(&mut samples),
        }
    }

    /// [`PocketSphinx::align`] on samples from memory or a file.
    pub fn align_samples(
        &mut self,
        samples: &mut Samples<'_>,
        transcript: &str,
    ) -> Result<Cuts, Error> {
        let script = xsheet_cuts::transcript::parse_transcript(transcript)?;
        let mut words = Vec::with_capacity(script.len());
        for w in &script {
            if crate::dict::normalize(&w.word).is_empty() {
                continue;
            }
            words.push(self.pronounce(&w.word)?);
        }
        let levels = samples.levels()?;
        if levels.len == 0 {
            return Ok(Cuts::default());
        }
        if levels.is_silent() {
            return Ok(Cuts {
                phones: silence(0.0, levels.len).phones,
                ..Cuts::default()
            });
        }
        let parts = vad::split_levels(&levels.energies, levels.len, vad::MAX_UTTERANCE);
        let speech: Vec<usize> = parts
            .iter()
            .map(|r| vad::speech_frames_levels(levels.frames(r)).max(1))
            .collect();
        let mut cuts = Cuts {
            alphabet: Alphabet::Arpabet,
            ..Cuts::default()
        };
        let mut next = 0usize;
        for (k, range) in parts.iter().enumerate() {
            let offset = range.start as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
            let chunk = samples.read(range.clone())?;
            let chunk: &[i16] = &chunk;
            let rest = &words[next..];
            let last = k + 1 == parts.len();
            let left: usize = speech[k..].iter().sum();
            let share = if last {
                rest.len()
            } else {
                ((rest.len() * speech[k]) as f64 / left as f64).round() as usize
            };
            let (required, take) = if last {
                (rest.len(), rest.len())
            } else {
                (
                    share.saturating_sub(SLACK_WORDS),
                    (share + SLACK_WORDS).min(rest.len()),
                )
            };
            let mut aligned = self
                .aligner
                .align_prefix(chunk, &rest[..take], required, offset)?;
            // A grammar finds a path through almost any audio: check the words against what
            // the transcriber hears on its own.
            let mut heard_instead = None;
            if let (Some(a), true) = (&aligned, self.check && self.transcriber.is_some()) {
                let heard = self
                    .transcriber
                    .as_mut()
                    .map(|t| t.hear_alone(&xsheet_core::audio::from_i16(chunk)));
                if let Some(Ok(heard)) = heard {
                    // Compared as phones, so that a word misheard as its near homophone
                    // ("artists" / "oddest") still fits.
                    let mut given = Vec::new();
                    for w in &a.words {
                        given.extend(self.first_pronunciation(&w.word)?);
                    }
                    let mut got = Vec::new();
                    for w in &heard {
                        got.extend(self.first_pronunciation(&w.word)?);
                    }
                    if !fits(&given, &got) {
                        aligned = None;
                        heard_instead = Some(heard);
                    }
                }
            }
            if std::env::var_os("XSHEET_DEBUG").is_some() {
                eprintln!(
                    "xsheet: utterance {k}: {:.2}-{:.2} s, words {next}+{required}..{take}: {}",
                    offset,
                    offset + chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                    aligned
                        .as_ref()
                        .map_or("not aligned".to_string(), |a| format!(
                            "{} words aligned",
                            a.words.len()
                        ))
                );
            }
            let piece = match aligned {
                Some(mut a) => {
                    next += a.words.len();
                    vad::snap_pauses(&mut a.phones, chunk, offset, SNAP_REACH);
                    a
                }
                None => {
                    let given = rest[..take]
                        .iter()
                        .map(|w| w.word.as_str())
                        .collect::<Vec<_>>()
                        .join(" ");
                    next += share.min(rest.len());
                    let heard = match heard_instead.take() {
                        Some(h) => Some(h),
                        None => self.hear_one(chunk)?,
                    };
                    let said = match &heard {
                        Some(h) if !h.is_empty() => format!(
                            "heard \"{}\"",
                            h.iter()
                                .map(|w| w.word.as_str())
                                .collect::<Vec<_>>()
                                .join(" ")
                        ),
                        Some(_) => "heard no words".to_string(),
                        None => "heard only phones".to_string(),
                    };
                    let message = format!(
                        "utterance {} ({:.2}-{:.2} s): the transcript does not fit the audio \
                         (its words here: \"{given}\"); {said}",
                        k + 1,
                        offset,
                        offset + chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                    );
                    if self.strict {
                        return Err(Error::Recognizer(format!("{message} (--strict)")));
                    }
                    self.warn(format!("{message}; recognised instead"));
                    self.recognize_chunk(chunk, offset, heard)?
                }
            };
            append(
                &mut cuts,
                piece,
                offset,
                offset + chunk.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
            );
            self.report(range.end, levels.len);
        }
        // Tags and sentence ends onto the timed words.
        if !cuts.words.is_empty() {
            xsheet_cuts::transcript::apply_transcript(&mut cuts.words, transcript)?;
        }
        Ok(cuts)
    }
}

/// Whether a transcript's phones fit the phones of the words heard: at least half of the longer
/// sequence is a common subsequence of both. Empty sequences fit only each other.
fn fits(given: &[Phone], heard: &[Phone]) -> bool {
    let longer = given.len().max(heard.len());
    if longer == 0 {
        return true;
    }
    let mut row = vec![0usize; heard.len() + 1];
    for g in given {
        let mut diag = 0;
        for (j, h) in heard.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = if g == h { diag + 1 } else { up.max(row[j]) };
            diag = up;
        }
    }
    2 * row[heard.len()] >= longer
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phones(arpabet: &str) -> Vec<Phone> {
        arpabet
            .split_whitespace()
            .filter_map(Phone::from_arpabet)
            .collect()
    }

    #[test]
    fn a_transcript_fits_the_words_heard_as_phones() {
        // CMUdict: "artists exchanged autographs" against Whisper's "oddest exchange
        // photographs": different words, mostly the same phones.
        let given = phones("aa r t ah s t s ih k s ch ey n jh d ao t ah g r ae f s");
        let heard = phones("aa d ah s t ih k s ch ey n jh f ow t ah g r ae f s");
        assert!(fits(&given, &heard));
        // "the quick brown fox" against "would you like to see a movie with me".
        let given = phones("dh ah k w ih k b r aw n f aa k s");
        let heard = phones("w uh d y uw l ay k t uw s iy ah m uw v iy w ih dh m iy");
        assert!(!fits(&given, &heard));
        assert!(fits(&[], &[]));
        assert!(!fits(&given, &[]));
    }
}
