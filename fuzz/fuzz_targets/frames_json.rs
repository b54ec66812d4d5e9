//! Any bytes into the frames JSON reader of the render crate: an error naming the input or an
//! animation, never a panic; what reads, the JSON exporter writes and the reader reads back the
//! same.
#![no_main]

use libfuzzer_sys::fuzz_target;
use xsheet_export::{Exporter, JsonExporter};
use xsheet_render::frames_from_json_str;

const NAME: &str = "fuzz.json";

fn check(text: &str) {
    let animation = match frames_from_json_str(text) {
        Ok(a) => a,
        Err(e) => {
            // What `frames_from_json` does with a file's text.
            let message = e.in_file(NAME).to_string();
            assert!(
                message.starts_with("fuzz.json:") && message.len() > NAME.len() + 10,
                "error that does not name the input, or says nothing: {message}"
            );
            assert!(!message.starts_with("fuzz.json:0:"), "line 0: {message}");
            return;
        }
    };
    assert!(animation.fps.is_finite() && animation.fps > 0.0);
    for (i, f) in animation.frames.iter().enumerate() {
        assert_eq!(f.index as usize, i);
        assert!(f.offset <= 4);
        let _ = f.image();
    }
    let mut out = Vec::new();
    if JsonExporter
        .write(&animation, &Default::default(), &mut out)
        .is_ok()
    {
        let written = String::from_utf8_lossy(&out);
        let back = match frames_from_json_str(&written) {
            Ok(b) => b,
            Err(e) => panic!("the exporter wrote what the reader cannot read: {e}\n{written}"),
        };
        assert_eq!(back.frames, animation.frames, "{written}");
        assert_eq!(back.phones.len(), animation.phones.len(), "{written}");
        assert_eq!(back.words.len(), animation.words.len(), "{written}");
    }
}

fuzz_target!(|data: &[u8]| {
    match std::str::from_utf8(data) {
        Ok(text) => check(text),
        Err(_) => check(&String::from_utf8_lossy(data)),
    }
});
