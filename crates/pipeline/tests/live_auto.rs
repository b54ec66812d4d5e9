//! The default live recogniser (`auto`): the acoustic model for the session's delay, and
//! PocketSphinx's allphone, said in a notice, where the acoustic model cannot be loaded (here:
//! the Whisper model looked for in an empty folder, through `XSHEET_MODELS`).

use std::sync::{Arc, Mutex};

use xsheet_pipeline::live::{LiveOptions, LiveSource, Session, ALLPHONE};

/// The recogniser a pushed session at `delay` runs by default, and the notices it gave.
fn default_at(delay: f64) -> (String, Vec<String>) {
    let notices = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&notices);
    let session = Session::start(LiveOptions {
        source: LiveSource::Pushed,
        delay,
        on_notice: Some(Box::new(move |m: &str| {
            sink.lock().expect("notices").push(m.to_string())
        })),
        ..LiveOptions::default()
    })
    .expect("session");
    let name = session.recognizer().to_string();
    session.stop().expect("stop");
    let notices = notices.lock().expect("notices").clone();
    (name, notices)
}

#[test]
fn the_default_is_the_acoustic_model_for_the_delay_or_allphone_said() {
    // One test: the environment variable below is the process's.
    let mut installed = true;
    // Below 80 ms allphone is chosen, not fallen back to: no notice.
    let (name, notices) = default_at(0.05);
    assert_eq!(name, ALLPHONE);
    assert!(notices.is_empty(), "{notices:?}");
    for (delay, model) in [
        (0.08, "whisper-probe-h40"),
        (0.1, "whisper-probe-h40"),
        (0.13, "whisper-probe-h40"),
        (0.15, "whisper-probe"),
        (0.4, "whisper-probe"),
    ] {
        let (name, notices) = default_at(delay);
        if name == ALLPHONE {
            // Only where the Whisper model is not installed (tools/setup installs it).
            assert!(
                notices.iter().any(|n| n.contains("falling back")),
                "{notices:?}"
            );
            eprintln!("SKIPPED: the acoustic choice: {notices:?}");
            installed = false;
            break;
        }
        assert_eq!(name, format!("xsheet-acoustic-{model}"), "D = {delay}");
        assert!(notices.is_empty(), "{notices:?}");
    }
    if installed {
        let empty = std::env::temp_dir().join(format!("xsheet-no-models-{}", std::process::id()));
        std::env::set_var("XSHEET_MODELS", &empty);
    }
    let (name, notices) = default_at(0.15);
    assert_eq!(name, ALLPHONE);
    assert_eq!(notices.len(), 1, "{notices:?}");
    let n = &notices[0];
    assert!(
        n.contains("whisper-probe") && n.contains("falling back to pocketsphinx-allphone"),
        "{n}"
    );
}
