//! A small Whisper model made here (tiny's shapes, D = 64, deterministic values) and its
//! vocabulary: the converter's tests (here) and whisper.cpp's loading of what it writes
//! (crates/whisper/tests/converted.rs, which includes this file) share it.
#![allow(dead_code)]

use std::collections::BTreeMap;

use xsheet_whisper_model::convert::f16_variable;
use xsheet_whisper_model::ct2::{Ct2Model, DType, Variable};

/// The model's width.
pub const D: usize = 64;
/// The multilingual vocabulary's size.
pub const VOCAB: usize = 51_864;

/// Deterministic values in [-1, 1) (a linear congruential generator).
pub fn values(seed: u64, n: usize) -> Vec<f32> {
    let mut x = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((x >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

pub fn int16(v: i16) -> Variable {
    Variable {
        shape: vec![],
        dtype: DType::I16,
        data: v.to_le_bytes().to_vec(),
    }
}

/// A Whisper of width 64, one layer each side, with the real vocabulary size and contexts.
pub fn small_model() -> Ct2Model {
    let mut vars = BTreeMap::new();
    let mut seed = 1;
    let mut put = |name: String, shape: &[usize], vars: &mut BTreeMap<String, Variable>| {
        seed += 1;
        let n = shape.iter().product();
        let mut v = values(seed, n);
        // The key's block of a fused bias is zero, as in CTranslate2's files.
        if name.ends_with("self_attention/linear_0/bias") {
            v[D..2 * D].iter_mut().for_each(|x| *x = 0.0);
        }
        if name.ends_with("attention/linear_1/bias") && !name.contains("self_attention") {
            v[..D].iter_mut().for_each(|x| *x = 0.0);
        }
        vars.insert(name, f16_variable(shape, &v));
    };
    put("encoder/conv1/weight".into(), &[D, 80, 3], &mut vars);
    put("encoder/conv1/bias".into(), &[D], &mut vars);
    put("encoder/conv2/weight".into(), &[D, D, 3], &mut vars);
    put("encoder/conv2/bias".into(), &[D], &mut vars);
    put(
        "encoder/position_encodings/encodings".into(),
        &[1500, D],
        &mut vars,
    );
    put(
        "decoder/position_encodings/encodings".into(),
        &[448, D],
        &mut vars,
    );
    put("decoder/embeddings/weight".into(), &[VOCAB, D], &mut vars);
    for side in ["encoder", "decoder"] {
        let l = format!("{side}/layer_0");
        for ln in ["self_attention/layer_norm", "ffn/layer_norm"] {
            put(format!("{l}/{ln}/gamma"), &[D], &mut vars);
            put(format!("{l}/{ln}/beta"), &[D], &mut vars);
        }
        put(
            format!("{l}/self_attention/linear_0/weight"),
            &[3 * D, D],
            &mut vars,
        );
        put(
            format!("{l}/self_attention/linear_0/bias"),
            &[3 * D],
            &mut vars,
        );
        put(
            format!("{l}/self_attention/linear_1/weight"),
            &[D, D],
            &mut vars,
        );
        put(format!("{l}/self_attention/linear_1/bias"), &[D], &mut vars);
        put(format!("{l}/ffn/linear_0/weight"), &[4 * D, D], &mut vars);
        put(format!("{l}/ffn/linear_0/bias"), &[4 * D], &mut vars);
        put(format!("{l}/ffn/linear_1/weight"), &[D, 4 * D], &mut vars);
        put(format!("{l}/ffn/linear_1/bias"), &[D], &mut vars);
        put(format!("{side}/layer_norm/gamma"), &[D], &mut vars);
        put(format!("{side}/layer_norm/beta"), &[D], &mut vars);
    }
    let l = "decoder/layer_0/attention";
    put(format!("{l}/layer_norm/gamma"), &[D], &mut vars);
    put(format!("{l}/layer_norm/beta"), &[D], &mut vars);
    put(format!("{l}/linear_0/weight"), &[D, D], &mut vars);
    put(format!("{l}/linear_0/bias"), &[D], &mut vars);
    put(format!("{l}/linear_1/weight"), &[2 * D, D], &mut vars);
    put(format!("{l}/linear_1/bias"), &[2 * D], &mut vars);
    put(format!("{l}/linear_2/weight"), &[D, D], &mut vars);
    put(format!("{l}/linear_2/bias"), &[D], &mut vars);
    vars.insert("encoder/num_heads".into(), int16(2));
    vars.insert("decoder/num_heads".into(), int16(2));
    let mut aliases = BTreeMap::new();
    aliases.insert(
        "decoder/projection/weight".to_string(),
        "decoder/embeddings/weight".to_string(),
    );
    Ct2Model {
        spec: "WhisperSpec".into(),
        revision: 3,
        variables: vars,
        aliases,
    }
}

/// GPT-2's printable spelling of the 50,256 byte-level tokens: the 256 single bytes, then
/// made-up pairs; then the special tokens.
pub fn vocabulary() -> String {
    let mut printable = Vec::new();
    let mut next = 256u32;
    for b in 0u32..256 {
        let ok = (33..=126).contains(&b) || (161..=172).contains(&b) || (174..=255).contains(&b);
        if ok {
            printable.push(char::from_u32(b).unwrap_or('?'));
        } else {
            printable.push(char::from_u32(next).unwrap_or('?'));
            next += 1;
        }
    }
    let mut lines: Vec<String> = printable.iter().map(|c| c.to_string()).collect();
    let mut k = 0;
    while lines.len() < 50_256 {
        lines.push(format!(
            "{}{}",
            printable[k % 256],
            printable[(k / 256) % 256]
        ));
        k += 1;
    }
    lines.push("<|endoftext|>".into());
    lines.push("<|startoftranscript|>".into());
    lines.join("\n")
}

pub fn f32s(v: &Variable) -> Vec<f32> {
    v.to_f32().expect("floats")
}
