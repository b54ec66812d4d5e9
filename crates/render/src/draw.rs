//! Drawing one frame: the mouth image, the eyes/brows layer over it, and the idle motions.
//!
//! [`Drawer::draw`] needs nothing but the frame itself (and the fps), so the same function draws
//! a batch render and, later, a live stream of frames as the rule engine emits them.

use image::{Rgba, RgbaImage};
use xsheet_avatar::{raster, Avatar, Pose};
use xsheet_core::{Eyes, Frame};

/// An idle motion ("while idle, the avatar blinks, shrugs and looks from side to side, at
/// irregular intervals", METHOD.md 6.3; the blinks come from the rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdleKind {
    /// The eyes glance to the viewer's left.
    GlanceLeft,
    /// The eyes glance to the viewer's right.
    GlanceRight,
    /// The head rises a little and comes down, with the shrug pose's brows.
    Shrug,
}

/// An idle motion under way at a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Idle {
    /// Which motion.
    pub kind: IdleKind,
    /// How far through it the frame is, 0 to 1.
    pub phase: f32,
}

impl Idle {
    /// How many whole pixels this motion moves a picture `height` high up: a shrug lifts the
    /// head by `sin(π·phase) × options.shrug_lift × height`, rounded; a glance lifts nothing, nor
    /// does a negative or NaN lift or one of the whole height.
    pub fn lift_px(&self, options: &DrawOptions, height: u32) -> u32 {
        match self.kind {
            IdleKind::Shrug => {
                let lift =
                    (std::f32::consts::PI * self.phase).sin() * options.shrug_lift * height as f32;
                let px = lift.round().max(0.0) as u32;
                if px >= height {
                    0
                } else {
                    px
                }
            }
            IdleKind::GlanceLeft | IdleKind::GlanceRight => 0,
        }
    }
}

/// The length of one idle slot, in seconds: each slot holds at most one idle motion.
pub const IDLE_SLOT: f64 = 3.0;

/// The idle motion under way at frame `index`, if any, at `fps`.
///
/// Time is cut into slots of [`IDLE_SLOT`] seconds. A hash of the slot number (SplitMix64)
/// decides whether the slot has a motion (3 slots in 4 do), which one (a glance either way, or
/// a shrug), how long it lasts (a glance 0.6 to 1.2 s, a shrug 0.8 s) and where in the slot it
/// starts, so motions come at irregular intervals but the same frame always gets the same
/// answer, in any order and in a stream. No motion starts in the first second. Whether it shows
/// is up to the frame: see [`Drawer::idle_at`].
pub fn idle_motion(index: u32, fps: f64) -> Option<Idle> {
    if !(fps.is_finite() && fps > 0.0) {
        return None;
    }
    let slot_len = (IDLE_SLOT * fps).round().max(1.0) as u64;
    let i = u64::from(index);
    let slot = i / slot_len;
    let h = splitmix(slot ^ 0x9e37_79b9_7f4a_7c15);
    if h.is_multiple_of(4) {
        return None;
    }
    let kind = match (h >> 8) % 3 {
        0 => IdleKind::GlanceLeft,
        1 => IdleKind::GlanceRight,
        _ => IdleKind::Shrug,
    };
    let secs = match kind {
        IdleKind::Shrug => 0.8,
        _ => 0.6 + 0.6 * ((h >> 16) % 1000) as f64 / 1000.0,
    };
    let len = ((secs * fps).round() as u64).clamp(1, slot_len);
    let room = slot_len - len;
    let start = slot * slot_len + if room > 0 { (h >> 32) % (room + 1) } else { 0 };
    if start < fps.round() as u64 || i < start || i >= start + len {
        return None;
    }
    Some(Idle {
        kind,
        phase: (i - start) as f32 / len as f32,
    })
}

fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// How a frame is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawOptions {
    /// Idle glances and shrugs on pauses.
    pub idle: bool,
    /// How far a shrug lifts the head, as a fraction of the height.
    pub shrug_lift: f32,
}

impl Default for DrawOptions {
    fn default() -> Self {
        DrawOptions {
            idle: true,
            shrug_lift: 0.03,
        }
    }
}

/// Draws frames of one avatar.
#[derive(Debug, Clone)]
pub struct Drawer<'a> {
    avatar: &'a Avatar,
    fps: f64,
    options: DrawOptions,
}

impl<'a> Drawer<'a> {
    /// A drawer for `avatar` at `fps` frames per second.
    pub fn new(avatar: &'a Avatar, fps: f64, options: DrawOptions) -> Drawer<'a> {
        Drawer {
            avatar,
            fps,
            options,
        }
    }

    /// The avatar.
    pub fn avatar(&self) -> &Avatar {
        self.avatar
    }

    /// The idle motion that shows on this frame: one is under way ([`idle_motion`]), idle
    /// motions are on, and the avatar is idle — a pause with no emotion playing. A glance shows
    /// only with the eyes open and when the avatar has the glance pose.
    pub fn idle_at(&self, frame: &Frame) -> Option<Idle> {
        if !self.options.idle || !frame.phone.is_pause() || frame.emotion.is_some() {
            return None;
        }
        let idle = idle_motion(frame.index, self.fps)?;
        match idle.kind {
            IdleKind::Shrug => Some(idle),
            IdleKind::GlanceLeft | IdleKind::GlanceRight => {
                let pose = if idle.kind == IdleKind::GlanceLeft {
                    Pose::GlanceLeft
                } else {
                    Pose::GlanceRight
                };
                (frame.eyes == Eyes::Open && self.avatar.pose(pose).is_some()).then_some(idle)
            }
        }
    }

    /// The eyes/brows pose of a frame. An emotion's pose wins over a blink (the overlay carries
    /// the whole expression, and blinks are short); then the blink's half or closed lids; then
    /// an idle glance or shrug; else the eyes are open.
    pub fn pose(&self, frame: &Frame) -> Pose {
        if let Some(e) = frame.emotion {
            return Pose::Emotion(e);
        }
        match frame.eyes {
            Eyes::Half => return Pose::Half,
            Eyes::Blink => return Pose::Closed,
            Eyes::Open => {}
        }
        match self.idle_at(frame).map(|i| i.kind) {
            Some(IdleKind::GlanceLeft) => Pose::GlanceLeft,
            Some(IdleKind::GlanceRight) => Pose::GlanceRight,
            Some(IdleKind::Shrug) => Pose::Emotion(xsheet_core::Emotion::Shrug),
            None => Pose::Open,
        }
    }

    /// Draws a frame into `out` (resized to the avatar's size if it is not).
    pub fn draw_into(&self, frame: &Frame, out: &mut RgbaImage) {
        let mouth = self.avatar.image(frame.image());
        if out.dimensions() != mouth.dimensions() {
            *out = RgbaImage::new(mouth.width(), mouth.height());
        }
        out.copy_from_slice(mouth.as_raw());
        let pose = self.pose(frame);
        if let Some(layer) = self
            .avatar
            .pose(pose)
            .or_else(|| self.avatar.pose(Pose::Open))
        {
            raster::over(out, layer);
        }
        if let Some(idle) = self.idle_at(frame) {
            lift_up(out, idle.lift_px(&self.options, out.height()));
        }
    }

    /// Draws a frame.
    pub fn draw(&self, frame: &Frame) -> RgbaImage {
        let (w, h) = self.avatar.size();
        let mut out = RgbaImage::new(w, h);
        self.draw_into(frame, &mut out);
        out
    }
}

/// Moves the picture up by `dy` whole pixels (no resampling blur), repeating the bottom row.
fn lift_up(img: &mut RgbaImage, dy: u32) {
    let (w, h) = img.dimensions();
    if dy == 0 || dy >= h {
        return;
    }
    let row = 4 * w as usize;
    let raw: &mut [u8] = img;
    raw.copy_within(dy as usize * row.., 0);
    let last_start = (h - dy - 1) as usize * row;
    let last: Vec<u8> = raw[last_start..last_start + row].to_vec();
    for y in (h - dy)..h {
        let s = y as usize * row;
        raw[s..s + row].copy_from_slice(&last);
    }
}

/// A blank frame of the avatar's size, for callers that keep one buffer.
pub fn blank(avatar: &Avatar) -> RgbaImage {
    let (w, h) = avatar.size();
    RgbaImage::from_pixel(w, h, Rgba([0, 0, 0, 255]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idle_motions_are_irregular_and_deterministic() {
        let fps = 30.0;
        let starts: Vec<u32> = (0..30 * 60)
            .filter(|&i| idle_motion(i, fps).is_some_and(|m| m.phase == 0.0))
            .collect();
        // About 3 in 4 slots of 3 s over a minute.
        assert!(starts.len() >= 8 && starts.len() <= 20, "{}", starts.len());
        let gaps: Vec<u32> = starts.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().any(|g| *g != gaps[0]), "regular gaps {gaps:?}");
        assert!(starts[0] >= 30, "nothing in the first second");
        for i in 0..2000 {
            assert_eq!(idle_motion(i, fps), idle_motion(i, fps));
        }
        assert!(idle_motion(100, 0.0).is_none());
    }

    #[test]
    fn lift_moves_rows_up() {
        let mut img = RgbaImage::new(2, 4);
        for (_, y, p) in img.enumerate_pixels_mut() {
            *p = Rgba([y as u8, 0, 0, 255]);
        }
        lift_up(&mut img, 1);
        let col: Vec<u8> = (0..4).map(|y| img.get_pixel(0, y)[0]).collect();
        assert_eq!(col, [1, 2, 3, 3]);
    }

    #[test]
    fn a_shrug_lifts_the_head_and_a_glance_not_at_all() {
        let shrug = |phase| Idle {
            kind: IdleKind::Shrug,
            phase,
        };
        let options = DrawOptions::default();
        assert_eq!(shrug(0.0).lift_px(&options, 256), 0);
        // sin(π/2) × 0.03 × 256 = 7.68.
        assert_eq!(shrug(0.5).lift_px(&options, 256), 8);
        let glance = Idle {
            kind: IdleKind::GlanceLeft,
            phase: 0.5,
        };
        assert_eq!(glance.lift_px(&options, 256), 0);
        let odd = |shrug_lift| DrawOptions {
            idle: true,
            shrug_lift,
        };
        assert_eq!(shrug(0.5).lift_px(&odd(-1.0), 256), 0);
        assert_eq!(shrug(0.5).lift_px(&odd(f32::NAN), 256), 0);
        assert_eq!(shrug(0.5).lift_px(&odd(2.0), 256), 0);
    }
}
