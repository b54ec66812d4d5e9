//! In-betweens by morphing: optical flow both ways, both images warped to the intermediate
//! position, then cross-dissolved.
//!
//! For two keyframes A and B, [`Morph::new`] computes the flows `F_AB` (A's pixels to B) and
//! `F_BA` with [`crate::flow::horn_schunck`]. The in-between at `t` (0 at A, 1 at B) is
//!
//! ```text
//! I_t(x) = (1 - t) · A(x + F_tA(x)) + t · B(x + F_tB(x))
//! F_tA   = -(1 - t)·t·F_AB + t²·F_BA
//! F_tB   = (1 - t)²·F_AB - t·(1 - t)·F_BA
//! ```
//!
//! that is, both images warped backward (bilinear sampling) toward the intermediate position `t`
//! and dissolved with weight `t`. The flows from the in-between toward each key are the
//! combination of the two key-to-key flows of Jiang et al., "Super SloMo" (CVPR 2018): exact
//! where motion is linear, and each leaning on the flow that starts on the nearer key.

use image::RgbaImage;

use crate::flow::{self, horn_schunck, Flow, FlowParams, Planes};

/// The two flows between a pair of images, ready to make in-betweens at any `t`.
#[derive(Debug, Clone)]
pub struct Morph {
    a: Planes,
    b: Planes,
    ab: Flow,
    ba: Flow,
}

impl Morph {
    /// Computes both flows between `a` and `b` (same size, opaque).
    pub fn new(a: &RgbaImage, b: &RgbaImage, params: &FlowParams) -> Morph {
        let (pa, pb) = (flow::planes(a), flow::planes(b));
        let ab = horn_schunck(&pa, &pb, params);
        let ba = horn_schunck(&pb, &pa, params);
        Morph {
            a: pa,
            b: pb,
            ab,
            ba,
        }
    }

    /// The in-between at `t` (0 is `a`, 1 is `b`).
    pub fn at(&self, t: f32) -> RgbaImage {
        let t = t.clamp(0.0, 1.0);
        let s = 1.0 - t;
        let uta = &self.ab.u * (-s * t) + &self.ba.u * (t * t);
        let vta = &self.ab.v * (-s * t) + &self.ba.v * (t * t);
        let utb = &self.ab.u * (s * s) + &self.ba.u * (-t * s);
        let vtb = &self.ab.v * (s * s) + &self.ba.v * (-t * s);
        let wa = flow::warp(&self.a, &uta, &vta);
        let wb = flow::warp(&self.b, &utb, &vtb);
        flow::to_image(&(wa * s + wb * t))
    }

    /// The flow from `a` to `b`.
    pub fn forward(&self) -> &Flow {
        &self.ab
    }

    /// The flow from `b` to `a`.
    pub fn backward(&self) -> &Flow {
        &self.ba
    }
}

/// The 4 in-betweens of a strip from `a` to `b` (images 1 to 4: `t = i / 5`) by morphing.
pub fn strip(a: &RgbaImage, b: &RgbaImage, params: &FlowParams) -> [RgbaImage; 4] {
    let m = Morph::new(a, b, params);
    [m.at(0.2), m.at(0.4), m.at(0.6), m.at(0.8)]
}

/// A plain cross-dissolve at `t`: `(1 - t)·a + t·b`, the baseline the morph must beat.
pub fn dissolve(a: &RgbaImage, b: &RgbaImage, t: f32) -> RgbaImage {
    let (pa, pb) = (flow::planes(a), flow::planes(b));
    flow::to_image(&(pa * (1.0 - t) + pb * t))
}
