//! The acoustic model loader (`xsheet_acoustic::Network::from_bytes`): any description and
//! weights give a model or an error, never a panic. The input is the description's text, a
//! NUL byte, then the weights; `@SHA@` in the text is replaced by the weights' SHA-256, so that
//! the checks after the checksum are reached.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sha2::{Digest, Sha256};

fuzz_target!(|data: &[u8]| {
    let (text, weights) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let sha: String = Sha256::digest(weights).iter().map(|b| format!("{b:02x}")).collect();
    let text = String::from_utf8_lossy(text).replace("@SHA@", &sha);
    let path = std::path::Path::new("fuzz.json");
    let loaded = xsheet_acoustic::Network::from_bytes(path, text.as_bytes(), |_| {
        Ok(weights.to_vec())
    });
    if let Ok(mut net) = loaded {
        // A model that loads also runs: five frames in, five frames of logits out.
        let mut n = 0;
        for _ in 0..5 {
            net.push(&[0.5f32; 40], |_| n += 1);
        }
        net.finish(|_| n += 1);
        assert_eq!(n, 5);
    }
});
