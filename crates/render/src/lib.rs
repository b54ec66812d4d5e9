//! Rendering xsheet animations with an avatar (`xsheet-avatar`): a PNG sequence, a sprite sheet,
//! an animated GIF or APNG, or a video with its audio through `ffmpeg`.
//!
//! Each frame is drawn by [`Drawer`]: the mouth image that [`xsheet_core::Frame::image`] names
//! (a keyframe, or an in-between of a strip, read backwards from the high key), the eyes/brows
//! layer over it (the emotion's pose, or the blink's, or open), and idle glances and shrugs on
//! pauses at irregular but reproducible times ([`idle_motion`]).
//!
//! ```no_run
//! # fn main() -> Result<(), xsheet_core::Error> {
//! use std::path::Path;
//! let avatar = xsheet_avatar::Avatar::load(Path::new("models/avatars/default"))?;
//! let animation = xsheet_render::frames_from_json(Path::new("love.json"))?;
//! let target = xsheet_render::RenderTarget::from_path(Path::new("love.mp4"), Some(Path::new("love.wav")))?;
//! xsheet_render::render(&animation, &avatar, &target, &Default::default(), &mut |done, total| {
//!     eprint!("\r{done}/{total}");
//! })?;
//! # Ok(()) }
//! ```

mod draw;
mod json;
mod video;

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::RgbaImage;
use xsheet_avatar::{raster, Avatar, Png};
use xsheet_core::{Animation, Error, Location};

pub use draw::{blank, idle_motion, DrawOptions, Drawer, Idle, IdleKind, IDLE_SLOT};
pub use json::{frames_from_json, frames_from_json_str};

/// Where a render goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RenderTarget {
    /// A folder of `frame_000000.png`, `frame_000001.png`, … (created if needed).
    PngDir(PathBuf),
    /// One PNG with every frame on a grid, left to right, top to bottom.
    SpriteSheet(PathBuf),
    /// An animated GIF that loops.
    Gif(PathBuf),
    /// An animated PNG that loops.
    Apng(PathBuf),
    /// A video through ffmpeg: H.264 (`.mp4`, `.mkv`, `.mov`) or VP9 (`.webm`), with the audio
    /// muxed in when given.
    Video {
        /// The video file.
        path: PathBuf,
        /// The speech, to play in sync.
        audio: Option<PathBuf>,
    },
}

impl RenderTarget {
    /// The target an output path asks for, by its extension: none, a trailing `/` or an existing
    /// folder is a PNG sequence; `.png` a sprite sheet; `.gif`; `.apng`; `.mp4`, `.mkv`, `.mov`,
    /// `.webm` a video. `audio` goes only with a video.
    pub fn from_path(path: &Path, audio: Option<&Path>) -> Result<RenderTarget, Error> {
        let text = path.to_string_lossy();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let target = if text.ends_with('/') || path.is_dir() || ext.is_none() {
            RenderTarget::PngDir(path.to_path_buf())
        } else {
            match ext.as_deref() {
                Some("png") => RenderTarget::SpriteSheet(path.to_path_buf()),
                Some("gif") => RenderTarget::Gif(path.to_path_buf()),
                Some("apng") => RenderTarget::Apng(path.to_path_buf()),
                Some("mp4" | "mkv" | "mov" | "webm") => RenderTarget::Video {
                    path: path.to_path_buf(),
                    audio: audio.map(Path::to_path_buf),
                },
                Some(other) => {
                    return Err(Error::Config(format!(
                        "cannot tell what to render from '.{other}' (known: a folder for PNG frames, .png for a sprite sheet, .gif, .apng, .mp4, .mkv, .mov, .webm)"
                    )))
                }
                None => RenderTarget::PngDir(path.to_path_buf()),
            }
        };
        if audio.is_some() && !matches!(target, RenderTarget::Video { .. }) {
            return Err(Error::Config(
                "audio goes only into a video (.mp4, .mkv, .mov, .webm)".into(),
            ));
        }
        Ok(target)
    }
}

/// How to render.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// How frames are drawn (idle motions on or off).
    pub draw: DrawOptions,
    /// Frames per row of a sprite sheet (at most this many; fewer when there are fewer frames).
    pub columns: u32,
    /// The ffmpeg program.
    pub ffmpeg: PathBuf,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            draw: DrawOptions::default(),
            columns: 10,
            ffmpeg: PathBuf::from("ffmpeg"),
        }
    }
}

/// A sprite sheet larger than this on a side is refused (split the render, or use a video).
pub const MAX_SHEET_SIDE: u64 = 32768;

/// Renders `animation` with `avatar` to `target`. `progress(done, total)` is called after each
/// frame. A file target is written under a temporary name and renamed at the end, so a failed
/// render never leaves half a file.
pub fn render(
    animation: &Animation,
    avatar: &Avatar,
    target: &RenderTarget,
    options: &RenderOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(), Error> {
    if !(animation.fps.is_finite() && animation.fps > 0.0) {
        return Err(Error::Config(format!(
            "fps {} must be a positive number",
            animation.fps
        )));
    }
    if animation.frames.is_empty() {
        return Err(Error::Config("the animation has no frames".into()));
    }
    let drawer = Drawer::new(avatar, animation.fps, options.draw);
    let total = animation.frames.len();
    match target {
        RenderTarget::PngDir(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| Error::from(e).in_file(dir))?;
            let mut buf = blank(avatar);
            for (i, f) in animation.frames.iter().enumerate() {
                drawer.draw_into(f, &mut buf);
                raster::write_png(&dir.join(format!("frame_{i:06}.png")), &buf, Png::Fast)?;
                progress(i + 1, total);
            }
            Ok(())
        }
        RenderTarget::SpriteSheet(path) => atomically(path, |tmp| {
            let sheet = sprite_sheet(animation, &drawer, options.columns, progress)?;
            raster::write_png(tmp, &sheet, Png::Fast)
        }),
        RenderTarget::Gif(path) => atomically(path, |tmp| gif(animation, &drawer, tmp, progress)),
        RenderTarget::Apng(path) => atomically(path, |tmp| apng(animation, &drawer, tmp, progress)),
        RenderTarget::Video { path, audio } => {
            let codec = if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("webm"))
            {
                video::Codec::Vp9
            } else {
                video::Codec::H264
            };
            let video_len = total as f64 / animation.fps;
            let duration = match audio {
                Some(a) => video_len.max(video::audio_duration(a, &options.ffmpeg)?),
                None => video_len,
            };
            let (w, h) = avatar.size();
            atomically(path, |tmp| {
                let args = video::arguments(
                    w,
                    h,
                    animation.fps,
                    total,
                    duration,
                    audio.as_deref(),
                    codec,
                    tmp,
                );
                let mut enc = video::Encoder::start(&options.ffmpeg, &args, tmp)?;
                let mut buf = blank(avatar);
                for (i, f) in animation.frames.iter().enumerate() {
                    drawer.draw_into(f, &mut buf);
                    enc.frame(buf.as_raw())?;
                    progress(i + 1, total);
                }
                enc.finish()
            })
        }
    }
}

/// Runs `write` on a temporary file next to `path` (same extension, for ffmpeg), then renames
/// it over `path`; on failure the temporary file is removed.
/// A symbolic link is written through (the file it points to is replaced, the link stays);
/// something there that is not a regular file (a device, a FIFO) is never replaced.
fn atomically(path: &Path, write: impl FnOnce(&Path) -> Result<(), Error>) -> Result<(), Error> {
    let resolved;
    let path = if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        resolved = std::fs::canonicalize(path).map_err(|e| Error::from(e).in_file(path))?;
        resolved.as_path()
    } else {
        path
    };
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(Error::Config(format!(
            "{}: there is something there that is not a regular file; not replacing it",
            path.display()
        )));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into());
    let tmp = path.with_file_name(format!(
        ".{name}.partial-{}.{}",
        std::process::id(),
        ext_of(path)
    ));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::from(e).in_file(dir))?;
    }
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::from(e).in_file(path)
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            // Name the real output, not the temporary one.
            Err(match e {
                Error::Io { at, source } if at.file.as_deref() == Some(tmp.as_path()) => {
                    Error::Io {
                        at: Location {
                            file: Some(path.to_path_buf()),
                            line: at.line,
                        },
                        source,
                    }
                }
                other => other,
            })
        }
    }
}

fn ext_of(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tmp".into())
}

/// Every frame on one grid of at most `columns` per row.
pub fn sprite_sheet(
    animation: &Animation,
    drawer: &Drawer<'_>,
    columns: u32,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RgbaImage, Error> {
    let total = animation.frames.len();
    let (w, h) = drawer.avatar().size();
    let cols = u64::from(columns.max(1)).min(total as u64);
    let rows = (total as u64).div_ceil(cols.max(1));
    if cols * u64::from(w) > MAX_SHEET_SIDE || rows * u64::from(h) > MAX_SHEET_SIDE {
        return Err(Error::Config(format!(
            "a sprite sheet of {total} frames would be {}x{} pixels (the most is {MAX_SHEET_SIDE} a side): render a video or a PNG folder",
            cols * u64::from(w),
            rows * u64::from(h)
        )));
    }
    let mut sheet = RgbaImage::new((cols * u64::from(w)) as u32, (rows * u64::from(h)) as u32);
    let mut buf = blank(drawer.avatar());
    for (i, f) in animation.frames.iter().enumerate() {
        drawer.draw_into(f, &mut buf);
        let (x, y) = (
            (i as u64 % cols) * u64::from(w),
            (i as u64 / cols) * u64::from(h),
        );
        image::imageops::replace(&mut sheet, &buf, x as i64, y as i64);
        progress(i + 1, total);
    }
    Ok(sheet)
}

/// Frame `i`'s display time in `unit`ths of a second, rounded on the running clock so that the
/// total stays in sync: `round((i + 1)·unit/fps) - round(i·unit/fps)`.
fn delay(i: usize, fps: f64, unit: f64) -> u32 {
    let at = |n: usize| (n as f64 * unit / fps).round() as u64;
    (at(i + 1) - at(i)) as u32
}

fn gif(
    animation: &Animation,
    drawer: &Drawer<'_>,
    path: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(), Error> {
    use image::codecs::gif::{GifEncoder, Repeat};
    use image::{Delay, Frame};
    let file = File::create(path).map_err(|e| Error::from(e).in_file(path))?;
    let encoding = |e: image::ImageError| Error::Io {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        source: std::io::Error::other(format!("GIF encoding failed: {e}")),
    };
    let mut enc = GifEncoder::new_with_speed(BufWriter::new(file), 10);
    enc.set_repeat(Repeat::Infinite).map_err(encoding)?;
    let total = animation.frames.len();
    let mut buf = blank(drawer.avatar());
    for (i, f) in animation.frames.iter().enumerate() {
        drawer.draw_into(f, &mut buf);
        // GIF counts in hundredths of a second.
        let cs = delay(i, animation.fps, 100.0);
        let frame = Frame::from_parts(buf.clone(), 0, 0, Delay::from_numer_denom_ms(cs * 10, 1));
        enc.encode_frame(frame).map_err(encoding)?;
        progress(i + 1, total);
    }
    Ok(())
}

fn apng(
    animation: &Animation,
    drawer: &Drawer<'_>,
    path: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(), Error> {
    let (w, h) = drawer.avatar().size();
    let file = File::create(path).map_err(|e| Error::from(e).in_file(path))?;
    let total = animation.frames.len();
    let encoding = |e: png::EncodingError| Error::Io {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        source: std::io::Error::other(format!("APNG encoding failed: {e}")),
    };
    let mut enc = png::Encoder::new(BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_animated(total as u32, 0).map_err(encoding)?;
    let whole = animation.fps.fract() == 0.0 && animation.fps <= f64::from(u16::MAX);
    if whole {
        enc.set_frame_delay(1, animation.fps as u16)
            .map_err(encoding)?;
    }
    let mut writer = enc.write_header().map_err(encoding)?;
    let mut buf = blank(drawer.avatar());
    for (i, f) in animation.frames.iter().enumerate() {
        if !whole {
            let ms = delay(i, animation.fps, 1000.0).min(u32::from(u16::MAX)) as u16;
            writer.set_frame_delay(ms, 1000).map_err(encoding)?;
        }
        drawer.draw_into(f, &mut buf);
        writer.write_image_data(buf.as_raw()).map_err(encoding)?;
        progress(i + 1, total);
    }
    writer.finish().map_err(encoding)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_follow_the_extension() {
        let t = |p: &str| RenderTarget::from_path(Path::new(p), None).unwrap();
        assert_eq!(t("out/"), RenderTarget::PngDir("out/".into()));
        assert_eq!(t("frames"), RenderTarget::PngDir("frames".into()));
        assert_eq!(t("a.png"), RenderTarget::SpriteSheet("a.png".into()));
        assert_eq!(t("a.GIF"), RenderTarget::Gif("a.GIF".into()));
        assert_eq!(t("a.apng"), RenderTarget::Apng("a.apng".into()));
        assert!(matches!(t("a.webm"), RenderTarget::Video { .. }));
        assert!(RenderTarget::from_path(Path::new("a.xyz"), None).is_err());
        assert!(RenderTarget::from_path(Path::new("a.gif"), Some(Path::new("a.wav"))).is_err());
    }

    #[test]
    fn delays_keep_sync() {
        let total: u32 = (0..30).map(|i| delay(i, 30.0, 100.0)).sum();
        assert_eq!(total, 100);
        let total: u32 = (0..2997).map(|i| delay(i, 29.97, 1000.0)).sum();
        assert_eq!(total, 100_000);
    }
}
