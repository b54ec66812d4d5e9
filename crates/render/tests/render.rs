//! End-to-end renders of a fixture with the shipped default avatar.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use xsheet_avatar::Avatar;
use xsheet_core::{Animation, Image};
use xsheet_render::{frames_from_json_str, render, Drawer, RenderOptions, RenderTarget};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn avatar() -> &'static Avatar {
    static AVATAR: OnceLock<Avatar> = OnceLock::new();
    AVATAR.get_or_init(|| Avatar::load(&root().join("models/avatars/default")).unwrap())
}

/// "I love you": Festival's timings, through the rules with the default settings.
fn love() -> Animation {
    let read = xsheet_cuts::read_file(
        &root().join("fixtures/love.segs"),
        None,
        &Default::default(),
    )
    .unwrap();
    xsheet_rules::animate(&read.cuts, &xsheet_rules::Config::default()).unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-render-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn png_sequence_has_every_frame_and_the_keyframes() {
    let animation = love();
    // The cuts end at 0.97 s: round(0.97 × 30) frames.
    assert_eq!(animation.frames.len(), 29);
    let dir = temp("love-frames");
    let mut calls = 0;
    render(
        &animation,
        avatar(),
        &RenderTarget::PngDir(dir.clone()),
        &RenderOptions::default(),
        &mut |done, total| {
            calls += 1;
            assert_eq!(total, 29);
            assert_eq!(done, calls);
        },
    )
    .unwrap();
    let files = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(files, 29);
    let drawer = Drawer::new(avatar(), animation.fps, Default::default());
    let mut keys_checked = 0;
    let mut strips_checked = 0;
    for f in &animation.frames {
        let png = image::open(dir.join(format!("frame_{:06}.png", f.index)))
            .unwrap()
            .to_rgba8();
        let plain =
            f.eyes == xsheet_core::Eyes::Open && f.emotion.is_none() && drawer.idle_at(f).is_none();
        if !plain {
            continue;
        }
        match f.image() {
            Image::Key(k) if f.offset == 0 => {
                assert!(
                    png == *avatar().key(k),
                    "frame {} is not keyframe {k}",
                    f.index
                );
                keys_checked += 1;
            }
            image @ Image::Strip { .. } => {
                assert!(
                    png == *avatar().image(image),
                    "frame {}: {image:?}",
                    f.index
                );
                strips_checked += 1;
            }
            _ => {}
        }
    }
    assert!(
        keys_checked >= 3 && strips_checked >= 3,
        "{keys_checked} keys, {strips_checked} strips"
    );
    // A blink frame shows the closed eyes, not the keyframe.
    if let Some(f) = animation
        .frames
        .iter()
        .find(|f| f.eyes == xsheet_core::Eyes::Blink)
    {
        let png = image::open(dir.join(format!("frame_{:06}.png", f.index)))
            .unwrap()
            .to_rgba8();
        assert!(png != *avatar().image(f.image()));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_export_reads_back() {
    let animation = love();
    let mut out = Vec::new();
    use xsheet_export::Exporter;
    xsheet_export::JsonExporter
        .write(&animation, &Default::default(), &mut out)
        .unwrap();
    let back = frames_from_json_str(std::str::from_utf8(&out).unwrap()).unwrap();
    assert_eq!(back.frames, animation.frames);
    assert_eq!(back.phones, animation.phones);
    assert_eq!(back.fps, animation.fps);
    let e = frames_from_json_str("{\"version\": 2, \"fps\": 30, \"duration\": 1, \"frames\": []}")
        .unwrap_err();
    assert!(e.to_string().contains("version 2"), "{e}");
    let e = xsheet_render::frames_from_json(Path::new("no/such/file.json")).unwrap_err();
    assert!(e.to_string().contains("no/such/file.json"), "{e}");
}

#[test]
fn sheet_gif_and_apng_hold_every_frame() {
    let animation = love();
    let none = &mut |_: usize, _: usize| {};
    let sheet = temp("love.png");
    render(
        &animation,
        avatar(),
        &RenderTarget::from_path(&sheet, None).unwrap(),
        &RenderOptions::default(),
        none,
    )
    .unwrap();
    let img = image::open(&sheet).unwrap();
    assert_eq!((img.width(), img.height()), (10 * 256, 3 * 256));

    let gif = temp("love.gif");
    render(
        &animation,
        avatar(),
        &RenderTarget::Gif(gif.clone()),
        &RenderOptions::default(),
        none,
    )
    .unwrap();
    use image::AnimationDecoder;
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let frames = decoder.into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 29);
    let cs: u32 = frames
        .iter()
        .map(|f| {
            let (n, d) = f.delay().numer_denom_ms();
            n / d
        })
        .sum();
    assert_eq!(cs, 970, "29 frames at 30 fps in hundredths, in ms");

    let apng = temp("love.apng");
    render(
        &animation,
        avatar(),
        &RenderTarget::Apng(apng.clone()),
        &RenderOptions::default(),
        none,
    )
    .unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&apng).unwrap()))
        .read_info()
        .unwrap();
    let actl = reader.info().animation_control.unwrap();
    assert_eq!(actl.num_frames, 29);
    // No temporary files are left behind.
    let left: Vec<_> = std::fs::read_dir(sheet.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(left.is_empty());
}

fn have(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn probe(path: &Path, entries: &str) -> String {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-show_entries", entries, "-of", "csv=p=0"])
        .arg(path)
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn mp4_plays_with_its_audio_in_sync() {
    if !have("ffmpeg") || !have("ffprobe") {
        eprintln!("skipped: ffmpeg or ffprobe is not installed (apt-get install ffmpeg)");
        return;
    }
    let animation = love();
    let audio = root().join("fixtures/love.wav");
    let out = temp("love.mp4");
    let target = RenderTarget::from_path(&out, Some(&audio)).unwrap();
    render(
        &animation,
        avatar(),
        &target,
        &RenderOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    let streams = probe(&out, "stream=codec_type,duration");
    let mut video = None;
    let mut sound = None;
    for line in streams.lines() {
        let mut parts = line.split(',');
        let kind = parts.next().unwrap_or("");
        let d: f64 = parts.next().unwrap_or("0").parse().unwrap_or(0.0);
        match kind {
            "video" => video = Some(d),
            "audio" => sound = Some(d),
            _ => {}
        }
    }
    let (v, a) = (
        video.expect("a video stream"),
        sound.expect("an audio stream"),
    );
    // The audio is 0.975 s, 29 frames are 0.967 s: the video holds its last frame to the end of
    // the audio.
    let expected = 0.9750625f64;
    let frame = 1.0 / animation.fps;
    assert!(
        (v - expected).abs() <= frame,
        "video {v} s, expected {expected} s"
    );
    assert!(
        (a - expected).abs() <= frame,
        "audio {a} s, expected {expected} s"
    );
    let size = probe(&out, "stream=width,height");
    assert!(size.lines().any(|l| l == "256,256"), "{size}");
}

#[test]
fn missing_ffmpeg_is_a_clear_error() {
    let animation = love();
    let options = RenderOptions {
        ffmpeg: "/no/such/ffmpeg".into(),
        ..RenderOptions::default()
    };
    let out = temp("never.mp4");
    let e = render(
        &animation,
        avatar(),
        &RenderTarget::Video {
            path: out.clone(),
            audio: None,
        },
        &options,
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("never.mp4") && e.to_string().contains("install ffmpeg"),
        "{e}"
    );
    assert!(!out.exists());
}
