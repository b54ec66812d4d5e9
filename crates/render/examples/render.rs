//! Renders a cut file with an avatar, the whole path from cuts to pictures (the lead's CLI will
//! do the same): `cargo run --release -p xsheet-render --example render -- CUTS AVATAR_DIR OUT
//! [--words FILE] [--text FILE] [--audio WAV] [--no-idle]`. OUT's extension picks the output
//! (see `RenderTarget::from_path`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use xsheet_core::Error;
use xsheet_render::{render, RenderOptions, RenderTarget};

fn run(args: &[String]) -> Result<(), Error> {
    let mut pos = Vec::new();
    let (mut words, mut text, mut audio, mut idle) = (None, None, None, true);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--words" => words = it.next().map(PathBuf::from),
            "--text" => text = it.next().map(PathBuf::from),
            "--audio" => audio = it.next().map(PathBuf::from),
            "--no-idle" => idle = false,
            _ => pos.push(PathBuf::from(a)),
        }
    }
    let [cuts, avatar, out] = &pos[..] else {
        return Err(Error::Config(
            "usage: render CUTS AVATAR_DIR OUT [--words FILE] [--text FILE] [--audio WAV] [--no-idle]".into(),
        ));
    };
    let mut read = xsheet_cuts::read_file(cuts, None, &Default::default())?;
    if let Some(w) = &words {
        read.cuts.words = xsheet_cuts::read_words_file(w, None)?;
    }
    if let Some(t) = &text {
        let transcript = std::fs::read_to_string(t).map_err(|e| Error::from(e).in_file(t))?;
        xsheet_cuts::transcript::apply_transcript(&mut read.cuts.words, &transcript)
            .map_err(|e| e.in_file(t))?;
    }
    let animation = xsheet_rules::animate(&read.cuts, &xsheet_rules::Config::default())?;
    let avatar = xsheet_avatar::Avatar::load(avatar)?;
    let target = RenderTarget::from_path(out, audio.as_deref().map(Path::new))?;
    let mut options = RenderOptions::default();
    options.draw.idle = idle;
    render(
        &animation,
        &avatar,
        &target,
        &options,
        &mut |done, total| {
            eprint!("\rrender: frame {done}/{total}");
        },
    )?;
    eprintln!();
    println!(
        "render: {} frames to {}",
        animation.frames.len(),
        out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("render: {e}");
            ExitCode::FAILURE
        }
    }
}
