//! xsheet's pipelines as library calls.
//!
//! [`Ears`] is the phoneme source chosen by name (`auto`, `whisper`, `words`, `phones`, or an
//! external program); [`Ears::cuts_of_files`] finds the cuts of many recordings in one run, the
//! models loaded once, short clips sharing Whisper's window; each file's result comes with the
//! warnings that concern it (a truncated WAV, a transcript that does not fit). [`say`] is text
//! through a speech engine to speech and frames.
//!
//! ```
//! use xsheet_pipeline::{Ears, EarsOptions, Job, RecognizerName};
//!
//! // PocketSphinx's own words here; `RecognizerName::Auto` (the default) takes Whisper when
//! // its model is installed.
//! let options = EarsOptions { recognizer: RecognizerName::Words, ..EarsOptions::default() };
//! let mut ears = Ears::new(&options)?;
//! let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
//! let jobs: Vec<Job> = ["love", "tom"]
//!     .iter()
//!     .map(|name| Job { audio: fixtures.join(format!("{name}.wav")), transcript: None })
//!     .collect();
//! let mut words = vec![Vec::new(); jobs.len()];
//! ears.cuts_of_files(&jobs, |i, found| {
//!     let cuts = found.cuts.expect("cuts");
//!     words[i] = cuts.words.iter().map(|w| w.word.to_lowercase()).collect::<Vec<_>>();
//! });
//! assert_eq!(words[0], ["i", "love", "you"]);
//! assert!(!words[1].is_empty(), "each file gets its own words");
//! # Ok::<(), xsheet_core::Error>(())
//! ```

pub mod ears;
pub mod eval;
pub mod live;
pub mod registry;
pub mod say;
pub mod sync;

pub use ears::{Ears, EarsOptions, FileCuts, Job};
pub use registry::RecognizerName;
pub use sync::{sync_file, Progress, SyncOptions, Synced, Syncer};
