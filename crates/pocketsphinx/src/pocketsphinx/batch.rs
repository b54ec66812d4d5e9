//! The many-file batch scheduler: inputs opened when reached, their utterances queued and handed
//! to the transcriber several at a time, each input finished as soon as its last utterance is.

use xsheet_core::{Alphabet, Cuts, Error};

use super::heard::append;
use super::PocketSphinx;
use crate::samples::Samples;
use crate::source::Audio;
use crate::vad;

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

impl PocketSphinx {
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

/// Windows of a packing transcriber filled per batch. A window holds whole utterances, so a
/// little less than its fill goes into each: 7.6 fills make about 8 windows (8 MB of samples
/// held at once), of which only the last is part-filled.
const BATCH_WINDOWS: f64 = 7.6;

/// An utterance waiting for the transcriber.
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
