//! `xsheet cuts AUDIO`, `xsheet sync AUDIO` and `xsheet eval`: speech in.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};

use xsheet::pipeline::eval::Conditions;
use xsheet::pipeline::{EarsOptions, Job, Progress, SyncOptions, Synced, Syncer};
use xsheet::rules::Config;
use xsheet::whisper::Window;

/// Where phoneme cuts come from.
#[derive(Args, Clone)]
pub struct SourceArgs {
    /// The transcript, as a file (emotion tags such as <love> allowed): forced alignment.
    #[arg(long, value_name = "FILE", conflicts_with = "transcript")]
    pub text: Option<PathBuf>,
    /// The transcript, given on the command line.
    #[arg(long, value_name = "TEXT")]
    pub transcript: Option<String>,
    #[command(flatten)]
    pub ears: EarsArgs,
    /// A transcript that does not fit its audio is an error, not a warning.
    #[arg(long)]
    pub strict: bool,
    /// Instead of PocketSphinx, run this program and read the cuts it prints, e.g.
    /// "my-aligner {audio} {text}" ({audio} is the WAV's path, {text} the transcript).
    #[arg(long, value_name = "COMMAND")]
    pub external: Option<String>,
    /// The format the external program prints (default: detected).
    #[arg(long, value_name = "FORMAT")]
    pub external_format: Option<String>,
}

/// Which recogniser hears speech, and how.
#[derive(Args, Clone)]
pub struct EarsArgs {
    /// Without a transcript: auto (Whisper when its model is installed, else words; the
    /// default), whisper (Whisper's words, aligned), words (PocketSphinx's word decoder, then
    /// phone alignment), allphone (or phones: allphone decoding, less accurate), or acoustic /
    /// acoustic:NAME
    /// (the streaming acoustic model of models/acoustic/ over the whole file; decoder settings
    /// may follow: acoustic:NAME,lag=6,min=3,penalty=4,scale=1).
    #[arg(long, default_value = "auto")]
    pub recognizer: String,
    /// The Whisper model: tiny.en (default), base, or a path to a ggml file.
    #[arg(long, value_name = "NAME")]
    pub model: Option<String>,
    /// Threads for Whisper.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// How clips meet Whisper's 30 s window: pack (several clips in one window, the default),
    /// fit (each alone, the window shortened, guarded against repetition) or full.
    #[arg(long, default_value = "pack")]
    pub window: String,
    /// Do not check a transcript against what Whisper hears (saves a Whisper pass per
    /// utterance).
    #[arg(long)]
    pub no_check: bool,
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProgressMode {
    /// A bar on a terminal, nothing otherwise.
    Auto,
    /// A bar.
    Bar,
    /// One JSON object per line on standard error.
    Json,
    /// Nothing.
    None,
}

impl SourceArgs {
    /// The transcript given, checked here (its tags, that it has words) so that what is wrong
    /// with it is named as the transcript's, not as the audio's.
    fn transcript(&self) -> Result<Option<String>> {
        let (text, origin) = if let Some(t) = &self.transcript {
            (t.clone(), "--transcript".to_string())
        } else if let Some(path) = &self.text {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read the transcript {}", path.display()))?;
            (text, path.display().to_string())
        } else {
            return Ok(None);
        };
        let script =
            xsheet::cuts::transcript::parse_transcript(&text).map_err(|e| e.in_file(&origin))?;
        if script.is_empty() {
            bail!(
                "{origin}: the transcript has no words (leave it out to hear the audio without one)"
            );
        }
        Ok(Some(text))
    }
}

impl SourceArgs {
    /// The ears these arguments ask for.
    pub fn options(&self) -> Result<EarsOptions> {
        let ears = &self.ears;
        Ok(EarsOptions {
            recognizer: ears.recognizer.parse()?,
            model: ears.model.clone(),
            threads: ears.threads,
            window: match ears.window.as_str() {
                "pack" => Window::Pack,
                "fit" => Window::Fit,
                "full" => Window::Full,
                other => bail!("unknown --window '{other}' (known: pack, fit, full)"),
            },
            strict: self.strict,
            no_check: ears.no_check,
            external: self.external.clone(),
            external_format: self.external_format.clone(),
        })
    }
}

/// Loads the ears these arguments ask for, with the rules' settings, saying any fallback.
pub fn syncer(source: &SourceArgs, config: Config) -> Result<Syncer> {
    let syncer = Syncer::new(&SyncOptions {
        ears: source.options()?,
        config,
    })?;
    for n in syncer.notices() {
        crate::warn(n);
    }
    Ok(syncer)
}

/// Shows the progress of hearing one file, as `progress` asks: a bar on a terminal for long
/// files, JSON lines, or nothing. Returns the bar, to be cleared when done.
pub fn show_progress(
    syncer: &mut Syncer,
    path: &Path,
    aligning: bool,
    progress: ProgressMode,
) -> Result<Option<indicatif::ProgressBar>> {
    // The header now (a file that is no WAV fails here, before the models work).
    let duration = xsheet::decode::WavSource::open(path)?.info().output_len() as f64
        / xsheet::core::audio::SAMPLE_RATE_F64;
    let show = match progress {
        ProgressMode::Auto if std::io::stderr().is_terminal() && duration > 30.0 => {
            ProgressMode::Bar
        }
        ProgressMode::Auto => ProgressMode::None,
        other => other,
    };
    match show {
        ProgressMode::Bar => {
            let bar = indicatif::ProgressBar::new((duration * 10.0).round() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} {msg} [{bar:40}] {pos}/{len} ds of audio, {eta} left",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(if aligning { "aligning" } else { "recognising" });
            let shown = bar.clone();
            syncer.set_progress(move |p| {
                if let Progress::Hearing { done_seconds, .. } = p {
                    shown.set_position((done_seconds * 10.0).round() as u64);
                }
            });
            Ok(Some(bar))
        }
        ProgressMode::Json => {
            let started = Instant::now();
            syncer.set_progress(move |p| {
                if let Progress::Hearing {
                    done_seconds,
                    total_seconds,
                    ..
                } = p
                {
                    eprintln!(
                        "{}",
                        serde_json::json!({
                            "stage": "cuts",
                            "done_seconds": (done_seconds * 1000.0).round() / 1000.0,
                            "total_seconds": (total_seconds * 1000.0).round() / 1000.0,
                            "elapsed_seconds": (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0,
                        })
                    );
                }
            });
            Ok(None)
        }
        _ => Ok(None),
    }
}

/// Lip-syncs one recording: the library's sync, with the progress shown and the warnings
/// printed.
pub fn sync_one(
    path: &Path,
    source: &SourceArgs,
    config: Config,
    progress: ProgressMode,
) -> Result<Synced> {
    let transcript = source.transcript()?;
    let mut syncer = syncer(source, config)?;
    let bar = show_progress(&mut syncer, path, transcript.is_some(), progress)?;
    let synced = syncer.sync_file(path, transcript.as_deref());
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let synced = synced?;
    for w in &synced.warnings {
        crate::warn(w);
    }
    Ok(synced)
}

/// Lip-syncs many recordings in one run (models loaded once, short clips sharing Whisper's
/// window) and hands each to `write` with its path as soon as it is done. A file that fails is
/// reported and the others go on; the error says how many failed.
pub fn sync_many(
    paths: &[PathBuf],
    source: &SourceArgs,
    config: Config,
    mut write: impl FnMut(&Path, Synced) -> Result<()>,
) -> Result<()> {
    if source.transcript.is_some() || source.text.is_some() {
        bail!("a transcript (--text, --transcript) is for one recording; several were given");
    }
    let mut syncer = syncer(source, config)?;
    let jobs: Vec<Job> = paths
        .iter()
        .map(|p| Job {
            audio: p.clone(),
            transcript: None,
        })
        .collect();
    let mut failed = 0usize;
    syncer.sync_files(&jobs, |i, synced, warnings| {
        for w in &warnings {
            crate::warn(w);
        }
        let result = synced
            .map_err(anyhow::Error::from)
            .and_then(|synced| write(&paths[i], synced));
        if let Err(e) = result {
            failed += 1;
            eprintln!("xsheet: error: {e:#}");
        }
    });
    if failed > 0 {
        bail!("{failed} of {} files failed", paths.len());
    }
    Ok(())
}

/// `xsheet eval` arguments.
#[derive(Args)]
pub struct EvalArgs {
    /// A folder of `<utt>.wav`, `<utt>.phn` (hand labels) and `<utt>.txt` (prompt).
    #[arg(long, value_name = "DIR")]
    pub corpus: PathBuf,
    #[command(flatten)]
    pub ears: EarsArgs,
    /// Score only with the transcript (alignment), or only without (recognition).
    #[arg(
        long,
        default_value = "both",
        value_parser = PossibleValuesParser::new(Conditions::NAMES).try_map(|s| s.parse::<Conditions>())
    )]
    pub mode: Conditions,
    /// Also write the scores as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Scores alignment and recognition against hand labels (the library's evaluation), and
/// prints the tables.
pub fn eval(args: EvalArgs) -> Result<()> {
    let source = SourceArgs {
        text: None,
        transcript: None,
        ears: args.ears.clone(),
        strict: false,
        external: None,
        external_format: None,
    };
    let reports = xsheet::pipeline::eval::evaluate(&args.corpus, &source.options()?, args.mode)?;
    let mut json = Vec::new();
    for report in &reports {
        for n in &report.notices {
            crate::warn(n);
        }
        println!("== {} ({}) ==", report.condition, report.source);
        print!("{}", report.scores.table());
        if let Some((hear, align)) = report.timing {
            println!(
                "time: {:.1} s in all; hearing words {hear:.1} s, aligning {align:.1} s",
                report.seconds
            );
        }
        println!("warnings: {}", report.warnings.len());
        for w in &report.warnings {
            println!("  {w}");
        }
        json.push(serde_json::json!({
            "condition": report.condition,
            "source": report.source,
            "scores": report.scores.to_json(),
        }));
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&json)?;
        std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
