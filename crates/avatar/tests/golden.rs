//! Golden images: the default avatar drawn now against the package in `models/avatars/default/`.
//!
//! tiny-skia is pure Rust and deterministic: on x86_64 (where the shipped files were made) the
//! drawings must match the stored PNGs pixel for pixel, and encode to the very same bytes. On
//! other architectures its SIMD code paths (NEON instead of SSE2) may round antialiased edge
//! pixels differently, so there the test allows what such rounding can do: no channel off by
//! more than 4 levels, and no more than 1% of the pixels off at all. Horsie's keyframes are stored
//! with a 256-colour palette, so they are held to the palette's error instead (PSNR ≥ 38 dB).

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use image::RgbaImage;
use xsheet_avatar::draw::{face, horse};
use xsheet_avatar::measure::psnr;
use xsheet_avatar::raster::{encode_png, read_png};
use xsheet_avatar::{Png, Pose};
use xsheet_core::Key;

fn package(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/avatars")
        .join(name)
}

const EXACT: bool = cfg!(target_arch = "x86_64");

fn compare(what: &str, drawn: &RgbaImage, stored: &RgbaImage) {
    assert_eq!(drawn.dimensions(), stored.dimensions(), "{what}: size");
    let mut off = 0usize;
    let mut worst = 0u8;
    for (a, b) in drawn.pixels().zip(stored.pixels()) {
        let d = (0..4).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
        if d > 0 {
            off += 1;
            worst = worst.max(d);
        }
    }
    if EXACT {
        assert_eq!(off, 0, "{what}: {off} pixels differ (worst by {worst})");
    } else {
        let limit = drawn.len() / 4 / 100;
        assert!(
            worst <= 4 && off <= limit,
            "{what}: {off} pixels differ, worst by {worst}"
        );
    }
}

#[test]
fn default_keyframes_match_the_package() {
    for k in Key::all() {
        let path = package("default").join(format!("keys/{k}.png"));
        let stored = read_png(&path, "keyframe").unwrap();
        let drawn = face::keyframe(256, k);
        compare(&format!("keyframe {k}"), &drawn, &stored);
        if EXACT {
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(
                encode_png(&drawn, Png::Lossless).unwrap(),
                bytes,
                "keyframe {k}: bytes"
            );
        }
    }
}

#[test]
fn default_strip_matches_the_package() {
    let (a, b) = (Key::new(2).unwrap(), Key::new(8).unwrap());
    let stored = read_png(&package("default").join("strips/2-8.png"), "strip").unwrap();
    assert_eq!(stored.dimensions(), (6 * 256, 256));
    for i in 0..6u8 {
        let part = image::imageops::crop_imm(&stored, u32::from(i) * 256, 0, 256, 256).to_image();
        compare(
            &format!("strip 2-8 image {i}"),
            &face::strip_image(256, a, b, i),
            &part,
        );
    }
}

#[test]
fn default_eyes_match_the_package() {
    for pose in [Pose::Closed, Pose::Emotion(xsheet_core::Emotion::Love)] {
        let stored =
            read_png(&package("default").join(format!("eyes/{pose}.png")), "eyes").unwrap();
        compare(
            &format!("eyes {pose}"),
            &face::eyes_layer(256, pose),
            &stored,
        );
    }
}

#[test]
fn horsie_keyframes_match_the_package() {
    for k in Key::all() {
        let stored =
            read_png(&package("horsie").join(format!("keys/{k}.png")), "keyframe").unwrap();
        let p = psnr(&horse::keyframe(256, k), &stored);
        assert!(p >= 38.0, "horsie keyframe {k}: {p:.1} dB");
    }
}

/// The open eyes layer laid over a keyframe gives the keyframe itself: what lets the renderer
/// compose any mouth with any eyes.
#[test]
fn open_eyes_over_a_keyframe_change_nothing() {
    for k in [Key::REST, Key::new(8).unwrap()] {
        let mut img = face::keyframe(64, k);
        xsheet_avatar::raster::over(&mut img, &face::eyes_layer(64, Pose::Open));
        assert_eq!(img, face::keyframe(64, k));
    }
}
