//! The embedded default phoneme source: CMU PocketSphinx.
//!
//! - With a transcript: forced alignment by phone grammar ([`crate::align`]), long audio split at
//!   pauses into utterances of at most 20 s, words given to each utterance in proportion to its
//!   speech with a few more allowed at its end. Words the dictionary lacks are spelled by eSpeak
//!   NG. An utterance that does not align, even with wide beams, falls back to recognition.
//! - Without: word decoding with the English language model, then phone alignment of the words
//!   heard ([`Recognizer::Words`], the default), or allphone decoding ([`Recognizer::Phones`]).

use std::collections::HashMap;

use xsheet_core::{Alphabet, Cuts, Error, Phone, PhoneCut, WordCut};
use xsheet_pocketsphinx_sys::Model;

use crate::align::{Aligner, Alignment, Pronounced};
use crate::dict::Dictionary;
use crate::g2p;
use crate::recognize::{PhoneRecognizer, WordRecognizer};
use crate::samples::Samples;
use crate::source::{Audio, Heard, PhonemeSource, Transcriber, Utterance};
use crate::vad;

/// How to find phones when there is no transcript (an internal switch: the names users give are
/// the pipeline's registry's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Recognizer {
    /// Word decoding with the language model, then phone alignment of the words: the default,
    /// far more accurate on real speech.
    #[default]
    Words,
    /// Context-independent phone decoding (`-allphone`): about 50% phone error on real speech.
    Phones,
}

/// How many words beyond its share an utterance may take from the transcript.
const SLACK_WORDS: usize = 4;

/// The PocketSphinx phoneme source.
pub struct PocketSphinx {
    model: Model,
    dict: Dictionary,
    aligner: Aligner,
    words: Option<WordRecognizer>,
    phones: Option<PhoneRecognizer>,
    spelled: HashMap<String, Vec<Phone>>,
    progress: Option<Progress>,
    transcriber: Option<Box<dyn Transcriber + Send>>,
    /// Warnings, with the input they concern (in [`PocketSphinx::cuts_of_many`]).
    warnings: Vec<(Option<usize>, String)>,
    current: Option<usize>,
    timing: (f64, f64),
    /// The recognizer used without a transcript, and as the fallback.
    pub recognizer: Recognizer,
    /// A transcript that does not fit its audio is an error, not a warning and recognition.
    pub strict: bool,
    /// With a transcriber, check each aligned utterance's words against what it hears alone
    /// (on by default).
    pub check: bool,
}

/// Called after each utterance with the seconds done and the seconds in all.
pub type Progress = Box<dyn FnMut(f64, f64) + Send>;

impl std::fmt::Debug for PocketSphinx {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PocketSphinx")
            .field("model", &self.model)
            .field("recognizer", &self.recognizer)
            .finish_non_exhaustive()
    }
}

impl PocketSphinx {
    /// Loads the model found by [`Model::find`]. The recognizers load when first needed.
    pub fn new(recognizer: Recognizer) -> Result<PocketSphinx, Error> {
        let model = Model::find()?;
        let dict = Dictionary::load(&model.dict)?;
        let aligner = Aligner::new(model.clone())?;
        Ok(PocketSphinx {
            model,
            dict,
            aligner,
            words: None,
            phones: None,
            spelled: HashMap::new(),
            progress: None,
            transcriber: None,
            warnings: Vec::new(),
            current: None,
            timing: (0.0, 0.0),
            recognizer,
            strict: false,
            check: true,
        })
    }

    /// The model PocketSphinx sources use ([`Model::find`]).
    pub fn model() -> Result<Model, Error> {
        Model::find()
    }

    /// Hears words with this transcriber (Whisper, say) instead of PocketSphinx's word decoder;
    /// the phone aligner still times them. Used with [`Recognizer::Words`].
    pub fn set_transcriber(&mut self, transcriber: Box<dyn Transcriber + Send>) {
        self.transcriber = Some(transcriber);
    }

    /// Reports progress after each utterance of a long recording.
    pub fn set_progress(&mut self, progress: impl FnMut(f64, f64) + Send + 'static) {
        self.progress = Some(Box::new(progress));
    }

    fn report(&mut self, done: usize, total: usize) {
        if let Some(p) = self.progress.as_mut() {
            p(
                done as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                total as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
            );
        }
    }

    fn pronounce(&mut self, word: &str) -> Result<Pronounced, Error> {
        if let Some(prons) = self.dict.get(word) {
            return Ok(Pronounced {
                word: word.to_string(),
                prons: prons.to_vec(),
            });
        }
        let key = crate::dict::normalize(word);
        if !self.spelled.contains_key(&key) {
            let pron = g2p::espeak(&key)?;
            self.spelled.insert(key.clone(), pron);
        }
        let pron = self.spelled.get(&key).cloned().unwrap_or_default();
        Ok(Pronounced {
            word: word.to_string(),
            prons: vec![pron],
        })
    }

    /// A word's most likely phones (none for a word of punctuation alone).
    fn first_pronunciation(&mut self, word: &str) -> Result<Vec<Phone>, Error> {
        if crate::dict::normalize(word).is_empty() {
            return Ok(Vec::new());
        }
        Ok(self
            .pronounce(word)?
            .prons
            .into_iter()
            .next()
            .unwrap_or_default())
    }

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

    /// Recognises speech with no transcript.
    pub fn recognize(&mut self, audio: Audio<'_>) -> Result<Cuts, Error> {
        let samples = xsheet_core::audio::to_i16(audio.samples);
        self.recognize_samples(&mut Samples::Memory(&samples))
    }

    /// [`PocketSphinx::recognize`] on samples from memory or a file.
    pub fn recognize_samples(&mut self, samples: &mut Samples<'_>) -> Result<Cuts, Error> {
        let mut result = None;
        // One input: its samples are lent to the job, and given back when done.
        let job = Pending::open_samples(0, std::mem::replace(samples, Samples::Memory(&[])))?;
        if job.ranges.is_empty() {
            *samples = job.samples;
            return Ok(job.cuts);
        }
        let mut queue = std::collections::VecDeque::new();
        job.queue_into(0, &mut queue);
        let mut jobs = vec![Some(job)];
        let batch = self.batch();
        while !queue.is_empty() {
            self.flush(&mut jobs, &mut queue, batch, &mut |_, r, _| {
                result = Some(r)
            });
        }
        if let Some(Some(job)) = jobs.pop() {
            *samples = job.samples;
        }
        result.unwrap_or_else(|| Ok(Cuts::default()))
    }

    /// The cuts of many inputs in one run, each handed to `done` with its index as soon as it is
    /// finished (not necessarily in order). Inputs with a transcript are aligned; the others are
    /// recognised, their utterances handed to the transcriber several at a time (so that
    /// Whisper fills its window with short clips from several files). One input's error does not
    /// stop the others. Files are opened when reached, and read in chunks.
    pub fn cuts_of_many(
        &mut self,
        inputs: &[Input<'_>],
        done: &mut dyn FnMut(usize, Result<Cuts, Error>, Vec<String>),
    ) {
        let batch = self.batch();
        let gap = self.gap();
        let mut jobs: Vec<Option<Pending<'_>>> = Vec::new();
        let mut queue = std::collections::VecDeque::new();
        for (index, input) in inputs.iter().enumerate() {
            if let Some(text) = input.transcript.filter(|t| !t.trim().is_empty()) {
                self.current = Some(index);
                let result = match input.source {
                    InputSource::File(path) => Samples::file(path)
                        .and_then(|mut s| {
                            for w in s.warnings() {
                                self.warn(w);
                            }
                            self.align_samples(&mut s, text)
                        })
                        .map_err(|e| e.in_file(path)),
                    InputSource::Memory(samples) => {
                        self.align_samples(&mut Samples::Memory(samples), text)
                    }
                };
                self.current = None;
                let warnings = self.take_warnings_of(index);
                done(index, result, warnings);
                continue;
            }
            self.current = Some(index);
            let opened = match input.source {
                InputSource::File(path) => Samples::file(path)
                    .and_then(|s| {
                        for w in s.warnings() {
                            self.warn(w);
                        }
                        Pending::open_samples(index, s)
                    })
                    .map_err(|e| e.in_file(path)),
                InputSource::Memory(samples) => {
                    Pending::open_samples(index, Samples::Memory(samples))
                }
            };
            self.current = None;
            match opened {
                Ok(job) if job.ranges.is_empty() => {
                    let w = self.take_warnings_of(index);
                    done(index, Ok(job.cuts), w);
                }
                Ok(job) => {
                    let slot = jobs.len();
                    job.queue_into(slot, &mut queue);
                    jobs.push(Some(job));
                }
                Err(e) => {
                    let w = self.take_warnings_of(index);
                    done(index, Err(e), w);
                }
            }
            let queued: f64 = queue.iter().map(|u: &Queued| u.seconds + gap).sum();
            if queued >= batch {
                self.flush(&mut jobs, &mut queue, batch, done);
            }
        }
        while !queue.is_empty() {
            self.flush(&mut jobs, &mut queue, batch, done);
        }
    }

    /// Seconds of utterances (and the transcriber's gaps between them) handed to the
    /// transcriber at once: [`BATCH_WINDOWS`] of its windows, so that only the last of them is
    /// left part-filled (0: one utterance at a time).
    fn batch(&self) -> f64 {
        self.transcriber
            .as_ref()
            .map_or(0.0, |t| t.batch_seconds())
            .max(0.0)
            * BATCH_WINDOWS
    }

    /// The transcriber's silence before each packed utterance.
    fn gap(&self) -> f64 {
        self.transcriber
            .as_ref()
            .map_or(0.0, |t| t.gap_seconds())
            .max(0.0)
    }

    /// Takes utterances off the queue (about `batch` seconds of them, at least one), has the
    /// transcriber hear them together, aligns each, and finishes the inputs that are done.
    fn flush<'a>(
        &mut self,
        jobs: &mut [Option<Pending<'a>>],
        queue: &mut std::collections::VecDeque<Queued>,
        batch: f64,
        done: &mut dyn FnMut(usize, Result<Cuts, Error>, Vec<String>),
    ) {
        if queue.is_empty() {
            return;
        }
        let mut taken = Vec::new();
        let mut seconds = 0.0;
        while let Some(u) = queue.front() {
            let len = u.seconds + self.gap();
            if !taken.is_empty() && seconds + len > batch {
                break;
            }
            seconds += len;
            taken.extend(queue.pop_front());
        }
        // Read each utterance's samples (in order within an input).
        let mut chunks: Vec<(usize, usize, Vec<i16>)> = Vec::with_capacity(taken.len());
        for u in &taken {
            let Some(job) = jobs[u.slot].as_mut() else {
                continue;
            };
            let range = job.ranges[u.range].clone();
            match job.samples.read(range) {
                Ok(chunk) => chunks.push((u.slot, u.range, chunk.into_owned())),
                Err(e) => {
                    // The input is lost; its other utterances go with it.
                    if let Some(job) = jobs[u.slot].take() {
                        let w = self.take_warnings_of(job.index);
                        done(job.index, Err(e), w);
                    }
                }
            }
        }
        chunks.retain(|(slot, _, _)| jobs[*slot].is_some());
        let started = std::time::Instant::now();
        let heard = self.hear(&chunks);
        self.timing.0 += started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        for ((slot, range, chunk), heard) in chunks.iter().zip(heard) {
            let Some(job) = jobs[*slot].as_mut() else {
                continue;
            };
            let r = job.ranges[*range].clone();
            let offset = r.start as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
            self.current = Some(job.index);
            let piece = heard.and_then(|h| self.recognize_chunk(chunk, offset, h));
            self.current = None;
            match piece {
                Ok(piece) => {
                    append(
                        &mut job.cuts,
                        piece,
                        offset,
                        r.end as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                    );
                    job.left -= 1;
                    let (end, len) = (r.end, job.len);
                    self.report(end, len);
                    if job.left == 0 {
                        if let Some(job) = jobs[*slot].take() {
                            let w = self.take_warnings_of(job.index);
                            done(job.index, Ok(job.cuts), w);
                        }
                    }
                }
                Err(e) => {
                    if let Some(job) = jobs[*slot].take() {
                        let w = self.take_warnings_of(job.index);
                        done(job.index, Err(e), w);
                    }
                }
            }
        }
        self.timing.1 += started.elapsed().as_secs_f64();
    }

    /// Seconds spent so far hearing words (the transcriber) and aligning them.
    pub fn timing(&self) -> (f64, f64) {
        self.timing
    }

    /// The words heard in each chunk (`None` for allphone: no words), or the error.
    fn hear(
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
    fn recognize_chunk(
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
    fn hear_one(&mut self, chunk: &[i16]) -> Result<Option<Vec<Heard>>, Error> {
        let chunks = [(0usize, 0usize, chunk.to_vec())];
        self.hear(&chunks)
            .pop()
            .unwrap_or_else(|| Ok(Some(Vec::new())))
    }

    fn warn(&mut self, message: String) {
        self.warnings.push((self.current, message));
    }

    /// The warnings since the last call: utterances whose transcript did not fit, words heard
    /// that did not align. Each names the utterance by its times.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
            .into_iter()
            .map(|(_, w)| w)
            .collect()
    }

    fn take_warnings_of(&mut self, index: usize) -> Vec<String> {
        let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut self.warnings)
            .into_iter()
            .partition(|(i, _)| *i == Some(index));
        self.warnings = rest;
        mine.into_iter().map(|(_, w)| w).collect()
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

/// One input: a file or samples, with or without its transcript.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Where the audio is.
    pub source: InputSource<'a>,
    /// Its transcript (emotion tags allowed), or `None` to recognise it.
    pub transcript: Option<&'a str>,
}

/// Where an input's audio is.
#[derive(Debug, Clone, Copy)]
pub enum InputSource<'a> {
    /// A WAV file, read in chunks.
    File(&'a std::path::Path),
    /// 16 kHz samples.
    Memory(&'a [i16]),
}

/// An input being recognised.
struct Pending<'a> {
    index: usize,
    samples: Samples<'a>,
    ranges: Vec<std::ops::Range<usize>>,
    left: usize,
    len: usize,
    cuts: Cuts,
}

/// An utterance waiting for the transcriber.
/// Windows of a packing transcriber filled per batch. A window holds whole utterances, so a
/// little less than its fill goes into each: 7.6 fills make about 8 windows (8 MB of samples
/// held at once), of which only the last is part-filled.
const BATCH_WINDOWS: f64 = 7.6;

struct Queued {
    slot: usize,
    range: usize,
    seconds: f64,
}

impl<'a> Pending<'a> {
    fn open_samples(index: usize, mut samples: Samples<'a>) -> Result<Pending<'a>, Error> {
        let levels = samples.levels()?;
        let ranges = if levels.len == 0 {
            Vec::new()
        } else {
            vad::split_levels(&levels.energies, levels.len, vad::MAX_UTTERANCE)
        };
        Ok(Pending {
            index,
            samples,
            left: ranges.len(),
            ranges,
            len: levels.len,
            cuts: Cuts {
                alphabet: Alphabet::Arpabet,
                ..Cuts::default()
            },
        })
    }

    fn queue_into(&self, slot: usize, queue: &mut std::collections::VecDeque<Queued>) {
        for (range, r) in self.ranges.iter().enumerate() {
            queue.push_back(Queued {
                slot,
                range,
                seconds: (r.end - r.start) as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
            });
        }
    }
}

/// The longest utterance whose heard words get the wide-beam retry.
const WIDE_BEAM_MAX_SECONDS: f64 = 5.0;

/// How far a boundary between a pause and speech may move to meet the audio's level (60 ms,
/// measured best on the dev set: none 79.1% keyframe accuracy, 40 ms 79.7%, 60 ms 80.0%).
const SNAP_REACH: f64 = 0.060;

/// Peak below -60 dBFS.
fn is_silent(samples: &[i16]) -> bool {
    samples.iter().all(|&s| s.unsigned_abs() < 33)
}

fn silence(offset: f64, samples: usize) -> Alignment {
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
fn append(cuts: &mut Cuts, piece: Alignment, start: f64, end: f64) {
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

impl PhonemeSource for PocketSphinx {
    fn name(&self) -> &str {
        match (self.recognizer, &self.transcriber) {
            (Recognizer::Words, Some(t)) => t.name(),
            (Recognizer::Words, None) => "pocketsphinx",
            (Recognizer::Phones, _) => "pocketsphinx-allphone",
        }
    }

    fn cuts(&mut self, audio: Audio<'_>, transcript: Option<&str>) -> Result<Cuts, Error> {
        if audio.samples.is_empty() {
            return Ok(Cuts::default());
        }
        match transcript {
            Some(text) if !text.trim().is_empty() => self.align(audio, text),
            _ => self.recognize(audio),
        }
    }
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
