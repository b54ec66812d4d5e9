//! Every rate, sample format, channel layout and header form decodes to the same 16 kHz signal.
//!
//! The test signal (300 Hz + 1 kHz + a 100 Hz–3 kHz chirp, 1.5 s, 10 ms fades) is written with
//! hound at each rate and format, and read back through [`read_all_16k`]; the result is compared
//! with the signal computed directly at 16 kHz, ignoring 5 ms at each end.
//!
//! Tolerances, from the quantisation noise each format adds (the resampler's own error, measured
//! on float input, is far below all of them):
//! - ≥ 16-bit and float: SNR ≥ 70 dB. 16-bit rounding noise is Δ²/12 with Δ = 2⁻¹⁵ (-101 dB)
//!   against a signal of mean power 0.085 (-10.7 dB), so ≈ 90 dB is expected in the worst case
//!   (8 kHz mono, where all of the noise is in band); 70 dB leaves 20 dB for the resampler's
//!   passband ripple and the f32 arithmetic. (The issue asks for 40 dB.)
//! - 8-bit: SNR ≥ 38 dB. Δ = 2⁻⁷ gives noise of -53.1 dB, so 42.4 dB is expected at 8 kHz mono,
//!   and more where the resampler filters out the noise above 8 kHz (+4.4 dB from 44.1 kHz) or
//!   several channels average it (+3 dB for stereo); 38 dB leaves 4 dB for the noise not being
//!   quite white on a deterministic signal.
//! - Length: exactly `round(frames × 16000 / rate)`.
//! - Alignment: the cross-correlation peak with the reference within 0.1 sample of lag 0 (the
//!   issue asks for 1 sample; the SNR above already needs far better: a 3 kHz tone 0.1 sample
//!   off is only 21 dB clean).

mod common;

use common::*;
use xsheet_decode::{read_all_16k, SampleFormat, WavSource};

const SKIP: usize = 80; // 5 ms at 16 kHz

/// Every format and header form in mono; with `all_layouts`, in stereo and 5.1 too, else those
/// only in 16-bit and float (to keep the 96 and 192 kHz cases quick in debug builds).
fn check_rate(rate: u32, all_layouts: bool) {
    let dir = TempDir::new(&format!("formats-{rate}"));
    let frames = frames_at(rate);
    let want_len = expected_len(frames, rate);
    let want = reference_16k(want_len);
    let mut report = Vec::new();
    for channels in [1u16, 2, 6] {
        let signal = test_signal(rate, usize::from(channels));
        for enc in Enc::ALL {
            for form in [Form::Plain, Form::Extensible] {
                if channels > 1 && !all_layouts && (form == Form::Plain) == (enc == Enc::F32) {
                    continue;
                }
                if channels > 1 && !all_layouts && ![Enc::I16, Enc::F32].contains(&enc) {
                    continue;
                }
                let name = format!("{rate}-{channels}ch-{enc:?}-{form:?}.wav");
                let path = dir.write(&name, &wav_bytes(rate, channels, enc, form, &signal));
                let audio = read_all_16k(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
                let info = &audio.source;
                assert_eq!(info.sample_rate, rate, "{name}");
                assert_eq!(info.channels, channels, "{name}");
                assert_eq!(info.bits_per_sample, enc.bits(), "{name}");
                assert_eq!(info.extensible, form == Form::Extensible, "{name}");
                assert_eq!(
                    info.format,
                    if enc.is_float() {
                        SampleFormat::Float
                    } else {
                        SampleFormat::Int
                    },
                    "{name}"
                );
                assert_eq!(info.frames as usize, frames, "{name}");
                assert!(info.warnings.is_empty(), "{name}: {:?}", info.warnings);
                assert_eq!(audio.rate, 16000);
                assert_eq!(audio.samples.len(), want_len, "{name}: length");
                assert!(audio.samples.iter().all(|s| (-1.0..=1.0).contains(s)));
                let snr = snr_db(&audio.samples, &want, SKIP);
                let floor = if enc == Enc::I8 { 38.0 } else { 70.0 };
                assert!(snr >= floor, "{name}: SNR {snr:.1} dB < {floor} dB");
                report.push(format!("{name}: {snr:.1} dB"));
                if form == Form::Plain && channels == 1 {
                    let lag = best_lag(&audio.samples, &want, 4);
                    assert!(lag.abs() < 0.1, "{name}: lag {lag:.3} samples");
                }
            }
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn rate_8000() {
    check_rate(8000, true);
}

#[test]
fn rate_11025() {
    check_rate(11025, true);
}

#[test]
fn rate_16000() {
    check_rate(16000, true);
}

#[test]
fn rate_22050() {
    check_rate(22050, true);
}

#[test]
fn rate_44100() {
    check_rate(44100, true);
}

#[test]
fn rate_48000() {
    check_rate(48000, true);
}

#[test]
fn rate_96000() {
    check_rate(96000, false);
}

#[test]
fn rate_192000() {
    check_rate(192000, false);
}

/// A click at 0.2 s (a whole sample at every rate) peaks at output sample 3200 exactly.
#[test]
fn a_click_lands_on_its_sample() {
    let dir = TempDir::new("click");
    for rate in [8000u32, 11025, 16000, 22050, 44100, 48000, 96000, 192000] {
        let frames = rate as usize; // 1 s
        let at = rate as usize / 5;
        let mut s = vec![0.0f64; frames];
        s[at] = 0.9;
        let path = dir.write(
            &format!("click-{rate}.wav"),
            &wav_bytes(rate, 1, Enc::F32, Form::Plain, &s),
        );
        let audio = read_all_16k(&path).unwrap_or_else(|e| panic!("{rate}: {e}"));
        assert_eq!(audio.samples.len(), 16000);
        let (peak, _) = audio
            .samples
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .expect("samples");
        assert_eq!(peak, 3200, "{rate} Hz: the click peaks at {peak}");
        let (ym, y0, yp) = (
            f64::from(audio.samples[peak - 1]),
            f64::from(audio.samples[peak]),
            f64::from(audio.samples[peak + 1]),
        );
        let frac = 0.5 * (ym - yp) / (ym - 2.0 * y0 + yp);
        assert!(
            frac.abs() < 0.05,
            "{rate} Hz: peak off by {frac:.3} samples"
        );
    }
}

/// 16 kHz input passes through bit-exact: 16-bit samples come back from `to_i16` unchanged.
#[test]
fn sixteen_khz_passes_through_exactly() {
    let dir = TempDir::new("pass");
    let signal = test_signal(16000, 1);
    let bytes = wav_bytes(16000, 1, Enc::I16, Form::Plain, &signal);
    let path = dir.write("pass.wav", &bytes);
    let source = WavSource::open(&path).expect("open");
    assert_eq!(source.resampler_delay(), 0.0);
    let audio = read_all_16k(&path).expect("read");
    let back = xsheet_decode::to_i16(&audio.samples);
    let want: Vec<i16> = signal.iter().map(|&x| quantize(x, 16) as i16).collect();
    assert_eq!(back, want);
}

/// Left-justified samples with fewer valid bits than their container (20 in 24, 24 in 32, 12 in
/// 16), as WAVE_FORMAT_EXTENSIBLE lays them out, read at full scale.
#[test]
fn valid_bits_are_left_justified() {
    let dir = TempDir::new("valid");
    let rate = 22050;
    let signal = test_signal(rate, 1);
    let want = reference_16k(expected_len(signal.len(), rate));
    for (container, valid) in [(24u16, 20u16), (32, 24), (16, 12)] {
        let shift = container - valid;
        let mut data = Vec::new();
        for &x in &signal {
            let v = quantize(x, u32::from(valid)) << shift;
            data.extend_from_slice(&v.to_le_bytes()[..usize::from(container / 8)]);
        }
        let bytes = build_wav(
            &WavHeader {
                form: Form::Extensible,
                rate,
                container_bits: container,
                valid_bits: valid,
                ..WavHeader::default()
            },
            &data,
        );
        let name = format!("{valid}-in-{container}.wav");
        let path = dir.write(&name, &bytes);
        let audio = read_all_16k(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(audio.source.valid_bits, valid);
        assert_eq!(audio.source.bits_per_sample, container);
        let snr = snr_db(&audio.samples, &want, SKIP);
        assert!(snr > 60.0, "{name}: SNR {snr:.1} dB");
    }
}

/// The rates in between, such as 32 kHz, 37.8 kHz and 88.2 kHz, and rates with no small common
/// factor with 16 kHz, resample too (a shorter signal, 16-bit mono).
#[test]
fn uncommon_rates() {
    let dir = TempDir::new("uncommon");
    for rate in [
        12000u32, 24000, 32000, 37800, 44056, 88200, 176400, 8001, 47999,
    ] {
        let signal = test_signal(rate, 1);
        let path = dir.write(
            &format!("{rate}.wav"),
            &wav_bytes(rate, 1, Enc::I16, Form::Plain, &signal),
        );
        let audio = read_all_16k(&path).unwrap_or_else(|e| panic!("{rate}: {e}"));
        let want = reference_16k(expected_len(signal.len(), rate));
        assert_eq!(audio.samples.len(), want.len(), "{rate}");
        let snr = snr_db(&audio.samples, &want, SKIP);
        assert!(snr >= 70.0, "{rate} Hz: SNR {snr:.1} dB");
    }
}
