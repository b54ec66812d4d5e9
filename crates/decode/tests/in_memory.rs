//! WAV in memory: `encode_wav_16bit` and `read_bytes_16k` (what the speech engines and the
//! chat's voice messages go through), and a header read for its length alone (what
//! `xsheet_eval`'s real-time factor takes), with the cases `xsheet_eval`'s own reader had.

mod common;

use common::{build_wav, TempDir, WavHeader};
use xsheet_core::Error;
use xsheet_decode::{encode_wav_16bit, read_bytes_16k, WavSource};

#[test]
fn encoded_speech_reads_back_sample_for_sample() {
    let samples: Vec<i16> = (0..1600)
        .map(|i| ((i * 37) % 20_000 - 10_000) as i16)
        .collect();
    let wav = encode_wav_16bit(&samples, 16_000).expect("encodes");
    // The canonical 44-byte PCM header, then the samples, little-endian.
    assert_eq!(wav.len(), 44 + 2 * samples.len());
    assert_eq!(&wav[..4], b"RIFF");
    assert_eq!(&wav[8..16], b"WAVEfmt ");
    assert_eq!(
        u32::from_le_bytes([wav[24], wav[25], wav[26], wav[27]]),
        16_000
    );
    let audio = read_bytes_16k(wav, "speech").expect("reads");
    assert_eq!(audio.rate, 16_000);
    assert_eq!(audio.to_i16(), samples);
    assert!(audio.warnings().is_empty());
    // At another rate it is resampled to 16 kHz.
    let wav = encode_wav_16bit(&vec![0; 22_050], 22_050).expect("encodes");
    let audio = read_bytes_16k(wav, "speech").expect("reads");
    assert_eq!(audio.source.sample_rate, 22_050);
    assert_eq!(audio.samples.len(), 16_000);
}

#[test]
fn bytes_that_are_no_wav_are_errors_naming_them() {
    let e = read_bytes_16k(b"hello".to_vec(), "the voice message").expect_err("not a WAV");
    assert!(matches!(e, Error::Parse { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with("the voice message: not a WAV"),
        "{e}"
    );
}

#[test]
fn the_header_gives_rate_and_length_past_other_chunks() {
    let dir = TempDir::new("in-memory");
    // 0.5 s of 16-bit mono, an odd-sized chunk (padded) before the data.
    let header = WavHeader {
        extra_chunks: b"LIST\x03\0\0\0abc\0".to_vec(),
        ..WavHeader::default()
    };
    let path = dir.write("ok.wav", &build_wav(&header, &[0; 16_000]));
    let source = WavSource::open(&path).expect("opens");
    let info = source.info();
    assert_eq!(
        (info.sample_rate, info.channels, info.frames),
        (16_000, 1, 8_000)
    );
    assert!((info.duration_secs() - 0.5).abs() < 1e-12);
    // A data chunk before any fmt chunk, and a file that is no WAV: errors naming the file.
    let bad = dir.write("bad.wav", b"RIFF\0\0\0\0WAVEdata\0\0\0\0");
    let e = WavSource::open(&bad).expect_err("no fmt");
    assert!(e.to_string().contains("bad.wav"), "{e}");
    assert!(e.to_string().contains("before any fmt chunk"), "{e}");
    std::fs::write(&bad, b"hello").expect("write");
    assert!(WavSource::open(&bad).is_err());
}
