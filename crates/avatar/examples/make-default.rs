//! Draws the default avatar and writes its package: `models/avatars/default/` unless a folder is
//! given. `cargo run --release -p xsheet-avatar --example make-default [-- OUT_DIR [SIZE]]`.
//! The output is the same, byte for byte, on every run.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let out = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/avatars/default")
    });
    let size = match args.next().map(|s| s.parse::<u32>()) {
        None => 256,
        Some(Ok(n)) if (16..=2048).contains(&n) => n,
        Some(_) => {
            eprintln!("make-default: SIZE must be a number from 16 to 2048");
            return ExitCode::FAILURE;
        }
    };
    // Lossless: the golden tests compare these files with fresh drawings pixel for pixel.
    let mode = xsheet_avatar::Png::Lossless;
    let result = xsheet_avatar::draw::face::avatar(size).and_then(|a| {
        let saved = a.save(&out, mode)?;
        Ok((a, saved))
    });
    match result {
        Ok((avatar, saved)) => {
            println!(
                "make-default: wrote {} files, {} bytes, to {} ({}x{}, {} bytes in memory)",
                saved.files.len(),
                saved.bytes,
                out.display(),
                avatar.size().0,
                avatar.size().1,
                avatar.byte_size()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("make-default: {e}");
            ExitCode::FAILURE
        }
    }
}
