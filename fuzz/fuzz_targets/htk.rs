//! Any bytes into the htk reader: an error or cuts, never a panic; what reads writes and reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use xsheet_cuts::htk::Htk;
use xsheet_cuts::{decode_text, read_str, CutReader, CutWriter, ReadOptions};

fn check(text: &str) {
    let _ = Htk.sniff(text);
    let options = ReadOptions::default();
    if let Ok(first) = read_str(&Htk, text, &options) {
        let mut out = Vec::new();
        if let Err(e) = Htk.write(&first.cuts, &mut out) {
            panic!("read but cannot write: {e}");
        }
        let written = String::from_utf8_lossy(&out);
        if let Err(e) = read_str(&Htk, &written, &options) {
            panic!("wrote what it cannot read: {e}\n{written}");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = decode_text(data) {
        check(&text);
    }
    check(&String::from_utf8_lossy(data));
});
