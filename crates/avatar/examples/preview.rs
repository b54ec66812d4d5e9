//! Contact sheets of a drawn avatar, for looking at the drawing:
//! `cargo run -p xsheet-avatar --example preview -- face|horse OUT_DIR`. Writes `keys.png` (the 8
//! keyframes), `poses.png` (every eyes pose over keyframe 1), `strip-1-8.png` and `mouths.png`
//! (the 8 mouths, close up, drawn at 512).

use image::RgbaImage;
use xsheet_avatar::draw::{face, horse};
use xsheet_avatar::Pose;
use xsheet_core::Key;

fn sheet(images: &[RgbaImage], cols: u32) -> RgbaImage {
    let (w, h) = images.first().map_or((1, 1), |i| i.dimensions());
    let rows = (images.len() as u32).div_ceil(cols);
    let mut out = RgbaImage::from_pixel(w * cols, h * rows, image::Rgba([255, 255, 255, 255]));
    for (i, im) in images.iter().enumerate() {
        let (x, y) = ((i as u32 % cols) * w, (i as u32 / cols) * h);
        image::imageops::overlay(&mut out, im, i64::from(x), i64::from(y));
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "face".into());
    let dir = args.next().unwrap_or_else(|| "/tmp/preview".into());
    std::fs::create_dir_all(&dir)?;
    let horse = which == "horse";
    let key = |size, k| {
        if horse {
            horse::keyframe(size, k)
        } else {
            face::keyframe(size, k)
        }
    };
    let eyes = |size, p| {
        if horse {
            horse::eyes_layer(size, p)
        } else {
            face::eyes_layer(size, p)
        }
    };
    let keys: Vec<RgbaImage> = Key::all().map(|k| key(256, k)).collect();
    sheet(&keys, 4).save(format!("{dir}/keys.png"))?;
    if !horse {
        let (a, b) = (Key::REST, Key::new(8).ok_or("key")?);
        let strip: Vec<RgbaImage> = (0..6).map(|i| face::strip_image(256, a, b, i)).collect();
        sheet(&strip, 6).save(format!("{dir}/strip-1-8.png"))?;
    }
    let poses: Vec<RgbaImage> = Pose::all()
        .map(|p| {
            let mut base = key(256, Key::REST);
            image::imageops::overlay(&mut base, &eyes(256, p), 0, 0);
            base
        })
        .collect();
    sheet(&poses, 5).save(format!("{dir}/poses.png"))?;
    let (cx, cy) = if horse { (140, 340) } else { (150, 300) };
    let mouths: Vec<RgbaImage> = Key::all()
        .map(|k| image::imageops::crop_imm(&key(512, k), cx, cy, 232, 180).to_image())
        .collect();
    sheet(&mouths, 4).save(format!("{dir}/mouths.png"))?;
    Ok(())
}
