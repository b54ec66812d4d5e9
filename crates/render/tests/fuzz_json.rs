//! Fuzzing the frames JSON reader (`frames_from_json_str`, `frames_from_json`) with proptest:
//! arbitrary bytes and text, random JSON values, frame-shaped documents with hostile values, and
//! damaged copies of real exports must give `Ok` or an error that names the input, never a
//! panic; what reads must export and read back the same frames. More cases:
//! `PROPTEST_CASES=3000 cargo test -p xsheet-render --test fuzz_json`.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use proptest::prelude::*;
use xsheet_core::Error;
use xsheet_export::{Exporter, JsonExporter};
use xsheet_render::{frames_from_json, frames_from_json_str};

/// What the errors of text read from a file are called here.
const NAME: &str = "fuzz.json";

/// Reads `text` and checks what comes out: an error is a parse error that, once it has a file,
/// names it (and a line from 1, when it has one); an animation is well formed and survives the
/// exporter and the reader again.
fn check(text: &str) {
    let animation = match frames_from_json_str(text) {
        Ok(a) => a,
        Err(e) => {
            assert!(matches!(e, Error::Parse { .. }), "not a parse error: {e:?}");
            if let Some(line) = e.location().and_then(|l| l.line) {
                assert!(line >= 1, "line 0 in {e}");
            }
            // What `frames_from_json` does with a file's text.
            let message = e.in_file(NAME).to_string();
            assert!(
                message.starts_with("fuzz.json:"),
                "unnamed error: {message}"
            );
            assert!(message.len() > NAME.len() + 10, "vague error: {message}");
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
        let written = String::from_utf8(out).unwrap();
        let back = frames_from_json_str(&written)
            .unwrap_or_else(|e| panic!("exported what it cannot read: {e}\n{written}"));
        assert_eq!(back.frames, animation.frames, "{written}");
        assert_eq!(back.phones.len(), animation.phones.len(), "{written}");
        assert_eq!(back.words.len(), animation.words.len(), "{written}");
    }
}

/// [`check`], and the same text read from a file by [`frames_from_json`], whose errors must
/// name the file.
fn check_file(text: &[u8]) {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let path = temp_dir().join(format!(
        "case-{}.json",
        COUNT.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::write(&path, text).unwrap();
    let read = frames_from_json(&path);
    std::fs::remove_file(&path).unwrap();
    match (read, std::str::from_utf8(text)) {
        (Err(e), _) => {
            let message = e.to_string();
            let named = format!("{}:", path.display());
            assert!(message.starts_with(&named), "unnamed error: {message}");
        }
        (Ok(a), Ok(text)) => {
            let b = frames_from_json_str(text).unwrap();
            assert_eq!(a.frames, b.frames);
        }
        (Ok(_), Err(_)) => panic!("read a file that is not UTF-8"),
    }
    if let Ok(text) = std::str::from_utf8(text) {
        check(text);
    }
}

fn temp_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("xsheet-render-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    })
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Real exports to damage: the fixtures' cuts and words with their transcripts' emotion tags,
/// through the rules and the JSON exporter, as `xsheet animate --format json` makes them.
fn seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let export = |cuts: &str, transcript: &str, fps: f64| {
            let mut read =
                xsheet_cuts::read_file(&root().join(cuts), None, &Default::default()).unwrap();
            xsheet_cuts::transcript::apply_transcript(&mut read.cuts.words, transcript).unwrap();
            let config = xsheet_rules::Config {
                fps,
                ..Default::default()
            };
            let animation = xsheet_rules::animate(&read.cuts, &config).unwrap();
            let mut out = Vec::new();
            JsonExporter
                .write(&animation, &Default::default(), &mut out)
                .unwrap();
            String::from_utf8(out).unwrap()
        };
        let movie = std::fs::read_to_string(root().join("fixtures/thesis/movie.txt")).unwrap();
        vec![
            export("fixtures/love.json", "I love <love> you.", 30.0),
            export("fixtures/movie.json", &movie, 24.0),
            export("fixtures/apple.json", "Hide <suspicious> the apple!", 29.97),
        ]
    })
}

/// Texts that JSON readers find hard: numbers out of every range, the wrong types, and the
/// schema's own words in the wrong places.
fn nasty() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "0",
            "-0",
            "1",
            "-1",
            "4",
            "5",
            "8",
            "9",
            "255",
            "256",
            "-129",
            "4294967295",
            "4294967296",
            "18446744073709551616",
            "1e308",
            "-1e308",
            "1e999",
            "1e-320",
            "0.5",
            "NaN",
            "Infinity",
            "null",
            "true",
            "\"\"",
            "\"pau\"",
            "\"aa\"",
            "\"AY1\"",
            "\"h#\"",
            "\"open\"",
            "\"blink\"",
            "\"love\"",
            "\"happy\"",
            "\"\\ud800\"",
            "\"\\u0000\"",
            "[]",
            "[1]",
            "[1, 2]",
            "[1, 2, 3]",
            "[0]",
            "{}",
            "{\"key\": 9}",
            "\"",
            "[",
            "]",
            "{",
            "}",
            ",",
            ":",
            "\n",
            "\u{feff}",
            "é",
        ])
        .prop_map(str::to_string),
        any::<f64>().prop_map(|f| f.to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        "[a-z_#0-9\"]{0,6}",
    ]
}

/// One damage done to a text, at positions taken modulo its length (in chars).
#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, String),
    Delete(usize, usize),
    /// Replaces the value after a `:` (up to the next `,` or `}`) with another.
    Value(usize, String),
    Truncate(usize),
    /// Copies a stretch of the text to another place (duplicated frames, fields).
    Duplicate(usize, usize, usize),
    SwapLines(usize, usize),
    DeleteLine(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        1 => (any::<usize>(), nasty()).prop_map(|(p, s)| Edit::Insert(p, s)),
        1 => (any::<usize>(), 0usize..20).prop_map(|(p, n)| Edit::Delete(p, n)),
        3 => (any::<usize>(), nasty()).prop_map(|(p, s)| Edit::Value(p, s)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => (any::<usize>(), 0usize..300, any::<usize>())
            .prop_map(|(p, n, to)| Edit::Duplicate(p, n, to)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        1 => any::<usize>().prop_map(Edit::DeleteLine),
    ]
}

fn mutate(seed: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = seed.chars().collect();
    for e in edits {
        let len = chars.len();
        let at = |p: usize| p % (len + 1);
        match e {
            Edit::Insert(p, s) => {
                let p = at(*p);
                chars.splice(p..p, s.chars());
            }
            Edit::Delete(p, n) => {
                let p = at(*p);
                chars.drain(p..(p + n).min(len));
            }
            Edit::Value(p, s) => {
                let colons: Vec<usize> = (0..len).filter(|&i| chars[i] == ':').collect();
                if colons.is_empty() {
                    continue;
                }
                let start = colons[p % colons.len()] + 1;
                let end = (start..len)
                    .find(|&i| matches!(chars[i], ',' | '}'))
                    .unwrap_or(len);
                chars.splice(start..end, s.chars());
            }
            Edit::Truncate(p) => chars.truncate(at(*p)),
            Edit::Duplicate(p, n, to) => {
                let p = at(*p);
                let piece: Vec<char> = chars[p..(p + n).min(len)].to_vec();
                let to = at(*to);
                chars.splice(to..to, piece);
            }
            Edit::SwapLines(a, b) => {
                let text: String = chars.iter().collect();
                let mut lines: Vec<&str> = text.split('\n').collect();
                let n = lines.len();
                lines.swap(a % n, b % n);
                chars = lines.join("\n").chars().collect();
            }
            Edit::DeleteLine(a) => {
                let text: String = chars.iter().collect();
                let mut lines: Vec<&str> = text.split('\n').collect();
                let n = lines.len();
                lines.remove(a % n);
                chars = lines.join("\n").chars().collect();
            }
        }
    }
    chars.into_iter().collect()
}

/// A random JSON value, its object keys drawn from the schema's field names.
fn json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::Value;
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_map(|f| serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number)),
        any::<i64>().prop_map(|i| Value::Number(i.into())),
        (0u64..10).prop_map(|i| Value::Number(i.into())),
        "\\PC{0,8}".prop_map(Value::String),
        prop::sample::select(vec![
            "pau", "aa", "ay", "open", "half", "blink", "love", "1"
        ])
        .prop_map(|s| Value::String(s.to_string())),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec(
                (
                    prop::sample::select(vec![
                        "version",
                        "fps",
                        "duration",
                        "alphabet",
                        "frames",
                        "phones",
                        "words",
                        "frame",
                        "from",
                        "to",
                        "offset",
                        "phone",
                        "phone_index",
                        "eyes",
                        "emotion",
                        "index",
                        "start",
                        "end",
                        "keys",
                        "word",
                        "sentence_end",
                        "x",
                    ]),
                    inner
                ),
                0..8
            )
            .prop_map(|kv| Value::Object(
                kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
            )),
        ]
    })
}

/// A frame object, its values mostly right and sometimes hostile.
fn frame_object(i: usize) -> impl Strategy<Value = String> {
    let small = |good: &'static [&'static str]| {
        prop_oneof![
            4 => prop::sample::select(good).prop_map(str::to_string),
            1 => nasty(),
        ]
    };
    (
        prop_oneof![4 => Just(i.to_string()), 1 => nasty()],
        small(&["1", "2", "3", "8"]),
        small(&["1", "5", "8"]),
        small(&["0", "2", "4"]),
        small(&["\"pau\"", "\"ay\"", "\"m\""]),
        small(&["0", "1"]),
        small(&["\"open\"", "\"half\"", "\"blink\""]),
        small(&["null", "\"love\"", "\"question\""]),
    )
        .prop_map(|(frame, from, to, offset, phone, pi, eyes, emotion)| {
            format!(
                "{{\"frame\":{frame},\"time\":0,\"from\":{from},\"to\":{to},\"offset\":{offset},\"phone\":{phone},\"phone_index\":{pi},\"eyes\":{eyes},\"emotion\":{emotion}}}"
            )
        })
}

fn frames_doc() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec!["1", "1", "1", "2", "0", "-1", "null", "\"1\""]),
        prop::sample::select(vec!["30", "24", "29.97", "0", "-30", "1e-300", "1e300", "null"]),
        prop::sample::select(vec!["1", "0", "-1", "1e308", "null"]),
        (0usize..12).prop_flat_map(|n| {
            (0..n)
                .map(frame_object)
                .collect::<Vec<_>>()
                .prop_map(|f| f.join(",\n"))
        }),
        prop::sample::select(vec![
            "",
            ",\"phones\":[]",
            ",\"phones\":[{\"phone\":\"ay\",\"index\":0,\"start\":0,\"end\":0.1,\"sheet_frames\":3,\"first_frame\":0,\"frames\":3,\"keys\":[8,3],\"word\":null}]",
            ",\"phones\":[{\"phone\":\"ay\",\"index\":0,\"start\":0,\"end\":0.1,\"sheet_frames\":3,\"first_frame\":0,\"frames\":3,\"keys\":[],\"word\":0}]",
            ",\"phones\":[{\"phone\":\"ay\",\"index\":0,\"start\":0,\"end\":0.1,\"sheet_frames\":3,\"first_frame\":0,\"frames\":3,\"keys\":[8,3,1],\"word\":0}]",
            ",\"words\":[{\"word\":\"me\",\"index\":0,\"start\":0,\"end\":1,\"first_phone\":0,\"phones\":1,\"first_frame\":0,\"frames\":3,\"emotion\":\"love\",\"sentence_end\":true}]",
            ",\"words\":[{\"word\":\"me\",\"index\":0,\"start\":0,\"end\":1,\"first_phone\":null,\"phones\":0,\"first_frame\":0,\"frames\":3,\"emotion\":\"LOVE\",\"sentence_end\":false}]",
        ]),
    )
        .prop_map(|(version, fps, duration, frames, rest)| {
            format!(
                "{{\"version\":{version},\"fps\":{fps},\"duration\":{duration},\"alphabet\":\"ARPAbet\",\n\"frames\":[\n{frames}\n]{rest}}}"
            )
        })
}

/// 256 cases (or `PROPTEST_CASES`), and no files of failures left behind.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        check_file(&bytes);
        check(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn arbitrary_text(text in "\\PC{0,400}") {
        check(&text);
        check(&format!("{{\"version\":1,\"fps\":30,\"duration\":1,\"frames\":[{text}]}}"));
    }

    #[test]
    fn random_json(value in json_value()) {
        check(&value.to_string());
        let doc = |frames: serde_json::Value| {
            serde_json::json!({"version": 1, "fps": 30, "duration": 1, "frames": frames}).to_string()
        };
        check(&doc(serde_json::json!([value.clone()])));
        check(&doc(value));
    }

    #[test]
    fn frame_shaped(text in frames_doc()) {
        check(&text);
    }

    #[test]
    fn damaged_exports(seed in 0usize..3, edits in prop::collection::vec(edit(), 1..6)) {
        let text = mutate(&seeds()[seed], &edits);
        check_file(text.as_bytes());
    }

    #[test]
    fn deep_nesting(depth in 0usize..3000, inside in prop::sample::select(vec!["frames", "phones", "version"])) {
        let text = format!(
            "{{\"version\":1,\"fps\":30,\"duration\":1,\"frames\":[],\"{inside}\":{}{}}}",
            "[".repeat(depth),
            "]".repeat(depth)
        );
        check(&text);
    }
}

/// The seeds themselves read, and so does each cut off at every line.
#[test]
fn seeds_read_and_every_truncation_is_named() {
    for seed in seeds() {
        frames_from_json_str(seed).unwrap();
        check_file(seed.as_bytes());
        let mut end = 0;
        for line in seed.split_inclusive('\n') {
            end += line.len();
            check(&seed[..end]);
            let mut half = end - line.len() / 2;
            while !seed.is_char_boundary(half) {
                half -= 1;
            }
            check(&seed[..half]);
        }
    }
}

/// Found by `frame_shaped`: a duration of 1e308 read, and the exporter rounded it to infinity and
/// wrote `null`, which it cannot read back; an fps of 1e300 or 1e-300 did the same (infinity, or
/// 0). Out-of-range fps and times are now errors that say what is wrong.
#[test]
fn numbers_the_exporter_cannot_write_back_are_refused() {
    let doc = |fps: &str, duration: &str, words: &str| {
        format!(
            "{{\"version\":1,\"fps\":{fps},\"duration\":{duration},\"alphabet\":\"ARPAbet\",\n\"frames\":[\n\n],\"words\":[{words}]}}"
        )
    };
    let word = |start: &str, end: &str| {
        format!("{{\"word\":\"me\",\"index\":0,\"start\":{start},\"end\":{end},\"first_phone\":0,\"phones\":1,\"first_frame\":0,\"frames\":3,\"emotion\":\"love\",\"sentence_end\":true}}")
    };
    let me = word("0", "1");
    let failing = doc("30", "1e308", &me);
    check(&failing);
    let error = |text: &str| {
        frames_from_json_str(text)
            .unwrap_err()
            .in_file(NAME)
            .to_string()
    };
    let e = error(&failing);
    assert!(
        e.starts_with("fuzz.json: duration: time 1e308 s is beyond"),
        "{e}"
    );
    for fps in ["1e300", "1e-300", "0.5", "1001"] {
        let e = error(&doc(fps, "1", &me));
        assert!(
            e.starts_with("fuzz.json: fps ") && e.ends_with(" must be from 1 to 1000"),
            "{e}"
        );
    }
    let e = error(&doc("1e300", "1", &me));
    assert_eq!(e, "fuzz.json: fps 1e300 must be from 1 to 1000");
    let e = error(&doc("30", "-1", &me));
    assert_eq!(e, "fuzz.json: duration -1 s is negative");
    let e = error(&doc("30", "1", &word("-0.5", "1")));
    assert!(
        e.starts_with("fuzz.json: word 0: negative start time -0.5"),
        "{e}"
    );
    let e = error(&doc("30", "1", &word("1", "0.5")));
    assert!(
        e.starts_with("fuzz.json: word 0: ends (0.5) before it starts (1)"),
        "{e}"
    );
    for fps in ["1", "29.97", "1000"] {
        check(&doc(fps, "1", &me));
        frames_from_json_str(&doc(fps, "1", &me)).unwrap();
    }
}
