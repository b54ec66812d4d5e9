//! "Horsie": a horse in an inked, cel-shaded style (after the thesis's "Horsie the Horse").
//!
//! Only the 8 keyframes and the eyes poses are drawn here; `tools/make-avatars` gives them to
//! [`crate::build_avatar`], whose optical-flow morph makes the 28 strips. The mouth reuses the
//! default avatar's parameters ([`Mouth::key`]), drawn big-toothed, on a muzzle whose lower jaw
//! drops.

use image::RgbaImage;
use tiny_skia::PathBuilder;
use xsheet_core::Key;

use super::face::{Eye, EyePose, Mouth};
use super::{circle, ellipse, fill_opt, lerp, mask_opt, quad, stroke_opt, Canvas, Rgba, DESIGN, P};
use crate::Pose;

const BACKGROUND: Rgba = Rgba::hex(0xfcecc0);
const SUN: Rgba = Rgba::hex(0xfff6da);
const GRASS: Rgba = Rgba::hex(0x9fcb6b);
const INK: Rgba = Rgba::hex(0x3b2314);
const COAT: Rgba = Rgba::hex(0xc0773f);
const COAT_SHADE: Rgba = Rgba::hex(0xa5622f);
const MUZZLE: Rgba = Rgba::hex(0xeec7a0);
const BLAZE: Rgba = Rgba::hex(0xfff7ea);
const MANE: Rgba = Rgba::hex(0x5b2f1a);
const EAR_INNER: Rgba = Rgba::hex(0xf0a49a);
const EYE: Rgba = Rgba::hex(0x24160e);
const WHITE: Rgba = Rgba::hex(0xffffff);
const MOUTH: Rgba = Rgba::hex(0x5c1e2a);
const TEETH: Rgba = Rgba::hex(0xfffbea);
const TONGUE: Rgba = Rgba::hex(0xe9788a);
const HEART: Rgba = Rgba::hex(0xe8354f);
const CHEEK: Rgba = Rgba::hex(0xf08a7a);
const SWEAT: Rgba = Rgba::hex(0x8fd3f5);

/// The design-unit row above which Horsie's eyes layer replaces the keyframe.
pub const EYES_SPLIT: f32 = 150.0;

const MOUTH_Y: f32 = 212.0;

/// Horsie's mouth for a keyframe: the default avatar's, wider and with longer teeth.
pub fn mouth(key: Key) -> Mouth {
    let m = Mouth::key(key);
    Mouth {
        width: m.width * 1.25,
        upper: m.upper * 0.9,
        lower: m.lower * 0.9,
        teeth_top: (m.teeth_top * 1.2).min(1.0),
        lip: m.lip * 1.1,
        ..m
    }
}

/// Horsie with this mouth and these eyes, `size × size`, opaque.
pub fn draw(size: u32, m: &Mouth, eyes: &EyePose) -> RgbaImage {
    let mut c = Canvas::new(size, size);
    paint(&mut c, m, eyes, true);
    c.into_image()
}

/// Keyframe `key` with the eyes open.
pub fn keyframe(size: u32, key: Key) -> RgbaImage {
    draw(size, &mouth(key), &EyePose::of(Pose::Open))
}

/// The eyes/brows overlay of `pose`: opaque above [`EYES_SPLIT`], transparent below except for
/// the pose's extras.
pub fn eyes_layer(size: u32, pose: Pose) -> RgbaImage {
    let ep = EyePose::of(pose);
    let mut full = draw(size, &mouth(Key::REST), &ep);
    let split = ((EYES_SPLIT * size as f32 / DESIGN).round() as u32).min(size);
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

fn paint(c: &mut Canvas, m: &Mouth, eyes: &EyePose, with_extras: bool) {
    c.clear(BACKGROUND);
    fill_opt(c, circle(206.0, 52.0, 34.0), SUN, None);
    let mut pb = PathBuilder::new();
    pb.move_to(0.0, 236.0);
    pb.quad_to(128.0, 222.0, 256.0, 236.0);
    pb.line_to(256.0, 256.0);
    pb.line_to(0.0, 256.0);
    pb.close();
    fill_opt(c, pb.finish(), GRASS, None);
    // Neck behind the head.
    let mut pb = PathBuilder::new();
    pb.move_to(84.0, 170.0);
    pb.line_to(172.0, 170.0);
    pb.line_to(186.0, 262.0);
    pb.line_to(70.0, 262.0);
    pb.close();
    let neck = pb.finish();
    fill_opt(c, neck.clone(), COAT_SHADE, None);
    stroke_opt(c, neck, INK, 4.0, None);
    // Ears.
    for s in [-1.0f32, 1.0] {
        let x = 128.0 + s * 46.0;
        let mut pb = PathBuilder::new();
        pb.move_to(x - s * 18.0, 64.0);
        pb.quad_to(x + s * 4.0, 6.0, x + s * 14.0, 14.0);
        pb.quad_to(x + s * 22.0, 40.0, x + s * 14.0, 70.0);
        pb.close();
        let ear = pb.finish();
        fill_opt(c, ear.clone(), COAT, None);
        stroke_opt(c, ear, INK, 4.0, None);
        let mut pb = PathBuilder::new();
        pb.move_to(x - s * 8.0, 60.0);
        pb.quad_to(x + s * 4.0, 22.0, x + s * 11.0, 24.0);
        pb.quad_to(x + s * 14.0, 44.0, x + s * 8.0, 62.0);
        pb.close();
        fill_opt(c, pb.finish(), EAR_INNER, None);
    }
    // Head: a long face, broad at the brow, narrowing to the cheeks.
    let mut pb = PathBuilder::new();
    pb.move_to(128.0, 44.0);
    pb.cubic_to(188.0, 44.0, 204.0, 90.0, 196.0, 130.0);
    pb.cubic_to(190.0, 158.0, 176.0, 166.0, 172.0, 180.0);
    pb.line_to(84.0, 180.0);
    pb.cubic_to(80.0, 166.0, 66.0, 158.0, 60.0, 130.0);
    pb.cubic_to(52.0, 90.0, 68.0, 44.0, 128.0, 44.0);
    pb.close();
    let head = pb.finish();
    fill_opt(c, head.clone(), COAT, None);
    stroke_opt(c, head, INK, 4.0, None);
    // Blaze down the nose.
    let mut pb = PathBuilder::new();
    pb.move_to(120.0, 70.0);
    pb.quad_to(128.0, 62.0, 136.0, 70.0);
    pb.line_to(142.0, 170.0);
    pb.line_to(114.0, 170.0);
    pb.close();
    fill_opt(c, pb.finish(), BLAZE, None);
    // Muzzle: the upper part is fixed, the jaw below the mouth drops.
    paint_muzzle(c, m);
    // Forelock.
    let mut pb = PathBuilder::new();
    pb.move_to(96.0, 52.0);
    pb.cubic_to(104.0, 30.0, 150.0, 26.0, 162.0, 50.0);
    pb.cubic_to(150.0, 50.0, 146.0, 62.0, 150.0, 80.0);
    pb.cubic_to(138.0, 70.0, 132.0, 66.0, 126.0, 86.0);
    pb.cubic_to(120.0, 70.0, 110.0, 64.0, 100.0, 76.0);
    pb.cubic_to(102.0, 64.0, 100.0, 58.0, 96.0, 52.0);
    pb.close();
    let lock = pb.finish();
    fill_opt(c, lock.clone(), MANE, None);
    stroke_opt(c, lock, INK, 3.0, None);
    paint_eye(c, 88.0, &eyes.left, true);
    paint_eye(c, 168.0, &eyes.right, false);
    if with_extras {
        paint_extras(c, eyes);
    }
}

fn paint_muzzle(c: &mut Canvas, m: &Mouth) {
    let jaw = m.jaw * 0.9 + m.lower * 0.5;
    let hw = m.width * 0.5;
    // Lower jaw (behind the upper muzzle).
    let mut pb = PathBuilder::new();
    pb.move_to(82.0, MOUTH_Y - 6.0);
    pb.cubic_to(
        80.0,
        MOUTH_Y + 22.0 + jaw,
        176.0,
        MOUTH_Y + 22.0 + jaw,
        174.0,
        MOUTH_Y - 6.0,
    );
    pb.close();
    let chin = pb.finish();
    fill_opt(c, chin.clone(), MUZZLE, None);
    stroke_opt(c, chin, INK, 4.0, None);
    // Mouth opening between the upper muzzle and the jaw.
    let top = MOUTH_Y - m.upper;
    let bottom = MOUTH_Y + m.lower * 1.1 + m.jaw * 0.3;
    let round = m.round;
    let k = lerp(0.5, 0.56, round);
    let corner = |s: f32| P(128.0 + s * hw, MOUTH_Y - m.smile * 0.8);
    let (l, r) = (corner(-1.0), corner(1.0));
    let mut pb = PathBuilder::new();
    pb.move_to(l.0, l.1);
    pb.cubic_to(
        l.0,
        l.1 - (l.1 - top) * 0.6 * round,
        128.0 - k * hw,
        top,
        128.0,
        top,
    );
    pb.cubic_to(
        128.0 + k * hw,
        top,
        r.0,
        r.1 - (r.1 - top) * 0.6 * round,
        r.0,
        r.1,
    );
    pb.cubic_to(
        r.0,
        r.1 + (bottom - r.1) * (0.2 + 0.4 * round),
        128.0 + k * hw,
        bottom,
        128.0,
        bottom,
    );
    pb.cubic_to(
        128.0 - k * hw,
        bottom,
        l.0,
        l.1 + (bottom - l.1) * (0.2 + 0.4 * round),
        l.0,
        l.1,
    );
    pb.close();
    let opening = pb.finish();
    let mask = mask_opt(c, &opening);
    fill_opt(c, opening.clone(), MOUTH, None);
    fill_opt(
        c,
        ellipse(
            128.0,
            bottom + 4.0 - m.tongue * (bottom - top) * 0.8,
            hw * 0.7,
            9.0,
        ),
        TONGUE,
        Some(&mask),
    );
    // Big square teeth, top and bottom, with gaps between them.
    let th = m.teeth_top * 13.0;
    if th > 0.1 {
        for i in 0..4 {
            let x0 = 128.0 - hw * 0.72 + f32::from(i as u8) * hw * 0.36;
            let mut pb = PathBuilder::new();
            pb.push_rect(
                tiny_skia::Rect::from_xywh(x0 + 0.8, top - 4.0, hw * 0.36 - 1.6, th + 4.0)
                    .unwrap_or_else(|| unreachable!("positive size")),
            );
            fill_opt(c, pb.finish(), TEETH, Some(&mask));
        }
    }
    let bh = m.teeth_bottom * 9.0;
    if bh > 0.1 {
        for i in 0..4 {
            let x0 = 128.0 - hw * 0.64 + f32::from(i as u8) * hw * 0.32;
            let mut pb = PathBuilder::new();
            pb.push_rect(
                tiny_skia::Rect::from_xywh(x0 + 0.8, bottom - bh, hw * 0.32 - 1.6, bh + 4.0)
                    .unwrap_or_else(|| unreachable!("positive size")),
            );
            fill_opt(c, pb.finish(), TEETH, Some(&mask));
        }
    }
    stroke_opt(c, opening, INK, 3.0, None);
    // Upper muzzle over it all, with nostrils; its lower edge is the upper lip.
    let lip = top - 1.0;
    let mut pb = PathBuilder::new();
    pb.move_to(80.0, 176.0);
    pb.cubic_to(76.0, 150.0, 180.0, 150.0, 176.0, 176.0);
    pb.cubic_to(178.0, 196.0, r.0 + 8.0, r.1 - 2.0, r.0 + 2.0, r.1);
    pb.cubic_to(128.0 + hw * 0.6, lip, 128.0 - hw * 0.6, lip, l.0 - 2.0, l.1);
    pb.cubic_to(l.0 - 8.0, l.1 - 2.0, 78.0, 196.0, 80.0, 176.0);
    pb.close();
    let muzzle = pb.finish();
    fill_opt(c, muzzle.clone(), MUZZLE, None);
    stroke_opt(c, muzzle, INK, 4.0, None);
    for s in [-1.0f32, 1.0] {
        let x = 128.0 + s * 24.0;
        let mut pb = PathBuilder::new();
        pb.move_to(x - s * 6.0, 178.0);
        pb.quad_to(x + s * 2.0, 168.0, x + s * 8.0, 180.0);
        pb.quad_to(x + s * 2.0, 186.0, x - s * 6.0, 178.0);
        pb.close();
        fill_opt(c, pb.finish(), INK, None);
    }
    // A smile crease at each corner.
    for (p, s) in [(l, -1.0f32), (r, 1.0)] {
        stroke_opt(
            c,
            quad(
                P(p.0 + s * 1.0, p.1),
                P(p.0 + s * 5.0, p.1 - 1.0),
                P(p.0 + s * 7.0, p.1 - 3.0 - m.smile * 0.4),
            ),
            INK,
            2.5,
            None,
        );
    }
}

fn paint_extras(c: &mut Canvas, eyes: &EyePose) {
    if eyes.blush > 0.0 {
        for x in [76.0, 180.0] {
            fill_opt(
                c,
                ellipse(x, 150.0, 14.0, 8.0),
                CHEEK.alpha(0.55 * eyes.blush),
                None,
            );
        }
    }
    if eyes.sweat {
        let mut pb = PathBuilder::new();
        pb.move_to(196.0, 70.0);
        pb.cubic_to(192.0, 80.0, 188.0, 86.0, 188.0, 90.0);
        pb.cubic_to(188.0, 96.0, 204.0, 96.0, 204.0, 90.0);
        pb.cubic_to(204.0, 86.0, 200.0, 80.0, 196.0, 70.0);
        pb.close();
        let drop = pb.finish();
        fill_opt(c, drop.clone(), SWEAT, None);
        stroke_opt(c, drop, INK, 2.0, None);
    }
}

/// One eye: a dark almond with a shine, a lid of coat colour, long lashes, and a brow tuft.
fn paint_eye(c: &mut Canvas, x: f32, e: &Eye, left: bool) {
    let y = 116.0;
    let inward = if left { 1.0 } else { -1.0 };
    let (rx, ry) = (13.0 * e.wide, 15.0 * e.wide);
    // Brow: a short thick stroke.
    let by = 88.0 + e.brow_y - (e.wide - 1.0) * 16.0;
    stroke_opt(
        c,
        quad(
            P(x - inward * 13.0, by - e.brow_tilt * 4.0 + 2.0),
            P(x, by - e.brow_arch - 1.0),
            P(x + inward * 12.0, by + e.brow_tilt * 6.0),
        ),
        MANE,
        7.0,
        None,
    );
    let socket = ellipse(x, y, rx, ry);
    let mask = mask_opt(c, &socket);
    fill_opt(c, socket.clone(), WHITE, None);
    let (ix, iy) = (x + e.gaze_x * 4.5, y + 1.0 + e.gaze_y * 4.0);
    if e.heart {
        let r = 10.0;
        let mut pb = PathBuilder::new();
        pb.move_to(ix, iy + r * 0.95);
        pb.cubic_to(
            ix - r * 1.25,
            iy + r * 0.1,
            ix - r,
            iy - r * 1.05,
            ix,
            iy - r * 0.4,
        );
        pb.cubic_to(
            ix + r,
            iy - r * 1.05,
            ix + r * 1.25,
            iy + r * 0.1,
            ix,
            iy + r * 0.95,
        );
        pb.close();
        fill_opt(c, pb.finish(), HEART, Some(&mask));
    } else {
        fill_opt(
            c,
            ellipse(ix, iy, 10.0 * e.iris, 12.0 * e.iris),
            EYE,
            Some(&mask),
        );
        fill_opt(
            c,
            circle(ix + 3.0 * e.iris, iy - 4.5 * e.iris, 3.4 * e.iris),
            WHITE,
            Some(&mask),
        );
    }
    // Upper lid (coat colour) down to `lid`, lower lid up by `low`; a little past the socket so
    // that no white shows at its antialiased rim.
    let mask = mask_opt(c, &ellipse(x, y, rx + 2.0, ry + 2.0));
    let closed = y + 0.25 * ry;
    let edge = lerp(y - ry - 1.0, closed, e.lid);
    let tilt = e.lid_tilt * 5.0 * (1.0 - e.lid);
    let mut pb = PathBuilder::new();
    pb.move_to(x - rx - 2.0, y - ry - 6.0);
    pb.line_to(x + rx + 2.0, y - ry - 6.0);
    pb.line_to(x + rx + 2.0, edge - inward * tilt);
    pb.quad_to(x, edge + 6.0 * e.lid, x - rx - 2.0, edge + inward * tilt);
    pb.close();
    fill_opt(c, pb.finish(), COAT, Some(&mask));
    let low = lerp(
        y + ry + 1.0,
        closed,
        (e.low * 0.6).max(((e.lid - 0.6) / 0.4).clamp(0.0, 1.0)),
    );
    let mut pb = PathBuilder::new();
    pb.move_to(x - rx - 2.0, y + ry + 6.0);
    pb.line_to(x + rx + 2.0, y + ry + 6.0);
    pb.line_to(x + rx + 2.0, low);
    pb.line_to(x - rx - 2.0, low);
    pb.close();
    fill_opt(c, pb.finish(), COAT, Some(&mask));
    // The socket's outline shows only below the lid.
    let lid_y = edge.max(y - ry);
    let below =
        tiny_skia::Rect::from_xywh(x - rx - 4.0, lid_y - 2.0, 2.0 * rx + 8.0, 2.0 * ry + 8.0)
            .map(PathBuilder::from_rect);
    let below = mask_opt(c, &below);
    stroke_opt(c, socket, INK, 3.5, Some(&below));
    // Lid line and lashes.
    let lx = x - rx;
    let rxp = x + rx;
    stroke_opt(
        c,
        quad(
            P(lx, y + if e.lid > 0.9 { 0.25 * ry } else { 0.0 }),
            P(x, lid_y + 6.0 * e.lid - 1.0),
            P(rxp, y + if e.lid > 0.9 { 0.25 * ry } else { 0.0 }),
        ),
        INK,
        3.5,
        None,
    );
    let outer = x - inward * rx;
    for k in 0..3 {
        let f = k as f32;
        stroke_opt(
            c,
            quad(
                P(outer + inward * f * 5.0, lid_y + 2.0 + f * 0.5),
                P(outer - inward * (4.0 - f), lid_y - 3.0),
                P(outer - inward * (7.0 - f * 1.5), lid_y - 7.0 + f * 1.5),
            ),
            INK,
            2.2,
            None,
        );
    }
}
