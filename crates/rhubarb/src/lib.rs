//! A drop-in for the command line of Rhubarb Lip Sync 1.14, over xsheet's pipeline.
//!
//! Programs written for Rhubarb (Blender add-ons, Godot and Unity plugins, the After Effects,
//! Spine and Vegas scripts) run its binary and read what it writes. [`run`] does what
//! `rhubarb [options] <input>` does: it reads a WAV or Ogg Vorbis recording (and a dialog file, the
//! transcript), finds its phonemes with xsheet's recognisers, animates them with xsheet's rules,
//! and writes Rhubarb's mouth cues as TSV, JSON, XML or Moho `.dat`, byte for byte in Rhubarb's
//! layout, with Rhubarb's stderr: a human line, quiet, or the `--machineReadable` JSON events.
//! The contract is written down in `docs/RHUBARB.md`; what xsheet does differently is there too.
//!
//! The command line itself is parsed into [`Options`] by [`cli::main`], which the `xsheet` binary
//! runs for `xsheet rhubarb ...` (and when it is called `rhubarb`).
//!
//! ```
//! use xsheet_rhubarb::{run, ExportFormat, Options};
//!
//! let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
//! let options = Options {
//!     input: fixtures.join("love.wav").display().to_string(),
//!     format: ExportFormat::Tsv,
//!     ..Options::default()
//! };
//! let mut stdout = Vec::new();
//! assert_eq!(run(&options, &mut stdout, Box::new(std::io::sink())), 0);
//! let tsv = String::from_utf8(stdout)?;
//! // The first cue starts at 0 with the mouth at rest, and the last line is the closed mouth at
//! // the end of the recording.
//! assert!(tsv.starts_with("0.00\tX\n"));
//! assert!(tsv.ends_with("\tX\n"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod cli;
mod events;
mod options;
mod resources;
mod sync;

pub use events::{
    failure_line, log_line, progress_line, start_line, success_line, Console, Events, Level,
};
pub use options::{ExportFormat, NotAValue, Options, RecognizerType};
pub use resources::{beside_executable, Resources};
pub use sync::run;

/// The Rhubarb version whose contract this implements, which `--version` reports.
pub const RHUBARB_VERSION: &str = "1.14.0";

/// What `--version` prints on standard output, as Rhubarb prints it: an empty line,
/// `Rhubarb Lip Sync version 1.14.0`, an empty line. Integrations read the version from it
/// (Blender's Rhubarb Lip Sync NG with `version\s+(\d+\.\d+\.\d+)`, Rhubarb's After Effects
/// script with `Rhubarb Lip Sync version ((\d+)\.(\d+).(\d+)...)`, which wants 1.9 or later).
pub fn version_text() -> String {
    format!("\nRhubarb Lip Sync version {RHUBARB_VERSION}\n\n")
}
