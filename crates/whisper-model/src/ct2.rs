//! CTranslate2's `model.bin`: a flat file of named arrays.
//!
//! Layout (binary version 6, little-endian): `u32` version, a string (the spec's name), `u32`
//! revision, `u32` count, then for each variable a string (its name), `u8` rank, `u32` × rank
//! dimensions, `u8` type, `u32` byte count and the bytes; then `u32` aliases, each two strings
//! (the alias, then the variable it names). A string is a `u16` length and that many bytes, the
//! last of them NUL.
//!
//! Only what a Whisper model holds is read: float32 and float16 arrays, and int8/int16/int32
//! scalars (flags and head counts). Anything else is an error naming the variable.

use std::collections::BTreeMap;
use std::path::Path;

use crate::bytes::Reader;
use crate::Error;

/// A CTranslate2 array type, as its numeric code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    /// 0: float32.
    F32,
    /// 1: int8.
    I8,
    /// 2: int16.
    I16,
    /// 3: int32.
    I32,
    /// 4: float16.
    F16,
}

impl DType {
    fn from_code(code: u8) -> Option<DType> {
        Some(match code {
            0 => DType::F32,
            1 => DType::I8,
            2 => DType::I16,
            3 => DType::I32,
            4 => DType::F16,
            _ => return None,
        })
    }

    /// The numeric code in the file.
    pub fn code(self) -> u8 {
        match self {
            DType::F32 => 0,
            DType::I8 => 1,
            DType::I16 => 2,
            DType::I32 => 3,
            DType::F16 => 4,
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::I8 => 1,
            DType::I16 | DType::F16 => 2,
            DType::F32 | DType::I32 => 4,
        }
    }
}

/// One named array.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Dimensions, outermost first (a PyTorch `Linear` weight is `[out, in]`).
    pub shape: Vec<usize>,
    /// Element type.
    pub dtype: DType,
    /// The raw little-endian bytes.
    pub data: Vec<u8>,
}

impl Variable {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// True for an array of no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements as float32 (from float32 or float16).
    pub fn to_f32(&self) -> Option<Vec<f32>> {
        match self.dtype {
            DType::F32 => Some(
                self.data
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect(),
            ),
            DType::F16 => Some(
                self.data
                    .chunks_exact(2)
                    .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32())
                    .collect(),
            ),
            _ => None,
        }
    }

    /// A scalar integer (int8, int16 or int32).
    pub fn to_int(&self) -> Option<i64> {
        let b = &self.data;
        match (self.dtype, b.len()) {
            (DType::I8, 1) => Some(i64::from(b[0] as i8)),
            (DType::I16, 2) => Some(i64::from(i16::from_le_bytes([b[0], b[1]]))),
            (DType::I32, 4) => Some(i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            _ => None,
        }
    }
}

/// A whole `model.bin`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ct2Model {
    /// The spec's name (`WhisperSpec`).
    pub spec: String,
    /// The spec's revision.
    pub revision: u32,
    /// The variables, by name.
    pub variables: BTreeMap<String, Variable>,
    /// Alias → the variable it names.
    pub aliases: BTreeMap<String, String>,
}

/// The binary version this reader knows.
pub const BINARY_VERSION: u32 = 6;

/// A CTranslate2 string: a `u16` length and that many bytes, the last of them NUL.
fn string(r: &mut Reader<'_>, what: &str) -> Result<String, Error> {
    let n = usize::from(r.u16(what)?);
    let b = r.take(n, what)?;
    let b = b.strip_suffix(&[0]).unwrap_or(b);
    String::from_utf8(b.to_vec()).map_err(|_| r.fail(format!("{what} is not UTF-8")))
}

impl Ct2Model {
    /// Reads a `model.bin`.
    pub fn read(path: &Path) -> Result<Ct2Model, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::parse(&bytes, path)
    }

    /// Parses the bytes of a `model.bin` (`path` names it in errors).
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Ct2Model, Error> {
        let mut r = Reader { bytes, at: 0, path };
        let version = r.u32("the binary version")?;
        if version != BINARY_VERSION {
            return Err(r.fail(format!(
                "binary version {version}; this converter reads version {BINARY_VERSION}"
            )));
        }
        let spec = string(&mut r, "the spec name")?;
        let revision = r.u32("the spec revision")?;
        let count = r.u32("the variable count")?;
        let mut variables = BTreeMap::new();
        for _ in 0..count {
            let name = string(&mut r, "a variable name")?;
            let rank = r.u8("a rank")?;
            let mut shape = Vec::with_capacity(usize::from(rank));
            for _ in 0..rank {
                shape.push(r.u32("a dimension")? as usize);
            }
            let code = r.u8("a type")?;
            let dtype = DType::from_code(code)
                .ok_or_else(|| r.fail(format!("variable {name}: unknown type code {code}")))?;
            let nbytes = r.u32("a byte count")? as usize;
            let elements = shape
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .ok_or_else(|| r.fail(format!("variable {name}: shape {shape:?} overflows")))?;
            if elements.checked_mul(dtype.size()) != Some(nbytes) {
                return Err(r.fail(format!(
                    "variable {name}: shape {shape:?} of {dtype:?} needs {} bytes, the file gives {nbytes}",
                    elements.saturating_mul(dtype.size())
                )));
            }
            let data = r.take(nbytes, &format!("variable {name}"))?.to_vec();
            if variables
                .insert(name.clone(), Variable { shape, dtype, data })
                .is_some()
            {
                return Err(r.fail(format!("variable {name} is given twice")));
            }
        }
        let mut aliases = BTreeMap::new();
        if r.more() {
            let n = r.u32("the alias count")?;
            for _ in 0..n {
                let alias = string(&mut r, "an alias")?;
                let target = string(&mut r, "an alias target")?;
                aliases.insert(alias, target);
            }
        }
        if r.more() {
            return Err(r.fail(format!("{} bytes after the last alias", r.left())));
        }
        Ok(Ct2Model {
            spec,
            revision,
            variables,
            aliases,
        })
    }

    /// The variable of this name, or that an alias of this name points to.
    pub fn get(&self, name: &str) -> Option<&Variable> {
        self.variables.get(name).or_else(|| {
            self.aliases
                .get(name)
                .and_then(|target| self.variables.get(target))
        })
    }

    /// Writes the model in the same layout (used by tests to make small models).
    pub fn to_bytes(&self) -> Vec<u8> {
        fn string(out: &mut Vec<u8>, s: &str) {
            let len = u16::try_from(s.len() + 1).unwrap_or(u16::MAX);
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(s.as_bytes());
            out.push(0);
        }
        let mut out = Vec::new();
        out.extend_from_slice(&BINARY_VERSION.to_le_bytes());
        string(&mut out, &self.spec);
        out.extend_from_slice(&self.revision.to_le_bytes());
        out.extend_from_slice(&(self.variables.len() as u32).to_le_bytes());
        for (name, v) in &self.variables {
            string(&mut out, name);
            out.push(v.shape.len() as u8);
            for &d in &v.shape {
                out.extend_from_slice(&(d as u32).to_le_bytes());
            }
            out.push(v.dtype.code());
            out.extend_from_slice(&(v.data.len() as u32).to_le_bytes());
            out.extend_from_slice(&v.data);
        }
        out.extend_from_slice(&(self.aliases.len() as u32).to_le_bytes());
        for (alias, target) in &self.aliases {
            string(&mut out, alias);
            string(&mut out, target);
        }
        out
    }
}
