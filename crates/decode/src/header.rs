//! Walking a RIFF/WAVE file's chunks before `hound` sees it.
//!
//! hound reads the fmt chunk and decodes the samples, but on a damaged file it says little more
//! than "Ill-formed WAVE file", it does not skip the pad byte after an odd-sized chunk, and it
//! fails at the first missing byte of a truncated data chunk. So the header is walked here first:
//! every problem gets a message that says what was wrong, a truncated data chunk is cut to the
//! whole frames that are there (with a warning), and hound is then handed a canonical
//! WAVE_FORMAT_EXTENSIBLE header followed by exactly the data bytes that exist.

use std::io::{self, Read, Seek, SeekFrom};

use crate::{SampleFormat, MAX_RATE, MIN_RATE};

/// What the header walk found: the format, where the data is and how much of it can be read.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub fmt: Fmt,
    /// Byte offset of the first data byte.
    pub data_offset: u64,
    /// The data chunk's size as its header gives it.
    pub declared_len: u64,
    /// The bytes to decode: what is there, cut to whole frames.
    pub usable_len: u64,
    /// Things that were not right but could be read past, in words.
    pub warnings: Vec<String>,
}

/// The fmt chunk, checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fmt {
    pub format: SampleFormat,
    pub extensible: bool,
    pub channels: u16,
    pub rate: u32,
    /// Bits each sample is stored in: 8, 16, 24 or 32.
    pub container_bits: u16,
    /// Bits that carry signal (left-justified in the container).
    pub valid_bits: u16,
    pub block_align: u16,
}

/// A header problem, in words (the caller adds the file name).
pub(crate) enum HeaderError {
    Io(io::Error),
    Bad(String),
}

impl From<io::Error> for HeaderError {
    fn from(e: io::Error) -> Self {
        HeaderError::Io(e)
    }
}

fn bad<T>(message: impl Into<String>) -> Result<T, HeaderError> {
    Err(HeaderError::Bad(message.into()))
}

/// The last 14 bytes of every `KSDATAFORMAT_SUBTYPE_*` GUID; the first two are the format tag.
const GUID_TAIL: [u8; 14] = [
    0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71,
];
const TAG_PCM: u16 = 0x0001;
const TAG_FLOAT: u16 = 0x0003;
const TAG_EXTENSIBLE: u16 = 0xfffe;
/// How much of a fmt chunk is looked at (WAVE_FORMAT_EXTENSIBLE needs 40).
const FMT_READ_MAX: usize = 64;
/// More chunks than this before the data chunk is damage, not a WAV.
const MAX_CHUNKS: u32 = 10_000;
/// The data chunk size that streaming writers put when they cannot seek back.
const UNKNOWN_SIZE: u32 = u32::MAX;

/// Reads as many bytes as fit in `buf`, stopping early only at the end of the input.
pub(crate) fn read_full<R: Read>(r: &mut R, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// A chunk id or magic number as text, escaped where it is not printable ASCII.
pub(crate) fn show_bytes(b: &[u8]) -> String {
    b.iter()
        .flat_map(|&c| std::ascii::escape_default(c))
        .map(char::from)
        .collect()
}

fn looks_like_id(b: &[u8]) -> bool {
    b.len() == 4 && b.iter().all(|c| (0x20..0x7f).contains(c))
}

/// The name of a WAVE format tag that xsheet cannot decode.
fn tag_name(tag: u16) -> String {
    let name = match tag {
        0x0000 => "format tag 0 (unknown)",
        0x0002 => "Microsoft ADPCM",
        0x0006 => "A-law",
        0x0007 => "mu-law",
        0x0011 => "IMA ADPCM",
        0x0031 => "GSM 6.10",
        0x0050 => "MPEG audio",
        0x0055 => "MPEG Layer 3 (MP3)",
        0x0092 => "Dolby AC-3",
        0x00ff => "AAC",
        0x0161..=0x0163 => "Windows Media Audio",
        0x2000 => "AC-3",
        0xf1ac => "FLAC",
        _ => return format!("format tag {tag:#06x}"),
    };
    format!("{name} (format tag {tag:#06x})")
}

const SUPPORTED: &str = "xsheet reads 8-, 16-, 24- and 32-bit integer and 32-bit float WAV";

/// Parses and checks a fmt chunk's first bytes (`b`, of a chunk `len` bytes long).
fn parse_fmt(b: &[u8], len: u64, warnings: &mut Vec<String>) -> Result<Fmt, HeaderError> {
    let tag = u16_at(b, 0);
    let channels = u16_at(b, 2);
    let rate = u32_at(b, 4);
    let byte_rate = u32_at(b, 8);
    let block_align = u16_at(b, 12);
    let bits = u16_at(b, 14);

    let (format, extensible, container_bits, valid_bits) = match tag {
        TAG_PCM | TAG_FLOAT => {
            let format = if tag == TAG_PCM {
                SampleFormat::Int
            } else {
                SampleFormat::Float
            };
            (format, false, bits, bits)
        }
        TAG_EXTENSIBLE => {
            if len < 40 || b.len() < 40 {
                return bad(format!(
                    "invalid WAV: a WAVE_FORMAT_EXTENSIBLE fmt chunk needs 40 bytes, this one has {len}"
                ));
            }
            let valid = u16_at(b, 18);
            let guid = &b[24..40];
            let sub = u16_at(guid, 0);
            if guid[2..] != GUID_TAIL {
                return bad(format!(
                    "unsupported format: WAVE_FORMAT_EXTENSIBLE with an unknown sub-format GUID ({SUPPORTED})"
                ));
            }
            let format = match sub {
                TAG_PCM => SampleFormat::Int,
                TAG_FLOAT => SampleFormat::Float,
                other => {
                    return bad(format!(
                        "unsupported format: {} in WAVE_FORMAT_EXTENSIBLE ({SUPPORTED})",
                        tag_name(other)
                    ))
                }
            };
            // A valid-bits field of 0 is common in the wild and means "all of them".
            let valid = if valid == 0 { bits } else { valid };
            (format, true, bits, valid)
        }
        other => {
            return bad(format!(
                "unsupported format: {} ({SUPPORTED})",
                tag_name(other)
            ))
        }
    };

    if channels == 0 {
        return bad("invalid WAV: the fmt chunk says 0 channels");
    }
    if rate == 0 {
        return bad("invalid WAV: the fmt chunk says a sample rate of 0 Hz");
    }
    if !(MIN_RATE..=MAX_RATE).contains(&rate) {
        return bad(format!(
            "unsupported sample rate: {rate} Hz (xsheet reads {MIN_RATE} to {MAX_RATE} Hz)"
        ));
    }
    if container_bits == 0 {
        return bad("invalid WAV: the fmt chunk says 0 bits per sample");
    }
    match format {
        SampleFormat::Int => {
            if ![8, 16, 24, 32].contains(&container_bits) {
                return bad(format!(
                    "unsupported format: {container_bits}-bit integer PCM ({SUPPORTED})"
                ));
            }
            if valid_bits > container_bits {
                return bad(format!(
                    "invalid WAV: {valid_bits} valid bits do not fit in a {container_bits}-bit sample"
                ));
            }
        }
        SampleFormat::Float => {
            if container_bits != 32 {
                return bad(format!(
                    "unsupported format: {container_bits}-bit float ({SUPPORTED})"
                ));
            }
            if valid_bits != 32 {
                return bad(format!(
                    "unsupported format: {valid_bits} valid bits in a 32-bit float ({SUPPORTED})"
                ));
            }
        }
    }
    let expected_align = u32::from(channels) * u32::from(container_bits / 8);
    if u32::from(block_align) != expected_align {
        return bad(format!(
            "invalid WAV: the block align is {block_align} bytes, but {channels} channel(s) of \
             {container_bits}-bit samples take {expected_align}"
        ));
    }
    match u32::from(block_align).checked_mul(rate) {
        None => {
            return bad(format!(
                "unsupported format: {channels} channels at {rate} Hz is more than 4 GB of data a second"
            ))
        }
        Some(expected) if expected != byte_rate => warnings.push(format!(
            "the fmt chunk says {byte_rate} bytes a second, but {channels} channel(s) of \
             {container_bits}-bit samples at {rate} Hz make {expected}; the byte rate is ignored"
        )),
        Some(_) => {}
    }
    Ok(Fmt {
        format,
        extensible,
        channels,
        rate,
        container_bits,
        valid_bits,
        block_align,
    })
}

/// Walks the RIFF chunks of `r` (whose total length is `file_len`) up to the data chunk.
pub(crate) fn walk<R: Read + Seek>(r: &mut R, file_len: u64) -> Result<Layout, HeaderError> {
    if file_len == 0 {
        return bad("not a WAV file: the file is empty (0 bytes)");
    }
    r.seek(SeekFrom::Start(0))?;
    let mut head = [0u8; 12];
    let n = read_full(r, &mut head)?;
    let magic = &head[..n.min(4)];
    if magic != b"RIFF" {
        if magic == b"RIFX" {
            return bad(format!(
                "unsupported format: big-endian RIFX WAV ({SUPPORTED})"
            ));
        }
        if magic == b"RF64" || magic == b"BW64" {
            return bad(format!(
                "unsupported format: {} (64-bit WAV) ({SUPPORTED})",
                show_bytes(magic)
            ));
        }
        if n < 4 && b"RIFF".starts_with(magic) {
            return bad(format!(
                "truncated header: the file ends after {n} bytes, inside the RIFF header"
            ));
        }
        return bad(format!(
            "not a WAV or Ogg Vorbis file (no RIFF or OggS header; it starts with \"{}\")",
            show_bytes(&head[..n.min(8)])
        ));
    }
    if n < 12 {
        return bad(format!(
            "truncated header: the file ends after {n} bytes, inside the RIFF header"
        ));
    }
    if &head[8..12] != b"WAVE" {
        return bad(format!(
            "not a WAV file (a RIFF file of form \"{}\", not \"WAVE\")",
            show_bytes(&head[8..12])
        ));
    }

    let mut warnings = Vec::new();
    let mut fmt: Option<Fmt> = None;
    let mut pos: u64 = 12;
    let mut chunks = 0u32;
    loop {
        chunks += 1;
        if chunks > MAX_CHUNKS {
            return bad(format!(
                "invalid WAV: more than {MAX_CHUNKS} chunks before the data chunk (the file is damaged)"
            ));
        }
        if pos + 8 > file_len {
            let what = if fmt.is_none() {
                "before the fmt chunk"
            } else {
                "after the fmt chunk, before any data chunk"
            };
            return bad(format!(
                "truncated header: the file ends after {file_len} bytes, {what}"
            ));
        }
        r.seek(SeekFrom::Start(pos))?;
        let mut ch = [0u8; 8];
        read_full(r, &mut ch)?;
        let id = [ch[0], ch[1], ch[2], ch[3]];
        let size = u32_at(&ch, 4);
        let body = pos + 8;
        match &id {
            b"data" => {
                let Some(fmt) = fmt else {
                    return bad("invalid WAV: the data chunk comes before any fmt chunk");
                };
                let present = file_len - body;
                let declared = u64::from(size);
                let mut usable = if size == UNKNOWN_SIZE && present != declared {
                    warnings.push(format!(
                        "the data chunk's size is unknown ({UNKNOWN_SIZE:#x}, as a streaming \
                         recorder writes it); reading the {present} bytes up to the end of the file"
                    ));
                    present
                } else if declared > present {
                    warnings.push(truncation(&fmt, declared, present));
                    present
                } else {
                    declared
                };
                // hound is handed a 32-bit data size: more than 4 GiB cannot be one WAV.
                let cap = u64::from(u32::MAX);
                if usable > cap {
                    warnings.push(
                        "the data runs past 4 GiB, the most a WAV can hold; the rest is ignored"
                            .to_string(),
                    );
                    usable = cap;
                }
                let stray = usable % u64::from(fmt.block_align);
                if stray != 0 && usable == declared {
                    warnings.push(format!(
                        "the data chunk ends in the middle of a frame; its last {stray} byte(s) are ignored"
                    ));
                }
                usable -= stray;
                return Ok(Layout {
                    fmt,
                    data_offset: body,
                    declared_len: declared,
                    usable_len: usable,
                    warnings,
                });
            }
            b"fmt " => {
                let len = u64::from(size);
                if len < 16 {
                    return bad(format!(
                        "invalid WAV: the fmt chunk is {len} bytes long, it needs at least 16"
                    ));
                }
                let want = len.min(FMT_READ_MAX as u64) as usize;
                let mut b = [0u8; FMT_READ_MAX];
                let got = read_full(r, &mut b[..want])?;
                if got < want || body + len > file_len {
                    return bad(format!(
                        "truncated header: the fmt chunk says {len} bytes but the file ends after \
                         {file_len}, {} bytes into it",
                        file_len.saturating_sub(body)
                    ));
                }
                if fmt.is_some() {
                    warnings.push("a second fmt chunk is ignored".to_string());
                } else {
                    fmt = Some(parse_fmt(&b[..want], len, &mut warnings)?);
                }
            }
            _ => {
                if !looks_like_id(&id) {
                    return bad(format!(
                        "invalid WAV: a chunk at byte {pos} has the id \"{}\", which is not a \
                         chunk id (the file is damaged, or not a WAV)",
                        show_bytes(&id)
                    ));
                }
                if body + u64::from(size) > file_len {
                    let before = if fmt.is_none() {
                        "before the fmt chunk"
                    } else {
                        "before any data chunk"
                    };
                    return bad(format!(
                        "truncated header: the \"{}\" chunk says {size} bytes but the file ends \
                         after {file_len}, {before}",
                        show_bytes(&id)
                    ));
                }
            }
        }
        // Chunks are padded to an even size; some writers forget the pad byte, so take it only
        // when what follows it looks like a chunk id and what follows without it does not.
        let mut next = body + u64::from(size);
        if size % 2 == 1 && next + 1 + 8 <= file_len {
            let mut peek = [0u8; 5];
            r.seek(SeekFrom::Start(next))?;
            read_full(r, &mut peek)?;
            if looks_like_id(&peek[1..5]) || !looks_like_id(&peek[0..4]) {
                next += 1;
            }
        } else if size % 2 == 1 {
            next += 1;
        }
        pos = next;
    }
}

/// The warning for a data chunk that promises `declared` bytes of which the file holds `present`:
/// both lengths in bytes, in samples (per channel) and in seconds, and what is decoded.
fn truncation(fmt: &Fmt, declared: u64, present: u64) -> String {
    let block = u64::from(fmt.block_align.max(1));
    let rate = f64::from(fmt.rate.max(1));
    let samples = if fmt.channels == 1 {
        "samples"
    } else {
        "samples per channel"
    };
    let (promised, there) = (declared / block, present / block);
    let secs = |frames: u64| frames as f64 / rate;
    format!(
        "truncated: the data chunk's header promises {declared} bytes ({promised} {samples}, \
         {:.3} s at {} Hz) but the file holds {present} bytes of it ({there} whole {samples}, \
         {:.3} s); decoding the {there} that are there, {:.3} s are missing",
        secs(promised),
        fmt.rate,
        secs(there),
        secs(promised - there)
    )
}

/// The canonical header hound is given: WAVE_FORMAT_EXTENSIBLE, with every valid-bits field set
/// to the container size (samples are left-justified, so reading the whole container is exact),
/// and a data chunk of `data_len` bytes.
pub(crate) fn canonical_header(fmt: &Fmt, data_len: u32) -> [u8; 68] {
    let mut h = [0u8; 68];
    let riff_len = 60u32.saturating_add(data_len);
    let sub = match fmt.format {
        SampleFormat::Int => TAG_PCM,
        SampleFormat::Float => TAG_FLOAT,
    };
    let byte_rate = u32::from(fmt.block_align).saturating_mul(fmt.rate);
    h[0..4].copy_from_slice(b"RIFF");
    h[4..8].copy_from_slice(&riff_len.to_le_bytes());
    h[8..12].copy_from_slice(b"WAVE");
    h[12..16].copy_from_slice(b"fmt ");
    h[16..20].copy_from_slice(&40u32.to_le_bytes());
    h[20..22].copy_from_slice(&TAG_EXTENSIBLE.to_le_bytes());
    h[22..24].copy_from_slice(&fmt.channels.to_le_bytes());
    h[24..28].copy_from_slice(&fmt.rate.to_le_bytes());
    h[28..32].copy_from_slice(&byte_rate.to_le_bytes());
    h[32..34].copy_from_slice(&fmt.block_align.to_le_bytes());
    h[34..36].copy_from_slice(&fmt.container_bits.to_le_bytes());
    h[36..38].copy_from_slice(&22u16.to_le_bytes());
    h[38..40].copy_from_slice(&fmt.container_bits.to_le_bytes());
    h[40..44].copy_from_slice(&0u32.to_le_bytes());
    h[44..46].copy_from_slice(&sub.to_le_bytes());
    h[46..60].copy_from_slice(&GUID_TAIL);
    h[60..64].copy_from_slice(b"data");
    h[64..68].copy_from_slice(&data_len.to_le_bytes());
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn walk_bytes(b: &[u8]) -> Result<Layout, String> {
        let mut c = Cursor::new(b.to_vec());
        walk(&mut c, b.len() as u64).map_err(|e| match e {
            HeaderError::Io(e) => e.to_string(),
            HeaderError::Bad(m) => m,
        })
    }

    fn pcm16_mono(rate: u32, data: &[u8]) -> Vec<u8> {
        let mut v = Vec::new();
        v.extend_from_slice(b"RIFF");
        v.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
        v.extend_from_slice(b"WAVEfmt ");
        v.extend_from_slice(&16u32.to_le_bytes());
        v.extend_from_slice(&1u16.to_le_bytes());
        v.extend_from_slice(&1u16.to_le_bytes());
        v.extend_from_slice(&rate.to_le_bytes());
        v.extend_from_slice(&(rate * 2).to_le_bytes());
        v.extend_from_slice(&2u16.to_le_bytes());
        v.extend_from_slice(&16u16.to_le_bytes());
        v.extend_from_slice(b"data");
        v.extend_from_slice(&(data.len() as u32).to_le_bytes());
        v.extend_from_slice(data);
        v
    }

    #[test]
    fn a_minimal_wav_walks() {
        let l = walk_bytes(&pcm16_mono(16000, &[0, 0, 1, 0])).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(l.data_offset, 44);
        assert_eq!(l.usable_len, 4);
        assert_eq!(l.fmt.channels, 1);
        assert!(l.warnings.is_empty());
    }

    #[test]
    fn odd_chunks_are_padded_or_not() {
        let base = pcm16_mono(16000, &[0, 0]);
        for pad in [true, false] {
            let mut v = base[..36].to_vec();
            v.extend_from_slice(b"LIST");
            v.extend_from_slice(&3u32.to_le_bytes());
            v.extend_from_slice(b"abc");
            if pad {
                v.push(0);
            }
            v.extend_from_slice(&base[36..]);
            let l = walk_bytes(&v).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(l.usable_len, 2, "pad {pad}");
        }
    }

    #[test]
    fn messages_say_what_is_wrong() {
        assert!(
            walk_bytes(b"hello world").err().is_some_and(
                |e| e.starts_with("not a WAV or Ogg Vorbis file (no RIFF or OggS header")
            )
        );
        let mut v = pcm16_mono(16000, &[0; 8]);
        v.truncate(48);
        let e = walk_bytes(&v).map(|l| l.warnings.join("; "));
        assert_eq!(
            e.ok().as_deref(),
            Some(
                "truncated: the data chunk's header promises 8 bytes (4 samples, 0.000 s at 16000 \
                 Hz) but the file holds 4 bytes of it (2 whole samples, 0.000 s); decoding the 2 \
                 that are there, 0.000 s are missing"
            )
        );
        let mut v = pcm16_mono(16000, &[]);
        v[34] = 12; // 12-bit
        assert!(walk_bytes(&v)
            .err()
            .is_some_and(|e| e.starts_with("unsupported format: 12-bit integer PCM")));
    }
}
