//! End to end through cpal and a real ALSA PCM: the ALSA `file` plugin's `infile` over the
//! `null` plugin plays a raw S16_LE 16 kHz mono copy of `fixtures/love.wav` as a capture device.
//!
//! The test's own ALSA configuration is the top-level one (`ALSA_CONFIG_PATH`); it includes the
//! system's `alsa.conf` and adds the PCM, with a hint so that cpal's device enumeration lists it.
//! Alone in its test binary, because it sets an environment variable.

use std::time::{Duration, Instant};

use xsheet_device::{Capture, CaptureConfig, Recv, SampleFormat};

const PCM: &str = "xsheet_fixture";

#[test]
fn captures_a_file_through_an_alsa_pcm() {
    let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/love.wav");
    let wav = std::fs::read(fixture).expect("fixture");
    // love.wav is a plain 44-byte-header PCM WAV: 16-bit mono 16 kHz.
    assert_eq!(&wav[36..40], b"data");
    let raw = &wav[44..];
    let want: Vec<f32> = raw
        .chunks_exact(2)
        .map(|b| f32::from(i16::from_le_bytes([b[0], b[1]])) / 32768.0)
        .collect();

    let dir = std::env::temp_dir().join(format!("xsheet-device-alsa-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let raw_path = dir.join("love.raw");
    std::fs::write(&raw_path, raw).expect("raw");
    let conf = dir.join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "</usr/share/alsa/alsa.conf>\n\
             pcm.{PCM} {{\n\
             \x20   type file\n\
             \x20   slave.pcm \"null\"\n\
             \x20   file \"/dev/null\"\n\
             \x20   infile \"{}\"\n\
             \x20   format \"raw\"\n\
             \x20   hint {{ show on description \"xsheet test fixture\" }}\n\
             }}\n",
            raw_path.display()
        ),
    )
    .expect("conf");
    std::env::set_var("ALSA_CONFIG_PATH", &conf);

    let devices = xsheet_device::list_devices().expect("devices");
    let listed = devices
        .iter()
        .find(|d| d.name == PCM)
        .unwrap_or_else(|| panic!("{PCM} not listed: {devices:?}"));
    assert!(
        listed
            .configs
            .iter()
            .any(|c| c.format == SampleFormat::I16 && (c.min_rate..=c.max_rate).contains(&16_000)),
        "{listed}"
    );

    // The null PCM is not paced: it delivers as fast as it is read. A queue as long as the
    // file keeps all of it however far the consumer lags; later chunks may be dropped.
    let mut input = Capture::open_with(&CaptureConfig {
        device: Some(PCM.into()),
        sample_rate: Some(16_000),
        channels: Some(1),
        sample_format: Some(SampleFormat::I16),
        queue_chunks: want.len() / 160 + 8,
        ..CaptureConfig::default()
    })
    .expect("open the ALSA PCM");
    assert_eq!(input.info().rate, 16_000);
    assert_eq!(input.output_delay_samples(), 160);
    assert_eq!(input.output_delay(), 0.01);
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while got.len() < want.len() {
        assert!(
            Instant::now() < deadline,
            "captured only {} samples",
            got.len()
        );
        match input
            .recv_timeout(Duration::from_millis(200))
            .expect("no device error")
        {
            Recv::Chunk(c) => {
                if c.start_sample as usize == got.len() {
                    got.extend_from_slice(&c.samples);
                } else {
                    panic!("gap at {} (chunk starts at {})", got.len(), c.start_sample);
                }
            }
            Recv::Timeout => {}
            Recv::Ended => panic!("the stream ended after {} samples", got.len()),
            other => panic!("{other:?}"),
        }
    }
    input.stop();
    // The 16 kHz path is a passthrough, and the PCM starts at the file's first byte.
    assert_eq!(&got[..want.len()], &want[..]);
    let _ = std::fs::remove_dir_all(&dir);
}
