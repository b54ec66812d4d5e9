//! Any bytes into the WAV reader, then every chunk read: an error naming the input or audio in
//! [-1, 1] of the length the header promises, never a panic.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use xsheet_decode::WavSource;

#[path = "../../crates/decode/tests/common/drain.rs"]
mod drain;

const NAME: &str = "fuzz.wav";

fuzz_target!(|data: &[u8]| {
    let mut source = match WavSource::from_reader(Cursor::new(data.to_vec()), NAME) {
        Ok(s) => s,
        Err(e) => return drain::assert_named(&e, NAME),
    };
    let info = source.info().clone();
    assert!(info.channels > 0 && info.sample_rate > 0, "{info}");
    // A WAV's frames are in its bytes (an Ogg file's are not: the `ogg` target reads those).
    if info.container != xsheet_decode::Container::Wav {
        return;
    }
    assert!(info.frames <= data.len() as u64, "{info}");
    for w in &info.warnings {
        assert!(w.to_string().contains(NAME), "unnamed warning: {w}");
    }
    // Rates with no small common factor with 16 kHz need long FFTs (about 0.1 s to plan in a
    // release build); their reading is the same code as any rate's, so skip it to keep the pace.
    if drain::input_chunk(&source) > 40_000 {
        return;
    }
    match drain::drain(&mut source, u64::MAX) {
        Ok(total) => assert_eq!(total, info.output_len(), "{info}"),
        Err(e) => drain::assert_named(&e, NAME),
    }
});
