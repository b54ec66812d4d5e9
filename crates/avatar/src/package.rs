//! A loaded avatar: its keyframes, strips and eyes layer, checked.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use xsheet_core::{Error, Image, Key, KeyMap, KeySpec, Phone, STRIP_LEN};

use crate::manifest::{self, strip_pairs, strip_slot, Manifest, MANIFEST};
use crate::raster::{self, io_error, parse_error, Png};
use crate::Pose;

/// The in-betweens of one strip: images 1 to 4.
pub type Strip = [RgbaImage; 4];

/// An avatar: 8 keyframes, the 4 in-betweens of each of the 28 strips, and the eyes/brows layer,
/// all one size. Every image is RGBA; keyframes and in-betweens are opaque, eyes images are
/// overlays (transparent where the mouth image shows through).
#[derive(Debug, Clone)]
pub struct Avatar {
    name: String,
    description: Option<String>,
    width: u32,
    height: u32,
    phones: Vec<(Phone, KeySpec)>,
    keymap: KeyMap,
    keys: Vec<RgbaImage>,
    strips: Vec<Strip>,
    poses: Vec<Option<RgbaImage>>,
}

/// What [`Avatar::save`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Saved {
    /// Every file written, the manifest last.
    pub files: Vec<PathBuf>,
    /// Their total size on disk, in bytes.
    pub bytes: u64,
}

impl Avatar {
    /// An avatar from its images: 8 keyframes (keyframe 1 first), 28 strips of 4 in-betweens in
    /// [`manifest::strip_pairs`] order, and the eyes poses (every required one; the glances
    /// optional). Checks that everything is one size and that nothing is missing.
    pub fn from_parts(
        name: &str,
        keys: Vec<RgbaImage>,
        strips: Vec<Strip>,
        poses: Vec<(Pose, RgbaImage)>,
    ) -> Result<Avatar, Error> {
        let config = |m: String| Error::Config(format!("avatar '{name}': {m}"));
        if keys.len() != usize::from(Key::COUNT) {
            return Err(config(format!("{} keyframes, not 8", keys.len())));
        }
        if strips.len() != 28 {
            return Err(config(format!("{} strips, not 28", strips.len())));
        }
        let (width, height) = keys[0].dimensions();
        if width == 0 || height == 0 {
            return Err(config("keyframe 1 is empty".into()));
        }
        let check = |img: &RgbaImage, what: String| {
            if img.dimensions() == (width, height) {
                Ok(())
            } else {
                Err(config(format!(
                    "{what} is {}x{}, keyframe 1 is {width}x{height}",
                    img.width(),
                    img.height()
                )))
            }
        };
        for (k, img) in Key::all().zip(&keys) {
            check(img, format!("keyframe {k}"))?;
        }
        for ((a, b), strip) in strip_pairs().zip(&strips) {
            for (i, img) in strip.iter().enumerate() {
                check(img, format!("strip {a}-{b} image {}", i + 1))?;
            }
        }
        let mut slots: Vec<Option<RgbaImage>> = Pose::all().map(|_| None).collect();
        for (pose, img) in poses {
            check(&img, format!("eyes pose {pose}"))?;
            slots[pose.index()] = Some(img);
        }
        if let Some(p) = Pose::all().find(|p| p.is_required() && slots[p.index()].is_none()) {
            return Err(config(format!("eyes pose {p} is missing")));
        }
        Ok(Avatar {
            name: name.to_string(),
            description: None,
            width,
            height,
            phones: Vec::new(),
            keymap: KeyMap::default(),
            keys,
            strips,
            poses: slots,
        })
    }

    /// Loads and checks the package in `dir` (see `FORMAT.md`). Every file is read and checked:
    /// a missing, unreadable or damaged file, a wrong size, a strip stored backwards or a path
    /// that escapes the folder is an error naming the file.
    pub fn load(dir: &Path) -> Result<Avatar, Error> {
        let m: Manifest = manifest::read(dir)?;
        let keymap = m.keymap()?;
        let (w, h) = m.size;
        let sized = |path: &Path, img: &RgbaImage, what: &str, ew: u32| -> Result<(), Error> {
            if img.dimensions() != (ew, h) {
                Err(parse_error(
                    path,
                    format!(
                        "{what} is {}x{}, but {} says {ew}x{h}{}",
                        img.width(),
                        img.height(),
                        MANIFEST,
                        if ew != w {
                            format!(" (6 frames of {w}x{h} side by side)")
                        } else {
                            String::new()
                        }
                    ),
                ))
            } else {
                Ok(())
            }
        };
        let mut keys = Vec::with_capacity(8);
        for (k, path) in Key::all().zip(&m.keys) {
            let what = format!("keyframe {k}");
            let img = raster::read_png(path, &what)?;
            sized(path, &img, &what, w)?;
            keys.push(img);
        }
        let mut strips = Vec::with_capacity(28);
        for ((a, b), path) in strip_pairs().zip(&m.strips) {
            let what = format!("strip {a}-{b}");
            let img = raster::read_png(path, &what)?;
            sized(path, &img, &what, w * u32::from(STRIP_LEN))?;
            let frames = raster::split_strip(&img, u32::from(STRIP_LEN));
            check_ends(path, &frames, &keys, a, b)?;
            let mut it = frames.into_iter().skip(1);
            let mut next = || it.next().unwrap_or_default();
            strips.push([next(), next(), next(), next()]);
        }
        let mut poses = Vec::new();
        for (pose, path) in Pose::all().zip(&m.eyes) {
            let what = format!("eyes pose {pose}");
            if !pose.is_required() && !path.exists() {
                continue;
            }
            let img = raster::read_png(path, &what)?;
            sized(path, &img, &what, w)?;
            poses.push((pose, img));
        }
        let mut avatar = Avatar::from_parts(&m.name, keys, strips, poses)?;
        avatar.description = m.description;
        avatar.phones = m.phones;
        avatar.keymap = keymap;
        Ok(avatar)
    }

    /// Writes the package into `dir` (created if needed): the manifest, and every image at its
    /// default place. The same avatar gives the same bytes every time.
    pub fn save(&self, dir: &Path, mode: Png) -> Result<Saved, Error> {
        let mut files = Vec::new();
        for sub in ["keys", "strips", "eyes"] {
            let d = dir.join(sub);
            std::fs::create_dir_all(&d).map_err(|e| io_error(&d, "", e))?;
        }
        for (k, img) in Key::all().zip(&self.keys) {
            let path = dir.join(manifest::key_file(k));
            raster::write_png(&path, img, mode)?;
            files.push(path);
        }
        for (a, b) in strip_pairs() {
            let path = dir.join(manifest::strip_file(a, b));
            let frames: Vec<RgbaImage> = (0..STRIP_LEN)
                .map(|i| self.strip(a, b, i).clone())
                .collect();
            raster::write_png(&path, &raster::join_strip(&frames), mode)?;
            files.push(path);
        }
        for pose in Pose::all() {
            if let Some(img) = self.pose(pose) {
                let path = dir.join(manifest::eyes_file(pose));
                raster::write_png(&path, img, mode)?;
                files.push(path);
            }
        }
        let text = manifest::write(
            &self.name,
            self.description.as_deref(),
            (self.width, self.height),
            &self.phones,
            self.pose(Pose::GlanceLeft).is_some() || self.pose(Pose::GlanceRight).is_some(),
        );
        let path = dir.join(MANIFEST);
        std::fs::write(&path, text).map_err(|e| io_error(&path, "", e))?;
        files.push(path);
        let mut bytes = 0;
        for f in &files {
            bytes += std::fs::metadata(f).map_err(|e| io_error(f, "", e))?.len();
        }
        Ok(Saved { files, bytes })
    }

    /// The avatar's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The description line, if any.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }

    /// Sets the description line.
    pub fn set_description(&mut self, description: Option<String>) {
        self.description = description;
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The phone→keyframe table: the default with this avatar's overrides.
    pub fn keymap(&self) -> &KeyMap {
        &self.keymap
    }

    /// The overrides of the phone→keyframe table, as the manifest lists them.
    pub fn phone_overrides(&self) -> &[(Phone, KeySpec)] {
        &self.phones
    }

    /// Overrides one phone's keyframes.
    pub fn set_phone(&mut self, phone: Phone, spec: KeySpec) -> Result<(), Error> {
        self.keymap.set(phone, spec)?;
        self.phones.retain(|(p, _)| *p != phone);
        self.phones.push((phone, spec));
        Ok(())
    }

    /// A keyframe.
    pub fn key(&self, key: Key) -> &RgbaImage {
        &self.keys[usize::from(key.get() - 1)]
    }

    /// Image `index` (0 to 5) of the strip between `low` and `high`, read low key first: 0 is
    /// `low`, 5 is `high`. `low` and `high` may come in either order; the strip is the same.
    pub fn strip(&self, low: Key, high: Key, index: u8) -> &RgbaImage {
        let (a, b) = if low <= high {
            (low, high)
        } else {
            (high, low)
        };
        let index = index.min(STRIP_LEN - 1);
        if a == b || index == 0 {
            return self.key(a);
        }
        if index == STRIP_LEN - 1 {
            return self.key(b);
        }
        &self.strips[strip_slot(a, b)][usize::from(index - 1)]
    }

    /// The mouth picture a frame shows ([`xsheet_core::Frame::image`]).
    pub fn image(&self, image: Image) -> &RgbaImage {
        match image {
            Image::Key(k) => self.key(k),
            Image::Strip { low, high, index } => self.strip(low, high, index),
        }
    }

    /// An eyes/brows overlay, if the avatar has that pose (every avatar has the required ones).
    pub fn pose(&self, pose: Pose) -> Option<&RgbaImage> {
        self.poses.get(pose.index()).and_then(Option::as_ref)
    }

    /// Replaces or adds an eyes pose (it must be the avatar's size).
    pub fn set_pose(&mut self, pose: Pose, img: RgbaImage) -> Result<(), Error> {
        if img.dimensions() != (self.width, self.height) {
            return Err(Error::Config(format!(
                "eyes pose {pose} is {}x{}, the avatar is {}x{}",
                img.width(),
                img.height(),
                self.width,
                self.height
            )));
        }
        self.poses[pose.index()] = Some(img);
        Ok(())
    }

    /// The memory the loaded avatar's pixels take, in bytes: 8 keyframes, 112 in-betweens and
    /// the eyes poses, 4 bytes a pixel.
    pub fn byte_size(&self) -> usize {
        let images = self.keys.len()
            + self.strips.len() * 4
            + self.poses.iter().filter(|p| p.is_some()).count();
        images * self.width as usize * self.height as usize * 4
    }
}

/// The size on disk of the package in `dir`, in bytes: the manifest and every file it uses.
pub fn package_bytes(dir: &Path) -> Result<u64, Error> {
    let m = manifest::read(dir)?;
    let mut total = std::fs::metadata(dir.join(MANIFEST))
        .map_err(|e| io_error(&dir.join(MANIFEST), "", e))?
        .len();
    for f in m.keys.iter().chain(&m.strips).chain(&m.eyes) {
        if let Ok(md) = std::fs::metadata(f) {
            total += md.len();
        }
    }
    Ok(total)
}

/// Checks that a strip starts at its low key and ends at its high key: a strip stored high key
/// first, or one that belongs to another pair, is an error.
fn check_ends(
    path: &Path,
    frames: &[RgbaImage],
    keys: &[RgbaImage],
    a: Key,
    b: Key,
) -> Result<(), Error> {
    let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
        return Ok(());
    };
    let ka = &keys[usize::from(a.get() - 1)];
    let kb = &keys[usize::from(b.get() - 1)];
    let (fa, fb) = (mean_abs(first, ka), mean_abs(first, kb));
    let (la, lb) = (mean_abs(last, ka), mean_abs(last, kb));
    if fa > fb + 0.5 && la + 0.5 < lb {
        return Err(parse_error(
            path,
            format!(
                "strip {a}-{b} is stored backwards: image 0 must be keyframe {a} and image 5 keyframe {b}"
            ),
        ));
    }
    // Generous: hand-drawn strips may redraw their ends; only a different picture fails.
    const LIMIT: f64 = 40.0;
    if fa > LIMIT {
        return Err(parse_error(
            path,
            format!("strip {a}-{b}: image 0 does not look like keyframe {a}"),
        ));
    }
    if lb > LIMIT {
        return Err(parse_error(
            path,
            format!("strip {a}-{b}: image 5 does not look like keyframe {b}"),
        ));
    }
    Ok(())
}

/// Mean absolute difference per channel, 0 to 255.
pub(crate) fn mean_abs(a: &RgbaImage, b: &RgbaImage) -> f64 {
    if a.dimensions() != b.dimensions() {
        return 255.0;
    }
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum();
    sum as f64 / a.as_raw().len().max(1) as f64
}
