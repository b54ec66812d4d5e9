//! Prints the words Whisper hears in WAV files, packed into shared windows:
//! `cargo run --release -p xsheet-whisper --example hear -- a.wav b.wav ...`

use xsheet_core::{Transcriber, Utterance};
use xsheet_whisper::{Whisper, WhisperOptions, Window};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut options = WhisperOptions::default();
    if args.first().is_some_and(|a| a == "--window") && args.len() > 1 {
        options.window = match args[1].as_str() {
            "pack" => Window::Pack,
            "full" => Window::Full,
            _ => Window::Fit,
        };
        args.drain(..2);
    }
    let paths = args;
    let mut clips = Vec::new();
    for p in &paths {
        clips.push(xsheet_decode::read_all_16k(p)?.quantized());
    }
    let mut whisper = Whisper::new(options)?;
    let refs: Vec<Utterance<'_>> = clips
        .iter()
        .map(|c| Utterance {
            samples: c,
            joined: false,
        })
        .collect();
    let started = std::time::Instant::now();
    let heard = whisper.transcribe(&refs)?;
    eprintln!("{:.2} s", started.elapsed().as_secs_f64());
    for (p, words) in paths.iter().zip(heard) {
        let text: Vec<String> = words
            .iter()
            .map(|w| format!("{}({:.2})", w.word, w.confidence.unwrap_or(0.0)))
            .collect();
        println!("{p}: {}", text.join(" "));
    }
    Ok(())
}
