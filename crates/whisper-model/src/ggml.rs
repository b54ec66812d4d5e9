//! whisper.cpp's model file (the "ggml" layout that `convert-pt-to-ggml.py` writes and
//! `whisper_model_load` reads), written and read back.
//!
//! Layout, all little-endian `i32` unless said: the magic `0x67676d6c`; eleven hyper-parameters
//! (`n_vocab`, `n_audio_ctx`, `n_audio_state`, `n_audio_head`, `n_audio_layer`, `n_text_ctx`,
//! `n_text_state`, `n_text_head`, `n_text_layer`, `n_mels`, `ftype`); the mel filter bank
//! (`n_mel`, `n_fft`, then `n_mel × n_fft` `f32`); the byte-level tokens (a count, then each as
//! a length and its bytes); then the tensors to the end of the file, each as `n_dims`, the
//! name's length, its type (0 f32, 1 f16, 8 q8_0), `n_dims` extents innermost first, the name
//! and the data.

use std::io::Write;
use std::path::Path;

use crate::bytes::Reader;
use crate::Error;

/// `"ggml"` as the file's first four bytes.
pub const MAGIC: u32 = 0x6767_6d6c;
/// `GGML_QNT_VERSION × GGML_QNT_VERSION_FACTOR`, added to a quantised file's `ftype`.
pub const QNT_VERSION_OFFSET: i32 = 2 * 1000;
/// Elements per q8_0 block.
pub const QK8_0: usize = 32;

/// A tensor's element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GgmlType {
    /// 32-bit float (type 0).
    F32,
    /// 16-bit float (type 1).
    F16,
    /// Blocks of 32 int8 with one f16 scale (type 8).
    Q8_0,
}

impl GgmlType {
    /// The type's number in the file.
    pub fn code(self) -> i32 {
        match self {
            GgmlType::F32 => 0,
            GgmlType::F16 => 1,
            GgmlType::Q8_0 => 8,
        }
    }

    fn from_code(code: i32) -> Option<GgmlType> {
        match code {
            0 => Some(GgmlType::F32),
            1 => Some(GgmlType::F16),
            8 => Some(GgmlType::Q8_0),
            _ => None,
        }
    }

    /// Bytes taken by `n` elements (for q8_0, `n` must be a multiple of 32).
    pub fn bytes(self, n: usize) -> Option<usize> {
        match self {
            GgmlType::F32 => n.checked_mul(4),
            GgmlType::F16 => n.checked_mul(2),
            GgmlType::Q8_0 => n.is_multiple_of(QK8_0).then(|| n / QK8_0 * (2 + QK8_0)),
        }
    }
}

/// The file's model type (`ftype`): the type of its big matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileType {
    /// Everything in f32 (0).
    F32,
    /// Matrices in f16 (1), the official files' type.
    F16,
    /// Matrices in q8_0 (7, stored as 2007 with the quantisation version).
    Q8_0,
}

impl FileType {
    /// The `ftype` field as written.
    pub fn code(self) -> i32 {
        match self {
            FileType::F32 => 0,
            FileType::F16 => 1,
            FileType::Q8_0 => QNT_VERSION_OFFSET + 7,
        }
    }

    fn from_code(code: i32) -> Option<FileType> {
        match code % 1000 {
            0 => Some(FileType::F32),
            1 => Some(FileType::F16),
            7 => Some(FileType::Q8_0),
            _ => None,
        }
    }

    /// The type of the big matrices.
    pub fn matrix_type(self) -> GgmlType {
        match self {
            FileType::F32 => GgmlType::F32,
            FileType::F16 => GgmlType::F16,
            FileType::Q8_0 => GgmlType::Q8_0,
        }
    }

    /// The type of the convolution kernels (f16 unless everything is f32, as whisper.cpp
    /// expects).
    pub fn conv_type(self) -> GgmlType {
        match self {
            FileType::F32 => GgmlType::F32,
            _ => GgmlType::F16,
        }
    }

    /// A short name: `f32`, `f16`, `q8_0`.
    pub fn name(self) -> &'static str {
        match self {
            FileType::F32 => "f32",
            FileType::F16 => "f16",
            FileType::Q8_0 => "q8_0",
        }
    }
}

impl std::str::FromStr for FileType {
    type Err = Error;

    fn from_str(s: &str) -> Result<FileType, Error> {
        match s {
            "f32" => Ok(FileType::F32),
            "f16" => Ok(FileType::F16),
            "q8_0" => Ok(FileType::Q8_0),
            _ => Err(Error::Invalid(format!(
                "unknown model type '{s}' (known: f32, f16, q8_0)"
            ))),
        }
    }
}

/// The eleven hyper-parameters at the head of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hparams {
    /// Vocabulary size (the token embedding's rows).
    pub n_vocab: usize,
    /// Encoder positions (1500 for a 30 s window).
    pub n_audio_ctx: usize,
    /// Encoder width.
    pub n_audio_state: usize,
    /// Encoder attention heads.
    pub n_audio_head: usize,
    /// Encoder layers.
    pub n_audio_layer: usize,
    /// Decoder positions (448).
    pub n_text_ctx: usize,
    /// Decoder width.
    pub n_text_state: usize,
    /// Decoder attention heads.
    pub n_text_head: usize,
    /// Decoder layers.
    pub n_text_layer: usize,
    /// Mel bands (80).
    pub n_mels: usize,
    /// The file's type.
    pub ftype: FileType,
}

/// One tensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// Its name, as whisper.cpp looks it up (`encoder.blocks.0.attn.query.weight`).
    pub name: String,
    /// Extents, innermost first (ggml's order: a `[out, in]` matrix is `[in, out]`).
    pub ne: Vec<usize>,
    /// Element type.
    pub ttype: GgmlType,
    /// The bytes.
    pub data: Vec<u8>,
}

impl Tensor {
    /// Encodes `values` (outermost-first `shape`) as `ttype`.
    pub fn encode(name: &str, shape: &[usize], values: &[f32], ttype: GgmlType) -> Tensor {
        let data = match ttype {
            GgmlType::F32 => values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            GgmlType::F16 => values
                .iter()
                .flat_map(|v| half::f16::from_f32(*v).to_le_bytes())
                .collect(),
            GgmlType::Q8_0 => quantize_q8_0(values),
        };
        Tensor {
            name: name.to_string(),
            ne: shape.iter().rev().copied().collect(),
            ttype,
            data,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.ne.iter().product()
    }

    /// True for a tensor of no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements as f32 (q8_0 dequantised).
    pub fn to_f32(&self) -> Vec<f32> {
        match self.ttype {
            GgmlType::F32 => self
                .data
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            GgmlType::F16 => self
                .data
                .chunks_exact(2)
                .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            GgmlType::Q8_0 => self
                .data
                .chunks_exact(2 + QK8_0)
                .flat_map(|block| {
                    let d = half::f16::from_le_bytes([block[0], block[1]]).to_f32();
                    block[2..].iter().map(move |&q| f32::from(q as i8) * d)
                })
                .collect(),
        }
    }
}

/// ggml's reference q8_0 quantisation (`quantize_row_q8_0_ref`): per block of 32, the scale is
/// the largest magnitude over 127, each value rounded to the nearest multiple of it.
pub fn quantize_q8_0(values: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() / QK8_0 * (2 + QK8_0));
    for block in values.chunks(QK8_0) {
        let amax = block.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let d = amax / 127.0;
        let id = if d != 0.0 { 1.0 / d } else { 0.0 };
        out.extend_from_slice(&half::f16::from_f32(d).to_le_bytes());
        for j in 0..QK8_0 {
            let x = block.get(j).copied().unwrap_or(0.0) * id;
            out.push(x.round() as i8 as u8);
        }
    }
    out
}

/// A whole model file.
#[derive(Debug, Clone, PartialEq)]
pub struct GgmlModel {
    /// The hyper-parameters.
    pub hparams: Hparams,
    /// Mel bands in the filter bank.
    pub n_mel: usize,
    /// FFT bins per band (201 for a 400-point FFT).
    pub n_fft: usize,
    /// The filter bank, band by band.
    pub filters: Vec<f32>,
    /// The byte-level tokens (special tokens excluded: whisper.cpp names those itself).
    pub tokens: Vec<Vec<u8>>,
    /// The tensors.
    pub tensors: Vec<Tensor>,
}

fn i32_of(n: usize, what: &str) -> Result<i32, Error> {
    i32::try_from(n).map_err(|_| Error::Invalid(format!("{what} {n} does not fit the file")))
}

impl GgmlModel {
    /// Writes the file.
    pub fn write(&self, out: &mut impl Write) -> Result<(), Error> {
        let h = &self.hparams;
        let mut head = Vec::new();
        head.extend_from_slice(&MAGIC.to_le_bytes());
        for (n, what) in [
            (h.n_vocab, "n_vocab"),
            (h.n_audio_ctx, "n_audio_ctx"),
            (h.n_audio_state, "n_audio_state"),
            (h.n_audio_head, "n_audio_head"),
            (h.n_audio_layer, "n_audio_layer"),
            (h.n_text_ctx, "n_text_ctx"),
            (h.n_text_state, "n_text_state"),
            (h.n_text_head, "n_text_head"),
            (h.n_text_layer, "n_text_layer"),
            (h.n_mels, "n_mels"),
        ] {
            head.extend_from_slice(&i32_of(n, what)?.to_le_bytes());
        }
        head.extend_from_slice(&h.ftype.code().to_le_bytes());
        head.extend_from_slice(&i32_of(self.n_mel, "n_mel")?.to_le_bytes());
        head.extend_from_slice(&i32_of(self.n_fft, "n_fft")?.to_le_bytes());
        for f in &self.filters {
            head.extend_from_slice(&f.to_le_bytes());
        }
        head.extend_from_slice(&i32_of(self.tokens.len(), "the token count")?.to_le_bytes());
        for t in &self.tokens {
            head.extend_from_slice(&i32_of(t.len(), "a token's length")?.to_le_bytes());
            head.extend_from_slice(t);
        }
        out.write_all(&head)?;
        for t in &self.tensors {
            let mut rec = Vec::with_capacity(12 + 4 * t.ne.len() + t.name.len());
            rec.extend_from_slice(&i32_of(t.ne.len(), "a rank")?.to_le_bytes());
            rec.extend_from_slice(&i32_of(t.name.len(), "a name's length")?.to_le_bytes());
            rec.extend_from_slice(&t.ttype.code().to_le_bytes());
            for &n in &t.ne {
                rec.extend_from_slice(&i32_of(n, "an extent")?.to_le_bytes());
            }
            rec.extend_from_slice(t.name.as_bytes());
            out.write_all(&rec)?;
            out.write_all(&t.data)?;
        }
        Ok(())
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, Error> {
        let mut v = Vec::new();
        self.write(&mut v)?;
        Ok(v)
    }

    /// Reads a model file.
    pub fn read(path: &Path) -> Result<GgmlModel, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::parse(&bytes, path)
    }

    /// Reads only the hyper-parameters (the first 48 bytes).
    pub fn read_hparams(path: &Path) -> Result<Hparams, Error> {
        use std::io::Read;
        let mut head = [0u8; 48];
        let mut f = std::fs::File::open(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        f.read_exact(&mut head).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let mut r = Cursor(Reader::new(&head, path));
        r.magic()?;
        r.hparams()
    }

    /// Parses a model file's bytes (`path` names it in errors).
    pub fn parse(bytes: &[u8], path: &Path) -> Result<GgmlModel, Error> {
        let mut r = Cursor(Reader::new(bytes, path));
        r.magic()?;
        let hparams = r.hparams()?;
        let n_mel = r.count("n_mel")?;
        let n_fft = r.count("n_fft")?;
        let n = n_mel
            .checked_mul(n_fft)
            .ok_or_else(|| r.fail("the filter bank's size overflows"))?;
        let raw = r.take(n.saturating_mul(4), "the filter bank")?;
        let filters = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let n_tokens = r.count("the token count")?;
        let mut tokens = Vec::with_capacity(n_tokens.min(1 << 20));
        for _ in 0..n_tokens {
            let len = r.count("a token's length")?;
            tokens.push(r.take(len, "a token")?.to_vec());
        }
        let mut tensors = Vec::new();
        while r.0.more() {
            let n_dims = r.count("a rank")?;
            if !(1..=4).contains(&n_dims) {
                return Err(r.fail(format!("a tensor of rank {n_dims}")));
            }
            let name_len = r.count("a name's length")?;
            let code = r.i32("a tensor type")?;
            let ttype = GgmlType::from_code(code)
                .ok_or_else(|| r.fail(format!("unknown tensor type {code}")))?;
            let mut ne = Vec::with_capacity(n_dims);
            for _ in 0..n_dims {
                ne.push(r.count("an extent")?);
            }
            let name = String::from_utf8(r.take(name_len, "a tensor name")?.to_vec())
                .map_err(|_| r.fail("a tensor name is not UTF-8"))?;
            let elements = ne
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .ok_or_else(|| r.fail(format!("tensor {name}: extents {ne:?} overflow")))?;
            let size = ttype.bytes(elements).ok_or_else(|| {
                r.fail(format!(
                    "tensor {name}: {elements} elements do not fill {ttype:?} blocks"
                ))
            })?;
            let data = r.take(size, &format!("tensor {name}"))?.to_vec();
            tensors.push(Tensor {
                name,
                ne,
                ttype,
                data,
            });
        }
        Ok(GgmlModel {
            hparams,
            n_mel,
            n_fft,
            filters,
            tokens,
            tensors,
        })
    }

    /// The tensor of this name.
    pub fn tensor(&self, name: &str) -> Option<&Tensor> {
        self.tensors.iter().find(|t| t.name == name)
    }
}

/// The reads of this layout on top of the checked reader.
struct Cursor<'a>(Reader<'a>);

impl Cursor<'_> {
    fn fail(&self, what: impl std::fmt::Display) -> Error {
        self.0.fail(what)
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], Error> {
        self.0.take(n, what)
    }

    fn i32(&mut self, what: &str) -> Result<i32, Error> {
        self.0.i32(what)
    }

    fn count(&mut self, what: &str) -> Result<usize, Error> {
        let v = self.i32(what)?;
        usize::try_from(v).map_err(|_| self.fail(format!("{what} is negative ({v})")))
    }

    fn magic(&mut self) -> Result<(), Error> {
        let b = self.take(4, "the magic number")?;
        let magic = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        if magic != MAGIC {
            return Err(self.fail(format!(
                "not a whisper.cpp model (magic {magic:#010x}, expected {MAGIC:#010x})"
            )));
        }
        Ok(())
    }

    fn hparams(&mut self) -> Result<Hparams, Error> {
        let mut v = [0usize; 10];
        for (slot, what) in v.iter_mut().zip([
            "n_vocab",
            "n_audio_ctx",
            "n_audio_state",
            "n_audio_head",
            "n_audio_layer",
            "n_text_ctx",
            "n_text_state",
            "n_text_head",
            "n_text_layer",
            "n_mels",
        ]) {
            *slot = self.count(what)?;
        }
        let code = self.i32("ftype")?;
        let ftype =
            FileType::from_code(code).ok_or_else(|| self.fail(format!("unknown ftype {code}")))?;
        Ok(Hparams {
            n_vocab: v[0],
            n_audio_ctx: v[1],
            n_audio_state: v[2],
            n_audio_head: v[3],
            n_audio_layer: v[4],
            n_text_ctx: v[5],
            n_text_state: v[6],
            n_text_head: v[7],
            n_text_layer: v[8],
            n_mels: v[9],
            ftype,
        })
    }
}
