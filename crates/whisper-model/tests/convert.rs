//! The converter against a small Whisper it makes itself: every tensor read back from the ggml
//! file equals the CTranslate2 array it came from (split, renamed, typed as whisper.cpp wants),
//! and the mel bank has librosa's properties (whisper.cpp itself loads the result:
//! crates/whisper/tests/converted.rs).

mod common;

use std::path::Path;

use common::*;
use xsheet_whisper_model::convert::{byte_tokens, convert, f16_variable, mel_filters};
use xsheet_whisper_model::ct2::Ct2Model;
use xsheet_whisper_model::ggml::{FileType, GgmlModel, GgmlType};

#[test]
fn the_model_reads_back_as_it_was_written_split_and_renamed() {
    let ct2 = small_model();
    // The CTranslate2 file itself round-trips.
    let bytes = ct2.to_bytes();
    assert_eq!(
        Ct2Model::parse(&bytes, Path::new("small.bin")).expect("parses"),
        ct2
    );

    for ftype in [FileType::F16, FileType::Q8_0] {
        let ggml = convert(&ct2, &vocabulary(), ftype).expect("converts");
        let file = ggml.to_bytes().expect("writes");
        let back = GgmlModel::parse(&file, Path::new("small-ggml.bin")).expect("reads back");
        assert_eq!(back, ggml);
        let h = back.hparams;
        assert_eq!(
            (
                h.n_vocab,
                h.n_audio_ctx,
                h.n_audio_state,
                h.n_audio_head,
                h.n_audio_layer
            ),
            (VOCAB, 1500, D, 2, 1)
        );
        assert_eq!(
            (h.n_text_ctx, h.n_text_head, h.n_text_layer, h.n_mels),
            (448, 2, 1, 80)
        );
        // 7 + 15 per layer in the encoder, 4 + 24 per layer in the decoder: the tensors
        // whisper.cpp's loader asks for.
        assert_eq!(back.tensors.len(), 7 + 15 + 4 + 24, "{ftype:?}");

        let tol = |t: GgmlType, v: &[f32]| match t {
            GgmlType::F32 | GgmlType::F16 => 0.0,
            GgmlType::Q8_0 => v.iter().fold(0.0f32, |m, x| m.max(x.abs())) / 127.0 * 0.51,
        };
        let check = |name: &str, expect: &[f32], ne: &[usize], ttype: GgmlType| {
            let t = back
                .tensor(name)
                .unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(t.ne, ne, "{name}");
            assert_eq!(t.ttype, ttype, "{name} {ftype:?}");
            let got = t.to_f32();
            assert_eq!(got.len(), expect.len(), "{name}");
            for (block_got, block_want) in got.chunks(32).zip(expect.chunks(32)) {
                let e = tol(ttype, block_want);
                for (g, w) in block_got.iter().zip(block_want) {
                    // Half a quantisation step, and the f16 rounding of the block's scale.
                    let e = e + if e > 0.0 { w.abs() / 1024.0 } else { 0.0 };
                    assert!((g - w).abs() <= e, "{name}: {g} vs {w} (tolerance {e})");
                }
            }
        };
        let matrix = ftype.matrix_type();
        let var = |n: &str| f32s(ct2.get(n).expect(n));
        // The fused self-attention: query, key, value in row order; the key has no bias.
        let qkv = var("encoder/layer_0/self_attention/linear_0/weight");
        let qkv_b = var("encoder/layer_0/self_attention/linear_0/bias");
        check(
            "encoder.blocks.0.attn.query.weight",
            &qkv[..D * D],
            &[D, D],
            matrix,
        );
        check(
            "encoder.blocks.0.attn.key.weight",
            &qkv[D * D..2 * D * D],
            &[D, D],
            matrix,
        );
        check(
            "encoder.blocks.0.attn.value.weight",
            &qkv[2 * D * D..],
            &[D, D],
            matrix,
        );
        check(
            "encoder.blocks.0.attn.query.bias",
            &qkv_b[..D],
            &[D],
            GgmlType::F32,
        );
        check(
            "encoder.blocks.0.attn.value.bias",
            &qkv_b[2 * D..],
            &[D],
            GgmlType::F32,
        );
        assert!(back.tensor("encoder.blocks.0.attn.key.bias").is_none());
        // The fused cross-attention key and value.
        let kv = var("decoder/layer_0/attention/linear_1/weight");
        let kv_b = var("decoder/layer_0/attention/linear_1/bias");
        check(
            "decoder.blocks.0.cross_attn.key.weight",
            &kv[..D * D],
            &[D, D],
            matrix,
        );
        check(
            "decoder.blocks.0.cross_attn.value.weight",
            &kv[D * D..],
            &[D, D],
            matrix,
        );
        check(
            "decoder.blocks.0.cross_attn.value.bias",
            &kv_b[D..],
            &[D],
            GgmlType::F32,
        );
        check(
            "decoder.blocks.0.cross_attn.query.weight",
            &var("decoder/layer_0/attention/linear_0/weight"),
            &[D, D],
            matrix,
        );
        // Convolutions stay f16, their biases f32 of shape [d, 1]; positions stay f32.
        check(
            "encoder.conv1.weight",
            &var("encoder/conv1/weight"),
            &[3, 80, D],
            GgmlType::F16,
        );
        check(
            "encoder.conv1.bias",
            &var("encoder/conv1/bias"),
            &[1, D],
            GgmlType::F32,
        );
        check(
            "encoder.positional_embedding",
            &var("encoder/position_encodings/encodings"),
            &[D, 1500],
            GgmlType::F32,
        );
        check(
            "decoder.token_embedding.weight",
            &var("decoder/embeddings/weight"),
            &[D, VOCAB],
            matrix,
        );
        check(
            "decoder.ln.weight",
            &var("decoder/layer_norm/gamma"),
            &[D],
            GgmlType::F32,
        );
        check(
            "decoder.blocks.0.mlp.2.weight",
            &var("decoder/layer_0/ffn/linear_1/weight"),
            &[4 * D, D],
            matrix,
        );
        // The byte-level tokens, up to and including <|endoftext|>.
        assert_eq!(back.tokens.len(), 50_257);
        assert_eq!(back.tokens[b' ' as usize], vec![b' ']);
        assert_eq!(back.tokens[50_256], b"<|endoftext|>".to_vec());
    }
}

#[test]
fn the_mel_bank_is_slaney_normalised_triangles() {
    let bank = mel_filters(16_000.0, 400, 80);
    assert_eq!(bank.len(), 80 * 201);
    let bin_hz = 8000.0 / 200.0;
    for (m, band) in bank.chunks(201).enumerate() {
        // Area 1 (Slaney's norm): each triangle's integral over frequency. Sampled at 40 Hz
        // bins, the sum is near 1 only for bands wide enough (above about 1.9 kHz, band 41).
        let area: f32 = band.iter().sum::<f32>() * bin_hz;
        if m >= 41 {
            assert!((area - 1.0).abs() < 0.05, "band {m}: area {area}");
        }
        // One rise and one fall.
        let peak = band
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i);
        assert!(band[..peak].windows(2).all(|w| w[0] <= w[1]), "band {m}");
        assert!(band[peak..].windows(2).all(|w| w[0] >= w[1]), "band {m}");
    }
    // Band 0 starts at 0 Hz, so it has nothing there; the last band reaches the bin below 8 kHz.
    assert_eq!(bank[0], 0.0);
    assert!(bank[79 * 201 + 199] > 0.0);
}

#[test]
fn tokens_are_bytes_again() {
    let v = "!\nĠthe\nĊ\n<|endoftext|>\n<|startoftranscript|>";
    let t = byte_tokens(v).expect("reads");
    assert_eq!(
        t,
        vec![
            b"!".to_vec(),
            b" the".to_vec(),
            b"\n".to_vec(),
            b"<|endoftext|>".to_vec()
        ]
    );
    assert!(byte_tokens("a\nb").is_err(), "no <|endoftext|>");
}

#[test]
fn damaged_models_are_errors_that_say_where() {
    let bytes = small_model().to_bytes();
    let e = Ct2Model::parse(&bytes[..bytes.len() / 2], Path::new("half.bin")).expect_err("cut");
    let m = e.to_string();
    assert!(
        m.starts_with("half.bin: at byte") && m.contains("ends inside"),
        "{m}"
    );
    // A key bias that is not zero is not Whisper's.
    let mut ct2 = small_model();
    let name = "encoder/layer_0/self_attention/linear_0/bias";
    let mut b = f32s(&ct2.variables[name]);
    b[D] = 0.5;
    ct2.variables
        .insert(name.into(), f16_variable(&[3 * D], &b));
    let e = convert(&ct2, &vocabulary(), FileType::F16).expect_err("key bias");
    assert!(e.to_string().contains("key has no bias"), "{e}");
    // A ggml file cut short.
    let ggml = convert(&small_model(), &vocabulary(), FileType::F16).expect("converts");
    let file = ggml.to_bytes().expect("writes");
    let e = GgmlModel::parse(&file[..file.len() - 10], Path::new("cut.bin")).expect_err("cut");
    assert!(e.to_string().contains("cut.bin: at byte"), "{e}");
}
