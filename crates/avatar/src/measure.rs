//! Image quality measures: PSNR and SSIM, and the morph-against-dissolve table of `MORPH.md`.

use image::RgbaImage;
use ndarray::Array2;

use crate::draw::face;
use crate::flow::FlowParams;
use crate::manifest::strip_pairs;
use crate::morph::{dissolve, Morph};
use xsheet_core::Key;

/// Peak signal-to-noise ratio over the RGB channels, in dB (`f64::INFINITY` for equal images).
pub fn psnr(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let mut sum = 0.0f64;
    let mut n = 0usize;
    for (p, q) in a.pixels().zip(b.pixels()) {
        for k in 0..3 {
            let d = f64::from(p[k]) - f64::from(q[k]);
            sum += d * d;
            n += 1;
        }
    }
    if sum == 0.0 || n == 0 {
        return f64::INFINITY;
    }
    let mse = sum / n as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

/// The luma of an image (BT.601), 0 to 255.
fn luma(img: &RgbaImage) -> Array2<f64> {
    let (w, h) = img.dimensions();
    let mut out = Array2::zeros((h as usize, w as usize));
    for (x, y, p) in img.enumerate_pixels() {
        out[[y as usize, x as usize]] =
            0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
    }
    out
}

/// Separable Gaussian blur, σ = 1.5, 11 taps, borders clamped (SSIM's window).
fn gauss(a: &Array2<f64>) -> Array2<f64> {
    let k: Vec<f64> = (-5i32..=5)
        .map(|i| (-(f64::from(i * i)) / (2.0 * 1.5 * 1.5)).exp())
        .collect();
    let sum: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / sum).collect();
    let (h, w) = a.dim();
    let a = a.as_standard_layout().into_owned();
    let s = a.as_slice().unwrap_or(&[]);
    if s.len() != h * w {
        return Array2::zeros((h, w));
    }
    let mut tmp = vec![0.0f64; h * w];
    for y in 0..h {
        let row = &s[y * w..(y + 1) * w];
        for x in 0..w {
            let mut acc = 0.0;
            for (i, kv) in k.iter().enumerate() {
                acc += kv * row[(x + i).saturating_sub(5).min(w - 1)];
            }
            tmp[y * w + x] = acc;
        }
    }
    let mut out = vec![0.0f64; h * w];
    for y in 0..h {
        for (i, kv) in k.iter().enumerate() {
            let yy = (y + i).saturating_sub(5).min(h - 1);
            for x in 0..w {
                out[y * w + x] += kv * tmp[yy * w + x];
            }
        }
    }
    Array2::from_shape_vec((h, w), out).unwrap_or_else(|_| Array2::zeros((h, w)))
}

/// Mean structural similarity of the luma (Wang et al. 2004: Gaussian window σ = 1.5,
/// K1 = 0.01, K2 = 0.03), 1 for equal images.
pub fn ssim(a: &RgbaImage, b: &RgbaImage) -> f64 {
    let (x, y) = (luma(a), luma(b));
    let (c1, c2) = ((0.01f64 * 255.0).powi(2), (0.03f64 * 255.0).powi(2));
    let mx = gauss(&x);
    let my = gauss(&y);
    let sxx = gauss(&(&x * &x)) - &mx * &mx;
    let syy = gauss(&(&y * &y)) - &my * &my;
    let sxy = gauss(&(&x * &y)) - &mx * &my;
    let num = (&mx * &my * 2.0 + c1) * (&sxy * 2.0 + c2);
    let den = (&mx * &mx + &my * &my + c1) * (sxx + syy + c2);
    (num / den).mean().unwrap_or(1.0)
}

/// One row of the morph table: a strip's 4 in-betweens, measured against the exact ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripScore {
    /// The strip's low key.
    pub low: Key,
    /// Its high key.
    pub high: Key,
    /// Mean PSNR of the morph's in-betweens, dB.
    pub morph_psnr: f64,
    /// Mean PSNR of the cross-dissolve's, dB.
    pub dissolve_psnr: f64,
    /// Mean SSIM of the morph's.
    pub morph_ssim: f64,
    /// Mean SSIM of the cross-dissolve's.
    pub dissolve_ssim: f64,
}

/// Which part of the picture [`morph_table`] morphs and measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// The whole face.
    Full,
    /// The box around the mouth and chin, where the keyframes differ: design units x 64 to
    /// 192, y 148 to 244 (half the width, three eighths of the height). The rest of the picture
    /// is the same in every keyframe, so this measure is not diluted by it.
    Mouth,
}

impl Region {
    fn cut(self, img: RgbaImage) -> RgbaImage {
        match self {
            Region::Full => img,
            Region::Mouth => {
                let s = img.width() as f32 / crate::draw::DESIGN;
                let px = |v: f32| (v * s).round() as u32;
                image::imageops::crop_imm(&img, px(64.0), px(148.0), px(128.0), px(96.0)).to_image()
            }
        }
    }
}

/// Measures the morph on the default avatar drawn at `size`: for each of the 28 strips, the
/// morph's in-betweens from the two keyframes and a plain cross-dissolve's, each against the
/// exact in-betweens drawn from interpolated parameters, over `region`. `progress` sees each
/// strip as it is done.
pub fn morph_table(
    size: u32,
    region: Region,
    params: &FlowParams,
    with_ssim: bool,
    progress: &mut dyn FnMut(&StripScore),
) -> Vec<StripScore> {
    let mut rows = Vec::new();
    for (a, b) in strip_pairs() {
        let ka = region.cut(face::keyframe(size, a));
        let kb = region.cut(face::keyframe(size, b));
        let m = Morph::new(&ka, &kb, params);
        let mut row = StripScore {
            low: a,
            high: b,
            morph_psnr: 0.0,
            dissolve_psnr: 0.0,
            morph_ssim: 0.0,
            dissolve_ssim: 0.0,
        };
        for i in 1..=4u8 {
            let t = f32::from(i) / 5.0;
            let exact = region.cut(face::strip_image(size, a, b, i));
            let morphed = m.at(t);
            let dissolved = dissolve(&ka, &kb, t);
            row.morph_psnr += psnr(&morphed, &exact) / 4.0;
            row.dissolve_psnr += psnr(&dissolved, &exact) / 4.0;
            if with_ssim {
                row.morph_ssim += ssim(&morphed, &exact) / 4.0;
                row.dissolve_ssim += ssim(&dissolved, &exact) / 4.0;
            }
        }
        progress(&row);
        rows.push(row);
    }
    rows
}

/// The table as Markdown: one row per strip, then the mean.
pub fn markdown(rows: &[StripScore]) -> String {
    let mut out = String::from(
        "| strip | morph PSNR (dB) | dissolve PSNR (dB) | gain (dB) | morph SSIM | dissolve SSIM |\n\
         |---|---|---|---|---|---|\n",
    );
    let n = rows.len().max(1) as f64;
    let mut mean = [0.0f64; 4];
    for r in rows {
        out.push_str(&format!(
            "| {}-{} | {:.2} | {:.2} | {:+.2} | {:.4} | {:.4} |\n",
            r.low,
            r.high,
            r.morph_psnr,
            r.dissolve_psnr,
            r.morph_psnr - r.dissolve_psnr,
            r.morph_ssim,
            r.dissolve_ssim
        ));
        mean[0] += r.morph_psnr / n;
        mean[1] += r.dissolve_psnr / n;
        mean[2] += r.morph_ssim / n;
        mean[3] += r.dissolve_ssim / n;
    }
    out.push_str(&format!(
        "| **mean** | **{:.2}** | **{:.2}** | **{:+.2}** | **{:.4}** | **{:.4}** |\n",
        mean[0],
        mean[1],
        mean[0] - mean[1],
        mean[2],
        mean[3]
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measures_are_sane() {
        let a = face::keyframe(48, Key::REST);
        let b = face::keyframe(48, Key::new(8).unwrap());
        assert!(psnr(&a, &a).is_infinite());
        assert!((ssim(&a, &a) - 1.0).abs() < 1e-9);
        let p = psnr(&a, &b);
        assert!(p > 10.0 && p < 40.0, "{p}");
        assert!(ssim(&a, &b) < 1.0);
    }
}
