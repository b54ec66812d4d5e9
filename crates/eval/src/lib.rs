//! Scoring of recognised or aligned phone cuts against hand-labelled speech: the library behind
//! `xsheet eval --corpus DIR`.
//!
//! - [`Corpus`] opens a directory in TIMIT's layout (`<utt>.wav`, `.phn`, `.wrd`, `.txt`, an
//!   optional `MANIFEST.tsv`) and reads each utterance's hand labels through the project's TIMIT
//!   reader, which folds TIMIT's 61 labels into our set (METHOD.md section 2).
//! - [`metrics`] holds the three metrics, each a pure function of (reference cuts, hypothesis cuts)
//!   that returns counts: [`phone_errors`] (phone error rate on 39 phones, silence removed),
//!   [`boundary_matches`] (reference boundaries matched one-to-one within 20 ms and 50 ms) and
//!   [`keyframe_accuracy`] (10 ms frames whose METHOD.md section 3 keyframe agrees).
//! - [`Scores`] keeps each utterance's counts with its timing, sums them per speaker and overall,
//!   and reports them as a table and as JSON.
//!
//! ```
//! use xsheet_core::{Phone, PhoneCut};
//! use xsheet_eval::{Scores, Timing};
//!
//! let reference = [
//!     PhoneCut::new(Phone::Pau, 0.0, 0.2),
//!     PhoneCut::new(Phone::M, 0.2, 0.3),
//!     PhoneCut::new(Phone::Aa, 0.3, 0.5),
//! ];
//! let hypothesis = [
//!     PhoneCut::new(Phone::Pau, 0.0, 0.21),
//!     PhoneCut::new(Phone::N, 0.21, 0.3),
//!     PhoneCut::new(Phone::Aa, 0.3, 0.5),
//! ];
//! let mut scores = Scores::new();
//! let timing = Timing { audio_seconds: 0.5, processing_seconds: 0.05 };
//! let one = scores.add("spk_1", "spk", &reference, &hypothesis, timing)?;
//! assert_eq!(one.counts.phones.rate(), Some(0.5)); // m → n: one substitution in two phones
//! assert_eq!(one.counts.boundaries.accuracy_20ms(), Some(1.0));
//! print!("{}", scores.table());
//! # Ok::<(), xsheet_core::Error>(())
//! ```

pub mod corpus;
pub mod metrics;
pub mod scores;

pub use corpus::{Corpus, Reference, Utterance};
pub use metrics::{
    align, all_pause, boundaries, boundary_matches, keyframe_accuracy, match_times, phone_errors,
    phone_errors_with, BoundaryCounts, Folding, KeyframeCounts, PhoneErrors,
};
pub use scores::{score, Counts, Scores, Timing, UtteranceScore};
