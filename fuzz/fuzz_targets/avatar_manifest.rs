//! Any bytes as an avatar manifest (`avatar.toml`): an error naming the manifest (and its line,
//! for TOML errors) or a manifest, never a panic; what parses, the manifest writer writes and the
//! parser reads back the same.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use xsheet_avatar::manifest;

fn check(text: &str) {
    let dir = Path::new("pkg");
    let file = dir.join(manifest::MANIFEST);
    let m = match manifest::parse(text, dir, &file) {
        Ok(m) => m,
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.starts_with("pkg/avatar.toml:") && message.len() > 25,
                "error that does not name the manifest, or says nothing: {message}"
            );
            return;
        }
    };
    assert_eq!(m.keys.len(), 8);
    assert_eq!(m.strips.len(), 28);
    assert!(m
        .keys
        .iter()
        .chain(&m.strips)
        .chain(&m.eyes)
        .all(|p| p.starts_with(dir)));
    if let Err(e) = m.keymap() {
        panic!("a manifest that parsed has a bad phone table: {e}");
    }
    let written = manifest::write(&m.name, m.description.as_deref(), m.size, &m.phones, false);
    let back = match manifest::parse(&written, dir, &file) {
        Ok(b) => b,
        Err(e) => panic!("the writer wrote what the parser cannot read: {e}\n{written}"),
    };
    assert_eq!(back.name, m.name, "{written}");
    assert_eq!(back.description, m.description, "{written}");
    assert_eq!(back.size, m.size, "{written}");
    assert_eq!(back.phones, m.phones, "{written}");
}

fuzz_target!(|data: &[u8]| {
    match std::str::from_utf8(data) {
        Ok(text) => check(text),
        Err(_) => check(&String::from_utf8_lossy(data)),
    }
});
