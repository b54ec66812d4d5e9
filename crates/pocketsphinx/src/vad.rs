//! Splitting long audio at pauses, so that no utterance given to the decoder is longer than
//! about 20 s (PocketSphinx's search and batch normalisation both want utterance-sized input).

use std::ops::Range;

/// 10 ms frames at 16 kHz.
pub(crate) const FRAME: usize = 160;

/// The longest utterance, in samples (20 s).
pub const MAX_UTTERANCE: usize = 20 * xsheet_core::audio::SAMPLE_RATE as usize;

/// Log energy per 10 ms frame.
fn energies(samples: &[i16]) -> Vec<f32> {
    samples.chunks(FRAME).map(frame_energy).collect()
}

/// The log energy of one frame of samples (10 log10 of the mean square, plus one).
pub(crate) fn frame_energy(frame: &[i16]) -> f32 {
    let e: f64 = frame
        .iter()
        .map(|&s| f64::from(s) * f64::from(s))
        .sum::<f64>()
        / frame.len().max(1) as f64;
    (10.0 * (e + 1.0).log10()) as f32
}

/// Frames below this level are silence: a third of the way from the noise floor (10th
/// percentile) to the speech level (95th percentile).
fn threshold(e: &[f32]) -> f32 {
    let mut sorted = e.to_vec();
    sorted.sort_by(f32::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q) as usize];
    let (floor, speech) = (at(0.10), at(0.95));
    floor + (speech - floor) / 3.0
}

/// The silent runs of at least `min_frames` frames, as frame ranges.
fn pauses(e: &[f32], min_frames: usize) -> Vec<Range<usize>> {
    let th = threshold(e);
    let mut out = Vec::new();
    let mut start = None;
    for (i, &v) in e.iter().enumerate() {
        match (v < th, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s >= min_frames {
                    out.push(s..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        if e.len() - s >= min_frames {
            out.push(s..e.len());
        }
    }
    out
}

/// Splits `samples` into utterances of at most `max` samples, cutting in the middle of pauses
/// (the longest pause in reach first). Where no pause is in reach, cuts at `max`.
pub fn split(samples: &[i16], max: usize) -> Vec<Range<usize>> {
    split_levels(&energies(samples), samples.len(), max)
}

/// [`split`] from the frame energies of `len` samples (see [`crate::samples::Levels`]).
#[allow(clippy::single_range_in_vec_init)] // a list of ranges that may hold one
pub fn split_levels(e: &[f32], len: usize, max: usize) -> Vec<Range<usize>> {
    if len <= max {
        return vec![0..len];
    }
    let candidates: Vec<(usize, usize)> = pauses(e, 15)
        .into_iter()
        .map(|r| (((r.start + r.end) / 2) * FRAME, r.len()))
        .collect();
    let mut out = Vec::new();
    let mut start = 0;
    while len - start > max {
        let limit = start + max;
        // Prefer a long pause in the second half of the window, so utterances are not tiny.
        let best = candidates
            .iter()
            .filter(|(at, _)| *at > start + max / 3 && *at <= limit)
            .max_by_key(|(_, len)| *len)
            .map(|(at, _)| *at);
        let cut = best.unwrap_or(limit);
        out.push(start..cut);
        start = cut;
    }
    out.push(start..len);
    out
}

/// Moves each boundary between a pause and speech to where the audio's level crosses the
/// speech threshold, if that is within `reach` seconds: the mouth should open when the sound
/// starts and close when it stops. `cuts` are contiguous and start at `offset` seconds in
/// `samples`' time line.
pub fn snap_pauses(cuts: &mut [xsheet_core::PhoneCut], samples: &[i16], offset: f64, reach: f64) {
    use xsheet_core::Phone;
    let e = energies(samples);
    if e.len() < 3 {
        return;
    }
    let th = threshold(&e);
    let loud = |f: usize| e.get(f).is_some_and(|&v| v >= th);
    let frames = |t: f64| ((t - offset) * 100.0).round().max(0.0) as usize;
    let reach_f = (reach * 100.0).round() as usize;
    for i in 1..cuts.len() {
        let (a, b) = (cuts[i - 1], cuts[i]);
        let onset = a.phone == Phone::Pau && b.phone != Phone::Pau;
        let offset_edge = a.phone != Phone::Pau && b.phone == Phone::Pau;
        if !onset && !offset_edge {
            continue;
        }
        let at = frames(b.start);
        let lo = at.saturating_sub(reach_f).max(frames(a.start) + 1);
        let hi = (at + reach_f)
            .min(frames(b.end).saturating_sub(1))
            .min(e.len());
        if lo >= hi {
            continue;
        }
        let found = if onset {
            (lo..hi).find(|&f| loud(f))
        } else {
            (lo..hi).rev().find(|&f| loud(f)).map(|f| f + 1)
        };
        if let Some(f) = found {
            let t = offset + f as f64 / 100.0;
            if t > a.start + 0.01 && t < b.end - 0.01 {
                cuts[i - 1].end = t;
                cuts[i].start = t;
            }
        }
    }
}

/// The share of 10 ms frames that are speech in a range (for giving words to utterances in
/// proportion to how much is said in each).
pub fn speech_frames(samples: &[i16]) -> usize {
    speech_frames_levels(&energies(samples))
}

/// [`speech_frames`] from the frame energies of the range.
pub fn speech_frames_levels(e: &[f32]) -> usize {
    if e.is_empty() {
        return 0;
    }
    let th = threshold(e);
    e.iter().filter(|&&v| v >= th).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bursts of "speech" (a loud tone) separated by silences of the given lengths (seconds).
    fn signal(parts: &[(f64, bool)]) -> Vec<i16> {
        let mut out = Vec::new();
        for &(secs, loud) in parts {
            let n = (secs * 16_000.0) as usize;
            for i in 0..n {
                let v = if loud {
                    (8000.0 * (i as f64 * 0.2).sin()) as i16
                } else {
                    ((i * 7919) % 21) as i16 - 10
                };
                out.push(v);
            }
        }
        out
    }

    #[test]
    #[allow(clippy::single_range_in_vec_init)]
    fn short_audio_is_one_utterance() {
        let s = signal(&[(3.0, true)]);
        assert_eq!(split(&s, MAX_UTTERANCE), vec![0..s.len()]);
    }

    #[test]
    fn long_audio_splits_in_pauses() {
        let s = signal(&[
            (12.0, true),
            (0.5, false),
            (12.0, true),
            (0.8, false),
            (12.0, true),
        ]);
        let parts = split(&s, MAX_UTTERANCE);
        assert_eq!(parts.len(), 3);
        let first_cut = parts[0].end as f64 / 16_000.0;
        assert!((12.0..12.5).contains(&first_cut), "{first_cut}");
        assert!(parts.iter().all(|r| r.len() <= MAX_UTTERANCE));
        assert_eq!(parts.last().map(|r| r.end), Some(s.len()));
    }

    #[test]
    fn no_pause_means_a_hard_cut() {
        let s = signal(&[(45.0, true)]);
        let parts = split(&s, MAX_UTTERANCE);
        assert_eq!(parts.len(), 3);
        assert!(parts.iter().all(|r| r.len() <= MAX_UTTERANCE));
    }
}
