//! whisper.cpp loads what xsheet's converter writes (the small model of the converter's tests).

#[path = "../../whisper-model/tests/common/mod.rs"]
mod common;

use xsheet_whisper::convert::convert;
use xsheet_whisper::ggml::FileType;

#[test]
fn whisper_cpp_loads_the_converted_model() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("ggml-small.bin");
    let ggml = convert(
        &common::small_model(),
        &common::vocabulary(),
        FileType::Q8_0,
    )
    .expect("converts");
    std::fs::write(&path, ggml.to_bytes().expect("writes")).expect("writes the file");
    let loaded = xsheet_whisper::transcribe::Whisper::load(&path, None, Default::default());
    assert!(loaded.is_ok(), "{:?}", loaded.err());
}
