//! The network: a model file (`NAME.json` + `NAME.bin`, the contract's `xsheet-acoustic-1`
//! format) loaded and checked, then run frame by frame.
//!
//! Each layer keeps what it needs of the past: a conv1d a ring of its last
//! `(kernel - 1) * dilation + 1` input frames, a GRU its hidden state. A conv1d with `right`
//! frames of right context gives its output for frame `t` when its input for `t + right`
//! arrives, so the network's logits for frame `t` come out with the features of frame
//! `t + R` ([`Network::right_context`]). At the end of the input, [`Network::finish`] feeds each
//! conv1d the zero frames after the last that its right context looks at (as before the first),
//! so every frame gets its logits. Nothing is allocated after loading.

mod desc;
mod layer;
mod load;

pub use desc::{Input, WhisperFront, FORMAT, MAX_RIGHT_CONTEXT, WHISPER_KIND};

use xsheet_core::Phone;

use crate::decoder::DecoderConfig;
use layer::Layer;

/// A loaded acoustic model, ready to run from the start of a stream.
#[derive(Debug, Clone)]
pub struct Network {
    name: String,
    decoder: DecoderConfig,
    input: Input,
    input_dim: usize,
    classes: Vec<Phone>,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    layers: Vec<Layer>,
    right_context: usize,
    a: Vec<f32>,
    b: Vec<f32>,
    zeros: Vec<f32>,
    trained: serde_json::Value,
    frames_in: u64,
    frames_out: u64,
}

impl Network {
    /// The model's name (from its description).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The decoder settings the model file asks for (the decoder's defaults where it is
    /// silent).
    pub fn decoder_config(&self) -> DecoderConfig {
        self.decoder
    }

    /// What its input frames are.
    pub fn input(&self) -> &Input {
        &self.input
    }

    /// Values per input frame.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// The phones its outputs stand for, in output order.
    pub fn classes(&self) -> &[Phone] {
        &self.classes
    }

    /// Frames of right context R: frame `t`'s logits need the features of frame `t + R`.
    pub fn right_context(&self) -> usize {
        self.right_context
    }

    /// The description's provenance block (`trained`), as written.
    pub fn provenance(&self) -> &serde_json::Value {
        &self.trained
    }

    /// Back to the start of a stream (zero history, zero GRU state).
    pub fn reset(&mut self) {
        self.layers.iter_mut().for_each(Layer::reset);
        self.frames_in = 0;
        self.frames_out = 0;
    }

    /// Frames whose logits have come out.
    pub fn frames_out(&self) -> u64 {
        self.frames_out
    }

    /// One input frame (unnormalised, as the front end gives it: [`Network::input_dim`]
    /// values; missing ones read as the mean) in; `logits` is called with the logits of the
    /// frame `R` before it, once there is one.
    pub fn push(&mut self, features: &[f32], logits: impl FnMut(&[f32])) {
        self.a[..self.input_dim].fill(0.0);
        for ((a, &x), (m, s)) in self
            .a
            .iter_mut()
            .zip(features)
            .zip(self.mean.iter().zip(&self.inv_std))
        {
            *a = (x - m) * s;
        }
        self.frames_in += 1;
        self.run_from(0, logits);
    }

    /// The input has ended: the logits of the last R frames come out, each conv1d's right
    /// context past the end read as zeros.
    pub fn finish(&mut self, mut logits: impl FnMut(&[f32])) {
        for i in 0..self.layers.len() {
            for _ in 0..self.layers[i].right() {
                let n = self.layers[i].dims().0;
                self.a[..n].copy_from_slice(&self.zeros[..n]);
                self.run_from(i, &mut logits);
            }
        }
    }

    /// Runs `self.a` (the input of layer `start`) through the layers from `start`.
    fn run_from(&mut self, start: usize, mut logits: impl FnMut(&[f32])) {
        let mut dim = self.layers.get(start).map_or(0, |l| l.dims().0);
        for layer in &mut self.layers[start..] {
            let (lin, lout) = layer.dims();
            debug_assert_eq!(lin, dim);
            if !layer.step(&self.a[..lin], &mut self.b[..lout]) {
                return;
            }
            std::mem::swap(&mut self.a, &mut self.b);
            dim = lout;
        }
        self.frames_out += 1;
        logits(&self.a[..dim]);
    }
}
