//! The real-time path allocates nothing: a counting global allocator
//! (`xsheet_test_support::alloc`) watches `AcousticSource::feed` — front end, network, decoder,
//! committed and tentative phones — in the steady state, on real speech, in capture-sized
//! chunks, for both random-init models (a GRU and a dilated TDNN) and the shipped model over
//! Whisper's encoder (skipped, said, when Whisper tiny.en is not installed).

use std::path::Path;

use xsheet_acoustic::{AcousticSource, DecoderConfig, Network};
use xsheet_core::StreamingSource;
use xsheet_test_support::alloc::{count, Counting};

#[global_allocator]
static A: Counting = Counting;

/// The shipped models over Whisper's encoder (its matrix products, attention, log-mel): a 1.0 s
/// window every 80 ms and every 40 ms, and a 640 ms one every 40 ms.
const WHISPER_PROBES: [&str; 3] = ["whisper-probe", "whisper-probe-40", "whisper-probe-h40"];

#[test]
fn the_counter_counts() {
    let (v, n) = count(|| vec![1u8; 100]);
    assert_eq!(v.len(), 100);
    assert!(n >= 1);
}

#[test]
fn feeding_never_allocates_in_the_steady_state() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let audio = xsheet_decode::read_all_16k(root.join("../../fixtures/movie.wav")).expect("wav");
    for model in ["random-gru", "random-tdnn"]
        .into_iter()
        .chain(WHISPER_PROBES)
    {
        let whisper = WHISPER_PROBES.contains(&model);
        let net = if whisper {
            xsheet_acoustic::find_model(model).unwrap_or_else(|e| panic!("{e}"))
        } else {
            Network::load(&root.join(format!("tests/data/{model}.json")))
                .unwrap_or_else(|e| panic!("{e}"))
        };
        let mut src = match AcousticSource::new(net, DecoderConfig::default()) {
            Ok(s) => s,
            // Only the Whisper encoder's model can be missing (tools/setup installs it).
            Err(e) if whisper => {
                eprintln!("SKIPPED: {model}: {e}");
                continue;
            }
            Err(e) => panic!("{model}: {e}"),
        };
        // The caller's lists: room for what a session keeps (as the live session's are).
        let mut committed = Vec::with_capacity(100_000);
        let mut tentative = Vec::with_capacity(64);
        // Warm up on the first second, then watch three passes over the whole file.
        let mut total = 0u64;
        let mut feeds = 0u64;
        for c in audio.samples[..16_000].chunks(320) {
            src.feed(c, &mut committed, &mut tentative).expect("feed");
        }
        for pass in 0..3 {
            // Capture-sized chunks of varying size (10 ms, 20 ms, 441 samples).
            let chunk = [160, 320, 441][pass];
            for c in audio.samples.chunks(chunk) {
                let (r, n) = count(|| src.feed(c, &mut committed, &mut tentative));
                r.expect("feed");
                total += n;
                feeds += 1;
            }
        }
        assert!(!committed.is_empty() && committed.len() < 100_000);
        assert_eq!(total, 0, "{model}: {feeds} feeds allocated {total} times");
    }
}
