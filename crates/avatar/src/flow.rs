//! Dense optical flow: pyramidal Horn–Schunck with warping, over `ndarray`.
//!
//! [`horn_schunck`] finds, for every pixel `x` of image A, the displacement `(u, v)` such that
//! `A(x) ≈ B(x + (u, v))`. It works coarse to fine on a Gaussian pyramid. At each level it warps
//! B toward A by the current flow (bilinear, backward), linearises the brightness-constancy
//! equation of every colour channel around it, and solves Horn and Schunck's energy — data term
//! plus `alpha²` times the flow's squared gradient — for the increment, by Gauss–Seidel sweeps.
//! Two refinements that matter for drawings, both standard:
//!
//! - **Robust data term** (Charbonnier, by iteratively reweighted least squares): pixels that
//!   appear or vanish, such as teeth and tongue, stop dragging the flow around them.
//! - **Edge-aware smoothness**: neighbours whose colours differ much (across an outline) barely
//!   smooth each other's flow, so the chin moves without taking the neck along.
//!
//! A 3×3 median filter on the flow after each warp removes outliers (Sun, Roth and Black, "Secrets
//! of optical flow estimation", CVPR 2010). Everything is `f32` arithmetic in a fixed order on
//! one thread, so the same images give the same flow, bit for bit, on every run.

use image::RgbaImage;
use ndarray::{Array2, Array3};

/// An image as colour planes, `(channel, row, column)`, values 0 to 1.
pub type Planes = Array3<f32>;

/// A dense flow field: `u` (columns) and `v` (rows) displacements in pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    /// Horizontal displacement, `(row, column)`.
    pub u: Array2<f32>,
    /// Vertical displacement, `(row, column)`.
    pub v: Array2<f32>,
}

impl Flow {
    /// A zero flow of `h × w`.
    pub fn zeros(h: usize, w: usize) -> Flow {
        Flow {
            u: Array2::zeros((h, w)),
            v: Array2::zeros((h, w)),
        }
    }
}

/// The settings of [`horn_schunck`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowParams {
    /// Smoothness weight: larger gives smoother flow. Intensities are 0 to 1.
    pub alpha: f32,
    /// The most pyramid levels.
    pub max_levels: usize,
    /// The coarsest level's smaller side is at least this.
    pub min_side: usize,
    /// Warps (re-linearisations) per level.
    pub warps: usize,
    /// Gauss–Seidel sweeps per warp.
    pub iterations: usize,
    /// A 3×3 median filter on the flow after each warp.
    pub median: bool,
    /// Edge-aware smoothness: neighbours whose colours differ by much more than this (RGB
    /// distance, 0 to 1) barely smooth each other's flow. 0 turns it off (plain Horn–Schunck).
    pub edge: f32,
    /// The robust (Charbonnier) data term; off is Horn and Schunck's quadratic one.
    pub robust: bool,
}

impl Default for FlowParams {
    /// The settings measured in `MORPH.md`.
    fn default() -> Self {
        FlowParams {
            alpha: 0.05,
            max_levels: 6,
            min_side: 12,
            warps: 3,
            iterations: 30,
            median: true,
            edge: 0.2,
            robust: true,
        }
    }
}

/// RGB planes of an image; alpha is dropped (callers flatten transparent images first).
pub fn planes(img: &RgbaImage) -> Planes {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let n = w * h;
    let mut out = vec![0.0f32; 3 * n];
    for (i, p) in img.as_raw().chunks_exact(4).enumerate() {
        out[i] = f32::from(p[0]) / 255.0;
        out[n + i] = f32::from(p[1]) / 255.0;
        out[2 * n + i] = f32::from(p[2]) / 255.0;
    }
    Array3::from_shape_vec((3, h, w), out).unwrap_or_else(|_| Array3::zeros((3, h, w)))
}

/// An opaque image from RGB planes, rounded and clamped.
pub fn to_image(p: &Planes) -> RgbaImage {
    let (_, h, w) = p.dim();
    let n = h * w;
    let p = p.as_standard_layout();
    let s = p.as_slice().unwrap_or(&[]);
    let q = |v: f32| (v * 255.0).round().clamp(0.0, 255.0) as u8;
    let mut raw = Vec::with_capacity(4 * n);
    for i in 0..n.min(s.len() / 3) {
        raw.extend_from_slice(&[q(s[i]), q(s[n + i]), q(s[2 * n + i]), 255]);
    }
    RgbaImage::from_raw(w as u32, h as u32, raw).unwrap_or_default()
}

/// The slice of a standard-layout array, or an empty one.
fn slice<D: ndarray::Dimension>(a: &ndarray::Array<f32, D>) -> &[f32] {
    a.as_slice().unwrap_or(&[])
}

/// The 5-tap binomial blur (1 4 6 4 1)/16 of one `h × w` plane, separable, borders clamped.
fn blur_plane(s: &[f32], h: usize, w: usize) -> Vec<f32> {
    const K: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
    let mut tmp = vec![0.0f32; h * w];
    for y in 0..h {
        let row = &s[y * w..(y + 1) * w];
        let dst = &mut tmp[y * w..(y + 1) * w];
        for (x, d) in dst.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (i, k) in K.iter().enumerate() {
                let xx = (x + i).saturating_sub(2).min(w - 1);
                acc += k * row[xx];
            }
            *d = acc;
        }
    }
    let mut out = vec![0.0f32; h * w];
    for y in 0..h {
        for (i, k) in K.iter().enumerate() {
            let yy = (y + i).saturating_sub(2).min(h - 1);
            let src = &tmp[yy * w..(yy + 1) * w];
            let dst = &mut out[y * w..(y + 1) * w];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += k * s;
            }
        }
    }
    out
}

/// The 5-tap binomial blur of a plane.
pub fn blur(a: &Array2<f32>) -> Array2<f32> {
    let (h, w) = a.dim();
    let a = a.as_standard_layout().into_owned();
    Array2::from_shape_vec((h, w), blur_plane(slice(&a), h, w))
        .unwrap_or_else(|_| Array2::zeros((h, w)))
}

fn blur_planes(p: &Planes) -> Planes {
    let (c, h, w) = p.dim();
    let p = p.as_standard_layout().into_owned();
    let s = slice(&p);
    let mut out = Vec::with_capacity(c * h * w);
    for k in 0..c {
        out.extend(blur_plane(&s[k * h * w..(k + 1) * h * w], h, w));
    }
    Array3::from_shape_vec((c, h, w), out).unwrap_or_else(|_| Array3::zeros((c, h, w)))
}

/// Blurs and halves (rounding up) every plane.
fn downsample(p: &Planes) -> Planes {
    let (c, h, w) = p.dim();
    let (h2, w2) = (h.div_ceil(2), w.div_ceil(2));
    let b = blur_planes(p);
    let s = slice(&b);
    let mut out = Vec::with_capacity(c * h2 * w2);
    for k in 0..c {
        let plane = &s[k * h * w..(k + 1) * h * w];
        for y in 0..h2 {
            let row = &plane[(2 * y).min(h - 1) * w..];
            out.extend((0..w2).map(|x| row[(2 * x).min(w - 1)]));
        }
    }
    Array3::from_shape_vec((c, h2, w2), out).unwrap_or_else(|_| Array3::zeros((c, h2, w2)))
}

/// Bilinear sample of a plane slice `s` (`h × w`) at (`x`, `y`), borders clamped.
#[inline]
fn sample(s: &[f32], w: usize, h: usize, x: f32, y: f32) -> f32 {
    let x = x.clamp(0.0, (w - 1) as f32);
    let y = y.clamp(0.0, (h - 1) as f32);
    let x0 = x as usize;
    let y0 = y as usize;
    let x1 = (x0 + 1).min(w - 1);
    let y1 = (y0 + 1).min(h - 1);
    let fx = x - x0 as f32;
    let fy = y - y0 as f32;
    let (r0, r1) = (y0 * w, y1 * w);
    let a = s[r0 + x0] + (s[r0 + x1] - s[r0 + x0]) * fx;
    let b = s[r1 + x0] + (s[r1 + x1] - s[r1 + x0]) * fx;
    a + (b - a) * fy
}

/// Backward warp: `out(x) = img(x + (u(x), v(x)))`, bilinear, borders clamped.
pub fn warp(img: &Planes, u: &Array2<f32>, v: &Array2<f32>) -> Planes {
    let (c, h, w) = img.dim();
    let img = img.as_standard_layout().into_owned();
    let u = u.as_standard_layout().into_owned();
    let v = v.as_standard_layout().into_owned();
    let (src, us, vs) = (slice(&img), slice(&u), slice(&v));
    let n = h * w;
    let mut out = vec![0.0f32; c * n];
    if us.len() == n && vs.len() == n && src.len() == c * n {
        for k in 0..c {
            let plane = &src[k * n..(k + 1) * n];
            let dst = &mut out[k * n..(k + 1) * n];
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    dst[i] = sample(plane, w, h, x as f32 + us[i], y as f32 + vs[i]);
                }
            }
        }
    }
    Array3::from_shape_vec((c, h, w), out).unwrap_or_else(|_| Array3::zeros((c, h, w)))
}

/// Resizes a flow to `h × w` (bilinear) and scales its vectors by the change of size.
fn upsample(f: &Flow, h: usize, w: usize) -> Flow {
    let (h0, w0) = f.u.dim();
    let sx = w as f32 / w0 as f32;
    let sy = h as f32 / h0 as f32;
    let u = f.u.as_standard_layout().into_owned();
    let v = f.v.as_standard_layout().into_owned();
    let (us, vs) = (slice(&u), slice(&v));
    let mut ou = Vec::with_capacity(h * w);
    let mut ov = Vec::with_capacity(h * w);
    for y in 0..h {
        let fy = (y as f32 + 0.5) / sy - 0.5;
        for x in 0..w {
            let fx = (x as f32 + 0.5) / sx - 0.5;
            ou.push(sample(us, w0, h0, fx, fy) * sx);
            ov.push(sample(vs, w0, h0, fx, fy) * sy);
        }
    }
    Flow {
        u: Array2::from_shape_vec((h, w), ou).unwrap_or_else(|_| Array2::zeros((h, w))),
        v: Array2::from_shape_vec((h, w), ov).unwrap_or_else(|_| Array2::zeros((h, w))),
    }
}

/// 3×3 median of one plane, borders clamped.
fn median3(s: &[f32], h: usize, w: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; h * w];
    let mut win = [0.0f32; 9];
    for y in 0..h {
        let rows = [y.saturating_sub(1), y, (y + 1).min(h - 1)];
        for x in 0..w {
            let cols = [x.saturating_sub(1), x, (x + 1).min(w - 1)];
            let mut n = 0;
            for r in rows {
                for c in cols {
                    win[n] = s[r * w + c];
                    n += 1;
                }
            }
            win.sort_unstable_by(f32::total_cmp);
            out[y * w + x] = win[4];
        }
    }
    out
}

/// The flow from `a` to `b` (same shape): `a(x) ≈ b(x + flow(x))`.
pub fn horn_schunck(a: &Planes, b: &Planes, params: &FlowParams) -> Flow {
    let (_, h, w) = a.dim();
    if a.dim() != b.dim() || h == 0 || w == 0 {
        return Flow::zeros(h, w);
    }
    // Pyramids, finest first. Level 0 is lightly smoothed too, which steadies the gradients of
    // antialiased edges.
    let mut pa = vec![blur_planes(a)];
    let mut pb = vec![blur_planes(b)];
    while pa.len() < params.max_levels.max(1) {
        let (_, lh, lw) = pa[pa.len() - 1].dim();
        if lh.div_ceil(2).min(lw.div_ceil(2)) < params.min_side.max(2) {
            break;
        }
        let na = downsample(&pa[pa.len() - 1]);
        let nb = downsample(&pb[pb.len() - 1]);
        pa.push(na);
        pb.push(nb);
    }
    let mut flow: Option<Flow> = None;
    for level in (0..pa.len()).rev() {
        let (la, lb) = (&pa[level], &pb[level]);
        let (_, lh, lw) = la.dim();
        let mut f = match flow {
            None => Flow::zeros(lh, lw),
            Some(f) => upsample(&f, lh, lw),
        };
        for _ in 0..params.warps.max(1) {
            refine(la, lb, &mut f, params);
            if params.median {
                let u = f.u.as_standard_layout().into_owned();
                let v = f.v.as_standard_layout().into_owned();
                let (mu, mv) = (median3(slice(&u), lh, lw), median3(slice(&v), lh, lw));
                f.u = Array2::from_shape_vec((lh, lw), mu).unwrap_or(u);
                f.v = Array2::from_shape_vec((lh, lw), mv).unwrap_or(v);
            }
        }
        flow = Some(f);
    }
    flow.unwrap_or_else(|| Flow::zeros(h, w))
}

/// One warp of Horn–Schunck at one level: linearise around `f` and solve for the increment.
fn refine(a: &Planes, b: &Planes, f: &mut Flow, params: &FlowParams) {
    let (c, h, w) = a.dim();
    let n = h * w;
    let bw = warp(b, &f.u, &f.v);
    let a = a.as_standard_layout().into_owned();
    let (sa, sb) = (slice(&a), slice(&bw));
    let u0 = f.u.as_standard_layout().into_owned();
    let v0 = f.v.as_standard_layout().into_owned();
    let (u0s, v0s) = (slice(&u0), slice(&v0));
    if sa.len() != c * n || sb.len() != c * n || u0s.len() != n || v0s.len() != n {
        return;
    }
    // Per pixel, the channel sums of the products of the derivatives Ix, Iy and It.
    let mut sxx = vec![0.0f32; n];
    let mut sxy = vec![0.0f32; n];
    let mut syy = vec![0.0f32; n];
    let mut sxt = vec![0.0f32; n];
    let mut syt = vec![0.0f32; n];
    let mut stt = vec![0.0f32; n];
    for k in 0..c {
        let pa = &sa[k * n..(k + 1) * n];
        let pb = &sb[k * n..(k + 1) * n];
        for y in 0..h {
            let (ym, yp) = (y.saturating_sub(1), (y + 1).min(h - 1));
            let dys = if yp - ym == 2 { 0.25 } else { 0.5 };
            for x in 0..w {
                let (xm, xp) = (x.saturating_sub(1), (x + 1).min(w - 1));
                let dxs = if xp - xm == 2 { 0.25 } else { 0.5 };
                let i = y * w + x;
                // Central differences, averaged over both images (the symmetric choice).
                let ix = dxs * (pa[y * w + xp] - pa[y * w + xm] + pb[y * w + xp] - pb[y * w + xm]);
                let iy = dys * (pa[yp * w + x] - pa[ym * w + x] + pb[yp * w + x] - pb[ym * w + x]);
                let it = pb[i] - pa[i];
                sxx[i] += ix * ix;
                sxy[i] += ix * iy;
                syy[i] += iy * iy;
                sxt[i] += ix * it;
                syt[i] += iy * it;
                stt[i] += it * it;
            }
        }
    }
    // Smoothness weights to the right and lower neighbours (the left and upper ones are those
    // neighbours' own): 1 in flat colour, small across an outline, 0 past the border.
    let mut wr = vec![0.0f32; n];
    let mut wd = vec![0.0f32; n];
    let k_edge = if params.edge > 0.0 {
        1.0 / (2.0 * params.edge * params.edge)
    } else {
        0.0
    };
    let colours = c.min(3);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let (mut dr, mut dd) = (0.0f32, 0.0f32);
            for ch in 0..colours {
                let p = &sa[ch * n..(ch + 1) * n];
                if x + 1 < w {
                    dr += (p[i + 1] - p[i]) * (p[i + 1] - p[i]);
                }
                if y + 1 < h {
                    dd += (p[i + w] - p[i]) * (p[i + w] - p[i]);
                }
            }
            if x + 1 < w {
                wr[i] = (-dr * k_edge).exp().max(0.01);
            }
            if y + 1 < h {
                wd[i] = (-dd * k_edge).exp().max(0.01);
            }
        }
    }
    let mut u = u0s.to_vec();
    let mut v = v0s.to_vec();
    let a2 = params.alpha * params.alpha;
    // Data weights: 1, or Charbonnier's reweighting of each pixel's residual, renewed 4 times.
    let mut dw = vec![1.0f32; n];
    let rounds = if params.robust { 4 } else { 1 };
    let sweeps = params.iterations.div_ceil(rounds);
    for _ in 0..rounds {
        if params.robust {
            for i in 0..n {
                let (du, dv) = (u[i] - u0s[i], v[i] - v0s[i]);
                // |It + Ix du + Iy dv|², summed over channels, from the sums above.
                let r2 = stt[i]
                    + 2.0 * (sxt[i] * du + syt[i] * dv)
                    + sxx[i] * du * du
                    + 2.0 * sxy[i] * du * dv
                    + syy[i] * dv * dv;
                dw[i] = 0.01 / (r2.max(0.0) + 1e-4).sqrt();
            }
        }
        for _ in 0..sweeps {
            for i in 0..n {
                let (x, y) = (i % w, i / w);
                let mut ws = 0.0f32;
                let (mut su, mut sv) = (0.0f32, 0.0f32);
                if x + 1 < w {
                    ws += wr[i];
                    su += wr[i] * u[i + 1];
                    sv += wr[i] * v[i + 1];
                }
                if x > 0 {
                    ws += wr[i - 1];
                    su += wr[i - 1] * u[i - 1];
                    sv += wr[i - 1] * v[i - 1];
                }
                if y + 1 < h {
                    ws += wd[i];
                    su += wd[i] * u[i + w];
                    sv += wd[i] * v[i + w];
                }
                if y > 0 {
                    ws += wd[i - w];
                    su += wd[i - w] * u[i - w];
                    sv += wd[i - w] * v[i - w];
                }
                // The increment (du, dv) around (u0, v0) solves, per pixel,
                // (d·S + a²·Σw) [du dv] = a²·(Σ w_j u_j - Σw·u0) - d·S_t.
                let d = dw[i];
                let r1 = a2 * (su - ws * u0s[i]) - d * sxt[i];
                let r2 = a2 * (sv - ws * v0s[i]) - d * syt[i];
                let m11 = d * sxx[i] + a2 * ws;
                let m22 = d * syy[i] + a2 * ws;
                let m12 = d * sxy[i];
                let det = m11 * m22 - m12 * m12;
                if det.abs() > 1e-12 {
                    u[i] = u0s[i] + (m22 * r1 - m12 * r2) / det;
                    v[i] = v0s[i] + (m11 * r2 - m12 * r1) / det;
                }
            }
        }
    }
    f.u = Array2::from_shape_vec((h, w), u).unwrap_or(u0);
    f.v = Array2::from_shape_vec((h, w), v).unwrap_or(v0);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A soft disc at (`cx`, `cy`) on a plain ground.
    fn disc(w: usize, h: usize, cx: f32, cy: f32) -> Planes {
        let mut p = Array3::zeros((3, h, w));
        for y in 0..h {
            for x in 0..w {
                let d = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt();
                let v = (10.0 - d).clamp(0.0, 1.0);
                p[[0, y, x]] = 0.2 + 0.7 * v;
                p[[1, y, x]] = 0.5 - 0.3 * v;
                p[[2, y, x]] = 0.4;
            }
        }
        p
    }

    #[test]
    fn finds_a_translation() {
        let a = disc(48, 40, 20.0, 20.0);
        let b = disc(48, 40, 26.0, 17.0);
        let f = horn_schunck(&a, &b, &FlowParams::default());
        // At the disc's centre the flow is the shift.
        let (u, v) = (f.u[[20, 20]], f.v[[20, 20]]);
        assert!(
            (u - 6.0).abs() < 1.0 && (v + 3.0).abs() < 1.0,
            "u {u} v {v}"
        );
        // Warping b back by the flow gives a.
        let back = warp(&b, &f.u, &f.v);
        let err = (&back - &a).mapv(f32::abs).mean().unwrap_or(1.0);
        assert!(err < 0.01, "error {err}");
    }

    #[test]
    fn identical_images_have_zero_flow() {
        let a = disc(32, 32, 16.0, 16.0);
        let f = horn_schunck(&a, &a, &FlowParams::default());
        assert!(f.u.iter().chain(f.v.iter()).all(|x| x.abs() < 1e-6));
    }

    #[test]
    fn planes_round_trip() {
        let mut img = RgbaImage::new(5, 3);
        for (x, y, p) in img.enumerate_pixels_mut() {
            *p = image::Rgba([(x * 50) as u8, (y * 80) as u8, 7, 255]);
        }
        assert_eq!(to_image(&planes(&img)), img);
    }
}
