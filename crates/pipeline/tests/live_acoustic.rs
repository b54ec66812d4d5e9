//! The acoustic recogniser by name in a live session and offline (`acoustic:NAME`), on the
//! random-init model of crates/acoustic/tests/data (found through `XSHEET_ACOUSTIC`): every
//! frame comes out, the committed phones cover the audio, and the offline cuts are the ones
//! the session committed.

use std::path::Path;

use xsheet_pipeline::live::{LiveOptions, LiveRecognizer, LiveSource, Session};
use xsheet_pipeline::{Ears, EarsOptions};

#[test]
fn acoustic_by_name_live_and_offline() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // This test binary's own process: no other test sees the variable.
    std::env::set_var("XSHEET_ACOUSTIC", root.join("crates/acoustic/tests/data"));
    let wav = root.join("fixtures/movie.wav");
    let audio = xsheet_decode::read_all_16k(&wav).expect("wav");
    let mut session = Session::start(LiveOptions {
        source: LiveSource::Pushed,
        delay: 0.15,
        keep_cuts: true,
        recognizer: LiveRecognizer::Named("acoustic:random-gru".into()),
        ..LiveOptions::default()
    })
    .expect("session");
    assert_eq!(session.recognizer(), "xsheet-acoustic-random-gru");
    assert!((session.lookahead() - 0.1075).abs() < 1e-12);
    session.push(&audio.samples, 16_000).expect("push");
    session.finish_input();
    let mut frames = 0usize;
    for f in &mut session {
        f.expect("frame");
        frames += 1;
    }
    let stats = session.stop().expect("stop");
    assert_eq!(frames as u64, stats.frames);
    assert_eq!(frames, (audio.duration_secs() * 30.0).round() as usize);
    let end = stats.cuts.last().map_or(0.0, |c| c.end);
    assert!((end - audio.duration_secs()).abs() < 0.011, "{end}");

    let mut ears = Ears::new(&EarsOptions {
        recognizer: "acoustic:random-gru".parse().expect("name"),
        ..EarsOptions::default()
    })
    .expect("ears");
    assert_eq!(ears.name(), "xsheet-acoustic-random-gru");
    let cuts = ears.cuts_of_file(&wav, None).cuts.expect("cuts");
    // Offline is the stream fed whole: the same phones (the live path feeds other chunk sizes,
    // which do not change the frames).
    let same: Vec<_> = cuts.phones.iter().map(|c| c.phone).collect();
    let live: Vec<_> = stats.cuts.iter().map(|c| c.phone).collect();
    assert_eq!(same, live);
}
