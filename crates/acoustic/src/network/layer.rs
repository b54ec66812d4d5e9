//! The layers, with their weights and their streaming state, and the arithmetic they run.

const LAYERNORM_EPS: f32 = 1e-5;

/// One layer, with its weights and its streaming state.
#[derive(Debug, Clone)]
pub(super) enum Layer {
    Conv {
        input: usize,
        out: usize,
        kernel: usize,
        dilation: usize,
        right: usize,
        /// `[out][kernel][in]` (rearranged from the file's `[out][in][kernel]`).
        weight: Vec<f32>,
        bias: Vec<f32>,
        /// The last `span` input frames, `[span][in]`, frame `u` at row `u % span`.
        ring: Vec<f32>,
        /// Input frames seen.
        seen: u64,
    },
    Relu {
        dim: usize,
    },
    Norm {
        dim: usize,
        gain: Vec<f32>,
        bias: Vec<f32>,
    },
    Gru {
        input: usize,
        hidden: usize,
        w_ih: Vec<f32>,
        w_hh: Vec<f32>,
        b_ih: Vec<f32>,
        b_hh: Vec<f32>,
        h: Vec<f32>,
        gi: Vec<f32>,
        gh: Vec<f32>,
    },
    Linear {
        input: usize,
        out: usize,
        weight: Vec<f32>,
        bias: Vec<f32>,
    },
}

fn matvec(w: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    let n = x.len();
    for ((row, b), o) in w.chunks_exact(n).zip(bias).zip(y.iter_mut()) {
        *o = b + dot(row, x);
    }
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    // Four partial sums: lets the compiler vectorise without reassociating one long sum.
    let mut s = [0.0f32; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

impl Layer {
    pub(super) fn dims(&self) -> (usize, usize) {
        match self {
            Layer::Conv { input, out, .. } | Layer::Linear { input, out, .. } => (*input, *out),
            Layer::Relu { dim } | Layer::Norm { dim, .. } => (*dim, *dim),
            Layer::Gru { input, hidden, .. } => (*input, *hidden),
        }
    }

    pub(super) fn right(&self) -> usize {
        match self {
            Layer::Conv { right, .. } => *right,
            _ => 0,
        }
    }

    pub(super) fn reset(&mut self) {
        match self {
            Layer::Conv { ring, seen, .. } => {
                ring.fill(0.0);
                *seen = 0;
            }
            Layer::Gru { h, .. } => h.fill(0.0),
            _ => {}
        }
    }

    /// One input frame in; `true` when an output frame came out into `y`.
    pub(super) fn step(&mut self, x: &[f32], y: &mut [f32]) -> bool {
        match self {
            Layer::Conv {
                input,
                kernel,
                dilation,
                right,
                weight,
                bias,
                ring,
                seen,
                ..
            } => {
                let (n_in, k, d) = (*input, *kernel, *dilation);
                let span = (k - 1) * d + 1;
                let u = *seen;
                let row = (u % span as u64) as usize;
                ring[row * n_in..(row + 1) * n_in].copy_from_slice(x);
                *seen += 1;
                if u < *right as u64 {
                    return false;
                }
                // Output frame u - right uses inputs u - (k-1) d + j d, j = 0..k; those before
                // the start are the ring's zeros.
                for (o, (wo, b)) in y
                    .iter_mut()
                    .zip(weight.chunks_exact(k * n_in).zip(bias.iter()))
                {
                    let mut acc = *b;
                    for j in 0..k {
                        let back = ((k - 1 - j) * d) as u64;
                        let r = ((u + span as u64 - back) % span as u64) as usize;
                        acc += dot(
                            &wo[j * n_in..(j + 1) * n_in],
                            &ring[r * n_in..(r + 1) * n_in],
                        );
                    }
                    *o = acc;
                }
                true
            }
            Layer::Relu { .. } => {
                for (o, &v) in y.iter_mut().zip(x) {
                    *o = v.max(0.0);
                }
                true
            }
            Layer::Norm { dim, gain, bias } => {
                let n = *dim as f32;
                let mean = x.iter().sum::<f32>() / n;
                let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
                let inv = 1.0 / (var + LAYERNORM_EPS).sqrt();
                for ((o, &v), (g, b)) in y.iter_mut().zip(x).zip(gain.iter().zip(bias.iter())) {
                    *o = (v - mean) * inv * g + b;
                }
                true
            }
            Layer::Gru {
                hidden,
                w_ih,
                w_hh,
                b_ih,
                b_hh,
                h,
                gi,
                gh,
                ..
            } => {
                let hn = *hidden;
                matvec(w_ih, b_ih, x, gi);
                matvec(w_hh, b_hh, h, gh);
                for i in 0..hn {
                    let r = sigmoid(gi[i] + gh[i]);
                    let z = sigmoid(gi[hn + i] + gh[hn + i]);
                    let n = (gi[2 * hn + i] + r * gh[2 * hn + i]).tanh();
                    h[i] = (1.0 - z) * n + z * h[i];
                }
                y.copy_from_slice(h);
                true
            }
            Layer::Linear { weight, bias, .. } => {
                matvec(weight, bias, x, y);
                true
            }
        }
    }
}
