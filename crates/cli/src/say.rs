//! `xsheet say` and `xsheet voices`: text in, through a speech engine; speech and frames out.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use xsheet::pipeline::say::SayOptions;
use xsheet::pipeline::Synced;

use crate::visual::{self, RenderArgs};
use crate::OutputArgs;

/// `xsheet say` arguments.
#[derive(Args)]
pub struct SayArgs {
    /// What to say; emotion tags such as <love> or <happy>...</happy> are not spoken but shown.
    #[arg(value_name = "TEXT")]
    pub text: String,
    /// The speech engine: espeak, festival or piper (see `xsheet voices`).
    #[arg(long, default_value = "espeak")]
    pub engine: String,
    /// The voice (see `xsheet voices`; default: the engine's first).
    #[arg(long)]
    pub voice: Option<String>,
    /// Also write the speech to this WAV file (16 kHz mono; Piper's 22.05 kHz is resampled).
    #[arg(long, value_name = "FILE")]
    pub wav: Option<PathBuf>,
    /// Play the speech on the default audio output (or --device).
    #[arg(long)]
    pub play: bool,
    /// The output device for --play: its ALSA name or description (see `xsheet devices`).
    #[arg(long, value_name = "DEVICE")]
    pub device: Option<String>,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// Runs `xsheet say`.
pub fn say(args: SayArgs) -> Result<()> {
    let config = args.output.config()?;
    xsheet::export::exporter_for(&args.output.format)?;
    // The avatar of a render, loaded before the engine runs; its keymap draws the frames.
    let avatar = match &args.render.render {
        Some(_) => Some(visual::load_avatar(&args.render.avatar)?),
        None => None,
    };
    let mut engine = xsheet::pipeline::say::engine(&args.engine)?;
    let options = SayOptions {
        config,
        keymap: avatar.map(|a| a.keymap().clone()),
        tail: false,
    };
    let said =
        xsheet::pipeline::say::say(engine.as_mut(), &args.text, args.voice.as_deref(), &options)?;
    for w in &said.speech.warnings {
        crate::warn(w);
    }
    if said.speech.timing == xsheet::tts::Timing::Aligned {
        crate::warn(format!(
            "{} gives no phone timings: the aligner timed its speech",
            engine.name()
        ));
    }
    let wav = match &args.wav {
        Some(path) => {
            std::fs::write(path, &said.wav)
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some(path.clone())
        }
        None => None,
    };
    if let (Some(out), Some(drawn)) = (&args.render.render, &said.drawn) {
        // A video gets the speech: from --wav, or a temporary file.
        let temp = tempfile::Builder::new()
            .suffix(".wav")
            .tempfile()
            .context("cannot make a temporary WAV")?;
        let audio = match &wav {
            Some(p) => p.clone(),
            None => {
                std::fs::write(temp.path(), &said.wav).context("cannot write a temporary WAV")?;
                temp.path().to_path_buf()
            }
        };
        visual::render_to(
            drawn,
            &args.render,
            out,
            Some(audio.as_path()).filter(|_| crate::is_video(out)),
        )?;
    }
    if args.play {
        let samples: Vec<f32> = said
            .speech
            .samples
            .iter()
            .map(|&s| f32::from(s) / 32_768.0)
            .collect();
        let played = xsheet::device::play(&samples, args.device.as_deref())?;
        if played.underruns > 0 {
            crate::warn(format!(
                "playback: {} device callbacks found nothing to play",
                played.underruns
            ));
        }
    }
    if args.render.render.is_some() && args.output.output.as_os_str() == "-" {
        return Ok(());
    }
    let sound = wav.map(|p| p.display().to_string());
    let synced = Synced {
        cuts: said.cuts,
        animation: said.animation,
        warnings: Vec::new(),
    };
    crate::write_frames(&synced, &args.output, &args.output.output, sound)
}

/// Runs `xsheet voices`.
pub fn voices() -> Result<()> {
    let (voices, missing) = xsheet::tts::voices();
    println!("engine\tvoice\tlanguage\tabout");
    for v in &voices {
        println!(
            "{}\t{}\t{}\t{}",
            v.engine, v.name, v.language, v.description
        );
    }
    for m in &missing {
        crate::warn(format!("not installed: {m}"));
    }
    Ok(())
}
