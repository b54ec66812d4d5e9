//! The acoustic model as a streaming phoneme source ([`AcousticSource`]), and the same run
//! over a whole recording as an offline one ([`AcousticRecognizer`]).
//!
//! The decoder works in frames of 10 ms. With the log-mel front end, frame `t` (centred at
//! `(160 t + 200) / 16000` s) stands for the 10 ms around its centre, so a phone that starts at
//! frame `t` starts at `(160 t + 120) / 16000` s, half-way between the centres of frames `t - 1`
//! and `t` (the first phone at 0). With Whisper's encoder, encoder frame `k` (centred at
//! `320 k / 16000` s) stands for the 20 ms around its centre, and its logits are the decoder's
//! frames `2 k` and `2 k + 1`: decoder frame `t` is `[160 (t - 1), 160 t)`. A phone is committed
//! when the first frame of the phone after it is: the decoder's lag after that frame's logits,
//! which need the audio up to `R` network frames after it, and the front end's own delay.

use xsheet_core::{Alphabet, Cuts, Error, Phone, PhoneCut};
use xsheet_core::{Audio, PhonemeSource, StreamingSource};

use crate::encoder::{Encoder, StreamConfig, StreamingEncoder};

use crate::decoder::{Decoder, DecoderConfig};
use crate::frontend::{FrontEnd, HOP, WINDOW};
use crate::network::{Input, Network, WhisperFront};

use xsheet_core::audio::SAMPLE_RATE_F64 as RATE;

/// What turns samples into the network's input frames. (The log-mel front end's 1.3 kB are
/// kept inline: one source holds one front end, for its whole life.)
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum Front {
    Mel(FrontEnd),
    Whisper(Box<StreamingEncoder>),
}

impl Front {
    fn new(input: &Input) -> Result<Front, Error> {
        match input {
            Input::LogMel => Ok(Front::Mel(FrontEnd::new())),
            Input::Whisper(w) => Ok(Front::Whisper(Box::new(whisper_encoder(w)?))),
        }
    }

    /// Decoder frames (10 ms) per network frame.
    fn repeat(&self) -> usize {
        match self {
            Front::Mel(_) => 1,
            Front::Whisper(_) => 2,
        }
    }

    fn timing(&self) -> Timing {
        match self {
            Front::Mel(_) => Timing::Mel,
            Front::Whisper(_) => Timing::Whisper,
        }
    }

    /// Samples from the start of a network frame's span to when its input is out, and samples
    /// per network frame.
    fn delay_and_step(&self) -> (usize, usize) {
        match self {
            Front::Mel(_) => (WINDOW - (WINDOW / 2 - HOP / 2), HOP),
            Front::Whisper(e) => {
                let c = e.config();
                // The span starts 160 samples before the centre, settled (hop + lookahead)
                // mel frames and 199 samples after it.
                (HOP + (c.hop + c.lookahead) * HOP + 199, 2 * HOP)
            }
        }
    }

    fn reset(&mut self) {
        match self {
            Front::Mel(f) => f.reset(),
            Front::Whisper(e) => e.reset(),
        }
    }
}

/// Where decoder frames lie in time, by front end.
#[derive(Debug, Clone, Copy)]
enum Timing {
    Mel,
    Whisper,
}

impl Timing {
    /// Where the phone starting at decoder frame `t` starts, in seconds.
    fn boundary(self, t: u64) -> f64 {
        if t == 0 {
            return 0.0;
        }
        let samples = match self {
            Timing::Mel => t as f64 * HOP as f64 + (WINDOW / 2 - HOP / 2) as f64,
            Timing::Whisper => (t - 1) as f64 * HOP as f64,
        };
        samples / RATE
    }
}

/// Whisper's encoder as a model file asks for it, from the installed Whisper model.
fn whisper_encoder(w: &WhisperFront) -> Result<StreamingEncoder, Error> {
    let (path, _) = xsheet_whisper_model::models::resolve(&w.model)?;
    let encoder = Encoder::load_blocks(&path, w.window, w.layers)?;
    if encoder.n_state() != w.dim {
        return Err(Error::Config(format!(
            "{}: its encoder frames have {} values, the acoustic model takes {}",
            path.display(),
            encoder.n_state(),
            w.dim
        )));
    }
    let config = StreamConfig {
        window: w.window,
        hop: w.hop,
        lookahead: w.lookahead,
        layers: w.layers,
    };
    Ok(StreamingEncoder::new(encoder, config)?)
}

/// Streaming phone recognition with an acoustic model: features, network, fixed-lag decoder.
#[derive(Debug, Clone)]
pub struct AcousticSource {
    name: String,
    front: Front,
    net: Network,
    decoder: Decoder,
    fed: u64,
    /// The phone being committed and where it started (not pushed until it ends).
    open: Option<(Phone, f64)>,
}

/// The committed-phone state the callbacks update.
struct Commit<'a> {
    timing: Timing,
    open: &'a mut Option<(Phone, f64)>,
    out: &'a mut Vec<PhoneCut>,
}

impl Commit<'_> {
    fn frame(&mut self, t: u64, phone: Phone) {
        match *self.open {
            Some((p, _)) if p == phone => {}
            Some((p, start)) => {
                let b = self.timing.boundary(t);
                self.out.push(PhoneCut::new(p, start, b));
                *self.open = Some((phone, b));
            }
            None => *self.open = Some((phone, 0.0)),
        }
    }
}

/// What follows the front end, borrowed from an [`AcousticSource`] for one feed or finish: the
/// network, the decoder (fed each network frame's logits `repeat` times) and the commits.
struct Stages<'a> {
    net: &'a mut Network,
    decoder: &'a mut Decoder,
    repeat: usize,
    commit: Commit<'a>,
}

impl Stages<'_> {
    /// One network input frame.
    fn features(&mut self, features: &[f32]) {
        let Stages {
            net,
            decoder,
            repeat,
            commit,
        } = self;
        net.push(features, |logits| decode(decoder, commit, *repeat, logits));
    }

    /// The end of the stream at `now` s: the network's and the decoder's last frames, and the
    /// open phone closed there (pau for a stream with no frames).
    fn finish(self, now: f64) {
        let Stages {
            net,
            decoder,
            repeat,
            mut commit,
        } = self;
        net.finish(|logits| decode(decoder, &mut commit, repeat, logits));
        decoder.finish(|t, p| commit.frame(t, p));
        match commit.open.take() {
            Some((p, start)) if now > start => commit.out.push(PhoneCut::new(p, start, now)),
            Some(_) => {}
            None if now > 0.0 => commit.out.push(PhoneCut::new(Phone::Pau, 0.0, now)),
            None => {}
        }
    }
}

/// One network frame's logits, as `repeat` decoder frames.
fn decode(decoder: &mut Decoder, commit: &mut Commit<'_>, repeat: usize, logits: &[f32]) {
    for _ in 0..repeat {
        decoder.push(logits, |t, p| commit.frame(t, p));
    }
}

impl AcousticSource {
    /// The front end, and the stages after it committing into `out`.
    fn stages<'a>(&'a mut self, out: &'a mut Vec<PhoneCut>) -> (&'a mut Front, Stages<'a>) {
        let AcousticSource {
            front,
            net,
            decoder,
            open,
            ..
        } = self;
        let stages = Stages {
            net,
            decoder,
            repeat: front.repeat(),
            commit: Commit {
                timing: front.timing(),
                open,
                out,
            },
        };
        (front, stages)
    }

    /// A source running `net` with the decoder `config`, on the front end the model names
    /// (a Whisper encoder is loaded from the installed Whisper model).
    pub fn new(net: Network, config: DecoderConfig) -> Result<AcousticSource, Error> {
        let decoder = Decoder::new(net.classes(), config)?;
        Ok(AcousticSource {
            name: format!("xsheet-acoustic-{}", net.name()),
            front: Front::new(net.input())?,
            net,
            decoder,
            fed: 0,
            open: None,
        })
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The decoder's settings.
    pub fn decoder_config(&self) -> DecoderConfig {
        self.decoder.config()
    }

    /// Back to the start of a stream.
    pub fn reset(&mut self) {
        self.front.reset();
        self.net.reset();
        self.decoder.reset();
        self.fed = 0;
        self.open = None;
    }

    /// The longest delay from a phone's end to its commitment: the decoder's lag (10 ms
    /// frames) and the network's right context R (network frames), plus the time from the
    /// start of a frame's span to when the front end has its input out: with the log-mel, the
    /// 17.5 ms from a phone's start (half a hop before its first frame's centre) to the end of
    /// that frame's window; with Whisper's encoder, 10 ms to the frame's centre, then
    /// (hop + lookahead) mel frames and 199 samples.
    pub fn commit_delay(&self) -> f64 {
        let (front, step) = self.front.delay_and_step();
        let lag = self.decoder.config().lag;
        // With two decoder frames per network frame, a lag that ends in the first half of a
        // network frame still waits for the whole of it.
        let lag_samples = lag.div_ceil(self.front.repeat()) * step;
        (lag_samples + self.net.right_context() * step + front) as f64 / RATE
    }

    fn tentative(&self, tentative: &mut Vec<PhoneCut>) {
        tentative.clear();
        let now = StreamingSource::time(self);
        let mut cur = self.open;
        let first = self.decoder.committed();
        for (i, &p) in self.decoder.tail().iter().enumerate() {
            match cur {
                Some((q, _)) if q == p => {}
                Some((q, start)) => {
                    let b = self.front.timing().boundary(first + i as u64);
                    tentative.push(PhoneCut::new(q, start, b));
                    cur = Some((p, b));
                }
                None => cur = Some((p, 0.0)),
            }
        }
        if let Some((q, start)) = cur {
            if now > start {
                tentative.push(PhoneCut::new(q, start, now));
            }
        }
    }
}

impl StreamingSource for AcousticSource {
    fn name(&self) -> &str {
        &self.name
    }

    /// [`AcousticSource::commit_delay`].
    fn lookahead(&self) -> f64 {
        self.commit_delay()
    }

    fn time(&self) -> f64 {
        self.fed as f64 / RATE
    }

    fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        let (front, mut stages) = self.stages(committed);
        match front {
            Front::Mel(f) => f.push(samples, |features| stages.features(features)),
            Front::Whisper(e) => e.push(samples, |_, features| stages.features(features))?,
        }
        self.fed += samples.len() as u64;
        self.tentative(tentative);
        Ok(())
    }

    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        let now = StreamingSource::time(self);
        let (front, mut stages) = self.stages(committed);
        if let Front::Whisper(e) = front {
            e.finish(|_, features| stages.features(features))?;
        }
        stages.finish(now);
        Ok(())
    }
}

/// The acoustic model over whole recordings: each is streamed through an
/// [`AcousticSource`] (fed in 20 ms chunks, then finished), so offline and live hear the same
/// phones. A transcript is not used: this hears phones only.
#[derive(Debug, Clone)]
pub struct AcousticRecognizer {
    source: AcousticSource,
    chunk: Vec<f32>,
}

/// Samples per chunk offline (20 ms, as a capture delivers them).
const OFFLINE_CHUNK: usize = 320;

impl AcousticRecognizer {
    /// A recogniser streaming each recording through `source`.
    pub fn new(source: AcousticSource) -> AcousticRecognizer {
        AcousticRecognizer {
            source,
            chunk: Vec::with_capacity(OFFLINE_CHUNK),
        }
    }

    /// The phones of 16 kHz samples in [-1, 1], contiguous from 0 to their end.
    pub fn phones(&mut self, samples: &[f32]) -> Result<Vec<PhoneCut>, Error> {
        self.source.reset();
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        for c in samples.chunks(OFFLINE_CHUNK) {
            self.source.feed(c, &mut committed, &mut tentative)?;
        }
        self.source.finish(&mut committed)?;
        Ok(committed)
    }
}

impl PhonemeSource for AcousticRecognizer {
    fn name(&self) -> &str {
        StreamingSource::name(&self.source)
    }

    fn cuts(&mut self, audio: Audio<'_>, _transcript: Option<&str>) -> Result<Cuts, Error> {
        let mut chunk = std::mem::take(&mut self.chunk);
        chunk.clear();
        chunk.extend_from_slice(audio.samples);
        let phones = self.phones(&chunk);
        self.chunk = chunk;
        Ok(Cuts {
            phones: phones?,
            words: Vec::new(),
            alphabet: Alphabet::Arpabet,
        })
    }
}
