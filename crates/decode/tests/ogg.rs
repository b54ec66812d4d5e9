//! Ogg Vorbis: `fixtures/movie.ogg` was made from `fixtures/movie.wav` by sox (see
//! fixtures/README.md), so it must decode to the WAV's length and, lossy as Vorbis is, to nearly
//! its samples. Damaged and foreign Ogg files give errors naming the file.

mod common;

use std::path::PathBuf;

use common::TempDir;
use xsheet_core::Error;
use xsheet_decode::{read_all_16k, Container, WavSource};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

#[test]
fn movie_ogg_decodes_to_the_wav_it_was_made_from() {
    let wav = read_all_16k(fixture("movie.wav")).expect("wav");
    let ogg = read_all_16k(fixture("movie.ogg")).expect("ogg");
    assert_eq!(ogg.source.container, Container::OggVorbis);
    assert_eq!(ogg.source.format_name(), "Ogg Vorbis");
    assert_eq!(ogg.source.sample_rate, 16_000);
    assert_eq!(ogg.source.channels, 1);
    // Gapless: exactly the frames that were encoded (sox's soxi says 34401 for both).
    assert_eq!(ogg.source.frames, wav.source.frames);
    assert_eq!(ogg.samples.len(), wav.samples.len());
    // Nearly the same samples: the error is some 20 dB below the signal, and no delay (the
    // best lag is 0).
    let energy: f64 = wav.samples.iter().map(|&s| f64::from(s).powi(2)).sum();
    let error_at = |lag: i64| -> f64 {
        wav.samples
            .iter()
            .enumerate()
            .filter_map(|(i, &w)| {
                let j = i as i64 + lag;
                (0..ogg.samples.len() as i64)
                    .contains(&j)
                    .then(|| (f64::from(w) - f64::from(ogg.samples[j as usize])).powi(2))
            })
            .sum()
    };
    let snr = 10.0 * (energy / error_at(0)).log10();
    assert!(snr > 15.0, "SNR {snr:.1} dB");
    for lag in [-2, -1, 1, 2] {
        assert!(error_at(lag) > error_at(0), "lag {lag} fits better than 0");
    }
}

#[test]
fn ogg_is_told_by_its_content_not_its_name() {
    let dir = TempDir::new("ogg-named-wav");
    let bytes = std::fs::read(fixture("movie.ogg")).expect("read");
    let path = dir.write("really-ogg.wav", &bytes);
    let audio = read_all_16k(&path).expect("decodes");
    assert_eq!(audio.source.container, Container::OggVorbis);
    assert_eq!(audio.samples.len(), 34_401);
}

#[test]
fn streamed_in_chunks_as_a_wav_is() {
    let whole = read_all_16k(fixture("movie.ogg")).expect("ogg");
    let mut source = WavSource::open(fixture("movie.ogg")).expect("open");
    let mut all = Vec::new();
    let mut chunk = Vec::new();
    loop {
        chunk.clear();
        if source.read_chunk(&mut chunk).expect("chunk") == 0 {
            break;
        }
        all.extend_from_slice(&chunk);
    }
    assert_eq!(all, whole.samples);
    assert_eq!(source.info().output_len(), all.len() as u64);
}

fn error_of(dir: &TempDir, name: &str, bytes: &[u8]) -> String {
    let path = dir.write(name, bytes);
    let e = read_all_16k(&path).expect_err(name);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())),
        "{name}: {msg}"
    );
    assert!(matches!(e, Error::Parse { .. } | Error::Io { .. }), "{e:?}");
    msg
}

#[test]
fn damaged_ogg_files_say_so() {
    let dir = TempDir::new("ogg-bad");
    let good = std::fs::read(fixture("movie.ogg")).expect("read");
    // Only the capture pattern.
    let m = error_of(&dir, "magic.ogg", b"OggS");
    assert!(m.contains("Ogg Vorbis"), "{m}");
    // The first page cut in the middle: no stream header.
    let m = error_of(&dir, "cut.ogg", &good[..20]);
    assert!(m.contains("Ogg"), "{m}");
    // The identification header's "vorbis" signature spoiled: not a Vorbis stream.
    let mut foreign = good.clone();
    let at = foreign
        .windows(6)
        .position(|w| w == b"vorbis")
        .expect("vorbis header");
    foreign[at..at + 6].copy_from_slice(b"OpusHe");
    let m = error_of(&dir, "foreign.ogg", &foreign);
    assert!(m.contains("Vorbis"), "{m}");
}

#[test]
fn a_truncated_ogg_reads_what_it_holds() {
    let dir = TempDir::new("ogg-truncated");
    let good = std::fs::read(fixture("movie.ogg")).expect("read");
    let path = dir.write("half.ogg", &good[..good.len() / 2]);
    match read_all_16k(&path) {
        Ok(audio) => {
            assert!(audio.samples.len() < 34_401, "{}", audio.samples.len());
            assert!(audio.samples.iter().all(|s| (-1.0..=1.0).contains(s)));
        }
        Err(e) => assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        ),
    }
}

mod mutated {
    use super::*;
    use common::drain;
    use proptest::prelude::*;
    use std::io::Cursor;

    const NAME: &str = "fuzz.ogg";

    /// Reads damaged bytes through the whole pipeline: `Ok` with samples in [-1, 1] and no more
    /// than the last page promises, or an error naming the input; never a panic.
    fn check(bytes: Vec<u8>) {
        let mut source = match WavSource::from_reader(Cursor::new(bytes), NAME) {
            Ok(s) => s,
            Err(e) => return drain::assert_named(&e, NAME),
        };
        let promised = source.info().output_len();
        match drain::drain(&mut source, u64::MAX) {
            Ok(total) => assert!(total <= promised + 16, "{total} > {promised}"),
            Err(e) => drain::assert_named(&e, NAME),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn flipped_bytes(flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8)) {
            let mut bytes = std::fs::read(fixture("movie.ogg")).expect("read");
            for (at, x) in flips {
                let i = at % bytes.len();
                bytes[i] ^= x | 1;
            }
            check(bytes);
        }

        #[test]
        fn cut_anywhere(len in 0usize..14_440) {
            let bytes = std::fs::read(fixture("movie.ogg")).expect("read");
            check(bytes[..len.min(bytes.len())].to_vec());
        }
    }
}
