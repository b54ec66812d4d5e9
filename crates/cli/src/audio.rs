//! `xsheet cuts AUDIO`, `xsheet sync AUDIO` and `xsheet eval`: speech in.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};

use xsheet::Cuts;
use xsheet_recognize::external::External;
use xsheet_recognize::{Audio, PhonemeSource, PocketSphinx, Recognizer};

/// Where phoneme cuts come from.
#[derive(Args, Clone)]
pub struct SourceArgs {
    /// The transcript, as a file (emotion tags such as <love> allowed): forced alignment.
    #[arg(long, value_name = "FILE", conflicts_with = "transcript")]
    pub text: Option<PathBuf>,
    /// The transcript, given on the command line.
    #[arg(long, value_name = "TEXT")]
    pub transcript: Option<String>,
    /// Without a transcript: words (word decoding, then phone alignment; the default) or phones
    /// (allphone decoding, less accurate).
    #[arg(long, default_value = "words")]
    pub recognizer: String,
    /// Instead of PocketSphinx, run this program and read the cuts it prints, e.g.
    /// "my-aligner {audio} {text}" ({audio} is the WAV's path, {text} the transcript).
    #[arg(long, value_name = "COMMAND")]
    pub external: Option<String>,
    /// The format the external program prints (default: detected).
    #[arg(long, value_name = "FORMAT")]
    pub external_format: Option<String>,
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
    fn transcript(&self) -> Result<Option<String>> {
        if let Some(t) = &self.transcript {
            return Ok(Some(t.clone()));
        }
        match &self.text {
            Some(path) => Ok(Some(std::fs::read_to_string(path).with_context(|| {
                format!("cannot read the transcript {}", path.display())
            })?)),
            None => Ok(None),
        }
    }
}

/// Reads a WAV file and finds its cuts.
pub fn cuts_from_audio(path: &Path, source: &SourceArgs, progress: ProgressMode) -> Result<Cuts> {
    // The header now (a file that is no WAV fails here); the samples are read in chunks, one
    // utterance at a time, so memory stays bounded whatever the length.
    let duration = xsheet_capture::WavSource::open(path)?.info().output_len() as f64 / 16_000.0;
    let transcript = source.transcript()?;
    if let Some(command) = &source.external {
        // The program reads the file itself.
        let mut ext = External::from_command_line(command, source.external_format.clone())?;
        let audio = Audio {
            samples: &[],
            path: Some(path),
        };
        return Ok(ext.cuts(audio, transcript.as_deref())?);
    }
    let recognizer: Recognizer = source.recognizer.parse()?;
    let mut sphinx = PocketSphinx::new(recognizer)?;
    let show = match progress {
        ProgressMode::Auto if std::io::stderr().is_terminal() && duration > 30.0 => {
            ProgressMode::Bar
        }
        ProgressMode::Auto => ProgressMode::None,
        other => other,
    };
    let bar = (show == ProgressMode::Bar).then(|| {
        let bar = indicatif::ProgressBar::new((duration * 10.0).round() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {pos}/{len} ds of audio, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(if transcript.is_some() {
            "aligning"
        } else {
            "recognising"
        });
        bar
    });
    match (show, bar.clone()) {
        (ProgressMode::Bar, Some(bar)) => {
            sphinx.set_progress(move |done, _| bar.set_position((done * 10.0).round() as u64));
        }
        (ProgressMode::Json, _) => {
            let started = Instant::now();
            sphinx.set_progress(move |done, total| {
                eprintln!(
                    "{}",
                    serde_json::json!({
                        "stage": "cuts",
                        "done_seconds": (done * 1000.0).round() / 1000.0,
                        "total_seconds": (total * 1000.0).round() / 1000.0,
                        "elapsed_seconds": (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0,
                    })
                );
            });
        }
        _ => {}
    }
    let cuts = sphinx.cuts_of_file(path, transcript.as_deref())?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if cuts.phones.is_empty() && duration > 0.0 {
        bail!("{}: no speech was found", path.display());
    }
    Ok(cuts)
}

/// `xsheet eval` arguments.
#[derive(Args)]
pub struct EvalArgs {
    /// A folder of `<utt>.wav`, `<utt>.phn` (hand labels) and `<utt>.txt` (prompt).
    #[arg(long, value_name = "DIR")]
    pub corpus: PathBuf,
    /// The recognizer scored without a transcript.
    #[arg(long, default_value = "words")]
    pub recognizer: String,
    /// Score only with the transcript (alignment), or only without (recognition).
    #[arg(long, value_enum, default_value = "both")]
    pub mode: EvalMode,
    /// Also write the scores as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Which conditions `xsheet eval` scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EvalMode {
    /// With and without the transcript.
    Both,
    /// With the transcript.
    Align,
    /// Without.
    Recognize,
}

/// Scores alignment and recognition against hand labels.
pub fn eval(args: EvalArgs) -> Result<()> {
    let corpus = xsheet_eval::Corpus::open(&args.corpus)?;
    let recognizer: Recognizer = args.recognizer.parse()?;
    let mut reports = Vec::new();
    for (label, with_text) in [("with transcript", true), ("without transcript", false)] {
        if (with_text && args.mode == EvalMode::Recognize)
            || (!with_text && args.mode == EvalMode::Align)
        {
            continue;
        }
        // One thread, model load included: the load is charged to the first utterance.
        let loading = Instant::now();
        let mut sphinx = PocketSphinx::new(recognizer)?;
        let mut load_seconds = loading.elapsed().as_secs_f64();
        let mut scores = xsheet_eval::Scores::new();
        for utt in corpus.utterances() {
            let reference = utt.load()?;
            let audio = xsheet_capture::read_all_16k(&utt.wav)?;
            let samples = audio.to_i16();
            let started = Instant::now();
            let a = Audio {
                samples: &samples,
                path: Some(&utt.wav),
            };
            let cuts = if with_text {
                sphinx.cuts(a, Some(&reference.transcript))?
            } else {
                sphinx.cuts(a, None)?
            };
            let processing = started.elapsed().as_secs_f64() + load_seconds;
            load_seconds = 0.0;
            scores.add(
                &utt.id,
                &utt.speaker,
                &reference.cuts.phones,
                &cuts.phones,
                xsheet_eval::Timing {
                    audio_seconds: audio.duration_secs(),
                    processing_seconds: processing,
                },
            )?;
        }
        println!(
            "== {label} ({}) ==",
            if with_text {
                "pocketsphinx-align"
            } else {
                sphinx.name()
            }
        );
        print!("{}", scores.table());
        reports.push(serde_json::json!({ "condition": label, "scores": scores.to_json() }));
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&reports)?;
        std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
