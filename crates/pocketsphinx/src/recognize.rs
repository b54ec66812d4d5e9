//! Recognition without a transcript: PocketSphinx word decoding with the bundled English
//! language model, or its allphone mode.

use xsheet_core::{Error, Phone, PhoneCut};
use xsheet_pocketsphinx_sys::{Decoder, Model, Segment, FRAME_RATE};

use crate::align::BOUNDARY_SHIFT;

/// A recognised word and its frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Word {
    /// The dictionary word, without its alternative marker (`the`, not `the(2)`).
    pub word: String,
    /// Start, seconds.
    pub start: f64,
    /// End, seconds.
    pub end: f64,
}

/// True for what PocketSphinx writes for silence and noise.
fn is_filler(word: &str) -> bool {
    word.starts_with('<') || word.starts_with('[') || word.starts_with('+') || word == "(NULL)"
}

use xsheet_cuts::sphinx::strip_alternate;

fn times(seg: &Segment) -> (f64, f64) {
    (
        f64::from(seg.start) / FRAME_RATE + BOUNDARY_SHIFT,
        (f64::from(seg.end) + 1.0) / FRAME_RATE + BOUNDARY_SHIFT,
    )
}

/// Word decoding with the trigram language model.
pub struct WordRecognizer {
    decoder: Decoder,
}

impl std::fmt::Debug for WordRecognizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WordRecognizer").finish_non_exhaustive()
    }
}

impl WordRecognizer {
    /// A recognizer on the model's dictionary and language model. `fast` turns off the second
    /// and third passes (`-fwdflat no -bestpath no`), scores 2 Gaussians per mixture instead of 4
    /// (`-topn 2`) and lets at most 10 words end per frame (`-maxwpf 10`). The beams stay at
    /// their defaults. Measured on timit-dev: real-time factor 0.194 → 0.143, keyframe accuracy
    /// 75.4% either way, phone error 27.8% → 28.0%.
    pub fn new(model: &Model, fast: bool) -> Result<WordRecognizer, Error> {
        Self::with_args(model, fast, &[])
    }

    /// Like [`WordRecognizer::new`], with more PocketSphinx options.
    pub fn with_args(
        model: &Model,
        fast: bool,
        extra: &[(&str, &str)],
    ) -> Result<WordRecognizer, Error> {
        let hmm = model.hmm.display().to_string();
        let dict = model.dict.display().to_string();
        let lm = model.lm.display().to_string();
        let mut args: Vec<(&str, &str)> = vec![
            ("-hmm", &hmm),
            ("-dict", &dict),
            ("-lm", &lm),
            ("-remove_silence", "no"),
        ];
        if fast {
            args.extend([
                ("-fwdflat", "no"),
                ("-bestpath", "no"),
                ("-topn", "2"),
                ("-maxwpf", "10"),
            ]);
        }
        args.extend_from_slice(extra);
        Ok(WordRecognizer {
            decoder: Decoder::new(&args)?,
        })
    }

    /// The words heard in one utterance of 16 kHz samples.
    pub fn words(&mut self, samples: &[i16]) -> Result<Vec<Word>, Error> {
        let segs = self.decoder.decode(samples)?;
        Ok(segs
            .iter()
            .filter(|s| !is_filler(&s.word))
            .map(|s| {
                let (start, end) = times(s);
                Word {
                    word: strip_alternate(&s.word).to_string(),
                    start,
                    end,
                }
            })
            .collect())
    }
}

/// Phone decoding (`-allphone`) with the phone language model, in context-dependent units
/// (triphones, PocketSphinx's default): slower than real time on timit-dev (real-time factor
/// about 2.5), more accurate than the context-independent units the streaming recogniser uses.
pub struct PhoneRecognizer {
    decoder: Decoder,
}

impl std::fmt::Debug for PhoneRecognizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhoneRecognizer").finish_non_exhaustive()
    }
}

impl PhoneRecognizer {
    /// An allphone recognizer on the model's phone language model.
    pub fn new(model: &Model) -> Result<PhoneRecognizer, Error> {
        let hmm = model.hmm.display().to_string();
        let lm = model.phone_lm.display().to_string();
        let args: Vec<(&str, &str)> = vec![
            ("-hmm", &hmm),
            ("-allphone", &lm),
            ("-remove_silence", "no"),
            ("-backtrace", "yes"),
            ("-beam", "1e-20"),
            ("-pbeam", "1e-20"),
            ("-lw", "2.0"),
        ];
        Ok(PhoneRecognizer {
            decoder: Decoder::new(&args)?,
        })
    }

    /// The phones heard in one utterance, contiguous from 0 to the end of the samples.
    pub fn phones(&mut self, samples: &[i16], offset: f64) -> Result<Vec<PhoneCut>, Error> {
        let segs = self.decoder.decode(samples)?;
        let duration = samples.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
        let mut cuts: Vec<PhoneCut> = Vec::with_capacity(segs.len());
        let mut t = 0.0;
        for (i, s) in segs.iter().enumerate() {
            let phone = if is_filler(&s.word) || s.word == "SIL" {
                Phone::Pau
            } else {
                match Phone::from_arpabet(&s.word) {
                    Some(p) => p,
                    None => Phone::Pau,
                }
            };
            let end = if i + 1 == segs.len() {
                duration
            } else {
                times(s).1.clamp(t, duration)
            };
            match cuts.last_mut() {
                Some(last) if last.phone == phone && phone == Phone::Pau => last.end = end + offset,
                _ => cuts.push(PhoneCut::new(phone, t + offset, end + offset)),
            }
            t = end;
        }
        Ok(cuts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fillers_and_alternates() {
        assert!(is_filler("<sil>") && is_filler("[NOISE]") && is_filler("+SPN+"));
        assert!(!is_filler("the"));
        assert_eq!(strip_alternate("the(2)"), "the");
        assert_eq!(strip_alternate("(2)"), "(2)");
    }
}
