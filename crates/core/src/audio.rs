//! Audio as every stage takes it: mono `f32` samples in [-1, 1] at [`SAMPLE_RATE`], and the
//! conversions between samples and seconds.
//!
//! Every delay, lookahead and length xsheet reports is in seconds (an `f64`), unless its name
//! carries another unit (`_samples`, `_frames`, `_ms`, `_phones`).

/// The one sample rate of every phoneme source, streaming source and recogniser: 16 kHz.
pub const SAMPLE_RATE: u32 = 16_000;

/// [`SAMPLE_RATE`] as a float, for time arithmetic.
pub const SAMPLE_RATE_F64: f64 = SAMPLE_RATE as f64;

/// `samples` at [`SAMPLE_RATE`], in seconds.
pub fn seconds(samples: u64) -> f64 {
    samples as f64 / SAMPLE_RATE_F64
}

/// `seconds` as a whole number of samples at [`SAMPLE_RATE`] (rounded; 0 for negative or NaN).
pub fn samples(seconds: f64) -> u64 {
    (seconds * SAMPLE_RATE_F64).round() as u64
}

/// Samples in [-1, 1] as 16-bit integers (rounded, clamped; NaN and infinities as 0).
pub fn to_i16(samples: &[f32]) -> Vec<i16> {
    samples.iter().map(|&x| sample_to_i16(x)).collect()
}

/// One sample in [-1, 1] as a 16-bit integer (see [`to_i16`]).
pub fn sample_to_i16(x: f32) -> i16 {
    if x.is_finite() {
        (x * 32768.0).round().clamp(-32768.0, 32767.0) as i16
    } else {
        0
    }
}

/// 16-bit samples as `f32` in [-1, 1) (`s / 32768`, exact: [`to_i16`] gives them back).
pub fn from_i16(samples: &[i16]) -> Vec<f32> {
    samples.iter().map(|&s| f32::from(s) / 32768.0).collect()
}

/// Samples rounded to the 16-bit grid (`from_i16(to_i16(x))`), as a 16-bit recording holds them.
pub fn quantize_16(samples: &[f32]) -> Vec<f32> {
    samples
        .iter()
        .map(|&x| f32::from(sample_to_i16(x)) / 32768.0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_16_bit_grid_round_trips_exactly() {
        let all: Vec<i16> = (i16::MIN..=i16::MAX).collect();
        assert_eq!(to_i16(&from_i16(&all)), all);
        let q = quantize_16(&[0.5, -1.0, 1.0, 1e-9, f32::NAN, 0.123_456]);
        assert_eq!(quantize_16(&q), q);
        assert_eq!(q[2], 32767.0 / 32768.0);
        assert_eq!(q[4], 0.0);
    }

    #[test]
    fn seconds_and_samples_agree() {
        assert_eq!(seconds(16_000), 1.0);
        assert_eq!(samples(0.5), 8_000);
        assert_eq!(samples(seconds(12_345)), 12_345);
    }
}
