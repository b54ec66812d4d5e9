//! Any bytes after an Ogg capture pattern into the audio reader (so the Ogg Vorbis path is the
//! one taken), then every chunk read: an error naming the input, or samples in [-1, 1], no more
//! than the last page's granule position promises; never a panic. Seed with `fixtures/movie.ogg`.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use xsheet_decode::{Container, WavSource};

#[path = "../../crates/decode/tests/common/drain.rs"]
mod drain;

const NAME: &str = "fuzz.ogg";

/// A forged granule position can promise hours: reading stops after a minute's worth.
const LIMIT: u64 = 16_000 * 60;

fuzz_target!(|data: &[u8]| {
    let mut bytes = b"OggS".to_vec();
    bytes.extend_from_slice(data.strip_prefix(b"OggS").unwrap_or(data));
    let mut source = match WavSource::from_reader(Cursor::new(bytes), NAME) {
        Ok(s) => s,
        Err(e) => return drain::assert_named(&e, NAME),
    };
    let info = source.info().clone();
    assert_eq!(info.container, Container::OggVorbis);
    assert!(info.channels > 0 && info.sample_rate > 0, "{info}");
    if drain::input_chunk(&source) > 40_000 {
        return;
    }
    match drain::drain(&mut source, LIMIT) {
        Ok(total) if total > LIMIT => {}
        Ok(total) => assert!(total <= info.output_len() + 16, "{info}: {total}"),
        Err(e) => drain::assert_named(&e, NAME),
    }
});
