//! Draws Horsie's 8 keyframes and eyes poses (`src/draw/horse.rs`) into a source folder, then
//! builds the package from them with `build_avatar`, whose optical-flow morph makes the strips:
//! `cargo run --release -p xsheet-avatar --example make-horsie [-- OUT_DIR [SOURCE_DIR]]`.
//! Defaults: `models/avatars/horsie/`, and `target/horsie-src/` for the drawings. The output is
//! the same, byte for byte, on every run.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use xsheet_avatar::draw::horse;
use xsheet_avatar::{build_avatar_with, BuildOptions, Png, Pose};
use xsheet_core::{Error, Key};

const SIZE: u32 = 256;

fn run(out: &Path, src: &Path) -> Result<(), Error> {
    let eyes = src.join("eyes");
    std::fs::create_dir_all(&eyes)?;
    for k in Key::all() {
        xsheet_avatar::raster::write_png(
            &src.join(format!("{k}.png")),
            &horse::keyframe(SIZE, k),
            Png::Lossless,
        )?;
    }
    for p in Pose::all() {
        xsheet_avatar::raster::write_png(
            &eyes.join(format!("{}.png", p.name())),
            &horse::eyes_layer(SIZE, p),
            Png::Lossless,
        )?;
    }
    let options = BuildOptions {
        description: Some(
            "Horsie the Horse: 8 keyframes drawn by crates/avatar/src/draw/horse.rs, strips morphed by build_avatar"
                .into(),
        ),
        ..BuildOptions::default()
    };
    let report = build_avatar_with(src, out, "horsie", &options, &mut |done, total| {
        eprint!("\rmake-horsie: morphing strip {done}/{total}");
    })?;
    eprintln!();
    println!(
        "make-horsie: wrote {} files, {} bytes, to {} ({} bytes in memory; eyes {})",
        report.saved.files.len(),
        report.saved.bytes,
        out.display(),
        report.byte_size,
        if report.derived_eyes {
            "derived"
        } else {
            "drawn"
        }
    );
    Ok(())
}

fn main() -> ExitCode {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("models/avatars/horsie"));
    let src = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/horsie-src"));
    match run(&out, &src) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("make-horsie: {e}");
            ExitCode::FAILURE
        }
    }
}
