//! The default avatar: a round, friendly cartoon face in flat colours.
//!
//! Its mouth is one parametric shape, [`Mouth`]. The 8 keyframes are 8 settings of its
//! parameters ([`Mouth::key`], matching METHOD.md 3), and in-between `i` of the strip `a-b` is the
//! shape drawn with the parameters interpolated at `t = i / 5` ([`Mouth::between`]). The strips are
//! therefore exact, which makes this avatar the reference for measuring the morph of
//! [`crate::build_avatar`].
//!
//! The eyes/brows layer is drawn from [`EyePose`]s, one per [`Pose`].

use image::RgbaImage;
use tiny_skia::{Path, PathBuilder};

use xsheet_core::{Emotion, Key};

use super::{
    circle, ellipse, fill_opt, lerp, mask_opt, polyline, quad, smoothstep, stroke_opt, Canvas,
    Rgba, DESIGN, P,
};
use crate::Pose;

const BACKGROUND: Rgba = Rgba::hex(0xbfe3f2);
const HALO: Rgba = Rgba::hex(0xd9eff8);
const SKIN: Rgba = Rgba::hex(0xffd4b3);
const SKIN_SHADE: Rgba = Rgba::hex(0xf4b38f);
const HAIR: Rgba = Rgba::hex(0x6e3f25);
const HAIR_LIGHT: Rgba = Rgba::hex(0x8f5a38);
const SHIRT: Rgba = Rgba::hex(0x3fa58f);
const SHIRT_DARK: Rgba = Rgba::hex(0x348a78);
const CHEEK: Rgba = Rgba::hex(0xff8f8a);
const INK: Rgba = Rgba::hex(0x3d2417);
const SCLERA: Rgba = Rgba::hex(0xffffff);
const IRIS: Rgba = Rgba::hex(0x2e1f18);
const IRIS_RIM: Rgba = Rgba::hex(0x5a3a28);
const HEART: Rgba = Rgba::hex(0xf0425f);
const LIP: Rgba = Rgba::hex(0xe0787a);
const LIP_DARK: Rgba = Rgba::hex(0xb6525a);
const MOUTH: Rgba = Rgba::hex(0x6e2234);
const TEETH: Rgba = Rgba::hex(0xfffcf5);
const TONGUE: Rgba = Rgba::hex(0xef7f92);
const TONGUE_DARK: Rgba = Rgba::hex(0xd8667b);
const SWEAT: Rgba = Rgba::hex(0x8fd3f5);

/// The design-unit row above which the eyes/brows layer replaces the keyframe: nothing the mouth
/// does reaches above it.
pub const EYES_SPLIT: f32 = 160.0;

/// The centre of the mouth, in design units.
const MOUTH_X: f32 = 128.0;
const MOUTH_Y: f32 = 184.0;

/// The mouth's parameters, in design units (the canvas is 256 wide). Every keyframe and every
/// in-between of the default avatar is one value of this.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mouth {
    /// Corner to corner.
    pub width: f32,
    /// How far the opening rises above the lip line.
    pub upper: f32,
    /// How far the opening drops below it.
    pub lower: f32,
    /// 0 for a spread, lens-shaped mouth with sharp corners; 1 for a round "O".
    pub round: f32,
    /// How far the corners rise (a smile).
    pub smile: f32,
    /// How much of the upper teeth shows, 0 to 1.
    pub teeth_top: f32,
    /// How much of the lower teeth shows, 0 to 1.
    pub teeth_bottom: f32,
    /// How far the tongue rises, 0 (resting low) to 1 (its tip at the upper teeth).
    pub tongue: f32,
    /// Lip thickness.
    pub lip: f32,
    /// How far the chin drops.
    pub jaw: f32,
}

impl Mouth {
    /// The mouth of a keyframe (METHOD.md 3).
    pub fn key(key: Key) -> Mouth {
        let m =
            |width, upper, lower, round, smile, teeth_top, teeth_bottom, tongue, lip, jaw| Mouth {
                width,
                upper,
                lower,
                round,
                smile,
                teeth_top,
                teeth_bottom,
                tongue,
                lip,
                jaw,
            };
        match key.get() {
            // rest: neutral, closed, a gentle smile
            1 => m(54.0, 0.0, 0.0, 0.15, 6.0, 0.0, 0.0, 0.0, 5.0, 0.0),
            // lips together: pressed, fuller, narrower, no smile
            2 => m(44.0, 0.0, 0.0, 0.3, 0.5, 0.0, 0.0, 0.0, 7.5, 1.0),
            // versatile mid: slightly open, a little upper teeth
            3 => m(52.0, 4.0, 7.0, 0.35, 2.5, 0.6, 0.0, 0.15, 5.5, 4.0),
            // teeth close, lips spread
            4 => m(72.0, 6.0, 6.0, 0.0, 5.0, 1.0, 1.0, 0.0, 4.5, 2.0),
            // mid-open
            5 => m(58.0, 8.0, 15.0, 0.45, 2.0, 0.75, 0.15, 0.2, 5.5, 9.0),
            // rounded
            6 => m(28.0, 9.0, 11.0, 1.0, 0.0, 0.25, 0.0, 0.1, 7.5, 7.0),
            // tongue visible
            7 => m(58.0, 7.0, 13.0, 0.45, 2.0, 0.45, 0.0, 1.0, 5.5, 8.0),
            // wide open
            _ => m(64.0, 11.0, 27.0, 0.65, 1.0, 0.85, 0.1, 0.25, 5.0, 18.0),
        }
    }

    /// The parameters a fraction `t` of the way from `self` to `other`.
    pub fn lerp(&self, other: &Mouth, t: f32) -> Mouth {
        Mouth {
            width: lerp(self.width, other.width, t),
            upper: lerp(self.upper, other.upper, t),
            lower: lerp(self.lower, other.lower, t),
            round: lerp(self.round, other.round, t),
            smile: lerp(self.smile, other.smile, t),
            teeth_top: lerp(self.teeth_top, other.teeth_top, t),
            teeth_bottom: lerp(self.teeth_bottom, other.teeth_bottom, t),
            tongue: lerp(self.tongue, other.tongue, t),
            lip: lerp(self.lip, other.lip, t),
            jaw: lerp(self.jaw, other.jaw, t),
        }
    }

    /// Image `index` (0 to 5) of the strip from `a` to `b`: `t = index / 5`.
    pub fn between(a: Key, b: Key, index: u8) -> Mouth {
        let t = f32::from(index.min(5)) / 5.0;
        Mouth::key(a).lerp(&Mouth::key(b), t)
    }
}

/// One eye and its brow. Distances are in design units; fractions are 0 to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eye {
    /// How far the upper lid is down: 0 open, 1 closed.
    pub lid: f32,
    /// Tilt of the upper lid's edge: positive lowers its inner end (an angry look).
    pub lid_tilt: f32,
    /// How far the lower lid is up (a squint), 0 to 1.
    pub low: f32,
    /// Gaze, -1 (viewer's left) to 1 (viewer's right).
    pub gaze_x: f32,
    /// Gaze, -1 (up) to 1 (down).
    pub gaze_y: f32,
    /// Iris size, 1 is normal.
    pub iris: f32,
    /// Eye size, 1 is normal.
    pub wide: f32,
    /// The brow's height offset: negative raises it.
    pub brow_y: f32,
    /// The brow's tilt: positive lowers its inner end (a frown).
    pub brow_tilt: f32,
    /// How much the brow arches.
    pub brow_arch: f32,
    /// Hearts instead of irises.
    pub heart: bool,
}

impl Default for Eye {
    fn default() -> Self {
        Eye {
            lid: 0.1,
            lid_tilt: 0.0,
            low: 0.0,
            gaze_x: 0.0,
            gaze_y: 0.0,
            iris: 1.0,
            wide: 1.0,
            brow_y: 0.0,
            brow_tilt: 0.0,
            brow_arch: 3.0,
            heart: false,
        }
    }
}

/// Both eyes and brows, plus the extras an emotion adds to the face.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EyePose {
    /// The eye on the viewer's left.
    pub left: Eye,
    /// The eye on the viewer's right.
    pub right: Eye,
    /// Extra blush on the cheeks, 0 to 1.
    pub blush: f32,
    /// A drop of sweat on the temple.
    pub sweat: bool,
}

impl EyePose {
    /// Both eyes the same.
    fn both(eye: Eye) -> EyePose {
        EyePose {
            left: eye,
            right: eye,
            ..EyePose::default()
        }
    }

    /// The default avatar's drawing of a pose.
    pub fn of(pose: Pose) -> EyePose {
        let e = Eye::default();
        match pose {
            Pose::Open => EyePose::both(e),
            Pose::Half => EyePose::both(Eye { lid: 0.55, ..e }),
            Pose::Closed => EyePose::both(Eye { lid: 1.0, ..e }),
            Pose::GlanceLeft => EyePose::both(Eye { gaze_x: -1.0, ..e }),
            Pose::GlanceRight => EyePose::both(Eye { gaze_x: 1.0, ..e }),
            Pose::Emotion(emotion) => match emotion {
                Emotion::Love => EyePose {
                    blush: 1.0,
                    ..EyePose::both(Eye {
                        heart: true,
                        lid: 0.0,
                        brow_y: -5.0,
                        brow_arch: 5.0,
                        brow_tilt: -0.3,
                        ..e
                    })
                },
                Emotion::Confused => EyePose {
                    left: Eye {
                        brow_y: -9.0,
                        brow_tilt: -0.3,
                        brow_arch: 5.0,
                        lid: 0.05,
                        gaze_x: 0.5,
                        gaze_y: -0.6,
                        ..e
                    },
                    right: Eye {
                        brow_y: 3.0,
                        brow_tilt: 0.5,
                        lid: 0.3,
                        gaze_x: 0.5,
                        gaze_y: -0.6,
                        ..e
                    },
                    ..EyePose::default()
                },
                Emotion::Question => EyePose::both(Eye {
                    brow_y: -10.0,
                    brow_arch: 6.0,
                    lid: 0.0,
                    wide: 1.06,
                    gaze_y: -0.35,
                    ..e
                }),
                Emotion::Shrug => EyePose::both(Eye {
                    brow_y: -7.0,
                    brow_tilt: -0.55,
                    brow_arch: 2.0,
                    lid: 0.4,
                    gaze_x: -0.7,
                    gaze_y: 0.2,
                    ..e
                }),
                Emotion::Angry => EyePose::both(Eye {
                    brow_y: 5.0,
                    brow_tilt: 0.85,
                    brow_arch: 0.0,
                    lid: 0.3,
                    lid_tilt: 0.6,
                    low: 0.15,
                    iris: 0.85,
                    ..e
                }),
                Emotion::Bored => EyePose::both(Eye {
                    brow_y: 2.0,
                    brow_arch: 1.0,
                    lid: 0.55,
                    low: 0.1,
                    gaze_y: 0.5,
                    gaze_x: 0.3,
                    ..e
                }),
                Emotion::Suspicious => EyePose {
                    left: Eye {
                        brow_y: 5.0,
                        brow_tilt: 0.5,
                        brow_arch: 0.0,
                        lid: 0.45,
                        low: 0.35,
                        gaze_x: 0.95,
                        ..e
                    },
                    right: Eye {
                        brow_y: -3.0,
                        brow_arch: 2.0,
                        lid: 0.4,
                        low: 0.3,
                        gaze_x: 0.95,
                        ..e
                    },
                    ..EyePose::default()
                },
                Emotion::Scared => EyePose {
                    sweat: true,
                    ..EyePose::both(Eye {
                        brow_y: -9.0,
                        brow_tilt: -0.6,
                        brow_arch: 2.0,
                        lid: 0.0,
                        wide: 1.12,
                        iris: 0.62,
                        ..e
                    })
                },
            },
        }
    }
}

/// The whole face with this mouth and these eyes, `size × size` pixels, opaque.
pub fn draw_face(size: u32, mouth: &Mouth, eyes: &EyePose) -> RgbaImage {
    let mut c = Canvas::new(size, size);
    paint_face(&mut c, mouth, eyes, true);
    c.into_image()
}

/// Keyframe `key`, `size × size` pixels, with the eyes open.
pub fn keyframe(size: u32, key: Key) -> RgbaImage {
    draw_face(size, &Mouth::key(key), &EyePose::of(Pose::Open))
}

/// Image `index` (0 to 5) of the strip from `low` to `high`, drawn exactly from the interpolated
/// mouth parameters.
pub fn strip_image(size: u32, low: Key, high: Key, index: u8) -> RgbaImage {
    draw_face(
        size,
        &Mouth::between(low, high, index),
        &EyePose::of(Pose::Open),
    )
}

/// The eyes/brows layer image of `pose`: the face drawn with that pose above
/// [`EYES_SPLIT`], opaque, and transparent below it except for the pose's extras (blush),
/// so that laid over any keyframe or in-between it gives the face with that pose.
pub fn eyes_layer(size: u32, pose: Pose) -> RgbaImage {
    let ep = EyePose::of(pose);
    let mut full = draw_face(size, &Mouth::key(Key::REST), &ep);
    let split = split_row(size);
    // Below the split: only the extras, on transparent.
    let mut extras = Canvas::new(size, size);
    paint_extras(&mut extras, &ep);
    let extras = extras.into_image();
    for y in split..size {
        for x in 0..size {
            full.put_pixel(x, y, *extras.get_pixel(x, y));
        }
    }
    full
}

/// The pixel row of [`EYES_SPLIT`] at this size.
pub fn split_row(size: u32) -> u32 {
    ((EYES_SPLIT * size as f32 / DESIGN).round() as u32).min(size)
}

fn paint_face(c: &mut Canvas, m: &Mouth, eyes: &EyePose, with_extras: bool) {
    c.clear(BACKGROUND);
    fill_opt(c, circle(128.0, 132.0, 122.0), HALO, None);
    // Shoulders and neck.
    let mut pb = PathBuilder::new();
    pb.move_to(22.0, 262.0);
    pb.cubic_to(26.0, 236.0, 70.0, 226.0, 128.0, 226.0);
    pb.cubic_to(186.0, 226.0, 230.0, 236.0, 234.0, 262.0);
    pb.close();
    fill_opt(c, pb.finish(), SHIRT, None);
    fill_opt(c, ellipse(128.0, 228.0, 26.0, 9.0), SHIRT_DARK, None);
    let mut pb = PathBuilder::new();
    pb.move_to(106.0, 196.0);
    pb.line_to(150.0, 196.0);
    pb.line_to(150.0, 226.0);
    pb.quad_to(128.0, 236.0, 106.0, 226.0);
    pb.close();
    fill_opt(c, pb.finish(), SKIN_SHADE, None);
    // Ears.
    for (x, inner) in [(41.0, 44.0), (215.0, 212.0)] {
        fill_opt(c, ellipse(x, 140.0, 16.0, 19.0), SKIN, None);
        fill_opt(c, ellipse(inner, 141.0, 8.0, 11.0), SKIN_SHADE, None);
    }
    // Head: the lower half drops with the jaw.
    head(c, m.jaw);
    hair(c);
    // Cheeks and nose.
    for x in [76.0, 180.0] {
        fill_opt(c, ellipse(x, 162.0, 15.0, 11.0), CHEEK.alpha(0.4), None);
    }
    let mut pb = PathBuilder::new();
    pb.move_to(121.0, 152.0);
    pb.quad_to(128.0, 159.0, 135.0, 152.0);
    stroke_opt(c, pb.finish(), SKIN_SHADE, 3.5, None);
    paint_eye(c, 93.0, &eyes.left, true);
    paint_eye(c, 163.0, &eyes.right, false);
    if with_extras {
        paint_extras(c, eyes);
    }
    paint_mouth(c, m);
}

/// The head: a fixed ellipse, and a chin that drops with the jaw. The chin only reaches above
/// the mouth's top by nothing, so the head above [`EYES_SPLIT`] is the same in every keyframe.
fn head(c: &mut Canvas, jaw: f32) {
    fill_opt(c, ellipse(128.0, 132.0, 88.0, 84.0), SKIN, None);
    let drop = jaw * 0.375;
    fill_opt(
        c,
        ellipse(128.0, 194.0 + drop, 50.0, 18.0 + drop),
        SKIN,
        None,
    );
}

/// A swept fringe over a rounded cap, with a curl on top.
fn hair(c: &mut Canvas) {
    let mut pb = PathBuilder::new();
    pb.move_to(38.0, 146.0);
    pb.cubic_to(28.0, 90.0, 62.0, 36.0, 128.0, 34.0);
    pb.cubic_to(194.0, 36.0, 228.0, 90.0, 218.0, 146.0);
    pb.cubic_to(214.0, 130.0, 212.0, 110.0, 204.0, 96.0);
    pb.cubic_to(196.0, 80.0, 172.0, 62.0, 148.0, 62.0);
    pb.cubic_to(140.0, 74.0, 120.0, 82.0, 98.0, 80.0);
    pb.cubic_to(110.0, 76.0, 118.0, 70.0, 120.0, 64.0);
    pb.cubic_to(100.0, 78.0, 74.0, 84.0, 58.0, 88.0);
    pb.cubic_to(48.0, 104.0, 46.0, 128.0, 38.0, 146.0);
    pb.close();
    fill_opt(c, pb.finish(), HAIR, None);
    // Shine.
    let mut pb = PathBuilder::new();
    pb.move_to(86.0, 52.0);
    pb.quad_to(108.0, 42.0, 132.0, 44.0);
    stroke_opt(c, pb.finish(), HAIR_LIGHT, 5.0, None);
    // Curl.
    let mut pb = PathBuilder::new();
    pb.move_to(124.0, 36.0);
    pb.cubic_to(118.0, 20.0, 138.0, 12.0, 144.0, 22.0);
    pb.cubic_to(148.0, 30.0, 138.0, 34.0, 134.0, 28.0);
    stroke_opt(c, pb.finish(), HAIR, 5.0, None);
}

fn paint_extras(c: &mut Canvas, eyes: &EyePose) {
    if eyes.blush > 0.0 {
        for x in [76.0, 180.0] {
            fill_opt(
                c,
                ellipse(x, 163.0, 17.0, 12.0),
                CHEEK.alpha(0.45 * eyes.blush),
                None,
            );
        }
    }
    if eyes.sweat {
        let mut pb = PathBuilder::new();
        pb.move_to(200.0, 84.0);
        pb.cubic_to(196.0, 94.0, 192.0, 100.0, 192.0, 104.0);
        pb.cubic_to(192.0, 110.0, 208.0, 110.0, 208.0, 104.0);
        pb.cubic_to(208.0, 100.0, 204.0, 94.0, 200.0, 84.0);
        pb.close();
        fill_opt(c, pb.finish(), SWEAT, None);
        fill_opt(c, circle(197.5, 103.0, 1.8), SCLERA.alpha(0.8), None);
    }
}

/// One eye centred at `x`; `left` is the eye on the viewer's left (its inner corner is on its
/// right).
fn paint_eye(c: &mut Canvas, x: f32, e: &Eye, left: bool) {
    let y = 124.0;
    let (rx, ry) = (15.0 * e.wide, 18.0 * e.wide);
    let inward = if left { 1.0 } else { -1.0 };
    // Brow: from the outer end to the inner end.
    let by = 91.0 + e.brow_y - (e.wide - 1.0) * 20.0;
    let outer = P(x - inward * 13.0, by - e.brow_tilt * 4.0 + 1.5);
    let inner = P(x + inward * 12.0, by + e.brow_tilt * 6.0);
    let mid = P(x, by - e.brow_arch - 1.0);
    stroke_opt(c, quad(outer, mid, inner), INK, 6.0, None);

    let sclera = ellipse(x, y, rx, ry);
    let eye_mask = mask_opt(c, &sclera);
    fill_opt(c, sclera, SCLERA, None);
    let (ix, iy) = (x + e.gaze_x * 5.5, y + 2.0 + e.gaze_y * 5.0);
    if e.heart {
        fill_opt(c, heart(ix, iy, 11.0), HEART, Some(&eye_mask));
        fill_opt(c, circle(ix - 4.0, iy - 4.0, 2.2), SCLERA, Some(&eye_mask));
    } else {
        let r = 11.0 * e.iris;
        fill_opt(c, circle(ix, iy, r), IRIS_RIM, Some(&eye_mask));
        fill_opt(c, circle(ix, iy, r * 0.82), IRIS, Some(&eye_mask));
        fill_opt(
            c,
            circle(ix + 3.5 * e.iris, iy - 4.0 * e.iris, 3.6 * e.iris),
            SCLERA,
            Some(&eye_mask),
        );
        fill_opt(
            c,
            circle(ix - 3.0 * e.iris, iy + 3.5 * e.iris, 1.6 * e.iris),
            SCLERA,
            Some(&eye_mask),
        );
    }
    // Lids. The upper lid's edge runs from above the eye (lid 0) down to the closed arc
    // (lid 1), a downward curve a little below the middle; the lower lid rises to the same arc
    // as the eye closes.
    let top = y - ry;
    let bottom = y + ry;
    let tilt = e.lid_tilt * 5.0;
    let closed = |t: f32| y + 0.1 * ry + 0.32 * ry * (1.0 - t * t);
    let edge = |t: f32| -> f32 {
        // t from -1 (viewer's left end) to 1; the inner end is lowered by the tilt.
        lerp(top - 1.0, closed(t), e.lid) + tilt * (t * inward).max(-0.3) * (1.0 - e.lid)
    };
    let rise = smoothstep(0.55, 1.0, e.lid).max(e.low * 0.55);
    let low_edge = |t: f32| lerp(bottom + 1.0, closed(t), rise);
    let n = 24;
    let xs: Vec<f32> = (0..=n).map(|i| -1.0 + 2.0 * i as f32 / n as f32).collect();
    let mut upper = vec![P(x - rx - 2.0, top - 8.0)];
    upper.extend(xs.iter().map(|&t| P(x + t * (rx + 2.0), edge(t))));
    upper.push(P(x + rx + 2.0, top - 8.0));
    fill_opt(c, polyline(&upper, true), SKIN, Some(&eye_mask));
    let mut lower = vec![P(x - rx - 2.0, bottom + 8.0)];
    lower.extend(xs.iter().map(|&t| P(x + t * (rx + 2.0), low_edge(t))));
    lower.push(P(x + rx + 2.0, bottom + 8.0));
    fill_opt(c, polyline(&lower, true), SKIN, Some(&eye_mask));
    // Lash line: the upper edge of what shows, the lid's edge held inside the eye's outline.
    let lash: Vec<P> = xs
        .iter()
        .map(|&t| {
            let px = x + t * rx;
            let half = (1.0 - t * t).max(0.0).sqrt() * ry;
            let lo = y - half;
            let hi = (y + half).min(low_edge(t)).max(lo);
            P(px, edge(t).clamp(lo, hi))
        })
        .collect();
    stroke_opt(c, polyline(&lash, false), INK, 3.2, None);
    // A flick at the outer corner.
    let corner = P(x - inward * rx, lash.first().map_or(y, |p| p.1));
    let corner = if left {
        corner
    } else {
        P(corner.0, lash.last().map_or(y, |p| p.1))
    };
    stroke_opt(
        c,
        quad(
            corner,
            P(corner.0 - inward * 3.0, corner.1 - 1.0),
            P(corner.0 - inward * 5.0, corner.1 - 4.0),
        ),
        INK,
        2.6,
        None,
    );
}

/// A heart centred at (`x`, `y`), `r` across half its width.
fn heart(x: f32, y: f32, r: f32) -> Option<Path> {
    let mut pb = PathBuilder::new();
    pb.move_to(x, y + r * 0.95);
    pb.cubic_to(
        x - r * 1.25,
        y + r * 0.1,
        x - r * 1.0,
        y - r * 1.05,
        x,
        y - r * 0.4,
    );
    pb.cubic_to(
        x + r * 1.0,
        y - r * 1.05,
        x + r * 1.25,
        y + r * 0.1,
        x,
        y + r * 0.95,
    );
    pb.close();
    pb.finish()
}

/// A lens between two corners at (`cx ± hw`, `cy - smile`), through (`cx`, `cy - up`) above and
/// (`cx`, `cy + lo`) below; `round` goes from sharp corners (0) to an ellipse (1).
fn lens(cx: f32, cy: f32, hw: f32, up: f32, lo: f32, smile: f32, round: f32) -> Option<Path> {
    let a = lerp(0.45, 0.0, round);
    let b = lerp(0.12, 0.56, round);
    let k = lerp(0.4, 0.56, round);
    let l = P(cx - hw, cy - smile);
    let r = P(cx + hw, cy - smile);
    let t = P(cx, cy - up);
    let bt = P(cx, cy + lo);
    let mut pb = PathBuilder::new();
    pb.move_to(l.0, l.1);
    pb.cubic_to(
        l.0 + a * hw,
        l.1 + (t.1 - l.1) * b,
        t.0 - k * hw,
        t.1,
        t.0,
        t.1,
    );
    pb.cubic_to(
        t.0 + k * hw,
        t.1,
        r.0 - a * hw,
        r.1 + (t.1 - r.1) * b,
        r.0,
        r.1,
    );
    pb.cubic_to(
        r.0 - a * hw,
        r.1 + (bt.1 - r.1) * b,
        bt.0 + k * hw,
        bt.1,
        bt.0,
        bt.1,
    );
    pb.cubic_to(
        bt.0 - k * hw,
        bt.1,
        l.0 + a * hw,
        l.1 + (bt.1 - l.1) * b,
        l.0,
        l.1,
    );
    pb.close();
    pb.finish()
}

fn paint_mouth(c: &mut Canvas, m: &Mouth) {
    let (cx, cy) = (MOUTH_X, MOUTH_Y + m.jaw * 0.12);
    let hw = m.width * 0.5;
    let lip = m.lip;
    // Lips: the opening grown by the lip thickness, the lower lip fuller.
    let outer = lens(
        cx,
        cy,
        hw + lip * 0.6,
        m.upper + lip * 0.95,
        m.lower + lip * 1.2,
        m.smile,
        m.round,
    );
    let outer_mask = mask_opt(c, &outer);
    fill_opt(c, outer, LIP, None);
    // A soft highlight on the lower lip.
    fill_opt(
        c,
        ellipse(cx, cy + m.lower + lip * 0.55, hw * 0.32, lip * 0.22),
        Rgba(255, 255, 255, 70),
        Some(&outer_mask),
    );
    // The line where the lips meet.
    let seam = quad(
        P(cx - hw, cy - m.smile),
        P(cx, cy + m.smile),
        P(cx + hw, cy - m.smile),
    );
    stroke_opt(c, seam, MOUTH, 2.6, Some(&outer_mask));
    // Corners: little creases that follow the smile.
    for s in [-1.0f32, 1.0] {
        let corner = P(cx + s * (hw + lip * 0.6), cy - m.smile);
        let lift = 1.0 + m.smile * 0.5;
        stroke_opt(
            c,
            quad(
                P(corner.0 - s * 1.0, corner.1 + 1.0),
                P(corner.0 + s * 2.5, corner.1 - lift * 0.3),
                P(corner.0 + s * 3.0, corner.1 - lift),
            ),
            LIP_DARK.alpha(0.8),
            2.0,
            None,
        );
    }
    // The opening, with teeth and tongue inside it.
    let opening = lens(cx, cy, hw, m.upper, m.lower, m.smile, m.round);
    let mask = mask_opt(c, &opening);
    fill_opt(c, opening, MOUTH, None);
    let tongue_y = cy + m.lower + 6.0 - m.tongue * (m.upper + m.lower) * 0.85;
    fill_opt(
        c,
        ellipse(cx, tongue_y, hw * 0.7, 10.0),
        TONGUE,
        Some(&mask),
    );
    stroke_opt(
        c,
        quad(
            P(cx, tongue_y - 5.0),
            P(cx, tongue_y - 2.0),
            P(cx, tongue_y + 2.0),
        ),
        TONGUE_DARK,
        1.4,
        Some(&mask),
    );
    let teeth_hw = hw * 0.82;
    if m.teeth_top > 0.01 {
        let top = cy - m.upper - 3.0;
        let h = m.teeth_top * 10.0;
        fill_opt(c, teeth(cx, top, teeth_hw, h, true), TEETH, Some(&mask));
    }
    if m.teeth_bottom > 0.01 {
        let bottom = cy + m.lower + 3.0;
        let h = m.teeth_bottom * 8.5;
        fill_opt(
            c,
            teeth(cx, bottom - h, teeth_hw, h, false),
            TEETH,
            Some(&mask),
        );
    }
}

/// A row of teeth: a rectangle rounded at its biting edge.
fn teeth(cx: f32, top: f32, hw: f32, h: f32, upper: bool) -> Option<Path> {
    let r = (h * 0.45).min(3.0);
    let (x0, x1, y0, y1) = (cx - hw, cx + hw, top, top + h);
    let mut pb = PathBuilder::new();
    if upper {
        pb.move_to(x0, y0);
        pb.line_to(x1, y0);
        pb.line_to(x1, y1 - r);
        pb.quad_to(x1, y1, x1 - r, y1);
        pb.line_to(x0 + r, y1);
        pb.quad_to(x0, y1, x0, y1 - r);
    } else {
        pb.move_to(x0, y1);
        pb.line_to(x0, y0 + r);
        pb.quad_to(x0, y0, x0 + r, y0);
        pb.line_to(x1 - r, y0);
        pb.quad_to(x1, y0, x1, y0 + r);
        pb.line_to(x1, y1);
    }
    pb.close();
    pb.finish()
}

/// The default avatar at `size × size` pixels: the 8 keyframes, the 28 strips drawn exactly from
/// interpolated mouth parameters, and every eyes pose including the glances.
pub fn avatar(size: u32) -> Result<crate::Avatar, xsheet_core::Error> {
    let keys = Key::all().map(|k| keyframe(size, k)).collect();
    let strips = crate::manifest::strip_pairs()
        .map(|(a, b)| {
            [
                strip_image(size, a, b, 1),
                strip_image(size, a, b, 2),
                strip_image(size, a, b, 3),
                strip_image(size, a, b, 4),
            ]
        })
        .collect();
    let poses = Pose::all().map(|p| (p, eyes_layer(size, p))).collect();
    let mut avatar = crate::Avatar::from_parts("default", keys, strips, poses)?;
    avatar.set_description(Some(
        "xsheet's default avatar, drawn by crates/avatar/src/draw/face.rs; its in-betweens are exact"
            .into(),
    ));
    Ok(avatar)
}
