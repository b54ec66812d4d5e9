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

const COLS: usize = 16;

/// A `depth × n` matrix (row-major), packed once into panels of 16 columns, each panel `depth`
/// rows of 16 values (zeros past column `n`): the product reads a panel front to back.
#[derive(Debug, Clone)]
pub struct Packed {
    depth: usize,
    n: usize,
    panels: Vec<f32>,
}

impl Packed {
    /// Packs `w` (`depth × n`, row-major; missing values read as zero).
    pub fn new(w: &[f32], depth: usize, n: usize) -> Packed {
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
        Packed { depth, n, panels }
    }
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
    for (p, panel) in w.panels.chunks_exact(depth * COLS).enumerate() {
        let j0 = p * COLS;
        let cols = COLS.min(n - j0);
        let mut b = [0f32; COLS];
        b[..cols].copy_from_slice(&bias[j0..j0 + cols]);
        let mut i0 = 0;
        while i0 + ROWS <= rows {
            let acc = block::<FMA, ROWS>(&x[i0 * depth..(i0 + ROWS) * depth], depth, panel, &b);
            for (ri, a) in acc.iter().enumerate() {
                let o = (i0 + ri) * n + j0;
                out[o..o + cols].copy_from_slice(&a[..cols]);
            }
            i0 += ROWS;
        }
        // The last rows, one at a time.
        for i in i0..rows {
            let mut a = b;
            let xi = &x[i * depth..(i + 1) * depth];
            for (xv, wk) in xi.iter().zip(panel.chunks_exact(COLS)) {
                for c in 0..COLS {
                    a[c] = madd::<FMA>(*xv, wk[c], a[c]);
                }
            }
            out[i * n + j0..i * n + j0 + cols].copy_from_slice(&a[..cols]);
        }
    }
}

/// `ROWS` rows of `x` (`ROWS × depth`) times one panel, plus `b`: the accumulators stay in
/// registers.
#[inline(always)]
fn block<const FMA: bool, const ROWS: usize>(
    xs: &[f32],
    depth: usize,
    panel: &[f32],
    b: &[f32; COLS],
) -> [[f32; COLS]; ROWS] {
    let mut out = [*b; ROWS];
    if ROWS == 8 {
        let (x0, rest) = xs.split_at(depth);
        let (x1, rest) = rest.split_at(depth);
        let (x2, rest) = rest.split_at(depth);
        let (x3, rest) = rest.split_at(depth);
        let (x4, rest) = rest.split_at(depth);
        let (x5, rest) = rest.split_at(depth);
        let (x6, x7) = rest.split_at(depth);
        let [mut a0, mut a1, mut a2, mut a3, mut a4, mut a5, mut a6, mut a7] = [*b; 8];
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
        for (o, a) in out.iter_mut().zip([a0, a1, a2, a3, a4, a5, a6, a7]) {
            *o = a;
        }
    } else {
        let (x0, rest) = xs.split_at(depth);
        let (x1, rest) = rest.split_at(depth);
        let (x2, x3) = rest.split_at(depth);
        let [mut a0, mut a1, mut a2, mut a3] = [*b; 4];
        for ((((wk, v0), v1), v2), v3) in panel.chunks_exact(COLS).zip(x0).zip(x1).zip(x2).zip(x3) {
            for c in 0..COLS {
                a0[c] = madd::<FMA>(*v0, wk[c], a0[c]);
                a1[c] = madd::<FMA>(*v1, wk[c], a1[c]);
                a2[c] = madd::<FMA>(*v2, wk[c], a2[c]);
                a3[c] = madd::<FMA>(*v3, wk[c], a3[c]);
            }
        }
        for (o, a) in out.iter_mut().zip([a0, a1, a2, a3]) {
            *o = a;
        }
    }
    out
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
        for (rows, depth, n) in [(1, 1, 1), (4, 3, 16), (7, 5, 37), (32, 384, 48), (9, 17, 3)] {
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
}
