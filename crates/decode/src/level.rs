//! Levels and sample conversion.

/// The peak level below which [`is_silent`] calls a signal silent, in dBFS.
pub const SILENCE_DBFS: f32 = -60.0;

/// The largest absolute sample value (0 for no samples; non-finite samples count as 0).
pub fn peak(samples: &[f32]) -> f32 {
    samples
        .iter()
        .filter(|s| s.is_finite())
        .fold(0.0f32, |m, s| m.max(s.abs()))
}

/// The peak level in dB relative to full scale (1.0): `20·log10(peak)`, `-inf` for silence.
pub fn peak_dbfs(samples: &[f32]) -> f32 {
    20.0 * peak(samples).log10()
}

/// Whether the peak is below [`SILENCE_DBFS`] (-60 dBFS, a peak under 0.001), so that there is
/// nothing to lip-sync. No samples at all are silent.
pub fn is_silent(samples: &[f32]) -> bool {
    peak_dbfs(samples) < SILENCE_DBFS
}

/// Samples in [-1, 1] as 16-bit integers, the form pocketsphinx takes: `round(x × 32768)`,
/// clamped to `i16`'s range (so 16-bit input decoded by this crate comes back bit-exact).
pub fn to_i16(samples: &[f32]) -> Vec<i16> {
    xsheet_core::audio::to_i16(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn i16_conversion_rounds_and_clamps() {
        assert_eq!(
            to_i16(&[0.0, 1.0, -1.0, 0.5, -0.5, 2.0, f32::NAN, 1.0 / 32768.0]),
            vec![0, 32767, -32768, 16384, -16384, 32767, 0, 1]
        );
    }

    #[test]
    fn silence_is_below_minus_60_dbfs() {
        assert!(is_silent(&[]));
        assert!(is_silent(&[0.0; 10]));
        assert!(is_silent(&[0.0009, -0.0009]));
        assert!(!is_silent(&[0.0, 0.0011]));
        assert!((peak_dbfs(&[0.5]) + 6.0206).abs() < 1e-3);
    }
}
