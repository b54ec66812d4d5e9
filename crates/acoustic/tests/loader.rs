//! A model that cannot be loaded is a clear error naming the file and what is wrong: bad JSON,
//! shapes that do not add up, a wrong checksum, a missing file. Never a panic.

use std::path::{Path, PathBuf};

use serde_json::Value;
use xsheet_acoustic::{Error, Network};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// A copy of random-gru in a temporary folder, its description changed by `edit`.
fn variant(edit: impl FnOnce(&mut Value)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(data().join("random-gru.json")).expect("random-gru.json");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    edit(&mut v);
    let json = dir.path().join("m.json");
    std::fs::write(&json, serde_json::to_string(&v).expect("json")).expect("write");
    std::fs::copy(
        data().join("random-gru.bin"),
        dir.path().join("random-gru.bin"),
    )
    .expect("bin");
    (dir, json)
}

fn error_of(json: &Path) -> Error {
    match Network::load(json) {
        Ok(_) => panic!("{} loaded", json.display()),
        Err(e) => e,
    }
}

#[test]
fn the_unchanged_copy_loads() {
    let (_d, json) = variant(|_| {});
    let net = Network::load(&json).expect("loads");
    assert_eq!(net.classes().len(), 41);
    assert_eq!(net.right_context(), 3);
}

#[test]
fn a_missing_description_or_weights_file_is_named() {
    let e = error_of(Path::new("/nonexistent/x.json"));
    assert!(matches!(e, Error::Missing { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/x.json"), "{e}");
    let (d, json) = variant(|_| {});
    std::fs::remove_file(d.path().join("random-gru.bin")).expect("rm");
    let e = error_of(&json);
    assert!(matches!(e, Error::Missing { .. }), "{e}");
    assert!(e.to_string().contains("random-gru.bin"), "{e}");
}

#[test]
fn bad_json_says_where() {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("m.json");
    std::fs::write(&json, "{\"format\": \"xsheet-acoustic-1\",\n \"name\": ").expect("write");
    let e = error_of(&json);
    assert!(matches!(e, Error::Json { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("m.json") && s.contains("line 2"), "{s}");
    // Well-formed JSON of the wrong form.
    std::fs::write(&json, "[1, 2, 3]").expect("write");
    assert!(matches!(error_of(&json), Error::Json { .. }));
}

#[test]
fn a_wrong_checksum_is_refused() {
    let (_d, json) = variant(|v| v["weights_sha256"] = Value::from("00".repeat(32)));
    let e = error_of(&json);
    assert!(matches!(e, Error::Checksum { .. }), "{e}");
    let s = e.to_string();
    assert!(
        s.contains("random-gru.bin") && s.contains(&"00".repeat(32)),
        "{s}"
    );
    // A damaged weights file, with the right description.
    let (d, json) = variant(|_| {});
    let bin = d.path().join("random-gru.bin");
    let mut bytes = std::fs::read(&bin).expect("bin");
    bytes[100] ^= 1;
    std::fs::write(&bin, bytes).expect("write");
    assert!(matches!(error_of(&json), Error::Checksum { .. }));
}

/// A change to a model description.
type Edit = Box<dyn FnOnce(&mut Value)>;

#[test]
fn shapes_that_do_not_add_up_are_refused() {
    let cases: Vec<(Edit, &str)> = vec![
        // The GRU's input is not what the layernorm before it gives.
        (
            Box::new(|v| v["layers"][3]["in"] = Value::from(100)),
            "layer 3",
        ),
        // A parameter's shape is not its layer's.
        (
            Box::new(|v| v["layers"][4]["params"]["weight"]["shape"] = Value::from(vec![41, 321])),
            "shape",
        ),
        // Weights past the end of the file.
        (
            Box::new(|v| v["layers"][4]["params"]["bias"]["offset"] = Value::from(10_000_000)),
            "past the end",
        ),
        // The declared right context is not the layers'.
        (
            Box::new(|v| v["right_context"] = Value::from(2)),
            "right_context",
        ),
        // An unknown class, and a missing one.
        (Box::new(|v| v["classes"][0] = Value::from("xx")), "class 0"),
        (
            Box::new(|v| {
                v["classes"].as_array_mut().expect("classes").pop();
            }),
            "classes",
        ),
        // Another front end.
        (
            Box::new(|v| v["front_end"]["n_mels"] = Value::from(80)),
            "front_end",
        ),
        (
            Box::new(|v| v["layers"][0]["type"] = Value::from("lstm")),
            "unknown type 'lstm'",
        ),
        (Box::new(|v| v["std"][3] = Value::from(0.0)), "input 3"),
        // A Whisper front end that is not one.
        (
            Box::new(|v| {
                v["front_end"] = serde_json::json!({"kind": "whisper-decoder", "model": "tiny.en",
                    "window": 64, "hop": 8, "lookahead": 2, "layers": 3, "dim": 40})
            }),
            "front_end kind 'whisper-decoder'",
        ),
        (
            Box::new(|v| {
                v["front_end"] = serde_json::json!({"kind": "whisper-encoder", "model": "tiny.en",
                    "window": 64, "hop": 8, "lookahead": 2, "layers": 3, "dim": 0})
            }),
            "front_end dim 0",
        ),
        (
            Box::new(|v| v["decoder"] = serde_json::json!({"min": 0})),
            "its decoder settings",
        ),
        // Whisper's 384 values, but the file's 40 mean values.
        (
            Box::new(|v| {
                v["front_end"] = serde_json::json!({"kind": "whisper-encoder", "model": "tiny.en",
                    "window": 64, "hop": 8, "lookahead": 2, "layers": 3, "dim": 384})
            }),
            "mean and std must have 384 values",
        ),
        (Box::new(|v| v["format"] = Value::from("onnx")), "format"),
        (
            Box::new(|v| v["weights_file"] = Value::from("../elsewhere.bin")),
            "weights_file",
        ),
    ];
    for (edit, says) in cases {
        let (_d, json) = variant(edit);
        let e = error_of(&json);
        let s = e.to_string();
        assert!(
            s.contains("m.json") && s.contains(says),
            "expected '{says}' in: {s}"
        );
    }
}

#[test]
fn models_are_found_by_name_only() {
    let e = xsheet_acoustic::find_model("../../etc/passwd").expect_err("a path");
    assert!(matches!(e, Error::NotFound { .. }), "{e}");
    let e = xsheet_acoustic::find_model("no-such-model").expect_err("missing");
    assert!(e.to_string().contains("no-such-model"), "{e}");
}
