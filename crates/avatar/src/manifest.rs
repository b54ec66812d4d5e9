//! The package manifest, `avatar.toml` (see `FORMAT.md`).

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;
use xsheet_core::{Error, Key, KeyMap, KeySpec, Location, Phone};

use crate::Pose;

/// The manifest's file name inside a package folder.
pub const MANIFEST: &str = "avatar.toml";

/// The version of the package format that this crate reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The largest width or height an avatar may have, to keep a bad manifest from asking for
/// gigabytes.
pub const MAX_SIDE: u32 = 4096;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    format: Spanned<u32>,
    name: Spanned<String>,
    #[serde(default)]
    description: Option<String>,
    size: Spanned<[u32; 2]>,
    #[serde(default)]
    phones: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    keys: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    strips: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    eyes: BTreeMap<String, Spanned<String>>,
}

/// A checked manifest: what the package says it holds and where each file is.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// The avatar's name.
    pub name: String,
    /// A line about it, if given.
    pub description: Option<String>,
    /// Width and height of every keyframe, in-between and eyes image, in pixels.
    pub size: (u32, u32),
    /// The phone→keyframe overrides, in phone order, each phone once.
    pub phones: Vec<(Phone, KeySpec)>,
    /// The keyframes' files, keyframe 1 first, resolved inside the package folder.
    pub keys: Vec<PathBuf>,
    /// The strips' files, resolved, in [`strip_pairs`] order.
    pub strips: Vec<PathBuf>,
    /// The eyes poses' files, resolved, in [`Pose::all`] order.
    pub eyes: Vec<PathBuf>,
}

impl Manifest {
    /// The phone→keyframe table: the default one with the manifest's overrides.
    pub fn keymap(&self) -> Result<KeyMap, Error> {
        let mut map = KeyMap::default();
        for (phone, spec) in &self.phones {
            map.set(*phone, *spec)?;
        }
        Ok(map)
    }
}

/// The 28 unordered pairs of keyframes, low key first: 1-2, 1-3, … 1-8, 2-3, … 7-8.
pub fn strip_pairs() -> impl Iterator<Item = (Key, Key)> {
    Key::all().flat_map(|a| Key::all().filter(move |b| *b > a).map(move |b| (a, b)))
}

/// The position of the strip `low-high` in [`strip_pairs`] order.
pub fn strip_slot(low: Key, high: Key) -> usize {
    let (a, b) = (usize::from(low.get()), usize::from(high.get()));
    (a - 1) * 8 - (a - 1) * a / 2 + (b - a - 1)
}

/// The default file of keyframe `n`.
pub fn key_file(key: Key) -> String {
    format!("keys/{key}.png")
}

/// The default file of the strip `low-high`.
pub fn strip_file(low: Key, high: Key) -> String {
    format!("strips/{low}-{high}.png")
}

/// The default file of an eyes pose.
pub fn eyes_file(pose: Pose) -> String {
    format!("eyes/{}.png", pose.name())
}

/// Reads and checks `dir/avatar.toml`: its fields, its phone overrides, and that every path stays
/// inside `dir`. Errors name the manifest and the line.
pub fn read(dir: &Path) -> Result<Manifest, Error> {
    let file = dir.join(MANIFEST);
    let text = match std::fs::read(&file) {
        Ok(bytes) => String::from_utf8(bytes).map_err(|_| at(&file, None, "not UTF-8 text"))?,
        Err(e) => {
            return Err(Error::Io {
                at: Location {
                    file: Some(file.clone()),
                    line: None,
                },
                source: std::io::Error::new(
                    e.kind(),
                    format!("no avatar manifest ({MANIFEST}) in this folder: {e}"),
                ),
            })
        }
    };
    parse(&text, dir, &file)
}

/// Checks a manifest's text; `dir` is its package folder and `file` its path, for errors.
pub fn parse(text: &str, dir: &Path, file: &Path) -> Result<Manifest, Error> {
    let raw: Raw = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        at(file, line, e.message().trim_end())
    })?;
    let line = |span: std::ops::Range<usize>| Some(line_of(text, span.start));
    if *raw.format.get_ref() != FORMAT_VERSION {
        return Err(at(
            file,
            line(raw.format.span()),
            format!(
                "format {} is not supported (this xsheet reads format {FORMAT_VERSION})",
                raw.format.get_ref()
            ),
        ));
    }
    let name = raw.name.get_ref().trim().to_string();
    if name.is_empty() {
        return Err(at(file, line(raw.name.span()), "name is empty"));
    }
    let [w, h] = *raw.size.get_ref();
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(at(
            file,
            line(raw.size.span()),
            format!("size {w}x{h}: width and height must be 1 to {MAX_SIDE}"),
        ));
    }
    let mut phones = Vec::new();
    let mut labels: BTreeMap<Phone, (&str, &Spanned<String>)> = BTreeMap::new();
    for (label, spec) in &raw.phones {
        let phone = Phone::from_arpabet(label).ok_or_else(|| {
            at(
                file,
                line(spec.span()),
                format!("[phones]: '{label}' is not an ARPAbet phone"),
            )
        })?;
        // Labels differ in case and stress digits (`aa`, `AA1`) but not in the phone they name.
        if let Some((first, other)) = labels.insert(phone, (label, spec)) {
            let later = other.span().start.max(spec.span().start);
            return Err(at(
                file,
                Some(line_of(text, later)),
                format!("[phones]: '{first}' and '{label}' are both {phone}; give each phone once"),
            ));
        }
        let parsed = KeyMap::parse_spec(spec.get_ref()).map_err(|e| {
            at(
                file,
                line(spec.span()),
                format!("[phones] {label}: {e} (write 8, 8>3 or 7/3)"),
            )
        })?;
        KeyMap::default()
            .set(phone, parsed)
            .map_err(|e| at(file, line(spec.span()), format!("[phones] {label}: {e}")))?;
        phones.push((phone, parsed));
    }
    phones.sort_by_key(|(phone, _)| *phone);

    let resolve = |rel: &Spanned<String>, what: &str| -> Result<PathBuf, Error> {
        inside(dir, rel.get_ref()).map_err(|m| at(file, line(rel.span()), format!("{what}: {m}")))
    };
    let keys_given = table(&raw.keys, file, text, "keys", |k| {
        k.parse::<u8>().ok().and_then(Key::new).map(|k| k.get())
    })?;
    let keys = Key::all()
        .map(|k| match keys_given.get(&k.get()) {
            Some(rel) => resolve(rel, &format!("[keys] {k}")),
            None => {
                inside(dir, &key_file(k)).map_err(|m| at(file, None, format!("keyframe {k}: {m}")))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let strips_given = table(&raw.strips, file, text, "strips", |k| {
        let (a, b) = k.split_once('-')?;
        let a = Key::new(a.parse().ok()?)?;
        let b = Key::new(b.parse().ok()?)?;
        (a < b).then(|| strip_slot(a, b))
    })?;
    let strips = strip_pairs()
        .map(|(a, b)| match strips_given.get(&strip_slot(a, b)) {
            Some(rel) => resolve(rel, &format!("[strips] {a}-{b}")),
            None => inside(dir, &strip_file(a, b))
                .map_err(|m| at(file, None, format!("strip {a}-{b}: {m}"))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let eyes_given = table(&raw.eyes, file, text, "eyes", |k| {
        k.parse::<Pose>().ok().map(Pose::index)
    })?;
    let eyes = Pose::all()
        .map(|p| match eyes_given.get(&p.index()) {
            Some(rel) => resolve(rel, &format!("[eyes] {p}")),
            None => inside(dir, &eyes_file(p))
                .map_err(|m| at(file, None, format!("eyes pose {p}: {m}"))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Manifest {
        name,
        description: raw.description.map(|d| d.trim().to_string()),
        size: (w, h),
        phones,
        keys,
        strips,
        eyes,
    })
}

/// Checks the keys of a path table, mapping each to a slot.
fn table<'a, K: Ord>(
    map: &'a BTreeMap<String, Spanned<String>>,
    file: &Path,
    text: &str,
    name: &str,
    slot: impl Fn(&str) -> Option<K>,
) -> Result<BTreeMap<K, &'a Spanned<String>>, Error> {
    let mut out: BTreeMap<K, (&'a str, &'a Spanned<String>)> = BTreeMap::new();
    for (k, v) in map {
        let s = slot(k).ok_or_else(|| {
            let expected = match name {
                "keys" => "a keyframe 1 to 8".to_string(),
                "strips" => "a strip such as 2-8 (low key first)".to_string(),
                _ => format!(
                    "an eyes pose ({})",
                    Pose::all().map(Pose::name).collect::<Vec<_>>().join(", ")
                ),
            };
            at(
                file,
                Some(line_of(text, v.span().start)),
                format!("[{name}]: '{k}' is not {expected}"),
            )
        })?;
        // Keys differ in spelling (`1`, `01`, `+1`) but not in the slot they name.
        if let Some((first, other)) = out.insert(s, (k, v)) {
            let later = other.span().start.max(v.span().start);
            let what = match name {
                "keys" => "keyframe",
                "strips" => "strip",
                _ => "eyes pose",
            };
            return Err(at(
                file,
                Some(line_of(text, later)),
                format!("[{name}]: '{first}' and '{k}' are the same {what}; give each once"),
            ));
        }
    }
    Ok(out.into_iter().map(|(s, (_, v))| (s, v)).collect())
}

/// `rel` joined to `dir`, if it is a relative path that stays inside `dir`.
pub fn inside(dir: &Path, rel: &str) -> Result<PathBuf, String> {
    if rel.trim().is_empty() {
        return Err("empty path".into());
    }
    if rel.contains('\\') {
        return Err(format!(
            "'{rel}': use '/' between folders (a backslash is not portable)"
        ));
    }
    let path = Path::new(rel);
    if path.is_absolute() || rel.starts_with('/') {
        return Err(format!(
            "'{rel}' is an absolute path; paths must be relative to the package folder"
        ));
    }
    for c in path.components() {
        match c {
            Component::ParentDir => {
                return Err(format!(
                    "'{rel}' escapes the package folder ('..' is not allowed)"
                ))
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(format!(
                    "'{rel}' is an absolute path; paths must be relative to the package folder"
                ))
            }
            Component::CurDir | Component::Normal(_) => {}
        }
    }
    let joined = dir.join(path);
    // A symbolic link may still lead outside; check where the file really is when it exists.
    if let (Ok(real_dir), Ok(real)) = (dir.canonicalize(), joined.canonicalize()) {
        if !real.starts_with(&real_dir) {
            return Err(format!(
                "'{rel}' leads outside the package folder (through a symbolic link)"
            ));
        }
    }
    Ok(joined)
}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn at(file: &Path, line: Option<usize>, message: impl Into<String>) -> Error {
    Error::Parse {
        at: Location {
            file: Some(file.to_path_buf()),
            line,
        },
        message: message.into(),
    }
}

/// The text of a manifest for a package at the default places.
pub fn write(
    name: &str,
    description: Option<&str>,
    size: (u32, u32),
    phones: &[(Phone, KeySpec)],
    has_glances: bool,
) -> String {
    let q = |s: &str| toml::Value::String(s.to_string()).to_string();
    let mut out = String::new();
    out.push_str("# An xsheet avatar package: see crates/avatar/FORMAT.md.\n");
    out.push_str(&format!("format = {FORMAT_VERSION}\n"));
    out.push_str(&format!("name = {}\n", q(name)));
    if let Some(d) = description {
        out.push_str(&format!("description = {}\n", q(d)));
    }
    out.push_str(&format!("size = [{}, {}]\n", size.0, size.1));
    out.push_str(
        "\n# Files are at their default places: keys/1.png .. keys/8.png, strips/1-2.png ..\n\
         # strips/7-8.png (6 frames side by side, index 0 = low key, 5 = high key) and\n\
         # eyes/<pose>.png",
    );
    out.push_str(if has_glances {
        " (with the optional glance-left and glance-right).\n"
    } else {
        ".\n"
    });
    if !phones.is_empty() {
        out.push_str("\n[phones]\n");
        for (phone, spec) in phones {
            let s = match spec {
                KeySpec::Single(k) => format!("{k}"),
                KeySpec::Diphthong(a, b) => format!("{a}>{b}"),
                KeySpec::Allophone {
                    at_start,
                    elsewhere,
                } => format!("{at_start}/{elsewhere}"),
            };
            out.push_str(&format!("{} = {}\n", phone.name(), q(&s)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_slots_follow_pair_order() {
        for (i, (a, b)) in strip_pairs().enumerate() {
            assert_eq!(strip_slot(a, b), i);
        }
        assert_eq!(strip_pairs().count(), 28);
    }

    #[test]
    fn paths_must_stay_inside() {
        let dir = Path::new("pkg");
        assert!(inside(dir, "keys/1.png").is_ok());
        assert!(inside(dir, "./keys/1.png").is_ok());
        assert!(inside(dir, "../x.png").unwrap_err().contains("escapes"));
        assert!(inside(dir, "keys/../../x.png").is_err());
        assert!(inside(dir, "/etc/passwd").unwrap_err().contains("absolute"));
        assert!(inside(dir, "..\\x.png").is_err());
        assert!(inside(dir, "").is_err());
    }

    #[test]
    fn manifest_errors_name_the_line() {
        let file = Path::new("pkg/avatar.toml");
        let text = "format = 1\nname = \"x\"\nsize = [8, 8]\n[keys]\n3 = \"../3.png\"\n";
        let e = parse(text, Path::new("pkg"), file).unwrap_err().to_string();
        assert!(
            e.starts_with("pkg/avatar.toml:5: [keys] 3: '../3.png' escapes"),
            "{e}"
        );
        let text = "format = 1\nname = \"x\"\nsize = [8, 8]\n[phones]\naa = \"9\"\n";
        let e = parse(text, Path::new("pkg"), file).unwrap_err().to_string();
        assert!(e.starts_with("pkg/avatar.toml:5: [phones] aa:"), "{e}");
        let text = "format = 1\nname = \"x\"\nsize = [8, 8]\ncolour = 3\n";
        let e = parse(text, Path::new("pkg"), file).unwrap_err().to_string();
        assert!(e.contains("avatar.toml:4:") && e.contains("colour"), "{e}");
        let text = "format = 1\nname = \"x\"\nsize = [0, 8]\n";
        assert!(parse(text, Path::new("pkg"), file).is_err());
    }

    #[test]
    fn one_phone_or_file_given_twice_is_an_error_naming_the_line() {
        // Found by the fuzz target `avatar_manifest`: the overrides came out in the order of
        // their labels' spelling, so `Pau` sorted before `ay` and came back from the writer, as
        // `pau`, after it. Found while fixing that: the same phone twice (`aa`, `AA1`) was kept
        // twice, so a loaded avatar saved a manifest with a duplicate key, which does not parse;
        // and `1` and `01` under `[keys]` silently dropped one of the two files.
        let file = Path::new("pkg/avatar.toml");
        let head = "format = 1\nname = \"x\"\nsize = [8, 8]\n";
        let text = format!("{head}[phones]\nay = \"8>3\"\nPau = \"1\"\n");
        let m = parse(&text, Path::new("pkg"), file).unwrap();
        let phones: Vec<Phone> = m.phones.iter().map(|(p, _)| *p).collect();
        assert_eq!(
            phones,
            [Phone::Ay, Phone::Pau],
            "in phone order, not by spelling"
        );
        let written = write(&m.name, None, m.size, &m.phones, false);
        assert_eq!(
            parse(&written, Path::new("pkg"), file).unwrap().phones,
            m.phones
        );
        let text = format!("{head}[phones]\naa = \"3\"\nAA1 = \"5\"\n");
        let e = parse(&text, Path::new("pkg"), file)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "pkg/avatar.toml:6: [phones]: 'AA1' and 'aa' are both aa; give each phone once"
        );
        let text = format!("{head}[keys]\n1 = \"a.png\"\n01 = \"b.png\"\n");
        let e = parse(&text, Path::new("pkg"), file)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "pkg/avatar.toml:6: [keys]: '01' and '1' are the same keyframe; give each once"
        );
        let text = format!("{head}[strips]\n\"+1-2\" = \"a.png\"\n1-2 = \"b.png\"\n");
        let e = parse(&text, Path::new("pkg"), file)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("pkg/avatar.toml:6: [strips]: '+1-2' and '1-2'"),
            "{e}"
        );
    }

    #[test]
    fn manifest_round_trips() {
        let phones = [(Phone::Ay, KeySpec::Diphthong(Key::REST, Key::LIPS))];
        let text = write("Pip \"the\" kid", Some("test"), (64, 48), &phones, true);
        let m = parse(&text, Path::new("pkg"), Path::new("pkg/avatar.toml")).unwrap();
        assert_eq!(m.name, "Pip \"the\" kid");
        assert_eq!(m.size, (64, 48));
        assert_eq!(m.phones, phones);
        assert_eq!(m.keys[2], Path::new("pkg/keys/3.png"));
        assert_eq!(m.strips[27], Path::new("pkg/strips/7-8.png"));
        assert_eq!(m.eyes[0], Path::new("pkg/eyes/open.png"));
        assert_eq!(m.keymap().unwrap().spec(Phone::Ay), phones[0].1);
    }
}
