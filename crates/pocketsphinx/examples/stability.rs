//! How soon the streaming allphone decoder's partial hypothesis settles, and how good it is.
//!
//! `cargo run --release -p xsheet-pocketsphinx --example stability -- CORPUS N [PocketSphinx options]`
//! feeds the first N `.wav` files of CORPUS in 10 ms chunks, and after each chunk reads the
//! partial segmentation. For each lag L it prints the share of 10 ms frames whose phone (and
//! keyframe) read L behind the newest audio equals the one at the end of the utterance, and the
//! keyframe accuracy of the final phones against the hand labels (`<utt>.phn`). Set `FULL=1` to
//! score a whole-utterance decode instead of the streamed final result.

use std::error::Error;
use std::path::PathBuf;

use xsheet_core::{KeyMap, Phone};
use xsheet_pocketsphinx_sys::{Decoder, Model, Segment};

const LAGS: [usize; 5] = [5, 10, 15, 20, 30];

fn label(word: &str) -> Phone {
    if word == "SIL" || word.starts_with('+') || word.starts_with('<') {
        return Phone::Pau;
    }
    Phone::from_arpabet(word).unwrap_or(Phone::Pau)
}

/// The phone of each of `n` frames, reading frame numbers from `first`.
fn frames_of(segs: &[Segment], n: usize, first: u32) -> Vec<Phone> {
    let mut v = vec![Phone::Pau; n];
    for s in segs {
        for f in s.start.saturating_sub(first)..=s.end.saturating_sub(first) {
            if let Some(slot) = v.get_mut(f as usize) {
                *slot = label(&s.word);
            }
        }
    }
    v
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(dir), Some(limit)) = (args.get(1), args.get(2)) else {
        return Err("usage: stability CORPUS N [options]".into());
    };
    let limit: usize = limit.parse()?;
    let model = Model::find()?;
    let mut options: Vec<(String, String)> = vec![
        ("-hmm".into(), model.hmm.display().to_string()),
        ("-allphone".into(), model.phone_lm.display().to_string()),
        ("-remove_silence".into(), "no".into()),
    ];
    for kv in args[3..].chunks(2) {
        if let [k, v] = kv {
            options.push((k.clone(), v.clone()));
        }
    }
    let refs: Vec<(&str, &str)> = options
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let mut decoder = Decoder::new(&refs)?;
    let keymap = KeyMap::default();
    let key = |p: Phone| keymap.spec(p).first(true).get();
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    files.sort();
    files.truncate(limit);
    let full = std::env::var_os("FULL").is_some();
    let (mut stable, mut stable_key) = ([0usize; LAGS.len()], [0usize; LAGS.len()]);
    let (mut frames, mut kf_ok, mut kf_n) = (0usize, 0usize, 0usize);
    let (started, mut audio_seconds) = (std::time::Instant::now(), 0.0);
    for file in &files {
        let audio = xsheet_decode::read_all_16k(file)?;
        audio_seconds += audio.duration_secs();
        let pcm: Vec<i16> = audio
            .samples
            .iter()
            .map(|&s| (s * 32767.0) as i16)
            .collect();
        let n = pcm.len() / 160;
        let mut at_lag = vec![vec![None; n]; LAGS.len()];
        decoder.start()?;
        // Chunked, PocketSphinx numbers frames on from the last utterance's.
        let mut first = None;
        for (i, chunk) in pcm.chunks(160).enumerate() {
            decoder.process(chunk, false)?;
            let segs = decoder.segments();
            if first.is_none() {
                first = segs.first().map(|s| s.start);
            }
            let now = frames_of(&segs, i + 1, first.unwrap_or(0));
            for (k, &lag) in LAGS.iter().enumerate() {
                if i >= lag && i - lag < n {
                    at_lag[k][i - lag] = Some(now[i - lag]);
                }
            }
        }
        decoder.end()?;
        let mut segs = decoder.segments();
        if full {
            segs = decoder.decode(&pcm)?;
            first = segs.first().map(|s| s.start);
        }
        let last = frames_of(&segs, n, first.unwrap_or(0));
        let reference = xsheet_cuts::read_file(
            &file.with_extension("phn"),
            Some("timit"),
            &Default::default(),
        )?
        .cuts;
        for (i, &phone) in last.iter().enumerate() {
            frames += 1;
            for k in 0..LAGS.len() {
                let seen = at_lag[k][i].unwrap_or(phone);
                stable[k] += usize::from(seen == phone);
                stable_key[k] += usize::from(key(seen) == key(phone));
            }
            let t = (i as f64 + 0.5) / 100.0;
            if let Some(c) = reference.phones.iter().find(|c| c.start <= t && t < c.end) {
                kf_n += 1;
                kf_ok += usize::from(key(c.phone) == key(phone));
            }
        }
    }
    print!(
        "{:?}: keyframe accuracy {:.1}%, real-time factor {:.3}; phone/keyframe settled at lag",
        &args[3..],
        100.0 * kf_ok as f64 / kf_n.max(1) as f64,
        started.elapsed().as_secs_f64() / audio_seconds.max(1e-9)
    );
    for k in 0..LAGS.len() {
        print!(
            " {} ms {:.1}/{:.1}%",
            LAGS[k] * 10,
            100.0 * stable[k] as f64 / frames.max(1) as f64,
            100.0 * stable_key[k] as f64 / frames.max(1) as f64
        );
    }
    println!();
    Ok(())
}
