//! Loading avatar packages: the shipped ones, and damaged ones, which must give clear errors that
//! name the file, never a panic.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use image::RgbaImage;
use xsheet_avatar::draw::face;
use xsheet_avatar::{package_bytes, Avatar, Png, Pose};
use xsheet_core::{Key, Phone};

fn models(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/avatars")
        .join(name)
}

/// A small valid package in a fresh temporary folder.
fn small_package(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-avatar-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    face::avatar(24).unwrap().save(&dir, Png::Lossless).unwrap();
    dir
}

fn load_err(dir: &Path) -> String {
    match Avatar::load(dir) {
        Ok(_) => panic!("{} loaded, but it is damaged", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn shipped_avatars_load() {
    for name in ["default", "horsie"] {
        let a = Avatar::load(&models(name)).unwrap();
        assert_eq!(a.name(), name);
        assert_eq!(a.size(), (256, 256));
        assert!(a.pose(Pose::GlanceLeft).is_some());
        // 8 keyframes, 112 in-betweens and 13 eyes poses of 256 × 256 × 4 bytes.
        assert_eq!(a.byte_size(), 133 * 256 * 256 * 4);
        let disk = package_bytes(&models(name)).unwrap();
        assert!(disk < 1_500_000, "{name}: {disk} bytes on disk");
    }
}

#[test]
fn saved_package_loads_back_the_same() {
    let dir = small_package("roundtrip");
    let mut a = face::avatar(24).unwrap();
    a.set_phone(
        Phone::Ay,
        xsheet_core::KeySpec::Single(Key::new(5).unwrap()),
    )
    .unwrap();
    a.save(&dir, Png::Lossless).unwrap();
    let b = Avatar::load(&dir).unwrap();
    assert_eq!(
        b.keymap().spec(Phone::Ay),
        xsheet_core::KeySpec::Single(Key::new(5).unwrap())
    );
    for k in Key::all() {
        assert_eq!(a.key(k), b.key(k));
    }
    let (lo, hi) = (Key::new(3).unwrap(), Key::new(7).unwrap());
    for i in 0..6 {
        assert_eq!(a.strip(lo, hi, i), b.strip(lo, hi, i));
        assert_eq!(
            a.strip(hi, lo, i),
            b.strip(lo, hi, i),
            "either order names one strip"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_keyframe_is_named() {
    let dir = small_package("missing");
    std::fs::remove_file(dir.join("keys/3.png")).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("keys/3.png") && e.contains("keyframe 3"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_eyes_pose_and_manifest_are_named() {
    let dir = small_package("eyes");
    std::fs::remove_file(dir.join("eyes/love.png")).unwrap();
    let e = load_err(&dir);
    assert!(
        e.contains("eyes/love.png") && e.contains("eyes pose love"),
        "{e}"
    );
    // The glances are optional.
    let dir2 = small_package("glance");
    std::fs::remove_file(dir2.join("eyes/glance-left.png")).unwrap();
    assert!(Avatar::load(&dir2)
        .unwrap()
        .pose(Pose::GlanceLeft)
        .is_none());
    std::fs::remove_file(dir2.join("avatar.toml")).unwrap();
    let e = load_err(&dir2);
    assert!(
        e.contains("avatar.toml") && e.contains("no avatar manifest"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&dir2).unwrap();
}

#[test]
fn wrong_sizes_are_named() {
    let dir = small_package("size");
    RgbaImage::new(23, 24).save(dir.join("keys/5.png")).unwrap();
    let e = load_err(&dir);
    assert!(
        e.contains("keys/5.png") && e.contains("23x24") && e.contains("24x24"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    let dir = small_package("stripsize");
    RgbaImage::new(24 * 5, 24)
        .save(dir.join("strips/2-6.png"))
        .unwrap();
    let e = load_err(&dir);
    assert!(
        e.contains("strips/2-6.png") && e.contains("6 frames"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corrupt_pngs_are_named() {
    let dir = small_package("corrupt");
    std::fs::write(dir.join("strips/4-8.png"), b"this is not a picture").unwrap();
    let e = load_err(&dir);
    assert!(
        e.contains("strips/4-8.png") && e.contains("not a PNG"),
        "{e}"
    );
    // A real PNG cut short.
    let bytes = std::fs::read(dir.join("keys/2.png")).unwrap();
    std::fs::write(dir.join("strips/4-8.png"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(dir.join("keys/2.png"), &bytes[..bytes.len() / 2]).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("keys/2.png") && e.contains("damaged"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reversed_strip_is_caught() {
    let dir = small_package("reversed");
    let path = dir.join("strips/1-8.png");
    let strip = image::open(&path).unwrap().to_rgba8();
    let frames = xsheet_avatar::raster::split_strip(&strip, 6);
    let reversed: Vec<RgbaImage> = frames.into_iter().rev().collect();
    xsheet_avatar::raster::join_strip(&reversed)
        .save(&path)
        .unwrap();
    let e = load_err(&dir);
    assert!(
        e.contains("strips/1-8.png") && e.contains("backwards"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn with_manifest_tail(tag: &str, tail: &str) -> (PathBuf, String) {
    let dir = small_package(tag);
    let path = dir.join("avatar.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str(tail);
    std::fs::write(&path, text).unwrap();
    let e = load_err(&dir);
    (dir, e)
}

#[test]
fn paths_escaping_the_package_are_refused() {
    let (dir, e) = with_manifest_tail("escape", "\n[keys]\n1 = \"../x.png\"\n");
    assert!(
        e.contains("avatar.toml:") && e.contains("escapes the package folder"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("absolute", "\n[eyes]\nopen = \"/etc/passwd\"\n");
    assert!(e.contains("absolute path"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("deep", "\n[strips]\n\"1-2\" = \"strips/../../../x.png\"\n");
    assert!(e.contains("escapes"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn symlinks_out_of_the_package_are_refused() {
    let dir = small_package("symlink");
    let outside = std::env::temp_dir().join(format!("xsheet-outside-{}.png", std::process::id()));
    std::fs::copy(dir.join("keys/4.png"), &outside).unwrap();
    std::fs::remove_file(dir.join("keys/4.png")).unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("keys/4.png")).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("symbolic link"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_file(outside).unwrap();
}

#[test]
fn bad_manifests_name_the_line() {
    let (dir, e) = with_manifest_tail("phone", "\n[phones]\naa = \"9\"\n");
    assert!(
        e.contains("avatar.toml:") && e.contains("[phones] aa"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("phone2", "\n[phones]\nqq = \"3\"\n");
    assert!(e.contains("'qq' is not an ARPAbet phone"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("pause", "\n[phones]\npau = \"3\"\n");
    assert!(e.contains("pau must map to keyframe 1"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("toml", "\nthis is = not toml =\n");
    assert!(e.contains("avatar.toml:"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let (dir, e) = with_manifest_tail("pose", "\n[eyes]\nhappy = \"eyes/open.png\"\n");
    assert!(e.contains("'happy' is not an eyes pose"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
