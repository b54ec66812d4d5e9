//! Fuzzing the WAV reader with proptest: arbitrary bytes, and valid files with damaged headers
//! and data, must give `Ok` or an error naming the input — never a panic — and what reads must
//! be in [-1, 1], of the length the header promises. More cases:
//! `PROPTEST_CASES=5000 cargo test -p xsheet-decode --test fuzz`.

mod common;

use std::io::Cursor;

use common::*;
use proptest::prelude::*;
use xsheet_decode::WavSource;

const NAME: &str = "fuzz.wav";

/// Reads `bytes` through the whole pipeline and checks what comes out.
fn check(bytes: &[u8]) {
    let mut source = match WavSource::from_reader(Cursor::new(bytes.to_vec()), NAME) {
        Ok(s) => s,
        Err(e) => return drain::assert_named(&e, NAME),
    };
    let info = source.info().clone();
    assert!(info.channels > 0 && info.sample_rate > 0);
    assert!(info.frames <= bytes.len() as u64);
    let _ = info.to_string();
    // Rates with no small common factor with 16 kHz take long FFTs, built in about a second in a
    // debug build (0.1 s in release); the reading itself is the same as for any rate, so the
    // harness skips reading those and keeps its pace (`uncommon_rates` covers them).
    if drain::input_chunk(&source) > 20_000 {
        return;
    }
    match drain::drain(&mut source, u64::MAX) {
        Ok(total) => assert_eq!(total, info.output_len(), "{info}"),
        Err(e) => drain::assert_named(&e, NAME),
    }
}

/// Small valid files of several kinds, to damage (made once).
fn seeds() -> &'static [Vec<u8>] {
    static SEEDS: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(make_seeds)
}

fn make_seeds() -> Vec<Vec<u8>> {
    let short = |rate: u32, ch: usize| -> Vec<f64> {
        let w = layout(ch);
        synth(rate, ch, 300, |t, c| {
            reference(t + 0.5) + w[c] * side(t + 0.5)
        })
    };
    let mut v = vec![
        wav_bytes(16000, 1, Enc::I16, Form::Plain, &short(16000, 1)),
        wav_bytes(44100, 2, Enc::I8, Form::Plain, &short(44100, 2)),
        wav_bytes(48000, 6, Enc::F32, Form::Extensible, &short(48000, 6)),
        wav_bytes(22050, 1, Enc::I24, Form::Extensible, &short(22050, 1)),
        wav_bytes(8000, 2, Enc::I32, Form::Plain, &short(8000, 2)),
        wav_bytes(16000, 1, Enc::F32, Form::Plain, &short(16000, 1)),
    ];
    v.push(build_wav(
        &WavHeader {
            extra_chunks: b"LIST\x05\x00\x00\x00INFOa\x00fact\x04\x00\x00\x00\x10\x00\x00\x00"
                .to_vec(),
            ..WavHeader::default()
        },
        &pcm16(&short(16000, 1)),
    ));
    v
}

#[derive(Debug, Clone)]
enum Edit {
    /// Sets one byte (positions modulo the length; biased to the header by the strategy).
    Byte(usize, u8),
    /// Writes a little-endian u16 that headers find hard.
    U16(usize, u16),
    /// Writes a little-endian u32 that headers find hard.
    U32(usize, u32),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
}

fn nasty_u16() -> impl Strategy<Value = u16> {
    prop_oneof![
        Just(0u16),
        Just(1),
        Just(2),
        Just(3),
        Just(6),
        Just(7),
        Just(8),
        Just(12),
        Just(16),
        Just(20),
        Just(22),
        Just(24),
        Just(32),
        Just(64),
        Just(0x7fff),
        Just(0xfffe),
        Just(0xffff),
        any::<u16>(),
    ]
}

fn nasty_u32() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0u32),
        Just(1),
        Just(7999),
        Just(8000),
        Just(11025),
        Just(16000),
        Just(44100),
        Just(48000),
        Just(192000),
        Just(192001),
        Just(0x7fff_ffff),
        Just(0xffff_fffe),
        Just(u32::MAX),
        any::<u32>(),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let header_pos = prop_oneof![3 => 0usize..72, 1 => any::<usize>()];
    prop_oneof![
        (header_pos.clone(), any::<u8>()).prop_map(|(p, b)| Edit::Byte(p, b)),
        (header_pos.clone(), nasty_u16()).prop_map(|(p, v)| Edit::U16(p, v)),
        (header_pos.clone(), nasty_u32()).prop_map(|(p, v)| Edit::U32(p, v)),
        any::<usize>().prop_map(Edit::Truncate),
        (
            header_pos.clone(),
            prop_oneof![
                Just(b"LIST".to_vec()),
                Just(b"fmt ".to_vec()),
                Just(b"data".to_vec()),
                Just(b"\x01\x00\x00\x00".to_vec()),
                prop::collection::vec(any::<u8>(), 0..12),
            ]
        )
            .prop_map(|(p, b)| Edit::Insert(p, b)),
        (header_pos, 0usize..16).prop_map(|(p, n)| Edit::Delete(p, n)),
    ]
}

fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for e in edits {
        let len = b.len().max(1);
        match e {
            Edit::Byte(p, v) => {
                if !b.is_empty() {
                    let p = p % len;
                    b[p] = *v;
                }
            }
            Edit::U16(p, v) => {
                let p = p % len;
                for (i, x) in v.to_le_bytes().into_iter().enumerate() {
                    if p + i < b.len() {
                        b[p + i] = x;
                    }
                }
            }
            Edit::U32(p, v) => {
                let p = p % len;
                for (i, x) in v.to_le_bytes().into_iter().enumerate() {
                    if p + i < b.len() {
                        b[p + i] = x;
                    }
                }
            }
            Edit::Truncate(n) => b.truncate(n % (b.len() + 1)),
            Edit::Insert(p, bytes) => {
                let p = p % (b.len() + 1);
                b.splice(p..p, bytes.iter().copied());
            }
            Edit::Delete(p, n) => {
                let p = p % (b.len() + 1);
                let end = (p + n).min(b.len());
                b.drain(p..end);
            }
        }
    }
    b
}

/// 256 cases (or `PROPTEST_CASES`), and no files of failures left behind.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        check(&bytes);
    }

    #[test]
    fn riff_wave_then_anything_never_panics(tail in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut b = b"RIFF\x00\x01\x00\x00WAVE".to_vec();
        b.extend_from_slice(&tail);
        check(&b);
    }

    #[test]
    fn damaged_valid_files_never_panic(
        seed in 0usize..7,
        edits in prop::collection::vec(edit(), 1..5),
    ) {
        let seeds = seeds();
        let b = mutate(&seeds[seed % seeds.len()], &edits);
        check(&b);
    }
}

/// The seeds themselves read, and so does each with its header cut at every byte.
#[test]
fn every_truncation_of_every_seed() {
    for seed in seeds() {
        for n in 0..seed.len().min(120) {
            check(&seed[..n]);
        }
        check(seed);
    }
}
