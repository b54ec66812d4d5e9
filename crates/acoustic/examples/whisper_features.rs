//! Whisper encoder features of WAV files on a sliding window, as the streaming probe hears
//! them (tools/train reads them to train the probe's head).
//!
//!   cargo run --release -p xsheet-whisper --example whisper_features -- \
//!       WINDOW HOP LOOKAHEAD LAYERS OUT_DIR FILE.wav...
//!
//! Writes OUT_DIR/NAME.f32: [frames][384] little-endian f32, encoder frame k centred at 0.02 k s.
//! Prints the encoder's CPU seconds per second of audio.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use xsheet_acoustic::encoder::{Encoder, StreamConfig, StreamingEncoder};
use xsheet_whisper_model::models;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 6 {
        return Err("usage: WINDOW HOP LOOKAHEAD LAYERS OUT_DIR FILE.wav...".into());
    }
    let num = |i: usize| -> Result<usize, Box<dyn std::error::Error>> {
        Ok(args[i]
            .parse::<usize>()
            .map_err(|e| format!("{}: {e}", args[i]))?)
    };
    let config = StreamConfig {
        window: num(0)?,
        hop: num(1)?,
        lookahead: num(2)?,
        layers: num(3)?,
    };
    let (path, _) = models::resolve(
        &std::env::var("XSHEET_WHISPER_MODEL").unwrap_or_else(|_| "tiny.en".into()),
    )?;
    let encoder = Encoder::load_blocks(&path, config.window, config.layers)?;
    let mut stream = StreamingEncoder::new(encoder, config)?;
    let out_dir = Path::new(&args[4]);
    std::fs::create_dir_all(out_dir)?;
    let (mut audio_s, mut cpu_s) = (0.0, 0.0);
    for file in &args[5..] {
        let audio = xsheet_decode::read_all_16k(file)?;
        let samples = &audio.samples;
        stream.reset();
        let mut feats: Vec<f32> = Vec::new();
        let started = Instant::now();
        for chunk in samples.chunks(160) {
            stream.push(chunk, |_, f| feats.extend_from_slice(f))?;
        }
        stream.finish(|_, f| feats.extend_from_slice(f))?;
        cpu_s += started.elapsed().as_secs_f64();
        audio_s += samples.len() as f64 / 16000.0;
        let name = Path::new(file).file_stem().ok_or("no file name")?;
        let mut out = std::io::BufWriter::new(std::fs::File::create(
            out_dir.join(name).with_extension("f32"),
        )?);
        for v in &feats {
            out.write_all(&v.to_le_bytes())?;
        }
    }
    println!(
        "{} files, {audio_s:.1} s of audio, encoder {:.3} s per second of audio",
        args.len() - 5,
        cpu_s / audio_s.max(1e-9)
    );
    Ok(())
}
