//! What a delay costs: every file of a corpus streamed through a [`Session`](super::Session)
//! at real-time pace, the frames compared with the same recogniser's phones offline and with
//! hand labels (`xsheet bench latency`).

use std::path::{Path, PathBuf};

use xsheet_core::{Cuts, Error, Frame, KeyMap};
use xsheet_rules::{Config, Fallback, Provenance};

use super::{LiveFrame, LiveOptions, LiveSource};

/// One row of the latency/accuracy curve: one delay over a corpus.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LatencyRow {
    /// The delay D, in ms.
    pub delay_ms: f64,
    /// The streaming recogniser that ran (the names, `+`-joined, if it differed between files).
    pub recognizer: String,
    /// Capture-to-emit latency over every frame of every file, ms (nearest-rank on the sorted
    /// list): the median.
    pub p50_ms: f64,
    /// The 95th percentile.
    pub p95_ms: f64,
    /// The largest.
    pub max_ms: f64,
    /// Frames compared with offline.
    pub frames: usize,
    /// Frames showing what the offline frame shows (mouth image, eyes, emotion).
    pub same_picture: usize,
    /// Frames equal to the offline frame in every field, the engine's phone numbering included.
    pub identical: usize,
    /// Frames whose phone's first key matches the hand label's, and frames checked (files
    /// with a `.phn` beside them).
    pub keyframe_ok: usize,
    /// See `keyframe_ok`.
    pub keyframe_checked: usize,
    /// Process CPU seconds per second of audio streamed, from each session's start (its model
    /// loaded) to its end.
    pub cpu_per_audio_s: f64,
    /// Process CPU seconds to start a session (load its recogniser), the mean over the files:
    /// paid once per session, however long it runs.
    pub load_cpu_s: f64,
    /// Capture chunks lost.
    pub overruns: u64,
    /// Files streamed.
    pub files: usize,
    /// Per provenance (final, provisional, fallback): frames, and frames showing the offline
    /// image.
    pub by_provenance: [(usize, usize); 3],
    /// Of the frames whose image differs from offline: how many differ first in `from`, in
    /// `to`, in `offset`, and how many have another phone.
    pub differ: [usize; 4],
    /// Frames compared with what `xsheet sync` draws for the file (the best offline result:
    /// its default ears, no transcript), when those frames were given ([`sync_frames`]).
    pub sync_checked: usize,
    /// Of those, frames showing the same mouth image and eyes.
    pub same_as_sync: usize,
    /// Of those, frames whose nearest keyframe ([`Frame::nearest_key`]) is sync's: the same
    /// mouth shape, whatever the blend or in-between.
    pub key_as_sync: usize,
}

/// The frames `xsheet sync FILE` draws for each file (the default ears, no transcript: Whisper
/// when its model is installed, else PocketSphinx's words, saying so in the notices returned),
/// for [`latency_row_with`] to compare the live frames with.
pub fn sync_frames(wavs: &[PathBuf]) -> Result<(Vec<Vec<Frame>>, Vec<String>), Error> {
    let mut syncer = crate::Syncer::new(&crate::SyncOptions::default())?;
    let notices = syncer.notices().to_vec();
    let jobs: Vec<crate::Job> = wavs
        .iter()
        .map(|w| crate::Job {
            audio: w.clone(),
            transcript: None,
        })
        .collect();
    let mut out: Vec<Result<Vec<Frame>, Error>> = (0..wavs.len())
        .map(|_| Err(Error::engine_message("no result")))
        .collect();
    syncer.sync_files(&jobs, |i, r, _| out[i] = r.map(|s| s.animation.frames));
    let frames = out
        .into_iter()
        .zip(wavs)
        .map(|(r, w)| r.map_err(|e| e.in_file(w)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((frames, notices))
}

/// The WAVs of a folder, sorted, at most `limit` of them.
pub fn corpus_wavs(dir: &Path, limit: Option<usize>) -> Result<Vec<PathBuf>, Error> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::Io {
        at: xsheet_core::Location::default().in_file(dir),
        source: e,
    })?;
    let mut wavs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    wavs.sort();
    if let Some(n) = limit {
        wavs.truncate(n);
    }
    if wavs.is_empty() {
        return Err(Error::Config(format!("{}: no .wav files", dir.display())));
    }
    Ok(wavs)
}

/// Process CPU seconds so far (user + system), from /proc (0 where there is none).
pub fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            let utime: f64 = f.get(11)?.parse().ok()?;
            let stime: f64 = f.get(12)?.parse().ok()?;
            Some((utime + stime) / 100.0)
        })
        .unwrap_or(0.0)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Streams every file at real-time pace at `delay_ms` (the default allphone recogniser, the
/// default engine settings, fallback hold) and compares.
pub fn latency_row(wavs: &[PathBuf], delay_ms: f64) -> Result<LatencyRow, Error> {
    latency_row_with(wavs, delay_ms, super::ALLPHONE, None)
}

/// [`latency_row`] with the streaming recogniser named `recognizer` (as
/// [`LiveRecognizer::Named`](super::LiveRecognizer::Named) takes it), and, when given, each
/// file's frames from `xsheet sync` ([`sync_frames`], in the order of `wavs`) to compare with.
pub fn latency_row_with(
    wavs: &[PathBuf],
    delay_ms: f64,
    recognizer: &str,
    sync: Option<&[Vec<Frame>]>,
) -> Result<LatencyRow, Error> {
    latency_row_paced(wavs, delay_ms, recognizer, sync, Pace::RealTime)
}

/// How [`latency_row_paced`] feeds the files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Pace {
    /// Each file played at real-time pace through the capture path, as a device is: every
    /// figure, latency included.
    RealTime,
    /// Each file pushed at once, the audio being the clock (a frame goes out once the audio up to
    /// its deadline has been pushed): the frames a paced run gives (they depend on the audio
    /// only, not the wall clock) as fast as the CPU allows. Latency is then meaningless: its
    /// columns are 0.
    AudioClock,
}

/// [`latency_row_with`], the files fed as `pace` says.
pub fn latency_row_paced(
    wavs: &[PathBuf],
    delay_ms: f64,
    recognizer: &str,
    sync: Option<&[Vec<Frame>]>,
    pace: Pace,
) -> Result<LatencyRow, Error> {
    let keymap = KeyMap::default();
    let mut row = LatencyRow {
        delay_ms,
        files: wavs.len(),
        ..LatencyRow::default()
    };
    let mut lat = Vec::new();
    let (mut cpu, mut load, mut audio) = (0.0, 0.0, 0.0);
    for (n, wav) in wavs.iter().enumerate() {
        let mut frames: Vec<LiveFrame> = Vec::new();
        let options = LiveOptions {
            source: match pace {
                Pace::RealTime => LiveSource::File(wav.clone()),
                Pace::AudioClock => LiveSource::Pushed,
            },
            config: Config::default(),
            delay: delay_ms / 1000.0,
            fallback: Fallback::Hold,
            keep_cuts: true,
            recognizer: super::LiveRecognizer::Named(recognizer.to_string()),
            ..LiveOptions::default()
        };
        // Starting a session loads its model, once per session however long it runs: counted
        // apart from the CPU the stream itself takes.
        let c0 = cpu_seconds();
        let mut session = super::Session::start(options)?;
        let c1 = cpu_seconds();
        load += c1 - c0;
        let stats = match pace {
            Pace::RealTime => super::session::play_out(session, |f| {
                frames.push(*f);
                Ok(())
            })?,
            Pace::AudioClock => {
                let audio = xsheet_decode::read_all_16k(wav)?;
                session.push(&audio.samples, audio.rate)?;
                session.finish_input();
                for f in &mut session {
                    let mut f = f?;
                    f.latency_ms = None;
                    frames.push(f);
                }
                session.stop()?
            }
        };
        cpu += cpu_seconds() - c1;
        if !row.recognizer.split('+').any(|r| r == stats.recognizer) {
            if !row.recognizer.is_empty() {
                row.recognizer.push('+');
            }
            row.recognizer.push_str(&stats.recognizer);
        }
        audio += stats.audio_seconds;
        row.overruns += stats.overruns;
        // The same recognizer offline: its committed cuts through the batch engine.
        let offline = xsheet_rules::animate(
            &Cuts {
                phones: stats.cuts.clone(),
                ..Cuts::default()
            },
            &Config::default(),
        )?;
        for (lf, g) in frames.iter().zip(&offline.frames) {
            let f = &lf.frame;
            row.frames += 1;
            row.identical += usize::from(f == g);
            row.same_picture +=
                usize::from(f.image() == g.image() && f.eyes == g.eyes && f.emotion == g.emotion);
            let k = match lf.provenance {
                Provenance::Final => 0,
                Provenance::Provisional => 1,
                _ => 2,
            };
            row.by_provenance[k].0 += 1;
            row.by_provenance[k].1 += usize::from(f.image() == g.image());
            if f.image() != g.image() {
                let c = if f.from != g.from {
                    0
                } else if f.to != g.to {
                    1
                } else {
                    2
                };
                row.differ[c] += 1;
                if f.phone != g.phone {
                    row.differ[3] += 1;
                }
            }
            if let Some(l) = lf.latency_ms {
                lat.push(l);
            }
        }
        if let Some(s) = sync.and_then(|s| s.get(n)) {
            for (lf, g) in frames.iter().zip(s) {
                row.sync_checked += 1;
                row.same_as_sync +=
                    usize::from(lf.frame.image() == g.image() && lf.frame.eyes == g.eyes);
                row.key_as_sync += usize::from(lf.frame.nearest_key() == g.nearest_key());
            }
        }
        let phn = wav.with_extension("phn");
        if phn.exists() {
            let reference = xsheet_cuts::read_file(&phn, Some("timit"), &Default::default())?.cuts;
            let key_at = |t: f64| {
                reference
                    .phones
                    .iter()
                    .find(|c| c.start <= t && t < c.end)
                    .map_or(1, |c| keymap.spec(c.phone).first(true).get())
            };
            for lf in &frames {
                let t = (f64::from(lf.frame.index) + 0.5) / 30.0;
                if t >= reference.duration() {
                    continue;
                }
                row.keyframe_checked += 1;
                row.keyframe_ok +=
                    usize::from(keymap.spec(lf.frame.phone).first(true).get() == key_at(t));
            }
        }
    }
    lat.sort_by(f64::total_cmp);
    row.p50_ms = percentile(&lat, 0.5);
    row.p95_ms = percentile(&lat, 0.95);
    row.max_ms = lat.last().copied().unwrap_or(0.0);
    row.cpu_per_audio_s = cpu / audio.max(1e-9);
    row.load_cpu_s = load / wavs.len().max(1) as f64;
    Ok(row)
}
