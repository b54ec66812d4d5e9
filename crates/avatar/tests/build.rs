//! `build_avatar`: 8 images in, a whole package out.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use image::RgbaImage;
use xsheet_avatar::draw::face;
use xsheet_avatar::{build_avatar, Avatar, Pose};
use xsheet_core::Key;

fn temp(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-build-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_keys(dir: &Path, size: u32, prefix: &str) {
    for k in Key::all() {
        face::keyframe(size, k)
            .save(dir.join(format!("{prefix}{k}.png")))
            .unwrap();
    }
}

#[test]
fn builds_a_loadable_package_with_derived_eyes() {
    let (src, out) = (temp("src"), temp("out"));
    write_keys(&src, 32, "key");
    let report = build_avatar(&src, &out, "kid").unwrap();
    assert!(report.derived_eyes);
    assert_eq!(report.keyframes.len(), 8);
    assert!(report.keyframes[0].ends_with("key1.png"));
    let a = Avatar::load(&out).unwrap();
    assert_eq!((a.name(), a.size()), ("kid", (32, 32)));
    assert_eq!(report.byte_size, a.byte_size());
    for p in Pose::REQUIRED {
        assert!(a.pose(p).is_some(), "{p}");
    }
    // The strip ends are the keyframes (up to the palette).
    let s = a.strip(Key::REST, Key::new(8).unwrap(), 0);
    assert_eq!(s, a.key(Key::REST));
    std::fs::remove_dir_all(&src).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn uses_the_eyes_it_is_given() {
    let (src, out) = (temp("eyes-src"), temp("eyes-out"));
    write_keys(&src, 24, "");
    std::fs::create_dir_all(src.join("eyes")).unwrap();
    for p in Pose::REQUIRED {
        face::eyes_layer(24, p)
            .save(src.join(format!("eyes/{p}.png")))
            .unwrap();
    }
    let report = build_avatar(&src, &out, "kid").unwrap();
    assert!(!report.derived_eyes);
    let a = Avatar::load(&out).unwrap();
    assert!(a.pose(Pose::GlanceLeft).is_none());
    assert!(a.pose(Pose::Closed).unwrap().pixels().any(|p| p[3] == 255));
    // A missing required pose is named.
    std::fs::remove_file(src.join("eyes/bored.png")).unwrap();
    let e = build_avatar(&src, &out, "kid").unwrap_err().to_string();
    assert!(e.contains("eyes/bored.png"), "{e}");
    std::fs::remove_dir_all(&src).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_inputs_are_named() {
    let (src, out) = (temp("bad-src"), temp("bad-out"));
    write_keys(&src, 24, "");
    std::fs::remove_file(src.join("6.png")).unwrap();
    let e = build_avatar(&src, &out, "kid").unwrap_err().to_string();
    assert!(
        e.contains("missing keyframe 6") && e.contains("key6.png"),
        "{e}"
    );
    RgbaImage::new(20, 24).save(src.join("6.png")).unwrap();
    let e = build_avatar(&src, &out, "kid").unwrap_err().to_string();
    assert!(e.contains("6.png") && e.contains("20x24"), "{e}");
    std::fs::write(src.join("6.png"), b"\x89PNG\r\n\x1a\nbroken").unwrap();
    let e = build_avatar(&src, &out, "kid").unwrap_err().to_string();
    assert!(e.contains("6.png") && e.contains("keyframe 6"), "{e}");
    let e = build_avatar(&src.join("nope"), &out, "kid")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a folder"), "{e}");
    std::fs::remove_dir_all(&src).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}
