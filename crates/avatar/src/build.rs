//! `avatar build`: 8 drawings or photos in, every file of an avatar package out (the thesis's
//! future-work toolkit, METHOD.md 7).
//!
//! The input folder holds the 8 keyframes as `1.png` … `8.png` or `key1.png` … `key8.png` (JPEG
//! photos as `.jpg`/`.jpeg` too), all one size. The 28 strips come from [`crate::morph`]. The eyes
//! layer comes from an `eyes/` subfolder when there is one (`eyes/open.png`, `eyes/half.png`,
//! `eyes/closed.png` and one per emotion, glances optional), or is derived (see [`derive_eyes`]).

use std::path::{Path, PathBuf};

use image::{Rgba, RgbaImage};
use xsheet_core::{Emotion, Error, Key, Location};

use crate::flow::FlowParams;
use crate::manifest::strip_pairs;
use crate::package::{Avatar, Saved};
use crate::raster::{self, Png};
use crate::{morph, Pose};

/// The settings of [`build_avatar_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct BuildOptions {
    /// The optical flow's settings.
    pub flow: FlowParams,
    /// How the package's PNGs are written.
    pub png: Png,
    /// A line about the avatar for its manifest.
    pub description: Option<String>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            flow: FlowParams::default(),
            png: Png::Palette,
            description: None,
        }
    }
}

/// What [`build_avatar`] did.
#[derive(Debug, Clone)]
pub struct BuildReport {
    /// The keyframe files read, keyframe 1 first.
    pub keyframes: Vec<PathBuf>,
    /// True when the eyes layer was derived rather than read from `eyes/`.
    pub derived_eyes: bool,
    /// What was written.
    pub saved: Saved,
    /// The avatar's size in memory once loaded ([`Avatar::byte_size`]).
    pub byte_size: usize,
}

/// Builds the avatar package `out_dir` named `name` from the keyframes in `keyframes_dir`, with
/// the default settings.
pub fn build_avatar(
    keyframes_dir: &Path,
    out_dir: &Path,
    name: &str,
) -> Result<BuildReport, Error> {
    build_avatar_with(
        keyframes_dir,
        out_dir,
        name,
        &BuildOptions::default(),
        &mut |_, _| {},
    )
}

/// Builds an avatar package. `progress(done, total)` is called as the 28 strips are morphed.
pub fn build_avatar_with(
    keyframes_dir: &Path,
    out_dir: &Path,
    name: &str,
    options: &BuildOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BuildReport, Error> {
    let (avatar, keyframes, derived_eyes) = assemble(keyframes_dir, name, options, progress)?;
    let saved = avatar.save(out_dir, options.png)?;
    // Read back what was written, so that the package is known to load.
    let loaded = Avatar::load(out_dir)?;
    Ok(BuildReport {
        keyframes,
        derived_eyes,
        saved,
        byte_size: loaded.byte_size(),
    })
}

/// The avatar [`build_avatar`] would write, without writing it.
pub fn assemble(
    keyframes_dir: &Path,
    name: &str,
    options: &BuildOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Avatar, Vec<PathBuf>, bool), Error> {
    if !keyframes_dir.is_dir() {
        return Err(io_at(
            keyframes_dir,
            std::io::ErrorKind::NotFound,
            "not a folder of keyframe images".into(),
        ));
    }
    let mut keys = Vec::new();
    let mut files = Vec::new();
    for k in Key::all() {
        let path = find_key(keyframes_dir, k)?;
        let img = raster::read_image(&path, &format!("keyframe {k}"))?;
        if let Some(first) = keys.first() {
            let first: &RgbaImage = first;
            if img.dimensions() != first.dimensions() {
                return Err(raster::parse_error(
                    &path,
                    format!(
                        "keyframe {k} is {}x{}, keyframe 1 is {}x{}: all 8 must be one size",
                        img.width(),
                        img.height(),
                        first.width(),
                        first.height()
                    ),
                ));
            }
        } else if img.width() > crate::manifest::MAX_SIDE
            || img.height() > crate::manifest::MAX_SIDE
        {
            return Err(raster::parse_error(
                &path,
                format!(
                    "keyframe 1 is larger than {0}x{0}",
                    crate::manifest::MAX_SIDE
                ),
            ));
        }
        // Keyframes are opaque: transparent parts are laid over white.
        keys.push(raster::flatten(&img, Rgba([255, 255, 255, 255])));
        files.push(path);
    }
    let total = 28;
    let mut strips = Vec::with_capacity(total);
    for (done, (a, b)) in strip_pairs().enumerate() {
        let ka = &keys[usize::from(a.get() - 1)];
        let kb = &keys[usize::from(b.get() - 1)];
        strips.push(morph::strip(ka, kb, &options.flow));
        progress(done + 1, total);
    }
    let eyes_dir = keyframes_dir.join("eyes");
    let (poses, derived) = if eyes_dir.is_dir() {
        (read_eyes(&eyes_dir, &keys[0])?, false)
    } else {
        (derive_eyes(&keys), true)
    };
    let mut avatar = Avatar::from_parts(name, keys, strips, poses)?;
    avatar.set_description(options.description.clone());
    Ok((avatar, files, derived))
}

/// The file of keyframe `k`: the first of `k.png`, `keyk.png`, `k.jpg`, `keyk.jpg`, `k.jpeg`,
/// `keyk.jpeg` that exists.
fn find_key(dir: &Path, k: Key) -> Result<PathBuf, Error> {
    let names: Vec<String> = ["png", "jpg", "jpeg"]
        .iter()
        .flat_map(|ext| [format!("{k}.{ext}"), format!("key{k}.{ext}")])
        .collect();
    names
        .iter()
        .map(|n| dir.join(n))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            io_at(
                &dir.join(format!("{k}.png")),
                std::io::ErrorKind::NotFound,
                format!(
                    "missing keyframe {k}: no {} in this folder",
                    names.join(", ")
                ),
            )
        })
}

fn io_at(path: &Path, kind: std::io::ErrorKind, message: String) -> Error {
    Error::Io {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        source: std::io::Error::new(kind, message),
    }
}

/// Reads `eyes/<pose>.png` for every pose (the glances may be missing). An overlay with no
/// transparent pixel at all is taken to be a whole face: it is cut down to where it differs from
/// keyframe 1 (by more than 12 levels in a channel, grown by 2 pixels), so that the mouth shows
/// through.
fn read_eyes(dir: &Path, key1: &RgbaImage) -> Result<Vec<(Pose, RgbaImage)>, Error> {
    let mut out = Vec::new();
    for pose in Pose::all() {
        let path = dir.join(format!("{}.png", pose.name()));
        if !pose.is_required() && !path.exists() {
            continue;
        }
        let img = raster::read_image(&path, &format!("eyes pose {pose}"))?;
        if img.dimensions() != key1.dimensions() {
            return Err(raster::parse_error(
                &path,
                format!(
                    "eyes pose {pose} is {}x{}, the keyframes are {}x{}",
                    img.width(),
                    img.height(),
                    key1.width(),
                    key1.height()
                ),
            ));
        }
        let img = if img.pixels().all(|p| p[3] == 255) {
            cut_to_difference(&img, key1)
        } else {
            img
        };
        out.push((pose, img));
    }
    Ok(out)
}

/// `img` made transparent wherever it matches `base`, keeping the differing pixels and a 2-pixel
/// margin round them.
fn cut_to_difference(img: &RgbaImage, base: &RgbaImage) -> RgbaImage {
    let (w, h) = img.dimensions();
    let differs: Vec<bool> = img
        .pixels()
        .zip(base.pixels())
        .map(|(a, b)| (0..3).any(|k| a[k].abs_diff(b[k]) > 12))
        .collect();
    let mut out = RgbaImage::new(w, h);
    let r = 2i64;
    for y in 0..h {
        for x in 0..w {
            let near = (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                    nx >= 0
                        && ny >= 0
                        && nx < i64::from(w)
                        && ny < i64::from(h)
                        && differs[(ny as usize) * w as usize + nx as usize]
                })
            });
            if near {
                out.put_pixel(x, y, *img.get_pixel(x, y));
            }
        }
    }
    out
}

/// A derived eyes layer, for keyframes that come without one. The eyes are taken to lie in the
/// band from 30% to 50% of the height, 15% to 85% of the width (a face seen from the front,
/// filling the picture), and only pixels that are the same in all 8 keyframes are touched:
///
/// - `open` is transparent: the keyframes already show open eyes.
/// - `closed` paints lids over the band: each column is filled with a blend of the colours just
///   above and just below the band, and a dark lid line is drawn across its lower third.
/// - `half` does the same over the upper half of the band.
/// - each emotion moves the brows (the band's upper neighbour, 12% of the height) up or down and
///   lowers the lids a little: love, question, shrug and scared raise the brows; angry, bored and
///   suspicious lower them and narrow the eyes; confused raises them a little.
/// - there are no glances.
pub fn derive_eyes(keys: &[RgbaImage]) -> Vec<(Pose, RgbaImage)> {
    let Some(key1) = keys.first() else {
        return Vec::new();
    };
    let (w, h) = key1.dimensions();
    let still: Vec<bool> = (0..(w * h) as usize)
        .map(|i| {
            let p = &key1.as_raw()[4 * i..4 * i + 4];
            keys.iter()
                .all(|k| (0..3).all(|c| k.as_raw()[4 * i + c].abs_diff(p[c]) <= 8))
        })
        .collect();
    let geom = Band {
        x0: (w as f32 * 0.15) as u32,
        x1: (w as f32 * 0.85) as u32,
        y0: (h as f32 * 0.30) as u32,
        y1: (h as f32 * 0.50) as u32,
        brow: (h as f32 * 0.12) as u32,
    };
    let pose = |lid: f32, brow: f32| derive_pose(key1, &still, &geom, lid, brow);
    let mut out = vec![
        (Pose::Open, RgbaImage::new(w, h)),
        (Pose::Half, pose(0.5, 0.0)),
        (Pose::Closed, pose(1.0, 0.0)),
    ];
    for e in Emotion::ALL {
        let (lid, brow) = match e {
            Emotion::Love => (0.1, -0.03),
            Emotion::Confused => (0.15, -0.015),
            Emotion::Question => (0.0, -0.045),
            Emotion::Shrug => (0.3, -0.035),
            Emotion::Angry => (0.3, 0.025),
            Emotion::Bored => (0.5, 0.01),
            Emotion::Suspicious => (0.4, 0.02),
            Emotion::Scared => (0.0, -0.05),
        };
        out.push((Pose::Emotion(e), pose(lid, brow)));
    }
    out
}

/// The eyes band of [`derive_eyes`], in pixels.
struct Band {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    brow: u32,
}

/// An overlay with the lids `lid` of the way down the band and the brows moved by `brow` (a
/// fraction of the height; negative is up).
fn derive_pose(key1: &RgbaImage, still: &[bool], g: &Band, lid: f32, brow: f32) -> RgbaImage {
    let (w, h) = key1.dimensions();
    let mut out = RgbaImage::new(w, h);
    let at = |x: u32, y: u32| *key1.get_pixel(x.min(w - 1), y.min(h - 1));
    let is_still = |x: u32, y: u32| still[(y.min(h - 1) * w + x.min(w - 1)) as usize];
    // Brows: the rows above the band, shifted.
    let shift = (brow * h as f32).round() as i64;
    if shift != 0 {
        let top = g.y0.saturating_sub(g.brow);
        for y in top..g.y0 {
            for x in g.x0..g.x1 {
                let sy = (i64::from(y) - shift).clamp(0, i64::from(h) - 1) as u32;
                if is_still(x, y) && is_still(x, sy) {
                    out.put_pixel(x, y, at(x, sy));
                }
            }
        }
    }
    // Lids: from the band's top down to `lid` of its height.
    if lid > 0.0 {
        let span = (g.y1 - g.y0) as f32;
        let bottom = g.y0 + (span * lid).round() as u32;
        let line = if lid >= 1.0 {
            g.y0 + (span * 0.62) as u32
        } else {
            bottom
        };
        let thick = (h / 128).max(1);
        let above_y = g.y0.saturating_sub(2);
        let below_y = (g.y1 + 2).min(h - 1);
        for x in g.x0..g.x1 {
            let (a, b) = (at(x, above_y), at(x, below_y));
            for y in g.y0..bottom.min(g.y1) {
                if !is_still(x, y) {
                    continue;
                }
                let f = (y - g.y0) as f32 / span.max(1.0);
                let mut c = [0u8; 4];
                for k in 0..3 {
                    c[k] = (f32::from(a[k]) * (1.0 - f) + f32::from(b[k]) * f).round() as u8;
                }
                c[3] = 255;
                out.put_pixel(x, y, Rgba(c));
            }
            for y in line.saturating_sub(thick)..(line + thick).min(g.y1) {
                if is_still(x, y) {
                    let p = at(x, y);
                    // Darken toward a lid line.
                    let d = |v: u8| (f32::from(v) * 0.35) as u8;
                    if out.get_pixel(x, y)[3] > 0 || lid >= 1.0 {
                        out.put_pixel(x, y, Rgba([d(p[0]), d(p[1]), d(p[2]), 255]));
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_eyes_cover_every_required_pose() {
        let keys: Vec<RgbaImage> = Key::all()
            .map(|k| crate::draw::face::keyframe(48, k))
            .collect();
        let poses = derive_eyes(&keys);
        for p in Pose::REQUIRED {
            assert!(poses.iter().any(|(q, _)| *q == p), "{p}");
        }
        let closed = &poses.iter().find(|(p, _)| *p == Pose::Closed).unwrap().1;
        assert!(closed.pixels().any(|p| p[3] == 255));
        // The mouth is never covered.
        for y in 24..48 {
            for x in 0..48 {
                assert_eq!(closed.get_pixel(x, y)[3], 0);
            }
        }
    }
}
