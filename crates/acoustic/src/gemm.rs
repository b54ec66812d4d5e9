//! The one matrix product the streaming encoder needs, `out = x · w + bias`, without
//! allocating (matrixmultiply, under ndarray, allocates its packing buffers on every call, and
//! repacked the weights each time: 42% of the encoder's time).
//!
//! The weights are packed once, when the model is loaded ([`Packed`]); the product is done in
//! blocks of rows by 16 columns held in registers. On x86-64 CPUs with AVX-512 (checked at run
//! time) the same code is compiled for it, blocks of 8 rows (one 16-lane register per row, 8
//! fused multiply-adds in flight); with AVX2 and FMA, for them, blocks of 4 rows (two 8-lane
//! registers per row); elsewhere it is plain multiply-add, blocks of 4. Every output is the bias
//! plus its products added in the same order, fused on both x86 paths, so the two give the same
//! bits.
//!
//! Weights that are a q8_0 model's (every 32 along the depth a scale times integers of at most
//! 127, as the installed Whisper file holds them) are kept so, a quarter of the bytes: a panel
//! is turned back into the very same f32 values, [`KC`] depths at a time, into a buffer on the
//! stack that stays in the first-level cache, and the product runs on that. Fewer bytes to
//! bring in from memory, the same bits out.

const COLS: usize = 16;
/// Values per q8_0 block.
const QK: usize = 32;
/// Depths of a panel turned back into f32 at a time (32 KB).
const KC: usize = 512;

/// A `depth × n` matrix (row-major), packed once into panels of 16 columns, each panel `depth`
/// rows of 16 values (zeros past column `n`): the product reads a panel front to back.
#[derive(Debug, Clone)]
pub struct Packed {
    depth: usize,
    n: usize,
    panels: Panels,
}

#[derive(Debug, Clone)]
enum Panels {
    F32(Vec<f32>),
    /// Per panel, `depth` rows of 16 integers, and for every 32 rows 16 scales: the value is
    /// the scale times the integer.
    Q8 {
        q: Vec<i8>,
        scales: Vec<f32>,
    },
}

impl Packed {
    /// Packs `w` (`depth × n`, row-major; missing values read as zero), as q8_0 blocks where
    /// every value is exactly one (see the module).
    pub fn new(w: &[f32], depth: usize, n: usize) -> Packed {
        let panels = panels_of(w, depth, n);
        let panels = match quantized(&panels, depth) {
            Some((q, scales)) => Panels::Q8 { q, scales },
            None => Panels::F32(panels),
        };
        Packed { depth, n, panels }
    }

    /// Whether the weights are kept as q8_0.
    #[cfg(test)]
    fn is_q8(&self) -> bool {
        matches!(self.panels, Panels::Q8 { .. })
    }
}

/// `w` in panels of 16 columns, as f32.
fn panels_of(w: &[f32], depth: usize, n: usize) -> Vec<f32> {
    let np = n.div_ceil(COLS);
    let mut panels = vec![0.0; np * depth * COLS];
    for p in 0..np {
        for k in 0..depth {
            for c in 0..COLS {
                let j = p * COLS + c;
                if j < n {
                    if let Some(v) = w.get(k * n + j) {
                        panels[(p * depth + k) * COLS + c] = *v;
                    }
                }
            }
        }
    }
    panels
}

/// The panels as q8_0, if every block of 32 depths of a column is exactly a scale times
/// integers of at most 127 (the scale the largest magnitude over 127, as q8_0 makes it).
fn quantized(panels: &[f32], depth: usize) -> Option<(Vec<i8>, Vec<f32>)> {
    if depth == 0 || !depth.is_multiple_of(QK) {
        return None;
    }
    let mut q = vec![0i8; panels.len()];
    let mut scales = vec![0f32; panels.len() / QK];
    for (b, block) in panels.chunks_exact(QK * COLS).enumerate() {
        for c in 0..COLS {
            let amax = (0..QK)
                .map(|k| block[k * COLS + c].abs())
                .fold(0f32, f32::max);
            let d = amax / 127.0;
            scales[b * COLS + c] = d;
            for k in 0..QK {
                let v = block[k * COLS + c];
                let i = if d == 0.0 { 0.0 } else { (v / d).round() };
                if !(-127.0..=127.0).contains(&i) {
                    return None;
                }
                // Exactly what the product computes from it (so -0.0 and NaN stay f32).
                let qi = i as i8;
                if (d * f32::from(qi)).to_bits() != v.to_bits() {
                    return None;
                }
                q[(b * QK + k) * COLS + c] = qi;
            }
        }
    }
    Some((q, scales))
}

/// `out[i][j] = bias[j] + Σ_k x[i][k] w[k][j]`: `x` is `rows × depth` and `out` `rows × n`,
/// both row-major, for as many whole rows as both hold. A `bias` shorter than `n` does nothing.
pub fn affine(x: &[f32], w: &Packed, bias: &[f32], out: &mut [f32]) {
    affine_on(Kernel::best(), x, w, bias, out);
}

/// The compiled forms of the product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kernel {
    Plain,
    Avx2Fma,
    Avx512,
}

impl Kernel {
    fn supported(self) -> bool {
        match self {
            Kernel::Plain => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2Fma => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest this CPU runs.
    fn best() -> Kernel {
        [Kernel::Avx512, Kernel::Avx2Fma]
            .into_iter()
            .find(|k| k.supported())
            .unwrap_or(Kernel::Plain)
    }
}

/// [`affine`] with `kernel`, if this CPU runs it (else the plain one).
fn affine_on(kernel: Kernel, x: &[f32], w: &Packed, bias: &[f32], out: &mut [f32]) {
    if w.depth == 0 || w.n == 0 || bias.len() < w.n {
        return;
    }
    let rows = (x.len() / w.depth).min(out.len() / w.n);
    #[cfg(target_arch = "x86_64")]
    if kernel != Kernel::Plain && kernel.supported() {
        // SAFETY: `affine_avx512` and `affine_fma` are `affine_body` compiled for AVX-512F
        // (which has fused multiply-adds) and for AVX2 with FMA; this CPU has the features of
        // the one called (`supported`, on the line above). They do nothing else unsafe: all
        // indexing is checked.
        #[allow(unsafe_code)]
        unsafe {
            match kernel {
                Kernel::Avx512 => affine_avx512(x, rows, w, bias, out),
                _ => affine_fma(x, rows, w, bias, out),
            }
        }
        return;
    }
    affine_body::<false, 4>(x, rows, w, bias, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn affine_avx512(x: &[f32], rows: usize, w: &Packed, bias: &[f32], out: &mut [f32]) {
    affine_body::<true, 8>(x, rows, w, bias, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn affine_fma(x: &[f32], rows: usize, w: &Packed, bias: &[f32], out: &mut [f32]) {
    affine_body::<true, 4>(x, rows, w, bias, out);
}

#[inline(always)]
fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
fn affine_body<const FMA: bool, const ROWS: usize>(
    x: &[f32],
    rows: usize,
    w: &Packed,
    bias: &[f32],
    out: &mut [f32],
) {
    let (depth, n) = (w.depth, w.n);
    let mut buf = [0f32; KC * COLS];
    for p in 0..n.div_ceil(COLS) {
        let j0 = p * COLS;
        let cols = COLS.min(n - j0);
        let mut k0 = 0;
        while k0 < depth {
            let k1 = depth.min(k0 + KC);
            let panel: &[f32] = match &w.panels {
                Panels::F32(v) => &v[(p * depth + k0) * COLS..(p * depth + k1) * COLS],
                Panels::Q8 { q, scales } => {
                    let q = &q[(p * depth + k0) * COLS..(p * depth + k1) * COLS];
                    let s0 = (p * depth + k0) / QK * COLS;
                    let scales = &scales[s0..s0 + (k1 - k0) / QK * COLS];
                    let buf = &mut buf[..(k1 - k0) * COLS];
                    for ((b, q), s) in buf
                        .chunks_exact_mut(QK * COLS)
                        .zip(q.chunks_exact(QK * COLS))
                        .zip(scales.chunks_exact(COLS))
                    {
                        for (b, q) in b.chunks_exact_mut(COLS).zip(q.chunks_exact(COLS)) {
                            for c in 0..COLS {
                                b[c] = s[c] * f32::from(q[c]);
                            }
                        }
                    }
                    buf
                }
            };
            // The sums so far: the bias at the first depths, then what the depths before left.
            let start = |i: usize, out: &[f32]| -> [f32; COLS] {
                let mut a = [0f32; COLS];
                if k0 == 0 {
                    a[..cols].copy_from_slice(&bias[j0..j0 + cols]);
                } else {
                    a[..cols].copy_from_slice(&out[i * n + j0..i * n + j0 + cols]);
                }
                a
            };
            let mut i0 = 0;
            while i0 + ROWS <= rows {
                let mut acc = [[0f32; COLS]; ROWS];
                for (r, a) in acc.iter_mut().enumerate() {
                    *a = start(i0 + r, out);
                }
                block::<FMA, ROWS>(x, depth, i0, k0..k1, panel, &mut acc);
                for (ri, a) in acc.iter().enumerate() {
                    let o = (i0 + ri) * n + j0;
                    out[o..o + cols].copy_from_slice(&a[..cols]);
                }
                i0 += ROWS;
            }
            // The last rows, one at a time.
            for i in i0..rows {
                let mut a = start(i, out);
                let xi = &x[i * depth + k0..i * depth + k1];
                for (xv, wk) in xi.iter().zip(panel.chunks_exact(COLS)) {
                    for c in 0..COLS {
                        a[c] = madd::<FMA>(*xv, wk[c], a[c]);
                    }
                }
                out[i * n + j0..i * n + j0 + cols].copy_from_slice(&a[..cols]);
            }
            k0 = k1;
        }
    }
}

/// Rows `i0 ..` (`ROWS` of them) of `x` (rows of `depth`), over depths `ks`, times `panel`
/// (those depths of one panel), added to `acc`: the accumulators stay in registers.
#[inline(always)]
fn block<const FMA: bool, const ROWS: usize>(
    x: &[f32],
    depth: usize,
    i0: usize,
    ks: std::ops::Range<usize>,
    panel: &[f32],
    acc: &mut [[f32; COLS]; ROWS],
) {
    let row = |r: usize| &x[(i0 + r) * depth + ks.start..(i0 + r) * depth + ks.end];
    if ROWS == 8 {
        let (x0, x1, x2, x3) = (row(0), row(1), row(2), row(3));
        let (x4, x5, x6, x7) = (row(4), row(5), row(6), row(7));
        let [mut a0, mut a1, mut a2, mut a3, mut a4, mut a5, mut a6, mut a7] = [
            acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6], acc[7],
        ];
        let lanes = panel.chunks_exact(COLS).zip(x0).zip(x1).zip(x2).zip(x3);
        let lanes = lanes.zip(x4).zip(x5).zip(x6).zip(x7);
        for ((((((((wk, v0), v1), v2), v3), v4), v5), v6), v7) in lanes {
            for c in 0..COLS {
                a0[c] = madd::<FMA>(*v0, wk[c], a0[c]);
                a1[c] = madd::<FMA>(*v1, wk[c], a1[c]);
                a2[c] = madd::<FMA>(*v2, wk[c], a2[c]);
                a3[c] = madd::<FMA>(*v3, wk[c], a3[c]);
                a4[c] = madd::<FMA>(*v4, wk[c], a4[c]);
                a5[c] = madd::<FMA>(*v5, wk[c], a5[c]);
                a6[c] = madd::<FMA>(*v6, wk[c], a6[c]);
                a7[c] = madd::<FMA>(*v7, wk[c], a7[c]);
            }
        }
        for (o, a) in acc.iter_mut().zip([a0, a1, a2, a3, a4, a5, a6, a7]) {
            *o = a;
        }
    } else {
        let (x0, x1, x2, x3) = (row(0), row(1), row(2), row(3));
        let [mut a0, mut a1, mut a2, mut a3] = [acc[0], acc[1], acc[2], acc[3]];
        for ((((wk, v0), v1), v2), v3) in panel.chunks_exact(COLS).zip(x0).zip(x1).zip(x2).zip(x3) {
            for c in 0..COLS {
                a0[c] = madd::<FMA>(*v0, wk[c], a0[c]);
                a1[c] = madd::<FMA>(*v1, wk[c], a1[c]);
                a2[c] = madd::<FMA>(*v2, wk[c], a2[c]);
                a3[c] = madd::<FMA>(*v3, wk[c], a3[c]);
            }
        }
        for (o, a) in acc.iter_mut().zip([a0, a1, a2, a3]) {
            *o = a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inputs of `rows × depth` times `depth × n`, plus `n` biases: fixed values in [-1, 1]
    /// (and [-2, 7] for the biases) that are not all alike.
    fn inputs(rows: usize, depth: usize, n: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let x = (0..rows * depth)
            .map(|i| ((i * 7919) % 23) as f32 / 11.0 - 1.0)
            .collect();
        let w = (0..depth * n)
            .map(|i| ((i * 104_729) % 31) as f32 / 15.0 - 1.0)
            .collect();
        let bias = (0..n).map(|j| j as f32 * 0.25 - 2.0).collect();
        (x, w, bias)
    }

    /// Each form this CPU runs gives the same bits as the others that fuse (the plain one
    /// rounds twice, so it only comes close).
    #[test]
    fn every_kernel_agrees() {
        let (rows, depth, n) = (19, 70, 37);
        let (x, w, bias) = inputs(rows, depth, n);
        let packed = Packed::new(&w, depth, n);
        let run = |k: Kernel| {
            let mut out = vec![f32::NAN; rows * n];
            affine_on(k, &x, &packed, &bias, &mut out);
            out
        };
        let plain = run(Kernel::Plain);
        let fused: Vec<Vec<f32>> = [Kernel::Avx2Fma, Kernel::Avx512]
            .into_iter()
            .filter(|k| k.supported())
            .map(run)
            .collect();
        eprintln!("kernels run here: plain and {} fused", fused.len());
        for f in &fused {
            assert_eq!(f, &fused[0]);
            for (a, b) in f.iter().zip(&plain) {
                assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
    }

    /// Against the textbook triple loop in f64, on shapes with edges in both directions.
    #[test]
    fn matches_the_triple_loop() {
        for (rows, depth, n) in [
            (1, 1, 1),
            (4, 3, 16),
            (7, 5, 37),
            (32, 384, 48),
            (9, 17, 3),
            (11, 1100, 20),
        ] {
            let (x, w, bias) = inputs(rows, depth, n);
            let mut out = vec![f32::NAN; rows * n];
            affine(&x, &Packed::new(&w, depth, n), &bias, &mut out);
            for i in 0..rows {
                for j in 0..n {
                    let want: f64 = f64::from(bias[j])
                        + (0..depth)
                            .map(|k| f64::from(x[i * depth + k]) * f64::from(w[k * n + j]))
                            .sum::<f64>();
                    let got = f64::from(out[i * n + j]);
                    assert!(
                        (got - want).abs() < 1e-4 * (1.0 + want.abs()),
                        "{rows}x{depth}x{n} [{i}][{j}]: {got} != {want}"
                    );
                }
            }
        }
    }

    /// Weights that are a q8_0 model's: kept as q8_0, and the product's bits are those of the
    /// same values kept as f32, over depths that take several buffers (KC) too.
    #[test]
    fn q8_weights_give_the_bits_of_f32_weights() {
        let (rows, depth, n) = (13, 1088, 40);
        let (x, _, bias) = inputs(rows, depth, n);
        // Column j, depths 32 b ..: a scale times integers of -127 ..= 127 (127 among them).
        let w: Vec<f32> = (0..depth * n)
            .map(|i| {
                let (k, j) = (i / n, i % n);
                let d = 0.001 + ((j * 7 + k / 32) % 13) as f32 * 0.0007;
                let q = if k % 32 == 5 {
                    127
                } else {
                    ((i * 7919) % 255) as i32 - 127
                };
                d / 127.0 * 127.0 * q as f32
            })
            .collect();
        let q8 = Packed::new(&w, depth, n);
        // The same weights as given, packed as f32 without looking for q8_0.
        let f32_kept = Packed {
            depth,
            n,
            panels: Panels::F32(panels_of(&w, depth, n)),
        };
        assert!(q8.is_q8(), "values a scale times integers are kept as q8_0");
        assert!(!f32_kept.is_q8());
        let run = |w: &Packed| {
            let mut out = vec![f32::NAN; rows * n];
            affine(&x, w, &bias, &mut out);
            out.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(run(&q8), run(&f32_kept));
        // One value off the grid: all of it kept as f32.
        let mut off = w.clone();
        off[3 * n + 1] += 1e-6;
        assert!(!Packed::new(&off, depth, n).is_q8());
        assert!(
            !Packed::new(&w[..depth * n - n], depth - 1, n).is_q8(),
            "a depth not of 32s"
        );
    }
}
