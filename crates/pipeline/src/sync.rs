//! `sync` as a library call: audio (and a transcript) in; cuts, frames and exports out.
//!
//! A [`Syncer`] loads the ears once and lip-syncs one recording after another, or many in one
//! run ([`Syncer::sync_files`], short clips sharing Whisper's window). [`sync_file`] is the
//! one-shot form.
//!
//! ```
//! use xsheet_pipeline::sync::{Progress, SyncOptions, Syncer};
//! use xsheet_pipeline::{EarsOptions, RecognizerName};
//!
//! let options = SyncOptions {
//!     ears: EarsOptions { recognizer: RecognizerName::Words, ..EarsOptions::default() },
//!     ..SyncOptions::default()
//! };
//! let mut syncer = Syncer::new(&options)?;
//! let seen = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
//! let counter = seen.clone();
//! syncer.set_progress(move |p| {
//!     if let Progress::Hearing { .. } = p {
//!         counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
//!     }
//! });
//! let wav = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/love.wav");
//! let synced = syncer.sync_file(&wav, Some("I love you"))?;
//! assert_eq!(synced.cuts.words.len(), 3);
//! assert!(!synced.animation.frames.is_empty());
//! let tsv = String::from_utf8(synced.export("rhubarb-tsv", &Default::default())?).expect("text");
//! assert!(tsv.lines().count() > 1);
//! assert!(seen.load(std::sync::atomic::Ordering::Relaxed) > 0, "progress was reported");
//! # Ok::<(), xsheet_core::Error>(())
//! ```

use std::path::Path;
use std::sync::{Arc, Mutex};

use xsheet_core::{Animation, Cuts, Error};
use xsheet_export::ExportOptions;
use xsheet_pocketsphinx::PhonemeSource;
use xsheet_rules::Config;

use crate::ears::{Ears, EarsOptions, Job};

/// How a recording is lip-synced.
#[derive(Debug, Clone, Default)]
pub struct SyncOptions {
    /// The phoneme source.
    pub ears: EarsOptions,
    /// The rule engine's settings (fps, rounding, rules, keymap).
    pub config: Config,
}

/// What lip-syncing one recording gave.
#[derive(Debug, Clone)]
pub struct Synced {
    /// The phone and word cuts.
    pub cuts: Cuts,
    /// The frames the rules made of them.
    pub animation: Animation,
    /// What was not quite right (a truncated WAV, a transcript that does not fit an
    /// utterance), each naming the file.
    pub warnings: Vec<String>,
}

impl Synced {
    /// The frames the rules make of cuts from elsewhere (a cut file, a TTS engine).
    pub fn from_cuts(cuts: Cuts, config: &Config) -> Result<Synced, Error> {
        let animation = xsheet_rules::animate(&cuts, config)?;
        Ok(Synced {
            cuts,
            animation,
            warnings: Vec::new(),
        })
    }

    /// The frames in one of the export formats (`json`, `tsv`, `xsheet`, `rhubarb-tsv`,
    /// `rhubarb-json`, `rhubarb-xml`, `dat`: see [`xsheet_export::exporters`]).
    pub fn export(&self, format: &str, options: &ExportOptions) -> Result<Vec<u8>, Error> {
        let mut out = Vec::new();
        self.write(format, options, &mut out)?;
        Ok(out)
    }

    /// The same, written to `out`.
    pub fn write(
        &self,
        format: &str,
        options: &ExportOptions,
        out: &mut dyn std::io::Write,
    ) -> Result<(), Error> {
        xsheet_export::exporter_for(format)?.write(&self.animation, options, out)
    }
}

/// How far a sync has got.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Progress {
    /// Hearing (or aligning) the speech of file `file` (its index in the run; 0 for one file):
    /// seconds done of its length.
    Hearing {
        /// The file's index in the run.
        file: usize,
        /// Seconds of its audio done.
        done_seconds: f64,
        /// Its length in seconds.
        total_seconds: f64,
    },
    /// File `file` is done (successfully or not).
    Finished {
        /// The file's index in the run.
        file: usize,
    },
}

type ProgressFn = Arc<Mutex<Box<dyn FnMut(Progress) + Send>>>;

/// The ears, loaded once, and the rules: lip-syncs recordings.
pub struct Syncer {
    ears: Ears,
    config: Config,
    progress: Option<ProgressFn>,
    /// The index of the file the ears are on, for progress reports.
    current: Arc<Mutex<usize>>,
}

impl std::fmt::Debug for Syncer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Syncer")
            .field("ears", &self.ears)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl Syncer {
    /// Loads the ears the options name. Their fallbacks are in [`Syncer::notices`].
    pub fn new(options: &SyncOptions) -> Result<Syncer, Error> {
        options.config.validate()?;
        Ok(Syncer::with_ears(
            Ears::new(&options.ears)?,
            options.config.clone(),
        ))
    }

    /// A syncer over any phoneme source.
    pub fn with_source(source: Box<dyn PhonemeSource + Send>, config: Config) -> Syncer {
        Syncer::with_ears(Ears::with_source(source), config)
    }

    fn with_ears(ears: Ears, config: Config) -> Syncer {
        Syncer {
            ears,
            config,
            progress: None,
            current: Arc::new(Mutex::new(0)),
        }
    }

    /// The phoneme source's name.
    pub fn source_name(&self) -> &str {
        self.ears.name()
    }

    /// What the ears said on loading (a fallback they took).
    pub fn notices(&self) -> &[String] {
        self.ears.notices()
    }

    /// The rules' settings.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Seconds spent so far hearing words and aligning them (PocketSphinx sources).
    pub fn timing(&self) -> Option<(f64, f64)> {
        self.ears.timing()
    }

    /// Reports progress through `f`, after each utterance heard and each file finished.
    pub fn set_progress(&mut self, f: impl FnMut(Progress) + Send + 'static) {
        let f: ProgressFn = Arc::new(Mutex::new(Box::new(f)));
        let (hear, current) = (f.clone(), self.current.clone());
        self.ears.set_progress(move |done, total| {
            let file = current.lock().map_or(0, |c| *c);
            if let Ok(mut f) = hear.lock() {
                f(Progress::Hearing {
                    file,
                    done_seconds: done,
                    total_seconds: total,
                });
            }
        });
        self.progress = Some(f);
    }

    fn finished(&self, file: usize) {
        if let Some(f) = &self.progress {
            if let Ok(mut f) = f.lock() {
                f(Progress::Finished { file });
            }
        }
    }

    /// Lip-syncs one recording (WAV, any rate, depth or channels). With a transcript (emotion
    /// tags allowed) its words are aligned; without, they are recognised. A recording with no
    /// speech in it is an error.
    pub fn sync_file(&mut self, audio: &Path, transcript: Option<&str>) -> Result<Synced, Error> {
        let job = Job {
            audio: audio.to_path_buf(),
            transcript: transcript.map(str::to_string),
        };
        let mut out = None;
        self.sync_files(std::slice::from_ref(&job), |_, r, _| out = Some(r));
        out.unwrap_or_else(|| Err(Error::Config(format!("{}: no result", audio.display()))))
    }

    /// Lip-syncs 16 kHz samples in memory (in [-1, 1]).
    pub fn sync_samples(
        &mut self,
        samples: &[f32],
        transcript: Option<&str>,
    ) -> Result<Synced, Error> {
        let cuts = self.ears.cuts_of_samples(samples, transcript)?;
        if cuts.phones.is_empty() && !samples.is_empty() {
            return Err(Error::Recognizer("no speech was found".to_string()));
        }
        let animation = xsheet_rules::animate(&cuts, &self.config)?;
        self.finished(0);
        Ok(Synced {
            cuts,
            animation,
            warnings: Vec::new(),
        })
    }

    /// Lip-syncs many recordings in one run, handing each result to `done` with its index and
    /// its warnings as soon as it is ready (not necessarily in order). The warnings come for a
    /// file that failed too; a result's own [`Synced::warnings`] are the same. One file's
    /// failure does not stop the others.
    pub fn sync_files(
        &mut self,
        jobs: &[Job],
        mut done: impl FnMut(usize, Result<Synced, Error>, Vec<String>),
    ) {
        let config = self.config.clone();
        let current = self.current.clone();
        let progress = self.progress.clone();
        let mut next = 0usize;
        if let Ok(mut c) = current.lock() {
            *c = 0;
        }
        self.ears.cuts_of_files(jobs, |i, found| {
            let warnings = found.warnings;
            let result = found.cuts.and_then(|cuts| {
                let animation = xsheet_rules::animate(&cuts, &config)?;
                Ok(Synced {
                    cuts,
                    animation,
                    warnings: warnings.clone(),
                })
            });
            if let Some(f) = &progress {
                if let Ok(mut f) = f.lock() {
                    f(Progress::Finished { file: i });
                }
            }
            next = next.max(i + 1);
            if let Ok(mut c) = current.lock() {
                *c = next.min(jobs.len().saturating_sub(1));
            }
            done(i, result, warnings);
        });
    }
}

/// Lip-syncs one recording with the ears the options name, loading them for this call.
pub fn sync_file(
    audio: &Path,
    transcript: Option<&str>,
    options: &SyncOptions,
) -> Result<Synced, Error> {
    Syncer::new(options)?.sync_file(audio, transcript)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn _is_send<T: Send>() {}

    #[test]
    fn a_syncer_can_move_to_another_thread() {
        _is_send::<Syncer>();
    }
}
