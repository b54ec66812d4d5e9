//! The acoustic model as a streaming phoneme source ([`AcousticSource`]), and the same run
//! over a whole recording as an offline one ([`AcousticRecognizer`]).
//!
//! Frame `t` (centred at `(160 t + 200) / 16000` s) stands for the 10 ms around its centre, so a
//! phone that starts at frame `t` starts at `(160 t + 120) / 16000` s, half-way between the
//! centres of frames `t - 1` and `t` (the first phone at 0). A phone is committed when the
//! first frame of the phone after it is: the decoder's lag after that frame's logits, which
//! need the audio up to `R` frames after it.

use xsheet_core::{Alphabet, Cuts, Error, Phone, PhoneCut};
use xsheet_recognize::streaming::StreamingSource;
use xsheet_recognize::{Audio, PhonemeSource};

use crate::decoder::{Decoder, DecoderConfig};
use crate::frontend::{FrontEnd, HOP, WINDOW};
use crate::network::Network;

const RATE: f64 = 16_000.0;

/// Where the phone starting at frame `t` starts, in seconds.
fn boundary(t: u64) -> f64 {
    if t == 0 {
        0.0
    } else {
        (t as f64 * HOP as f64 + (WINDOW / 2 - HOP / 2) as f64) / RATE
    }
}

/// Streaming phone recognition with an acoustic model: features, network, fixed-lag decoder.
#[derive(Debug, Clone)]
pub struct AcousticSource {
    name: String,
    front: FrontEnd,
    net: Network,
    decoder: Decoder,
    fed: u64,
    /// The phone being committed and where it started (not pushed until it ends).
    open: Option<(Phone, f64)>,
}

/// The committed-phone state the callbacks update.
struct Commit<'a> {
    open: &'a mut Option<(Phone, f64)>,
    out: &'a mut Vec<PhoneCut>,
}

impl Commit<'_> {
    fn frame(&mut self, t: u64, phone: Phone) {
        match *self.open {
            Some((p, _)) if p == phone => {}
            Some((p, start)) => {
                let b = boundary(t);
                self.out.push(PhoneCut::new(p, start, b));
                *self.open = Some((phone, b));
            }
            None => *self.open = Some((phone, 0.0)),
        }
    }
}

impl AcousticSource {
    /// A source running `net` with the decoder `config`.
    pub fn new(net: Network, config: DecoderConfig) -> Result<AcousticSource, Error> {
        let decoder = Decoder::new(net.classes(), config)?;
        Ok(AcousticSource {
            name: format!("xsheet-acoustic-{}", net.name()),
            front: FrontEnd::new(),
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

    /// The delay from a phone's end to its commitment, exactly: the decoder's lag and the
    /// network's right context R in frames, plus the 17.5 ms from a phone's start (half a hop
    /// before its first frame's centre) to the end of that frame's window.
    pub fn commit_delay(&self) -> f64 {
        let frames = self.decoder.config().lag + self.net.right_context();
        (frames * HOP + WINDOW - (WINDOW / 2 - HOP / 2)) as f64 / RATE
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
                    let b = boundary(first + i as u64);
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
        let AcousticSource {
            front,
            net,
            decoder,
            open,
            ..
        } = self;
        let mut commit = Commit {
            open,
            out: committed,
        };
        front.push(samples, |features| {
            net.push(features, |logits| {
                decoder.push(logits, |t, p| commit.frame(t, p));
            });
        });
        self.fed += samples.len() as u64;
        self.tentative(tentative);
        Ok(())
    }

    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        let now = StreamingSource::time(self);
        let AcousticSource {
            net, decoder, open, ..
        } = self;
        let mut commit = Commit {
            open,
            out: committed,
        };
        net.finish(|logits| decoder.push(logits, |t, p| commit.frame(t, p)));
        decoder.finish(|t, p| commit.frame(t, p));
        match commit.open.take() {
            Some((p, start)) if now > start => commit.out.push(PhoneCut::new(p, start, now)),
            Some(_) => {}
            None if now > 0.0 => commit.out.push(PhoneCut::new(Phone::Pau, 0.0, now)),
            None => {}
        }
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
        chunk.extend(audio.samples.iter().map(|&s| f32::from(s) / 32768.0));
        let phones = self.phones(&chunk);
        self.chunk = chunk;
        Ok(Cuts {
            phones: phones?,
            words: Vec::new(),
            alphabet: Alphabet::Arpabet,
        })
    }
}
