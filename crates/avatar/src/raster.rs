//! Reading, writing and combining RGBA images.
//!
//! PNGs are written deterministically (the same pixels give the same bytes): truecolour when the
//! image has more than 256 colours, indexed (with a `tRNS` chunk for alpha) when it has 256 or
//! fewer, and, with [`Png::Palette`], quantised to 256 colours by a deterministic median cut so
//! that the shipped avatars stay small.

use std::collections::HashMap;
use std::path::Path;

use image::{Rgba, RgbaImage};
use xsheet_core::{Error, Location};

/// How to write a PNG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Png {
    /// Lossless: indexed when the image has at most 256 colours, else RGB or RGBA.
    #[default]
    Lossless,
    /// At most 256 colours: a median-cut palette when the image has more (lossy, small files).
    Palette,
    /// Truecolour, fast compression: for rendered frames, where speed matters more than size.
    Fast,
}

/// An I/O error naming `path`, with `what` saying which file of the avatar it is.
pub(crate) fn io_error(path: &Path, what: &str, e: std::io::Error) -> Error {
    let message = if what.is_empty() {
        e.to_string()
    } else {
        format!("{what}: {e}")
    };
    Error::Io {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        source: std::io::Error::new(e.kind(), message),
    }
}

/// A format error naming `path`.
pub(crate) fn parse_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        message: message.into(),
    }
}

/// Reads an image file (PNG, or JPEG for photos) as RGBA. `what` names its role in errors
/// (`keyframe 3`).
pub fn read_image(path: &Path, what: &str) -> Result<RgbaImage, Error> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, what, e))?;
    let format = image::guess_format(&bytes).map_err(|_| {
        parse_error(
            path,
            format!("{what}: not a PNG or JPEG image (unrecognised content)"),
        )
    })?;
    let decoded = image::load_from_memory_with_format(&bytes, format)
        .map_err(|e| parse_error(path, format!("{what}: damaged or unreadable image: {e}")))?;
    Ok(decoded.to_rgba8())
}

/// Reads a PNG as RGBA; anything else is an error naming the file.
pub fn read_png(path: &Path, what: &str) -> Result<RgbaImage, Error> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, what, e))?;
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err(parse_error(path, format!("{what}: not a PNG file")));
    }
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| parse_error(path, format!("{what}: damaged PNG: {e}")))?;
    Ok(decoded.to_rgba8())
}

/// Encodes an image as PNG bytes.
pub fn encode_png(img: &RgbaImage, mode: Png) -> Result<Vec<u8>, Error> {
    let (w, h) = img.dimensions();
    let mut out = Vec::new();
    let encoding = |e: png::EncodingError| Error::engine("PNG encoding failed", e);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_compression(if mode == Png::Fast {
            png::Compression::Fast
        } else {
            png::Compression::High
        });
        enc.set_filter(png::Filter::Adaptive);
        enc.set_depth(png::BitDepth::Eight);
        let indexed = match mode {
            Png::Lossless => palette_exact(img),
            Png::Palette => palette_exact(img).or_else(|| Some(median_cut(img, 256))),
            Png::Fast => None,
        };
        if let Some((palette, indices)) = indexed {
            enc.set_color(png::ColorType::Indexed);
            let rgb: Vec<u8> = palette.iter().flat_map(|c| [c[0], c[1], c[2]]).collect();
            let alpha: Vec<u8> = palette.iter().map(|c| c[3]).collect();
            enc.set_palette(rgb);
            if alpha.iter().any(|&a| a != 255) {
                let last = alpha.iter().rposition(|&a| a != 255).map_or(0, |i| i + 1);
                enc.set_trns(alpha[..last].to_vec());
            }
            let mut writer = enc.write_header().map_err(encoding)?;
            writer.write_image_data(&indices).map_err(encoding)?;
        } else if img.pixels().all(|p| p[3] == 255) {
            enc.set_color(png::ColorType::Rgb);
            let rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
            let mut writer = enc.write_header().map_err(encoding)?;
            writer.write_image_data(&rgb).map_err(encoding)?;
        } else {
            enc.set_color(png::ColorType::Rgba);
            let mut writer = enc.write_header().map_err(encoding)?;
            writer.write_image_data(img.as_raw()).map_err(encoding)?;
        }
    }
    Ok(out)
}

/// Writes an image as PNG, naming the file in errors.
pub fn write_png(path: &Path, img: &RgbaImage, mode: Png) -> Result<(), Error> {
    let bytes = encode_png(img, mode).map_err(|e| Error::engine(path.display().to_string(), e))?;
    std::fs::write(path, bytes).map_err(|e| io_error(path, "", e))
}

/// The image's own colours, when it has at most 256: the palette sorted (so the bytes do not
/// depend on hashing) and one index per pixel.
fn palette_exact(img: &RgbaImage) -> Option<(Vec<[u8; 4]>, Vec<u8>)> {
    let mut colours: Vec<[u8; 4]> = Vec::new();
    let mut seen: HashMap<[u8; 4], ()> = HashMap::new();
    for p in img.pixels() {
        if seen.insert(p.0, ()).is_none() {
            colours.push(p.0);
            if colours.len() > 256 {
                return None;
            }
        }
    }
    colours.sort_unstable();
    let index: HashMap<[u8; 4], u8> = colours
        .iter()
        .enumerate()
        .map(|(i, c)| (*c, i as u8))
        .collect();
    let indices = img.pixels().map(|p| index[&p.0]).collect();
    Some((colours, indices))
}

/// A deterministic median-cut palette of at most `n` colours, and each pixel's nearest entry.
fn median_cut(img: &RgbaImage, n: usize) -> (Vec<[u8; 4]>, Vec<u8>) {
    let mut counts: HashMap<[u8; 4], u32> = HashMap::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_insert(0) += 1;
    }
    let mut colours: Vec<([u8; 4], u32)> = counts.into_iter().collect();
    colours.sort_unstable();
    let mut boxes: Vec<Vec<([u8; 4], u32)>> = vec![colours];
    while boxes.len() < n {
        // Split the box with the largest weighted spread along its widest channel.
        let mut best: Option<(usize, usize, u64)> = None;
        for (i, b) in boxes.iter().enumerate() {
            if b.len() < 2 {
                continue;
            }
            let weight: u64 = b.iter().map(|c| u64::from(c.1)).sum();
            for ch in 0..4 {
                let lo = b.iter().map(|c| c.0[ch]).min().unwrap_or(0);
                let hi = b.iter().map(|c| c.0[ch]).max().unwrap_or(0);
                let score =
                    u64::from(hi - lo) * weight.max(1).ilog2() as u64 * 64 + u64::from(hi - lo);
                if best.is_none_or(|(_, _, s)| score > s) {
                    best = Some((i, ch, score));
                }
            }
        }
        let Some((i, ch, score)) = best else { break };
        if score == 0 {
            break;
        }
        let mut b = boxes.swap_remove(i);
        b.sort_unstable_by_key(|c| (c.0[ch], c.0));
        let total: u64 = b.iter().map(|c| u64::from(c.1)).sum();
        let mut acc = 0u64;
        let mut cut = 1;
        for (j, c) in b.iter().enumerate() {
            acc += u64::from(c.1);
            if acc * 2 >= total {
                cut = (j + 1).clamp(1, b.len() - 1);
                break;
            }
        }
        let rest = b.split_off(cut);
        boxes.push(b);
        boxes.push(rest);
    }
    let mut palette: Vec<[u8; 4]> = boxes
        .iter()
        .map(|b| {
            let w: u64 = b.iter().map(|c| u64::from(c.1)).sum::<u64>().max(1);
            let mut m = [0u8; 4];
            for (ch, v) in m.iter_mut().enumerate() {
                let s: u64 = b.iter().map(|c| u64::from(c.0[ch]) * u64::from(c.1)).sum();
                *v = ((s + w / 2) / w) as u8;
            }
            m
        })
        .collect();
    palette.sort_unstable();
    palette.dedup();
    let mut cache: HashMap<[u8; 4], u8> = HashMap::new();
    let indices = img
        .pixels()
        .map(|p| {
            *cache.entry(p.0).or_insert_with(|| {
                let mut best = (u32::MAX, 0usize);
                for (i, c) in palette.iter().enumerate() {
                    let d: u32 = (0..4)
                        .map(|k| {
                            let e = i32::from(c[k]) - i32::from(p.0[k]);
                            (e * e) as u32
                        })
                        .sum();
                    if d < best.0 {
                        best = (d, i);
                    }
                }
                best.1 as u8
            })
        })
        .collect();
    (palette, indices)
}

/// Lays `src` over `dst` (straight alpha, source-over), both the same size.
pub fn over(dst: &mut RgbaImage, src: &RgbaImage) {
    for (d, s) in dst.pixels_mut().zip(src.pixels()) {
        *d = blend(*d, *s);
    }
}

/// One pixel of source-over.
pub fn blend(d: Rgba<u8>, s: Rgba<u8>) -> Rgba<u8> {
    let sa = u32::from(s[3]);
    if sa == 255 {
        return s;
    }
    if sa == 0 {
        return d;
    }
    let da = u32::from(d[3]);
    // out_a = sa + da (1 - sa), in 0..255 fixed point.
    let out_a = sa * 255 + da * (255 - sa);
    if out_a == 0 {
        return Rgba([0, 0, 0, 0]);
    }
    let mut out = [0u8; 4];
    for k in 0..3 {
        let num = u32::from(s[k]) * sa * 255 + u32::from(d[k]) * da * (255 - sa);
        out[k] = ((num + out_a / 2) / out_a) as u8;
    }
    out[3] = ((out_a + 127) / 255) as u8;
    Rgba(out)
}

/// Lays `img` over an opaque colour.
pub fn flatten(img: &RgbaImage, background: Rgba<u8>) -> RgbaImage {
    let mut out = RgbaImage::from_pixel(img.width(), img.height(), background);
    over(&mut out, img);
    out
}

/// Splits a sprite strip of `count` frames side by side into its frames.
pub fn split_strip(strip: &RgbaImage, count: u32) -> Vec<RgbaImage> {
    let w = strip.width() / count.max(1);
    (0..count)
        .map(|i| image::imageops::crop_imm(strip, i * w, 0, w, strip.height()).to_image())
        .collect()
}

/// Joins frames of one size side by side into a sprite strip.
pub fn join_strip(frames: &[RgbaImage]) -> RgbaImage {
    let (w, h) = frames.first().map_or((0, 0), |f| f.dimensions());
    let mut out = RgbaImage::new(w * frames.len() as u32, h);
    for (i, f) in frames.iter().enumerate() {
        image::imageops::replace(&mut out, f, i64::from(i as u32 * w), 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_source_over() {
        let d = Rgba([0, 0, 255, 255]);
        assert_eq!(blend(d, Rgba([255, 0, 0, 255])), Rgba([255, 0, 0, 255]));
        assert_eq!(blend(d, Rgba([255, 0, 0, 0])), d);
        let half = blend(d, Rgba([255, 0, 0, 128]));
        assert_eq!(half[3], 255);
        assert!((i32::from(half[0]) - 128).abs() <= 1 && (i32::from(half[2]) - 127).abs() <= 1);
    }

    #[test]
    fn png_round_trips_and_is_deterministic() {
        let mut img = RgbaImage::new(40, 30);
        for (x, y, p) in img.enumerate_pixels_mut() {
            *p = Rgba([(x * 6) as u8, (y * 8) as u8, ((x + y) * 3) as u8, 255]);
        }
        let a = encode_png(&img, Png::Lossless).unwrap();
        let b = encode_png(&img, Png::Lossless).unwrap();
        assert_eq!(a, b);
        let back = image::load_from_memory(&a).unwrap().to_rgba8();
        assert_eq!(back, img);
        let q = encode_png(&img, Png::Palette).unwrap();
        let back = image::load_from_memory(&q).unwrap().to_rgba8();
        let err: f64 = back
            .pixels()
            .zip(img.pixels())
            .map(|(a, b)| {
                (0..3)
                    .map(|k| (f64::from(a[k]) - f64::from(b[k])).abs())
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (img.len() as f64);
        assert!(err < 6.0, "mean error {err}");
    }
}
