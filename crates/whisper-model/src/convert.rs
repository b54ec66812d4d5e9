//! CTranslate2 Whisper → whisper.cpp: the converter that installs the model.
//!
//! CTranslate2 keeps OpenAI's weights unchanged (here in f16) under its own names, with two
//! differences: the self-attention's query, key and value are one fused matrix (`linear_0`,
//! `[3d, d]`) and the cross-attention's key and value another (`linear_1`, `[2d, d]`), and the
//! fused biases carry a zero block for the key, which has no bias in Whisper. The converter
//! splits the fused matrices, drops the key bias (refusing one that is not zero), renames
//! everything to whisper.cpp's names, adds the mel filter bank (computed here, as librosa's
//! `filters.mel(sr=16000, n_fft=400, n_mels=80)`, Slaney scale and norm) and the byte-level
//! tokens (from `vocabulary.txt`, GPT-2's printable spelling undone), and writes the matrices as
//! f16 or q8_0, the small tensors as f32, exactly as whisper.cpp's own converter and quantiser
//! do.

use std::path::Path;

use crate::ct2::{Ct2Model, Variable};
use crate::ggml::{FileType, GgmlModel, GgmlType, Hparams, Tensor};
use crate::Error;

/// Reads a CTranslate2 Whisper model folder (`model.bin`, `vocabulary.txt`) and converts it.
pub fn convert_dir(dir: &Path, ftype: FileType) -> Result<GgmlModel, Error> {
    let bin = dir.join("model.bin");
    let model = Ct2Model::read(&bin)?;
    let vocab_path = dir.join("vocabulary.txt");
    let vocab = std::fs::read_to_string(&vocab_path).map_err(|e| Error::Io {
        path: vocab_path.clone(),
        source: e,
    })?;
    convert(&model, &vocab, ftype).map_err(|e| match e {
        Error::Invalid(m) => Error::Format {
            path: bin,
            message: m,
        },
        other => other,
    })
}

/// Converts a CTranslate2 Whisper model and its vocabulary (one token a line) to whisper.cpp's
/// layout.
pub fn convert(model: &Ct2Model, vocabulary: &str, ftype: FileType) -> Result<GgmlModel, Error> {
    if model.spec != "WhisperSpec" {
        return Err(Error::Invalid(format!(
            "the model is a {}, not a WhisperSpec",
            model.spec
        )));
    }
    let get = |name: &str| {
        model
            .get(name)
            .ok_or_else(|| Error::Invalid(format!("the model has no variable {name}")))
    };
    let floats = |name: &str| -> Result<(Vec<usize>, Vec<f32>), Error> {
        let v = get(name)?;
        let values = v
            .to_f32()
            .ok_or_else(|| Error::Invalid(format!("{name} is {:?}, not a float array", v.dtype)))?;
        Ok((v.shape.clone(), values))
    };
    let int = |name: &str| -> Result<usize, Error> {
        get(name)?
            .to_int()
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| Error::Invalid(format!("{name} is not a count")))
    };
    let count_layers = |prefix: &str| {
        (0..)
            .take_while(|i| {
                model
                    .variables
                    .contains_key(&format!("{prefix}/layer_{i}/ffn/linear_0/weight"))
            })
            .count()
    };

    let (emb_shape, _) = floats("decoder/embeddings/weight")?;
    let (enc_pe_shape, _) = floats("encoder/position_encodings/encodings")?;
    let (dec_pe_shape, _) = floats("decoder/position_encodings/encodings")?;
    let (conv1_shape, _) = floats("encoder/conv1/weight")?;
    let dims2 = |s: &[usize], name: &str| -> Result<(usize, usize), Error> {
        match s {
            [a, b] => Ok((*a, *b)),
            _ => Err(Error::Invalid(format!("{name} has shape {s:?}, not 2-D"))),
        }
    };
    let (n_vocab, n_state) = dims2(&emb_shape, "decoder/embeddings/weight")?;
    let (n_audio_ctx, _) = dims2(&enc_pe_shape, "encoder/position_encodings/encodings")?;
    let (n_text_ctx, _) = dims2(&dec_pe_shape, "decoder/position_encodings/encodings")?;
    let n_mels = match conv1_shape.as_slice() {
        [_, mels, 3] => *mels,
        s => {
            return Err(Error::Invalid(format!(
                "encoder/conv1/weight has shape {s:?}, not [d, mels, 3]"
            )))
        }
    };
    let hparams = Hparams {
        n_vocab,
        n_audio_ctx,
        n_audio_state: n_state,
        n_audio_head: int("encoder/num_heads")?,
        n_audio_layer: count_layers("encoder"),
        n_text_ctx,
        n_text_state: n_state,
        n_text_head: int("decoder/num_heads")?,
        n_text_layer: count_layers("decoder"),
        n_mels,
        ftype,
    };

    let mut tensors = Vec::new();
    // A matrix (2-D) in the file's matrix type; anything else in f32.
    let mut put = |name: &str, shape: &[usize], values: &[f32], kind: Kind| {
        let ttype = match kind {
            Kind::Matrix if shape.len() == 2 && shape[1].is_multiple_of(crate::ggml::QK8_0) => {
                ftype.matrix_type()
            }
            Kind::Matrix => match ftype {
                FileType::F32 => GgmlType::F32,
                _ => GgmlType::F16,
            },
            Kind::Conv => ftype.conv_type(),
            Kind::Small => GgmlType::F32,
        };
        tensors.push(Tensor::encode(name, shape, values, ttype));
    };

    // Encoder.
    for (conv, to) in [("conv1", "encoder.conv1"), ("conv2", "encoder.conv2")] {
        let (s, w) = floats(&format!("encoder/{conv}/weight"))?;
        put(&format!("{to}.weight"), &s, &w, Kind::Conv);
        let (s, b) = floats(&format!("encoder/{conv}/bias"))?;
        // whisper.cpp keeps the conv bias as [d, 1].
        put(&format!("{to}.bias"), &[s[0], 1], &b, Kind::Small);
    }
    let (s, pe) = floats("encoder/position_encodings/encodings")?;
    put("encoder.positional_embedding", &s, &pe, Kind::Small);
    for i in 0..hparams.n_audio_layer {
        layer(
            &floats,
            &mut put,
            ENCODER_LAYER,
            &format!("encoder/layer_{i}"),
            &format!("encoder.blocks.{i}"),
        )?;
    }
    norm(&floats, &mut put, "encoder/layer_norm", "encoder.ln_post")?;

    // Decoder.
    let (s, te) = floats("decoder/embeddings/weight")?;
    put("decoder.token_embedding.weight", &s, &te, Kind::Matrix);
    let (s, pe) = floats("decoder/position_encodings/encodings")?;
    put("decoder.positional_embedding", &s, &pe, Kind::Small);
    for i in 0..hparams.n_text_layer {
        layer(
            &floats,
            &mut put,
            DECODER_LAYER,
            &format!("decoder/layer_{i}"),
            &format!("decoder.blocks.{i}"),
        )?;
    }
    norm(&floats, &mut put, "decoder/layer_norm", "decoder.ln")?;

    let tokens = byte_tokens(vocabulary)?;
    let filters = mel_filters(xsheet_core::audio::SAMPLE_RATE_F64, 400, hparams.n_mels);
    Ok(GgmlModel {
        hparams,
        n_mel: hparams.n_mels,
        n_fft: 201,
        filters,
        tokens,
        tensors,
    })
}

/// How one CTranslate2 layer's variables become whisper.cpp's.
#[derive(Clone, Copy)]
enum Map {
    /// `gamma`, `beta` → `.weight`, `.bias`.
    Norm,
    /// `weight`, `bias` → the same.
    Linear,
    /// One fused projection, split into these parts in row order.
    Fused(&'static [&'static str]),
}

/// An encoder layer: CTranslate2's scope under `layer_N`, whisper.cpp's under `blocks.N`.
const ENCODER_LAYER: &[(Map, &str, &str)] = &[
    (Map::Norm, "self_attention/layer_norm", "attn_ln"),
    (
        Map::Fused(&["query", "key", "value"]),
        "self_attention/linear_0",
        "attn",
    ),
    (Map::Linear, "self_attention/linear_1", "attn.out"),
    (Map::Norm, "ffn/layer_norm", "mlp_ln"),
    (Map::Linear, "ffn/linear_0", "mlp.0"),
    (Map::Linear, "ffn/linear_1", "mlp.2"),
];

/// A decoder layer: an encoder layer's, and the cross-attention.
const DECODER_LAYER: &[(Map, &str, &str)] = &[
    (Map::Norm, "self_attention/layer_norm", "attn_ln"),
    (
        Map::Fused(&["query", "key", "value"]),
        "self_attention/linear_0",
        "attn",
    ),
    (Map::Linear, "self_attention/linear_1", "attn.out"),
    (Map::Norm, "attention/layer_norm", "cross_attn_ln"),
    (Map::Linear, "attention/linear_0", "cross_attn.query"),
    (
        Map::Fused(&["key", "value"]),
        "attention/linear_1",
        "cross_attn",
    ),
    (Map::Linear, "attention/linear_2", "cross_attn.out"),
    (Map::Norm, "ffn/layer_norm", "mlp_ln"),
    (Map::Linear, "ffn/linear_0", "mlp.0"),
    (Map::Linear, "ffn/linear_1", "mlp.2"),
];

/// Converts one layer by its table.
fn layer(
    floats: &Floats<'_>,
    put: &mut impl FnMut(&str, &[usize], &[f32], Kind),
    table: &[(Map, &str, &str)],
    from: &str,
    to: &str,
) -> Result<(), Error> {
    for (map, ct2, ggml) in table {
        let (from, to) = (format!("{from}/{ct2}"), format!("{to}.{ggml}"));
        match map {
            Map::Norm => norm(floats, put, &from, &to)?,
            Map::Linear => linear(floats, put, &from, &to)?,
            Map::Fused(parts) => fused(floats, put, &from, &to, parts)?,
        }
    }
    Ok(())
}

#[derive(Clone, Copy)]
enum Kind {
    Matrix,
    Conv,
    Small,
}

type Floats<'a> = dyn Fn(&str) -> Result<(Vec<usize>, Vec<f32>), Error> + 'a;

fn norm(
    floats: &Floats<'_>,
    put: &mut impl FnMut(&str, &[usize], &[f32], Kind),
    from: &str,
    to: &str,
) -> Result<(), Error> {
    let (s, g) = floats(&format!("{from}/gamma"))?;
    put(&format!("{to}.weight"), &s, &g, Kind::Small);
    let (s, b) = floats(&format!("{from}/beta"))?;
    put(&format!("{to}.bias"), &s, &b, Kind::Small);
    Ok(())
}

fn linear(
    floats: &Floats<'_>,
    put: &mut impl FnMut(&str, &[usize], &[f32], Kind),
    from: &str,
    to: &str,
) -> Result<(), Error> {
    let (s, w) = floats(&format!("{from}/weight"))?;
    put(&format!("{to}.weight"), &s, &w, Kind::Matrix);
    let (s, b) = floats(&format!("{from}/bias"))?;
    put(&format!("{to}.bias"), &s, &b, Kind::Small);
    Ok(())
}

/// Splits a fused projection into `parts` (rows in order); the key has no bias in Whisper, so
/// its block of the fused bias must be zero and is dropped.
fn fused(
    floats: &Floats<'_>,
    put: &mut impl FnMut(&str, &[usize], &[f32], Kind),
    from: &str,
    to: &str,
    parts: &[&str],
) -> Result<(), Error> {
    let (s, w) = floats(&format!("{from}/weight"))?;
    let (_, b) = floats(&format!("{from}/bias"))?;
    let (rows, cols) = match s.as_slice() {
        [r, c] if r.is_multiple_of(parts.len()) => (*r, *c),
        _ => {
            return Err(Error::Invalid(format!(
                "{from}/weight has shape {s:?}, not {} fused blocks",
                parts.len()
            )))
        }
    };
    let d = rows / parts.len();
    if b.len() != rows {
        return Err(Error::Invalid(format!(
            "{from}/bias has {} values for {rows} rows",
            b.len()
        )));
    }
    for (k, part) in parts.iter().enumerate() {
        let block = &w[k * d * cols..(k + 1) * d * cols];
        put(
            &format!("{to}.{part}.weight"),
            &[d, cols],
            block,
            Kind::Matrix,
        );
        let bias = &b[k * d..(k + 1) * d];
        if *part == "key" {
            if let Some(v) = bias.iter().find(|v| **v != 0.0) {
                return Err(Error::Invalid(format!(
                    "{from}/bias: the key's block holds {v}, but Whisper's key has no bias"
                )));
            }
        } else {
            put(&format!("{to}.{part}.bias"), &[d], bias, Kind::Small);
        }
    }
    Ok(())
}

/// GPT-2's byte ↔ printable character table: the printable bytes stand for themselves, the
/// others (controls, space, 127-160, 173) for 256, 257, … in byte order.
fn printable_to_byte() -> std::collections::HashMap<char, u8> {
    let mut map = std::collections::HashMap::with_capacity(256);
    let mut next = 256u32;
    for b in 0u16..=255 {
        let b8 = b as u8;
        let printable =
            (33..=126).contains(&b) || (161..=172).contains(&b) || (174..=255).contains(&b);
        let c = if printable {
            char::from(b8)
        } else {
            let c = char::from_u32(next).unwrap_or('\u{fffd}');
            next += 1;
            c
        };
        map.insert(c, b8);
    }
    map
}

/// The byte-level tokens, in id order, up to and including `<|endoftext|>`: whisper.cpp names
/// the special tokens after it itself.
pub fn byte_tokens(vocabulary: &str) -> Result<Vec<Vec<u8>>, Error> {
    let map = printable_to_byte();
    let mut tokens = Vec::new();
    for (i, line) in vocabulary.lines().enumerate() {
        if line == "<|endoftext|>" {
            // Written as its text, as whisper.cpp's converter does; the special tokens after it
            // are named by whisper.cpp itself.
            tokens.push(line.as_bytes().to_vec());
            return Ok(tokens);
        }
        let mut bytes = Vec::with_capacity(line.len());
        for c in line.chars() {
            match map.get(&c) {
                Some(&b) => bytes.push(b),
                None => {
                    return Err(Error::Invalid(format!(
                        "vocabulary.txt:{}: '{c}' is not in GPT-2's byte alphabet",
                        i + 1
                    )))
                }
            }
        }
        tokens.push(bytes);
    }
    Err(Error::Invalid(
        "vocabulary.txt has no <|endoftext|> token".to_string(),
    ))
}

fn hz_to_mel(f: f64) -> f64 {
    // Slaney: linear below 1 kHz (200/3 Hz per mel), logarithmic above.
    let f_sp = 200.0 / 3.0;
    let min_log_hz = 1000.0;
    let min_log_mel = min_log_hz / f_sp;
    let logstep = (6.4f64).ln() / 27.0;
    if f >= min_log_hz {
        min_log_mel + (f / min_log_hz).ln() / logstep
    } else {
        f / f_sp
    }
}

fn mel_to_hz(m: f64) -> f64 {
    let f_sp = 200.0 / 3.0;
    let min_log_hz = 1000.0;
    let min_log_mel = min_log_hz / f_sp;
    let logstep = (6.4f64).ln() / 27.0;
    if m >= min_log_mel {
        min_log_hz * (logstep * (m - min_log_mel)).exp()
    } else {
        f_sp * m
    }
}

/// librosa's `filters.mel(sr, n_fft, n_mels)` (fmin 0, fmax sr/2, Slaney scale and area
/// norm), band by band, `1 + n_fft/2` bins each: the bank Whisper was trained with.
pub fn mel_filters(sr: f64, n_fft: usize, n_mels: usize) -> Vec<f32> {
    let bins = 1 + n_fft / 2;
    let fft_freqs: Vec<f64> = (0..bins)
        .map(|k| k as f64 * (sr / 2.0) / (bins - 1) as f64)
        .collect();
    let (lo, hi) = (hz_to_mel(0.0), hz_to_mel(sr / 2.0));
    let mel_f: Vec<f64> = (0..n_mels + 2)
        .map(|i| mel_to_hz(lo + (hi - lo) * i as f64 / (n_mels + 1) as f64))
        .collect();
    let mut out = Vec::with_capacity(n_mels * bins);
    for i in 0..n_mels {
        let (f0, f1, f2) = (mel_f[i], mel_f[i + 1], mel_f[i + 2]);
        let enorm = 2.0 / (f2 - f0);
        for &f in &fft_freqs {
            let lower = (f - f0) / (f1 - f0);
            let upper = (f2 - f) / (f2 - f1);
            out.push((lower.min(upper).max(0.0) * enorm) as f32);
        }
    }
    out
}

/// A variable from f32 values (for tests that build small models).
pub fn f16_variable(shape: &[usize], values: &[f32]) -> Variable {
    Variable {
        shape: shape.to_vec(),
        dtype: crate::ct2::DType::F16,
        data: values
            .iter()
            .flat_map(|v| half::f16::from_f32(*v).to_le_bytes())
            .collect(),
    }
}
