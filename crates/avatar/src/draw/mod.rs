//! Avatars drawn by our own code with `tiny-skia`: antialiased vector shapes, deterministic to the
//! bit on one architecture.
//!
//! Both drawn avatars work on a design canvas of [`DESIGN`] units and scale to any pixel size, so a
//! test can draw them small (64×64) and the shipped packages large (256×256).
//!
//! - [`face`]: the default avatar. Its mouth is a parametric shape ([`face::Mouth`]), so its
//!   in-betweens are drawn exactly by interpolating parameters: the reference for the morph.
//! - [`horse`]: "Horsie", a horse in an inked, cel-shaded style, whose strips come from
//!   [`crate::build_avatar`]'s optical-flow morph instead.

pub mod face;
pub mod horse;

use image::RgbaImage;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Mask, Paint, Path, PathBuilder, Pixmap, Rect, Stroke,
    Transform,
};

/// The side of the square design canvas that drawings are written in; the pixel size scales it.
pub const DESIGN: f32 = 256.0;

/// An sRGB colour with straight alpha.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgba(pub u8, pub u8, pub u8, pub u8);

impl Rgba {
    /// An opaque colour from `0xRRGGBB`.
    pub const fn hex(v: u32) -> Rgba {
        Rgba((v >> 16) as u8, (v >> 8) as u8, v as u8, 255)
    }

    /// The same colour with alpha `a` (0 to 1).
    pub fn alpha(self, a: f32) -> Rgba {
        Rgba(
            self.0,
            self.1,
            self.2,
            (a.clamp(0.0, 1.0) * 255.0).round() as u8,
        )
    }

    fn color(self) -> Color {
        Color::from_rgba8(self.0, self.1, self.2, self.3)
    }
}

/// A pixmap with the transform from design units to pixels.
pub(crate) struct Canvas {
    pub pixmap: Pixmap,
    transform: Transform,
}

impl Canvas {
    /// A transparent canvas of `width × height` pixels showing the design square scaled to fit
    /// the width.
    pub fn new(width: u32, height: u32) -> Canvas {
        let scale = width as f32 / DESIGN;
        Canvas {
            // A zero size is the caller's bug; draw nothing rather than panic.
            pixmap: Pixmap::new(width.max(1), height.max(1))
                .unwrap_or_else(|| Pixmap::new(1, 1).unwrap_or_else(|| unreachable!("1x1 pixmap"))),
            transform: Transform::from_scale(scale, scale),
        }
    }

    pub fn clear(&mut self, c: Rgba) {
        self.pixmap.fill(c.color());
    }

    pub fn fill(&mut self, path: &Path, c: Rgba, mask: Option<&Mask>) {
        let paint = paint(c);
        self.pixmap
            .fill_path(path, &paint, FillRule::Winding, self.transform, mask);
    }

    pub fn stroke(&mut self, path: &Path, c: Rgba, width: f32, mask: Option<&Mask>) {
        let paint = paint(c);
        let stroke = Stroke {
            width,
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            ..Stroke::default()
        };
        self.pixmap
            .stroke_path(path, &paint, &stroke, self.transform, mask);
    }

    /// A mask that lets through the inside of `path`.
    pub fn mask(&self, path: &Path) -> Mask {
        let mut mask = Mask::new(self.pixmap.width(), self.pixmap.height())
            .unwrap_or_else(|| unreachable!("canvas sizes are at least 1"));
        mask.fill_path(path, FillRule::Winding, true, self.transform);
        mask
    }

    /// A mask that lets nothing through (for shapes of zero area).
    pub fn empty_mask(&self) -> Mask {
        Mask::new(self.pixmap.width(), self.pixmap.height())
            .unwrap_or_else(|| unreachable!("canvas sizes are at least 1"))
    }

    /// The picture, demultiplied to straight alpha.
    pub fn into_image(self) -> RgbaImage {
        let (w, h) = (self.pixmap.width(), self.pixmap.height());
        let data = self.pixmap.take_demultiplied();
        RgbaImage::from_raw(w, h, data).unwrap_or_else(|| unreachable!("pixmap is w*h*4 bytes"))
    }
}

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(c.color());
    p.anti_alias = true;
    p
}

/// A point in design units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct P(pub f32, pub f32);

/// An axis-aligned ellipse; `None` only for a degenerate (zero or negative) size.
pub(crate) fn ellipse(cx: f32, cy: f32, rx: f32, ry: f32) -> Option<Path> {
    if rx <= 0.0 || ry <= 0.0 {
        return None;
    }
    PathBuilder::from_oval(Rect::from_xywh(cx - rx, cy - ry, 2.0 * rx, 2.0 * ry)?)
}

pub(crate) fn circle(cx: f32, cy: f32, r: f32) -> Option<Path> {
    ellipse(cx, cy, r, r)
}

/// A closed polygon or open polyline through `points`.
pub(crate) fn polyline(points: &[P], close: bool) -> Option<Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = points.split_first()?;
    pb.move_to(first.0, first.1);
    for p in rest {
        pb.line_to(p.0, p.1);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

/// A quadratic curve from `a` to `b` with control `c`.
pub(crate) fn quad(a: P, c: P, b: P) -> Option<Path> {
    let mut pb = PathBuilder::new();
    pb.move_to(a.0, a.1);
    pb.quad_to(c.0, c.1, b.0, b.1);
    pb.finish()
}

/// Linear interpolation.
pub(crate) fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Hermite smoothstep from 0 at `e0` to 1 at `e1`.
pub(crate) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Fills `path` if there is one.
pub(crate) fn fill_opt(c: &mut Canvas, path: Option<Path>, color: Rgba, mask: Option<&Mask>) {
    if let Some(p) = path {
        c.fill(&p, color, mask);
    }
}

/// Strokes `path` if there is one.
pub(crate) fn stroke_opt(
    c: &mut Canvas,
    path: Option<Path>,
    color: Rgba,
    width: f32,
    mask: Option<&Mask>,
) {
    if let Some(p) = path {
        c.stroke(&p, color, width, mask);
    }
}

/// A mask of `path`, or an empty one when the shape has no area.
pub(crate) fn mask_opt(c: &Canvas, path: &Option<Path>) -> Mask {
    match path {
        Some(p) if p.bounds().width() > 1e-3 && p.bounds().height() > 1e-3 => c.mask(p),
        _ => c.empty_mask(),
    }
}
