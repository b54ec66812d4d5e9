//! The morph against a plain cross-dissolve, measured on the default avatar's exact in-betweens.
//!
//! Debug builds are slow, so this measures the mouth region (`Region::Mouth`, 128×96 pixels of
//! the 256×256 face: everything outside it is the same in every keyframe) and PSNR only;
//! `cargo run --release -p xsheet-avatar --example morph-table` prints the whole table of
//! `MORPH.md`, on the full face with SSIM as well.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use xsheet_avatar::flow::FlowParams;
use xsheet_avatar::measure::{morph_table, Region};

#[test]
fn morph_beats_cross_dissolve_on_every_strip_and_on_average() {
    let rows = morph_table(
        256,
        Region::Mouth,
        &FlowParams::default(),
        false,
        &mut |_| {},
    );
    assert_eq!(rows.len(), 28);
    for r in &rows {
        assert!(
            r.morph_psnr > r.dissolve_psnr,
            "strip {}-{}: morph {:.2} dB, dissolve {:.2} dB",
            r.low,
            r.high,
            r.morph_psnr,
            r.dissolve_psnr
        );
    }
    let mean = |f: fn(&xsheet_avatar::measure::StripScore) -> f64| {
        rows.iter().map(f).sum::<f64>() / rows.len() as f64
    };
    let (m, d) = (mean(|r| r.morph_psnr), mean(|r| r.dissolve_psnr));
    assert!(m > d + 2.0, "mean: morph {m:.2} dB, dissolve {d:.2} dB");
}
