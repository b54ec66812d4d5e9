//! A WAV file cut short, written here with hound and then cut: its header promises more data
//! than the file holds. It reads, with a warning that gives both lengths, and what is read is
//! exactly what is there.

use std::path::{Path, PathBuf};

use xsheet_decode::{read_all_16k, WavSource};

/// A folder of its own under the temporary folder, removed at the end.
struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str) -> Dir {
        let d = std::env::temp_dir().join(format!(
            "xsheet-decode-truncated-{tag}-{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&d).expect("temporary folder");
        Dir(d)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes `samples` (interleaved) with hound and returns the file's bytes.
fn write_wav(path: &Path, rate: u32, channels: u16, samples: &[i16]) -> Vec<u8> {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).expect("create");
    for &s in samples {
        w.write_sample(s).expect("write");
    }
    w.finalize().expect("finalize");
    std::fs::read(path).expect("read back")
}

/// Where the data chunk's bytes start.
fn data_start(bytes: &[u8]) -> usize {
    bytes
        .windows(4)
        .position(|w| w == b"data")
        .expect("a data chunk")
        + 8
}

/// A signal with a different value at every sample, so that a shift or a lost sample shows.
fn signal(n: usize) -> Vec<i16> {
    (0..n)
        .map(|k| (((k * 7919) % 60_000) as i32 - 30_000) as i16)
        .collect()
}

#[test]
fn a_truncated_mono_file_says_both_lengths_and_reads_what_is_there() {
    let dir = Dir::new("mono");
    let path = dir.0.join("cut.wav");
    // One second at 16 kHz (no resampling, so the samples come out as they went in).
    let written = signal(16_000);
    let bytes = write_wav(&path, 16_000, 1, &written);
    let start = data_start(&bytes);
    assert_eq!(bytes.len(), start + 32_000);
    // Cut after 6000 samples and one byte of the next: 12001 bytes of data are left.
    std::fs::write(&path, &bytes[..start + 12_001]).expect("cut");

    let source = WavSource::open(&path).expect("a truncated file still opens");
    let warnings = source.warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let message = &warnings[0].message;
    for said in [
        "promises 32000 bytes (16000 samples, 1.000 s at 16000 Hz)",
        "the file holds 12001 bytes of it (6000 whole samples, 0.375 s)",
        "0.625 s are missing",
    ] {
        assert!(message.contains(said), "{said:?} not in {message:?}");
    }
    // The warning names the file.
    assert!(
        warnings[0]
            .to_string()
            .starts_with(&path.display().to_string()),
        "{}",
        warnings[0]
    );
    let info = source.info();
    assert!(info.truncated);
    assert_eq!((info.frames, info.declared_frames), (6000, 16_000));
    assert_eq!(info.warnings, warnings);

    let audio = read_all_16k(&path).expect("reads");
    assert_eq!(audio.warnings(), warnings);
    assert_eq!(audio.samples.len(), 6000);
    for (k, (&got, &put)) in audio.samples.iter().zip(&written).enumerate() {
        assert_eq!(got, f32::from(put) / 32_768.0, "sample {k}");
    }
    assert_eq!(audio.to_i16(), written[..6000]);
}

#[test]
fn a_truncated_stereo_file_counts_samples_per_channel() {
    let dir = Dir::new("stereo");
    let path = dir.0.join("cut.wav");
    // One second of 44.1 kHz stereo: 44100 frames of 4 bytes.
    let written = signal(2 * 44_100);
    let bytes = write_wav(&path, 44_100, 2, &written);
    let start = data_start(&bytes);
    assert_eq!(bytes.len(), start + 176_400);
    // Cut after half a second and three bytes of the next frame.
    std::fs::write(&path, &bytes[..start + 88_203]).expect("cut");

    let source = WavSource::open(&path).expect("opens");
    let message = source
        .warnings()
        .iter()
        .map(|w| w.message.as_str())
        .collect::<Vec<_>>()
        .join("; ");
    for said in [
        "promises 176400 bytes (44100 samples per channel, 1.000 s at 44100 Hz)",
        "the file holds 88203 bytes of it (22050 whole samples per channel, 0.500 s)",
        "0.500 s are missing",
    ] {
        assert!(message.contains(said), "{said:?} not in {message:?}");
    }
    assert_eq!(source.info().frames, 22_050);

    // Resampled to 16 kHz: half a second is 8000 samples.
    let audio = read_all_16k(&path).expect("reads");
    assert_eq!(audio.samples.len(), 8000);
    assert_eq!(audio.warnings(), source.warnings());
}

#[test]
fn a_whole_file_has_no_warning() {
    let dir = Dir::new("whole");
    let path = dir.0.join("whole.wav");
    let written = signal(1600);
    write_wav(&path, 16_000, 1, &written);
    let source = WavSource::open(&path).expect("opens");
    assert!(source.warnings().is_empty(), "{:?}", source.warnings());
    assert!(!source.info().truncated);
    let audio = read_all_16k(&path).expect("reads");
    assert!(audio.warnings().is_empty());
    assert_eq!(audio.to_i16(), written);
}
