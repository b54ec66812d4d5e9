//! Damaged, truncated, foreign, empty and silent files: a clear error naming the file and what
//! was wrong, or a clear result — never a panic.

mod common;

use std::path::Path;

use common::*;
use xsheet_core::Error;
use xsheet_decode::{read_all_16k, WavSource};

/// A small valid file: 0.1 s of the test signal, 16-bit mono at 22.05 kHz.
fn valid() -> Vec<u8> {
    let mut s = test_signal(22050, 1);
    s.truncate(2205);
    wav_bytes(22050, 1, Enc::I16, Form::Plain, &s)
}

/// Reads `bytes` as a file called `name` and returns the error message, which must name it.
fn error_of(dir: &TempDir, name: &str, bytes: &[u8]) -> String {
    let path = dir.write(name, bytes);
    let e = match read_all_16k(&path) {
        Ok(a) => panic!(
            "{name}: read {} samples, expected an error",
            a.samples.len()
        ),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())),
        "{name}: the message does not start with the file name: {msg}"
    );
    assert!(matches!(e, Error::Parse { .. }), "{name}: {e:?}");
    msg
}

fn assert_says(msg: &str, what: &str) {
    assert!(msg.contains(what), "expected {what:?} in: {msg}");
}

#[test]
fn non_wav_files_say_so() {
    let dir = TempDir::new("bad-nonwav");
    let m = error_of(
        &dir,
        "text.wav",
        b"this is not a WAV file, just some text\n",
    );
    assert_says(
        &m,
        "not a WAV or Ogg Vorbis file (no RIFF or OggS header; it starts with \"this is \")",
    );
    let m = error_of(&dir, "empty.wav", b"");
    assert_says(&m, "not a WAV file: the file is empty (0 bytes)");
    let m = error_of(&dir, "avi.wav", b"RIFF\x04\x00\x00\x00AVI LIST");
    assert_says(
        &m,
        "not a WAV file (a RIFF file of form \"AVI \", not \"WAVE\")",
    );
    let m = error_of(&dir, "rifx.wav", b"RIFX\x00\x00\x00\x24WAVEfmt ");
    assert_says(&m, "unsupported format: big-endian RIFX WAV");
    let m = error_of(&dir, "rf64.wav", b"RF64\xff\xff\xff\xffWAVEds64");
    assert_says(&m, "unsupported format: RF64 (64-bit WAV)");
    // Random bytes (a fixed xorshift stream, so the test is repeatable).
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let m = error_of(&dir, "random.wav", &random);
    assert_says(&m, "not a WAV or Ogg Vorbis file (no RIFF or OggS header");
}

#[test]
fn truncated_headers_say_where_they_end() {
    let dir = TempDir::new("bad-trunc-header");
    let v = valid();
    let m = error_of(&dir, "t2.wav", &v[..2]);
    assert_says(
        &m,
        "truncated header: the file ends after 2 bytes, inside the RIFF header",
    );
    let m = error_of(&dir, "t10.wav", &v[..10]);
    assert_says(
        &m,
        "truncated header: the file ends after 10 bytes, inside the RIFF header",
    );
    let m = error_of(&dir, "t12.wav", &v[..12]);
    assert_says(
        &m,
        "truncated header: the file ends after 12 bytes, before the fmt chunk",
    );
    let m = error_of(&dir, "t30.wav", &v[..30]);
    assert_says(
        &m,
        "truncated header: the fmt chunk says 16 bytes but the file ends after 30",
    );
    let m = error_of(&dir, "t40.wav", &v[..40]);
    assert_says(&m, "truncated header: the file ends after 40 bytes, after the fmt chunk, before any data chunk");
}

#[test]
fn truncated_data_decodes_what_is_there() {
    let dir = TempDir::new("bad-trunc-data");
    let v = valid();
    let full = read_all_16k(dir.write("full.wav", &v)).expect("full");
    // Cut in the middle of a sample: 1000 whole frames and one stray byte are left.
    let cut = 44 + 2000 + 1;
    let path = dir.write("cut.wav", &v[..cut]);
    let audio = read_all_16k(&path).expect("a truncated file still reads");
    let info = &audio.source;
    assert!(info.truncated);
    assert_eq!(info.frames, 1000);
    assert_eq!(info.declared_frames, 2205);
    assert_eq!(info.warnings.len(), 1);
    let w = info.warnings[0].to_string();
    assert_eq!(
        w,
        format!(
            "{}: truncated: the data chunk's header promises 4410 bytes (2205 samples, 0.100 s at \
             22050 Hz) but the file holds 2001 bytes of it (1000 whole samples, 0.045 s); decoding \
             the 1000 that are there, 0.055 s are missing",
            path.display()
        )
    );
    assert_eq!(audio.samples.len(), expected_len(1000, 22050));
    // Up to a few ms before the cut, it is the same signal as the whole file's.
    let same = audio.samples.len() - 80;
    let diff = audio.samples[..same]
        .iter()
        .zip(&full.samples)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(diff < 1e-3, "differs by {diff}");
    // A data chunk cut to nothing at all.
    let audio = read_all_16k(dir.write("cut0.wav", &v[..44])).expect("reads");
    assert!(audio.source.truncated);
    assert!(audio.samples.is_empty());
}

fn header(h: WavHeader) -> Vec<u8> {
    build_wav(&h, &[0u8; 64])
}

#[test]
fn impossible_formats_are_named() {
    let dir = TempDir::new("bad-fmt");
    let cases: Vec<(&str, WavHeader, &str)> = vec![
        (
            "zero-channels.wav",
            WavHeader {
                channels: 0,
                block_align: Some(2),
                ..WavHeader::default()
            },
            "invalid WAV: the fmt chunk says 0 channels",
        ),
        (
            "zero-rate.wav",
            WavHeader {
                rate: 0,
                ..WavHeader::default()
            },
            "invalid WAV: the fmt chunk says a sample rate of 0 Hz",
        ),
        (
            "4khz.wav",
            WavHeader {
                rate: 4000,
                ..WavHeader::default()
            },
            "unsupported sample rate: 4000 Hz (xsheet reads 8000 to 192000 Hz)",
        ),
        (
            "384khz.wav",
            WavHeader {
                rate: 384_000,
                ..WavHeader::default()
            },
            "unsupported sample rate: 384000 Hz",
        ),
        (
            "12bit.wav",
            WavHeader {
                container_bits: 12,
                valid_bits: 12,
                block_align: Some(2),
                ..WavHeader::default()
            },
            "unsupported format: 12-bit integer PCM (xsheet reads 8-, 16-, 24- and 32-bit integer and 32-bit float WAV)",
        ),
        (
            "zero-bits.wav",
            WavHeader {
                container_bits: 0,
                valid_bits: 0,
                block_align: Some(2),
                ..WavHeader::default()
            },
            "invalid WAV: the fmt chunk says 0 bits per sample",
        ),
        (
            "f64.wav",
            WavHeader {
                float: true,
                container_bits: 64,
                valid_bits: 64,
                ..WavHeader::default()
            },
            "unsupported format: 64-bit float",
        ),
        (
            "adpcm.wav",
            WavHeader {
                tag: Some(2),
                container_bits: 4,
                ..WavHeader::default()
            },
            "unsupported format: Microsoft ADPCM (format tag 0x0002)",
        ),
        (
            "mulaw-ext.wav",
            WavHeader {
                form: Form::Extensible,
                tag: Some(7),
                container_bits: 8,
                valid_bits: 8,
                ..WavHeader::default()
            },
            "unsupported format: mu-law (format tag 0x0007) in WAVE_FORMAT_EXTENSIBLE",
        ),
        (
            "mp3.wav",
            WavHeader {
                tag: Some(0x55),
                ..WavHeader::default()
            },
            "unsupported format: MPEG Layer 3 (MP3) (format tag 0x0055)",
        ),
        (
            "align.wav",
            WavHeader {
                channels: 2,
                block_align: Some(3),
                ..WavHeader::default()
            },
            "invalid WAV: the block align is 3 bytes, but 2 channel(s) of 16-bit samples take 4",
        ),
        (
            "valid-bits.wav",
            WavHeader {
                form: Form::Extensible,
                valid_bits: 20,
                ..WavHeader::default()
            },
            "invalid WAV: 20 valid bits do not fit in a 16-bit sample",
        ),
    ];
    for (name, h, want) in cases {
        let m = error_of(&dir, name, &header(h));
        assert_says(&m, want);
    }
}

#[test]
fn damaged_chunk_structure_is_named() {
    let dir = TempDir::new("bad-chunks");
    let v = valid();
    // The data chunk before the fmt chunk.
    let mut d = b"RIFF\x00\x00\x00\x00WAVEdata\x04\x00\x00\x00\x00\x00\x00\x00".to_vec();
    d.extend_from_slice(&v[12..36]);
    let m = error_of(&dir, "data-first.wav", &d);
    assert_says(&m, "invalid WAV: the data chunk comes before any fmt chunk");
    // A fmt chunk too short to be one.
    let mut s = v.clone();
    s[16] = 14;
    let m = error_of(&dir, "short-fmt.wav", &s);
    assert_says(
        &m,
        "invalid WAV: the fmt chunk is 14 bytes long, it needs at least 16",
    );
    // Garbage where a chunk should start.
    let mut g = v[..36].to_vec();
    g.extend_from_slice(&[0xff, 0x00, 0x13, 0x07, 1, 0, 0, 0]);
    g.extend_from_slice(&v[36..]);
    let m = error_of(&dir, "garbage-chunk.wav", &g);
    assert_says(
        &m,
        "invalid WAV: a chunk at byte 36 has the id \"\\xff\\x00\\x13\\x07\"",
    );
    // A chunk that claims more than the file holds, before the data chunk.
    let mut l = v[..36].to_vec();
    l.extend_from_slice(b"LIST\x00\x00\x01\x00abc");
    let m = error_of(&dir, "long-list.wav", &l);
    assert_says(
        &m,
        "truncated header: the \"LIST\" chunk says 65536 bytes but the file ends after 47, before any data chunk",
    );
}

#[test]
fn odd_but_readable_files_warn() {
    let dir = TempDir::new("odd");
    let signal: Vec<f64> = test_signal(16000, 1).into_iter().take(1000).collect();
    let data = pcm16(&signal);
    // A LIST chunk of odd size (padded), and one whose writer forgot the pad byte.
    for pad in [true, false] {
        let mut extra = b"LIST\x03\x00\x00\x00abc".to_vec();
        if pad {
            extra.push(0);
        }
        let bytes = build_wav(
            &WavHeader {
                extra_chunks: extra,
                ..WavHeader::default()
            },
            &data,
        );
        let audio = read_all_16k(dir.write("list.wav", &bytes)).expect("reads");
        assert_eq!(audio.samples.len(), 1000, "pad {pad}");
        assert!(audio.source.warnings.is_empty());
    }
    // The unknown size a streaming recorder writes.
    let bytes = build_wav(
        &WavHeader {
            data_size: Some(u32::MAX),
            ..WavHeader::default()
        },
        &data,
    );
    let audio = read_all_16k(dir.write("stream.wav", &bytes)).expect("reads");
    assert_eq!(audio.samples.len(), 1000);
    assert!(audio.source.warnings[0]
        .message
        .starts_with("the data chunk's size is unknown"));
    // A data chunk that ends in the middle of a frame (stereo, 3 stray bytes).
    let mut odd = pcm16(&[0.1, 0.1, 0.2, 0.2]);
    odd.extend_from_slice(&[1, 2, 3]);
    let bytes = build_wav(
        &WavHeader {
            channels: 2,
            ..WavHeader::default()
        },
        &odd,
    );
    let audio = read_all_16k(dir.write("stray.wav", &bytes)).expect("reads");
    assert_eq!(audio.samples.len(), 2);
    assert_eq!(
        audio.source.warnings[0].message,
        "the data chunk ends in the middle of a frame; its last 3 byte(s) are ignored"
    );
    // A wrong byte rate.
    let mut bytes = build_wav(&WavHeader::default(), &data);
    bytes[28] ^= 1;
    let audio = read_all_16k(dir.write("byterate.wav", &bytes)).expect("reads");
    assert_eq!(audio.samples.len(), 1000);
    assert!(audio.source.warnings[0]
        .message
        .contains("the byte rate is ignored"));
}

#[test]
fn zero_length_and_silent_files_are_results() {
    let dir = TempDir::new("silent");
    for rate in [16000u32, 44100, 8000] {
        let empty = wav_bytes(rate, 2, Enc::I16, Form::Plain, &[]);
        let audio = read_all_16k(dir.write("empty.wav", &empty)).expect("zero frames read");
        assert!(audio.samples.is_empty());
        assert_eq!(audio.source.frames, 0);
        assert!(audio.is_silent());
        let mut source = WavSource::open(dir.path().join("empty.wav")).expect("open");
        let mut out = Vec::new();
        assert_eq!(source.read_chunk(&mut out).expect("read"), 0);
        assert_eq!(source.read_chunk(&mut out).expect("read again"), 0);
    }
    let zeros = vec![0.0; 44100];
    let audio = read_all_16k(dir.write(
        "zeros.wav",
        &wav_bytes(44100, 1, Enc::I16, Form::Plain, &zeros),
    ))
    .expect("reads");
    assert_eq!(audio.samples.len(), 16000);
    assert!(audio.is_silent());
    assert_eq!(audio.peak_dbfs(), f32::NEG_INFINITY);
    // -70 dBFS of tone is silent; -50 dBFS is not.
    for (db, silent) in [(-70.0, true), (-50.0, false)] {
        let a = 10f64.powf(db / 20.0);
        let s: Vec<f64> = (0..48000)
            .map(|n| a * (n as f64 * 440.0 * std::f64::consts::TAU / 48000.0).sin())
            .collect();
        let audio = read_all_16k(dir.write(
            "quiet.wav",
            &wav_bytes(48000, 1, Enc::I24, Form::Extensible, &s),
        ))
        .expect("reads");
        assert_eq!(audio.is_silent(), silent, "{db} dBFS");
    }
}

#[test]
fn float_overs_and_nans_are_clamped() {
    let dir = TempDir::new("overs");
    let s = [0.5, 1.5, -3.0, f64::NAN, f64::INFINITY, -0.25, 0.0, 0.0];
    let bytes = wav_bytes(16000, 1, Enc::F32, Form::Plain, &s);
    let path = dir.write("overs.wav", &bytes);
    let mut source = WavSource::open(&path).expect("open");
    let mut out = Vec::new();
    while source.read_chunk(&mut out).expect("read") > 0 {}
    assert_eq!(out, vec![0.5, 1.0, -1.0, 0.0, 0.0, -0.25, 0.0, 0.0]);
    assert_eq!(source.clipped_samples(), 2);
    // Resampled, the output stays in [-1, 1] too.
    let loud: Vec<f64> = (0..4410)
        .map(|n| if n % 20 < 10 { 4.0 } else { -4.0 })
        .collect();
    let audio = read_all_16k(dir.write(
        "square.wav",
        &wav_bytes(44100, 1, Enc::F32, Form::Plain, &loud),
    ))
    .expect("reads");
    assert!(audio.samples.iter().all(|s| (-1.0..=1.0).contains(s)));
}

#[test]
fn missing_files_are_io_errors_naming_the_file() {
    let dir = TempDir::new("missing");
    let path = dir.path().join("no-such.wav");
    let e = WavSource::open(&path).expect_err("no file");
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().starts_with(&format!("{}: ", path.display())));
    let e = read_all_16k(Path::new(dir.path())).expect_err("a directory");
    assert!(e.to_string().starts_with(&dir.path().display().to_string()));
}
