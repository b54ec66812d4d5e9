//! The encoder's two convolutions (conv1d k3 + GELU, conv1d k3 stride 2 + GELU), with what a
//! sliding window lets them keep.
//!
//! A convolution's output row depends only on the mel frames under it, not on where the window
//! starts, so when a window is the one before moved on by `s` frames (the same frames, bit for
//! bit), the rows both windows computed from the same frames are moved, not computed again:
//! only the rows at the edges (the first, which reads the zero padding, and the newest) are
//! computed. Whether the frames are the same is checked on every call, value by value, so a
//! change anywhere (a louder frame moving the floor of the log-mel) recomputes every row, and
//! the output is the whole window's, to the bit, either way (each row of the product is summed
//! in the same order whichever rows it is computed with).

use super::gelu;
use crate::gemm::{self, Packed};

/// The convolutions' weights, their scratch, and the last window's frames and outputs.
#[derive(Clone)]
pub(super) struct Stem {
    n_mels: usize,
    n_state: usize,
    /// [3 n_mels][n_state], rows in (tap, mel) order.
    conv1: Packed,
    conv1_bias: Vec<f32>,
    /// [3 n_state][n_state].
    conv2: Packed,
    conv2_bias: Vec<f32>,
    col1: Vec<f32>,
    /// conv1 + GELU: a row per mel frame.
    h1: Vec<f32>,
    col2: Vec<f32>,
    /// conv2 + GELU: a row per encoder frame (before the positions are added).
    out: Vec<f32>,
    /// The frames of the last window, and how many (0: none yet).
    last: Vec<f32>,
    last_frames: usize,
    /// The last shift found, tried first.
    last_shift: usize,
}

impl Stem {
    pub(super) fn new(
        (conv1, conv1_bias): (Packed, Vec<f32>),
        (conv2, conv2_bias): (Packed, Vec<f32>),
        n_mels: usize,
        n_state: usize,
        max_frames: usize,
    ) -> Stem {
        let t = max_frames / 2;
        Stem {
            n_mels,
            n_state,
            conv1,
            conv1_bias,
            conv2,
            conv2_bias,
            col1: vec![0.0; max_frames * 3 * n_mels],
            h1: vec![0.0; max_frames * n_state],
            col2: vec![0.0; t * 3 * n_state],
            out: vec![0.0; t * n_state],
            last: vec![0.0; max_frames * n_mels],
            last_frames: 0,
            last_shift: 0,
        }
    }

    /// The shift `s` (even) by which `mel` (`w` frames) is the last window moved on, if it is
    /// one and leaves rows to keep.
    fn shift(&self, mel: &[f32], w: usize) -> Option<usize> {
        if self.last_frames != w || w < 8 {
            return None;
        }
        let m = self.n_mels;
        let same = |s: usize| {
            mel[..(w - s) * m]
                .iter()
                .zip(&self.last[s * m..w * m])
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let tried = self.last_shift;
        if tried + 6 <= w && same(tried) {
            return Some(tried);
        }
        (0..=w - 6).step_by(2).find(|&s| s != tried && same(s))
    }

    /// conv1 + GELU for mel frames `rows` of the window (`w` frames).
    fn conv1_rows(&mut self, mel: &[f32], w: usize, rows: std::ops::Range<usize>) {
        let (m, n) = (self.n_mels, self.n_state);
        let col1 = &mut self.col1[..rows.len() * 3 * m];
        col1.fill(0.0);
        // Row i reads frames i-1, i, i+1 (zero past either end).
        for (r, i) in rows.clone().enumerate() {
            for k in 0..3 {
                if (1..=w).contains(&(i + k)) {
                    let src = i + k - 1;
                    col1[(r * 3 + k) * m..(r * 3 + k + 1) * m]
                        .copy_from_slice(&mel[src * m..(src + 1) * m]);
                }
            }
        }
        let h1 = &mut self.h1[rows.start * n..rows.end * n];
        gemm::affine(col1, &self.conv1, &self.conv1_bias, h1);
        h1.iter_mut().for_each(|v| *v = gelu(*v));
    }

    /// conv2 + GELU for encoder frames `rows` of the window (`w` mel frames).
    fn conv2_rows(&mut self, w: usize, rows: std::ops::Range<usize>) {
        let n = self.n_state;
        let col2 = &mut self.col2[..rows.len() * 3 * n];
        col2.fill(0.0);
        // Output j reads conv1 rows 2j-1, 2j, 2j+1 (zero before the first).
        for (r, j) in rows.clone().enumerate() {
            for k in 0..3 {
                if (1..=w).contains(&(2 * j + k)) {
                    let src = 2 * j + k - 1;
                    col2[(r * 3 + k) * n..(r * 3 + k + 1) * n]
                        .copy_from_slice(&self.h1[src * n..(src + 1) * n]);
                }
            }
        }
        let out = &mut self.out[rows.start * n..rows.end * n];
        gemm::affine(col2, &self.conv2, &self.conv2_bias, out);
        out.iter_mut().for_each(|v| *v = gelu(*v));
    }

    /// Both convolutions over `mel` (`w` frames of `n_mels`, `w` even and at most the
    /// maximum): `w / 2` rows of `n_state`.
    pub(super) fn run(&mut self, mel: &[f32], w: usize) -> &[f32] {
        let (m, n, t) = (self.n_mels, self.n_state, w / 2);
        match self.shift(mel, w) {
            Some(s) => {
                // conv1 rows 1 ..= w-s-2 read frames that were the last window's s later, none
                // of them padding in either; conv2 rows 1 ..= t-s/2-2 read only those.
                self.h1.copy_within((1 + s) * n..(w - 1) * n, n);
                self.conv1_rows(mel, w, 0..1);
                self.conv1_rows(mel, w, w - s - 1..w);
                let kept = t - s / 2 - 2;
                self.out
                    .copy_within((1 + s / 2) * n..(kept + 1 + s / 2) * n, n);
                self.conv2_rows(w, 0..1);
                self.conv2_rows(w, kept + 1..t);
                self.last_shift = s;
            }
            None => {
                self.conv1_rows(mel, w, 0..w);
                self.conv2_rows(w, 0..t);
            }
        }
        self.last[..w * m].copy_from_slice(&mel[..w * m]);
        self.last_frames = w;
        &self.out[..t * n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers in [-1, 1) from a fixed linear congruential sequence.
    fn numbers(count: usize, seed: u64) -> Vec<f32> {
        let mut x = seed;
        (0..count)
            .map(|_| {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                ((x >> 40) as f32 / (1u64 << 23) as f32) - 1.0
            })
            .collect()
    }

    fn stem(m: usize, n: usize, max_frames: usize) -> Stem {
        Stem::new(
            (Packed::new(&numbers(3 * m * n, 1), 3 * m, n), numbers(n, 2)),
            (Packed::new(&numbers(3 * n * n, 3), 3 * n, n), numbers(n, 4)),
            m,
            n,
            max_frames,
        )
    }

    #[test]
    fn a_sliding_window_gives_the_bits_of_each_window_alone() {
        let (m, n, w) = (5, 24, 40);
        let mut frames = numbers(400 * m, 7);
        // A changed frame inside the window (as a louder frame moves the log-mel's floor).
        frames[150 * m + 2] = 3.0;
        for hop in [2, 4, 8, 12] {
            let mut sliding = stem(m, n, w);
            let mut start = 0;
            while start + w <= 400 {
                let mel = &frames[start * m..(start + w) * m];
                let kept = sliding.run(mel, w).to_vec();
                let alone = stem(m, n, w).run(mel, w).to_vec();
                let same = kept
                    .iter()
                    .zip(&alone)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "hop {hop}, window at frame {start}");
                start += hop;
            }
        }
    }
}
