//! Reading a source to its end with every sample checked, and the check that an error names its
//! input: shared by the proptest harnesses (`tests/fuzz.rs`, `tests/ogg.rs`) and the libFuzzer
//! targets (`fuzz/fuzz_targets/wav.rs`, `ogg.rs`, which include this file by its path).

use xsheet_decode::WavSource;

/// Reads `source` chunk by chunk to its end, asserting that every sample is in [-1, 1]: the
/// number of 16 kHz samples read, or the first error a chunk gave. Stops as soon as more than
/// `limit` samples have come (a forged header can promise hours).
pub fn drain(source: &mut WavSource, limit: u64) -> Result<u64, xsheet_core::Error> {
    let mut out = Vec::new();
    let mut total = 0u64;
    loop {
        out.clear();
        let n = source.read_chunk(&mut out)?;
        if n == 0 {
            return Ok(total);
        }
        total += n as u64;
        assert!(out.iter().all(|s| (-1.0..=1.0).contains(s)), "out of range");
        if total > limit {
            return Ok(total);
        }
    }
}

/// The input frames one chunk takes: large for rates with no small common factor with 16 kHz,
/// whose long FFTs take a while to plan (their reading is the same code as any rate's).
pub fn input_chunk(source: &WavSource) -> u64 {
    source.resampler_delay_samples() as u64 * 2 * u64::from(source.info().sample_rate) / 16000
}

/// Asserts that `e` names the input `name` and says something after it.
pub fn assert_named(e: &xsheet_core::Error, name: &str) {
    let message = e.to_string();
    assert!(
        message.starts_with(&format!("{name}: ")) && message.len() > name.len() + 10,
        "error that does not name the input, or says nothing: {message}"
    );
}
