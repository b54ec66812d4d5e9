//! `xsheet`: keyframe lip-sync from phoneme cuts to frames.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

use xsheet::cuts::{self, ReadOptions};
use xsheet::export::{self, ExportOptions};
use xsheet::pipeline::Synced;
use xsheet::rules::{Config, Rounding, Rules};
use xsheet::{Alphabet, Cuts};

mod audio;
mod chat;
mod live;
mod models;
mod say;
mod visual;
use audio::{EvalArgs, ProgressMode, SourceArgs};
use visual::{AvatarCommand, RenderArgs, RenderCommand};

const AFTER_HELP: &str = "\
Cut formats read (detected from the extension, else from the content; or give --cut-format):
  textgrid (.TextGrid), timit (.phn .wrd), htk (.lab), festival (.segs, end-time lists),
  mbrola (.pho), sphinx (pocketsphinx -time yes), json (ours), tsv (start end phone)

Output formats (--format):
  json, xsheet, tsv, rhubarb-tsv, rhubarb-json, rhubarb-xml, dat

Rules (--rules): all, simple (the thesis's chapter 6), none, or a comma list of
  diphthongs, steal, accent, allophones, pauses, blinks, emotions, each optionally
  with a leading '-' to switch it off: --rules all,-steal";

#[derive(Parser)]
#[command(
    name = "xsheet",
    version,
    about = "Keyframe lip-sync: phoneme cuts in, mouth animation frames out",
    long_about = "Keyframe lip-sync after Pechter (2004): phoneme cuts (from a forced aligner, a \
                  recognizer, a TTS engine or a file) in; frames of an 8-keyframe mouth \
                  animation, with blinks and emotions, out, at any fps.",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the rules over phoneme cuts and write the frames.
    #[command(after_help = AFTER_HELP)]
    Animate(AnimateArgs),
    /// Find the phoneme cuts of a recording (with a transcript: forced alignment; without:
    /// recognition), or convert cuts from one format to another (--convert).
    #[command(after_help = AFTER_HELP)]
    Cuts(CutsArgs),
    /// The main job: a recording in, its mouth animation out (cuts, then rules, then export).
    #[command(after_help = AFTER_HELP)]
    Sync(SyncArgs),
    /// Score alignment and recognition against hand-labelled speech.
    Eval(EvalArgs),
    /// Draw frames (from the JSON export) with an avatar: PNGs, a sprite sheet, GIF, APNG or video.
    Render(RenderCommand),
    /// Build or check avatar packages.
    #[command(subcommand)]
    Avatar(AvatarCommand),
    /// List the audio input devices (ALSA through cpal) with their rates and formats.
    Devices,
    /// Lip-sync a live voice at a fixed delay: one JSON line per frame on standard output.
    Live(live::LiveArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// List the installed recogniser models, or install one (`xsheet models install`).
    Models(models::ModelsArgs),
    /// Say text with a speech engine (emotion tags allowed): its frames, as sync writes them,
    /// and the speech (--wav, --play, --render).
    Say(say::SayArgs),
    /// List the speech engines' installed voices.
    Voices,
    /// A chat in the browser: rooms where every message is spoken and lip-synced on the
    /// speaker's avatar (loopback unless --allow-remote).
    Chat(chat::ChatArgs),
    /// Rhubarb Lip Sync 1.14's command line (`xsheet rhubarb --help`); also what this binary
    /// does when it is called `rhubarb`.
    #[command(disable_help_flag = true)]
    Rhubarb {
        /// Rhubarb's options and input file.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<std::ffi::OsString>,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Stream a corpus at real-time pace for each delay D: latency, agreement with offline,
    /// keyframe accuracy, CPU, overruns.
    Latency(live::BenchLatencyArgs),
}

/// How cut files are read.
#[derive(Args, Clone)]
struct ReadArgs {
    /// The cut file's format, when neither its extension nor its content tells.
    #[arg(long, value_name = "FORMAT")]
    cut_format: Option<String>,
    /// The alphabet of the labels: arpabet, timit, ipa, xsampa, espeak (default: detected).
    #[arg(long, value_name = "NAME")]
    alphabet: Option<String>,
    /// Map unknown phone labels (to another alphabet's reading, else pau) with a warning,
    /// instead of stopping.
    #[arg(long)]
    lenient: bool,
    /// TextGrid: the phone tier's name.
    #[arg(long, value_name = "NAME")]
    tier: Option<String>,
    /// TextGrid: the word tier's name.
    #[arg(long, value_name = "NAME")]
    word_tier: Option<String>,
    /// TIMIT files in samples: the sample rate.
    #[arg(long, value_name = "HZ")]
    sample_rate: Option<f64>,
}

impl ReadArgs {
    fn options(&self) -> Result<ReadOptions> {
        let alphabet = self
            .alphabet
            .as_deref()
            .map(str::parse::<Alphabet>)
            .transpose()?;
        Ok(ReadOptions {
            map: xsheet::core::MapOptions {
                alphabet,
                lenient: self.lenient,
            },
            tier: self.tier.clone(),
            word_tier: self.word_tier.clone(),
            sample_rate: self.sample_rate,
        })
    }
}

#[derive(Args)]
struct AnimateArgs {
    /// The phoneme cuts.
    #[arg(long, value_name = "FILE")]
    cuts: PathBuf,
    /// Word timings, when the cut file has none (any cut format; a TIMIT .wrd, a Festival word
    /// file, a TextGrid word tier...).
    #[arg(long, value_name = "FILE")]
    words: Option<PathBuf>,
    /// The transcript, with emotion tags such as <love> or <question> on words or at sentence
    /// ends. Its words are matched, in order, to the timed words.
    #[arg(long, value_name = "FILE")]
    text: Option<PathBuf>,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    read: ReadArgs,
}

/// What the rules do and what is written.
#[derive(Args, Clone)]
struct OutputArgs {
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// cumulative (drift-free, the default) or thesis (per-phone rounding, as Table 5.1).
    #[arg(long, default_value = "cumulative")]
    rounding: String,
    /// Which rules run: all, simple, none, or a list such as all,-steal.
    #[arg(long, default_value = "all")]
    rules: String,
    /// Output format: json, xsheet, tsv, rhubarb-tsv, rhubarb-json, rhubarb-xml, dat.
    #[arg(long, default_value = "json")]
    format: String,
    /// Moho .dat: Preston Blair shape names instead of keyframe numbers.
    #[arg(long)]
    preston_blair: bool,
    /// Rhubarb JSON/XML: the sound file named in the metadata.
    #[arg(long, value_name = "FILE")]
    sound_file: Option<String>,
    /// Where to write; - for standard output.
    #[arg(short, long, value_name = "FILE", default_value = "-")]
    output: PathBuf,
}

#[derive(Args)]
struct CutsArgs {
    /// WAV recordings (any rate, depth or channel count) to find the cuts of; several go
    /// through one run (give --out-dir).
    #[arg(
        value_name = "AUDIO",
        required_unless_present = "convert",
        conflicts_with = "convert"
    )]
    audio: Vec<PathBuf>,
    /// With several recordings: write DIR/NAME.EXT for each NAME.wav (EXT the format's usual
    /// extension: tsv, json, TextGrid...).
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// A cut file to convert instead.
    #[arg(long, value_name = "FILE")]
    convert: Option<PathBuf>,
    /// Word timings to add, when the cut file has none.
    #[arg(long, value_name = "FILE")]
    words: Option<PathBuf>,
    /// The format to write: tsv, json, textgrid, timit, htk, festival, mbrola, sphinx.
    #[arg(long, default_value = "tsv")]
    format: String,
    /// Where to write; - for standard output.
    #[arg(short, long, value_name = "FILE", default_value = "-")]
    output: PathBuf,
    #[command(flatten)]
    read: ReadArgs,
    #[command(flatten)]
    source: SourceArgs,
    /// Progress on long files: auto (a bar on a terminal), bar, json (lines on stderr), none.
    #[arg(long, value_enum, default_value = "auto")]
    progress: ProgressMode,
}

#[derive(Args)]
struct SyncArgs {
    /// The WAV recordings; several go through one run (give --out-dir).
    #[arg(value_name = "AUDIO", required = true)]
    audio: Vec<PathBuf>,
    /// With several recordings: write DIR/NAME.EXT for each NAME.wav (EXT the format's usual
    /// extension: json, tsv, xml, dat...).
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    #[command(flatten)]
    source: SourceArgs,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    render: RenderArgs,
    /// Progress on long files: auto (a bar on a terminal), bar, json (lines on stderr), none.
    #[arg(long, value_enum, default_value = "auto")]
    progress: ProgressMode,
}

fn main() -> ExitCode {
    // Called `rhubarb` (a link or a copy), this is Rhubarb's command line.
    let mut argv = std::env::args_os();
    let argv0 = argv.next().unwrap_or_default();
    if Path::new(&argv0)
        .file_stem()
        .is_some_and(|s| s == "rhubarb")
    {
        return ExitCode::from(xsheet::rhubarb::cli::main(argv0, argv.collect()));
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Animate(args) => animate(args),
        Command::Cuts(args) => cuts(args),
        Command::Sync(args) => sync(args),
        Command::Eval(args) => audio::eval(args),
        Command::Render(args) => visual::render_command(args),
        Command::Avatar(cmd) => visual::avatar_command(cmd),
        Command::Devices => devices(),
        Command::Live(args) => live::live(args),
        Command::Bench(BenchCommand::Latency(args)) => live::bench_latency(args),
        Command::Models(args) => models::models(args),
        Command::Say(args) => say::say(args),
        Command::Voices => say::voices(),
        Command::Chat(args) => chat::chat(args),
        Command::Rhubarb { args } => {
            return ExitCode::from(xsheet::rhubarb::cli::main("xsheet rhubarb".into(), args))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed pipe (xsheet ... | head) is not an error worth a message.
            if e.downcast_ref::<io::Error>()
                .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            // Each cause once: an error that prints its cause is not followed by it again.
            eprintln!("xsheet: error: {}", xsheet::core::Error::report(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

fn devices() -> Result<()> {
    let devices = xsheet::device::list_devices()?;
    if devices.is_empty() {
        println!("no audio input devices");
    }
    for d in devices {
        println!("{d}");
    }
    Ok(())
}

pub(crate) fn warn(message: impl std::fmt::Display) {
    eprintln!("xsheet: warning: {message}");
}

/// Reads cuts, and words from a separate file where given.
fn read_cuts(path: &Path, words: Option<&Path>, read: &ReadArgs) -> Result<Cuts> {
    let result = cuts::read_file(path, read.cut_format.as_deref(), &read.options()?)?;
    for w in &result.warnings {
        warn(format!("{}: {w}", path.display()));
    }
    let mut cuts = result.cuts;
    if let Some(words) = words {
        cuts.words = cuts::read_words_file(words, None)?;
    }
    Ok(cuts)
}

fn animate(args: AnimateArgs) -> Result<()> {
    // Check the settings before reading anything.
    args.output.config()?;
    export::exporter_for(&args.output.format)?;
    let mut cuts = read_cuts(&args.cuts, args.words.as_deref(), &args.read)?;
    if let Some(text) = &args.text {
        let transcript = std::fs::read_to_string(text)
            .with_context(|| format!("cannot read the transcript {}", text.display()))?;
        if cuts.words.is_empty() {
            bail!(
                "{}: the transcript's tags need word timings: give --words FILE, or cuts that carry words",
                text.display()
            );
        }
        let warnings = cuts::transcript::apply_transcript(&mut cuts.words, &transcript)
            .map_err(|e| e.in_file(text))?;
        for w in warnings {
            warn(format!("{}: {w}", text.display()));
        }
    }
    let synced = Synced::from_cuts(cuts, &args.output.config()?)?;
    write_frames(&synced, &args.output, &args.output.output, None)
}

fn sync(args: SyncArgs) -> Result<()> {
    // Check the output settings before the slow part.
    let config = args.output.config()?;
    export::exporter_for(&args.output.format)?;
    let avatar = match &args.render.render {
        Some(_) => Some(visual::load_avatar(&args.render.avatar)?),
        None => None,
    };
    if args.audio.len() > 1 || args.out_dir.is_some() {
        if args.render.render.is_some() {
            bail!("--render takes one recording; several were given");
        }
        let ext = export::extension_for(&args.output.format);
        distinct_outputs(&args.audio, ext)?;
        let dir = out_dir(args.out_dir.as_deref(), args.audio.len())?;
        return audio::sync_many(&args.audio, &args.source, config, |path, synced| {
            let target = dir.join(output_name(path, ext)?);
            write_frames(
                &synced,
                &args.output,
                &target,
                Some(path.display().to_string()),
            )
        });
    }
    let audio = &args.audio[0];
    let synced = audio::sync_one(audio, &args.source, config.clone(), args.progress)?;
    if let (Some(out), Some(avatar)) = (&args.render.render, &avatar) {
        let drawn = Synced::from_cuts(
            synced.cuts.clone(),
            &config.with_keymap(avatar.keymap().clone()),
        )?;
        visual::render_to(
            &drawn.animation,
            &args.render,
            out,
            Some(audio).filter(|_| is_video(out)).map(|p| p.as_path()),
        )?;
        // The frames file too, when -o names one.
        if args.output.output.as_os_str() == "-" {
            return Ok(());
        }
    }
    write_frames(
        &synced,
        &args.output,
        &args.output.output,
        Some(audio.display().to_string()),
    )
}

fn is_video(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        matches!(
            e.to_ascii_lowercase().as_str(),
            "mp4" | "mkv" | "mov" | "webm"
        )
    })
}

impl OutputArgs {
    fn config(&self) -> Result<Config> {
        let config = Config {
            fps: self.fps,
            rounding: self.rounding.parse::<Rounding>()?,
            rules: self.rules.parse::<Rules>()?,
            ..Config::default()
        };
        config.validate()?;
        Ok(config)
    }
}

/// Writes the frames in the format `out` asks for, to `path` (`-`: standard output).
fn write_frames(
    synced: &Synced,
    out: &OutputArgs,
    path: &Path,
    sound_file: Option<String>,
) -> Result<()> {
    let options = ExportOptions {
        preston_blair: out.preston_blair,
        sound_file: out.sound_file.clone().or(sound_file),
    };
    write_output(path, |w| {
        synced.write(&out.format, &options, w).map_err(Into::into)
    })
}

fn cuts(args: CutsArgs) -> Result<()> {
    let writer = cuts::writer_for(&args.format)?;
    if args.audio.len() > 1 || args.out_dir.is_some() {
        if args.words.is_some() {
            bail!("--words is for one recording; several were given");
        }
        let ext = cuts::extension_for(&args.format);
        distinct_outputs(&args.audio, ext)?;
        let dir = out_dir(args.out_dir.as_deref(), args.audio.len())?;
        return audio::sync_many(
            &args.audio,
            &args.source,
            Config::default(),
            |path, found| {
                let target = dir.join(output_name(path, ext)?);
                write_output(&target, |out| {
                    writer.write(&found.cuts, out).map_err(Into::into)
                })
            },
        );
    }
    let found = match (args.audio.first(), &args.convert) {
        (Some(audio), _) => {
            let mut found =
                audio::sync_one(audio, &args.source, Config::default(), args.progress)?.cuts;
            if let Some(words) = &args.words {
                found.words = cuts::read_words_file(words, None)?;
            }
            found
        }
        (None, Some(file)) => read_cuts(file, args.words.as_deref(), &args.read)?,
        (None, None) => {
            bail!("give a recording (xsheet cuts AUDIO) or a cut file (--convert FILE)")
        }
    };
    write_output(&args.output, |out| {
        writer.write(&found, out).map_err(Into::into)
    })
}

/// The folder several outputs go to (made if missing).
fn out_dir(dir: Option<&Path>, files: usize) -> Result<PathBuf> {
    let Some(dir) = dir else {
        bail!("{files} recordings were given: say where their outputs go with --out-dir DIR");
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot make {}", dir.display()))?;
    Ok(dir.to_path_buf())
}

/// Two recordings with the same name (a/x.wav, b/x.wav) would write the same output, the
/// second over the first: refused before anything runs.
fn distinct_outputs(audio: &[PathBuf], ext: &str) -> Result<()> {
    let mut seen = std::collections::HashMap::new();
    for path in audio {
        let name = output_name(path, ext)?;
        if let Some(first) = seen.insert(name.clone(), path) {
            bail!(
                "{} and {} would both be written as {}: give recordings with different names",
                first.display(),
                path.display(),
                name.display()
            );
        }
    }
    Ok(())
}

/// `NAME.EXT` for the recording `NAME.wav`.
fn output_name(audio: &Path, ext: &str) -> Result<PathBuf> {
    let stem = audio
        .file_stem()
        .with_context(|| format!("{} has no file name", audio.display()))?;
    let mut name = stem.to_os_string();
    name.push(".");
    name.push(ext);
    Ok(PathBuf::from(name))
}

/// Writes to a file (through a temporary file renamed into place, so that a failed run leaves
/// no half-written output: `xsheet::core::fs::write_atomic`) or to standard output.
fn write_output(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    if path.as_os_str() == "-" {
        let stdout = io::stdout();
        let mut out = BufWriter::new(stdout.lock());
        write(&mut out)?;
        out.flush()?;
        return Ok(());
    }
    xsheet::core::fs::write_atomic(path, |w| write(w).map_err(io::Error::other))?;
    Ok(())
}
