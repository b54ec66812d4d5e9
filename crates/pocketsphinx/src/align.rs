//! Forced alignment with PocketSphinx 0.8, which has no public alignment API.
//!
//! What works: a dictionary in which every phone is a "word" (`ph_hh` → `HH`), and a JSGF
//! grammar that strings the transcript's phones together, each word's pronunciations as
//! alternatives, an optional silence between words. The word segments of the best path are then
//! the phone segments. Word boundaries are recovered by parsing the phone path against the
//! grammar.

use std::fmt::Write as _;
use std::io::Write as _;

use xsheet_core::{Error, Phone, PhoneCut, WordCut};
use xsheet_pocketsphinx_sys::{Decoder, Model, Segment, FRAME_RATE};

/// PocketSphinx's segment boundaries come out about 10 ms early (measured on hand-labelled
/// speech); this is added to every boundary.
pub const BOUNDARY_SHIFT: f64 = 0.010;

/// The beams tried in turn: PocketSphinx's defaults, then the wide ones that rescue hard audio.
const BEAMS: [[(&str, &str); 3]; 2] = [
    [("-beam", "1e-48"), ("-pbeam", "1e-48"), ("-wbeam", "7e-29")],
    [("-beam", "1e-80"), ("-pbeam", "1e-80"), ("-wbeam", "1e-60")],
];

/// The grammar "word" for a phone.
fn token(phone: Phone) -> String {
    format!("ph_{}", phone.name())
}

/// The acoustic model's name for a phone (it has no `AX`: schwa is `AH`).
pub fn model_phone(phone: Phone) -> &'static str {
    match phone {
        Phone::Pau => "SIL",
        Phone::Ax => "AH",
        Phone::Aa => "AA",
        Phone::Ae => "AE",
        Phone::Ah => "AH",
        Phone::Ao => "AO",
        Phone::Aw => "AW",
        Phone::Ay => "AY",
        Phone::B => "B",
        Phone::Ch => "CH",
        Phone::D => "D",
        Phone::Dh => "DH",
        Phone::Eh => "EH",
        Phone::Er => "ER",
        Phone::Ey => "EY",
        Phone::F => "F",
        Phone::G => "G",
        Phone::Hh => "HH",
        Phone::Ih => "IH",
        Phone::Iy => "IY",
        Phone::Jh => "JH",
        Phone::K => "K",
        Phone::L => "L",
        Phone::M => "M",
        Phone::N => "N",
        Phone::Ng => "NG",
        Phone::Ow => "OW",
        Phone::Oy => "OY",
        Phone::P => "P",
        Phone::R => "R",
        Phone::S => "S",
        Phone::Sh => "SH",
        Phone::T => "T",
        Phone::Th => "TH",
        Phone::Uh => "UH",
        Phone::Uw => "UW",
        Phone::V => "V",
        Phone::W => "W",
        Phone::Y => "Y",
        Phone::Z => "Z",
        Phone::Zh => "ZH",
    }
}

/// One position of a pronunciation as the grammar allows it: one or two phones, maybe none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Slot {
    first: Phone,
    or: Option<Phone>,
    optional: bool,
}

impl Slot {
    fn matches(&self, p: Phone) -> bool {
        self.first == p || self.or == Some(p)
    }
}

/// A dictionary pronunciation with the variation of American speech that hand labels show
/// often and the dictionary does not:
/// - a reduced vowel: `ah` may be `ih` (TIMIT's `ix`);
/// - flapping: a `t` between a vowel (or `r`) and a vowel may be `d` (TIMIT's `dx`);
/// - a word-final `t` or `d` after a consonant may be dropped ("las' night").
///
/// The decoder picks what it hears.
fn pattern(pron: &[Phone]) -> Vec<Slot> {
    let n = pron.len();
    (0..n)
        .map(|i| {
            let p = pron[i];
            let prev = i.checked_sub(1).map(|j| pron[j]);
            let next = pron.get(i + 1).copied();
            let mut slot = Slot {
                first: p,
                or: None,
                optional: false,
            };
            match p {
                Phone::Ah => slot.or = Some(Phone::Ih),
                Phone::T
                    if prev.is_some_and(|q| q.is_vowel() || q == Phone::R)
                        && next.is_some_and(Phone::is_vowel) =>
                {
                    slot.or = Some(Phone::D);
                }
                Phone::T | Phone::D
                    if i + 1 == n && n >= 3 && prev.is_some_and(|q| !q.is_vowel()) =>
                {
                    slot.optional = true;
                }
                _ => {}
            }
            slot
        })
        .collect()
}

/// The positions after matching `pattern` against `seq` from `k`.
fn ends(pattern: &[Slot], seq: &[Phone], k: usize) -> Vec<usize> {
    let mut at = vec![k];
    for slot in pattern {
        let mut next = Vec::with_capacity(at.len() + 1);
        for &pos in &at {
            if pos < seq.len() && slot.matches(seq[pos]) && !next.contains(&(pos + 1)) {
                next.push(pos + 1);
            }
            if slot.optional && !next.contains(&pos) {
                next.push(pos);
            }
        }
        if next.is_empty() {
            return next;
        }
        at = next;
    }
    at
}

/// A word to align and the pronunciations it may have.
#[derive(Debug, Clone, PartialEq)]
pub struct Pronounced {
    /// The word as written.
    pub word: String,
    /// Its pronunciations, most likely first; never empty.
    pub prons: Vec<Vec<Phone>>,
}

/// Phone and word cuts of one aligned stretch.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Alignment {
    /// Phones, contiguous, pauses as `pau`.
    pub phones: Vec<PhoneCut>,
    /// Words.
    pub words: Vec<WordCut>,
}

/// A PocketSphinx decoder set up for alignment by phone grammar.
pub struct Aligner {
    /// Added to every boundary: [`BOUNDARY_SHIFT`] by default.
    pub shift: f64,
    model: Model,
    decoders: [Option<Decoder>; 2],
    /// Try the default beams only.
    narrow_only: bool,
    /// The phone dictionary the decoders are made from (each reads it when it is made, and the
    /// second one is made only when needed); removed when the aligner is dropped.
    dict: tempfile::TempPath,
}

impl std::fmt::Debug for Aligner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Aligner")
            .field("model", &self.model)
            .finish()
    }
}

/// A dictionary file of one "word" per phone, for PocketSphinx, which reads a dictionary only
/// from a file. It is private to this aligner: created in the temporary folder under a random
/// name (`xsheet-phones-XXXXXX.dict`) that must not exist yet (`O_EXCL`), readable and writable
/// by its owner only (mode 0600), and removed when the returned path is dropped. A file someone
/// else put in the temporary folder is never read.
fn phone_dict() -> Result<tempfile::TempPath, Error> {
    let mut text = String::new();
    for phone in Phone::all() {
        let _ = writeln!(text, "{} {}", token(phone), model_phone(phone));
    }
    let dir = std::env::temp_dir();
    let mut file = tempfile::Builder::new()
        .prefix("xsheet-phones-")
        .suffix(".dict")
        .tempfile_in(&dir)
        .map_err(|e| Error::from(e).in_file(&dir))?;
    file.write_all(text.as_bytes())
        .and_then(|()| file.flush())
        .map_err(|e| Error::from(e).in_file(file.path()))?;
    Ok(file.into_temp_path())
}

impl Aligner {
    /// An aligner on the given model. The decoder with wide beams is made only when needed.
    pub fn new(model: Model) -> Result<Aligner, Error> {
        let mut aligner = Aligner {
            shift: BOUNDARY_SHIFT,
            model,
            decoders: [None, None],
            narrow_only: false,
            dict: phone_dict()?,
        };
        aligner.decoder(0)?;
        Ok(aligner)
    }

    fn decoder(&mut self, which: usize) -> Result<&mut Decoder, Error> {
        if self.decoders[which].is_none() {
            let hmm = self.model.hmm.display().to_string();
            let dict_s = self.dict.display().to_string();
            let mut args: Vec<(&str, &str)> = vec![
                ("-hmm", &hmm),
                ("-dict", &dict_s),
                ("-remove_silence", "no"),
                ("-fsgusefiller", "no"),
                ("-bestpath", "no"),
            ];
            args.extend_from_slice(&BEAMS[which]);
            self.decoders[which] = Some(Decoder::new(&args)?);
        }
        self.decoders[which]
            .as_mut()
            .ok_or_else(|| Error::Config("no decoder".into()))
    }

    /// Aligns with the default beams only, no wide-beam retry (see [`Aligner::narrow_only`]).
    pub fn align_narrow(
        &mut self,
        samples: &[i16],
        words: &[Pronounced],
        offset: f64,
    ) -> Result<Option<Alignment>, Error> {
        let was = std::mem::replace(&mut self.narrow_only, true);
        let result = self.align_prefix(samples, words, words.len(), offset);
        self.narrow_only = was;
        result
    }

    /// Frees the wide-beam decoder, if it was made (each decoder holds its own copy of the
    /// acoustic model); it is made again when next needed.
    pub fn release_wide(&mut self) {
        self.decoders[1] = None;
    }

    /// The JSGF grammar for a word sequence. Words from `required` on may be left out, from the
    /// end: they are nested optionals (`[ <w5> [ <w6> ] ]`), so the path takes a prefix of them.
    pub fn grammar(words: &[Pronounced], required: usize) -> String {
        let required = required.min(words.len());
        let mut g = String::from("#JSGF V1.0;\ngrammar align;\npublic <utt> = [ ph_pau ]");
        for i in 0..required {
            let _ = write!(g, " <w{i}> [ ph_pau ]");
        }
        for i in required..words.len() {
            let _ = write!(g, " [ <w{i}> [ ph_pau ]");
        }
        for _ in required..words.len() {
            g.push_str(" ]");
        }
        g.push_str(";\n");
        for (i, w) in words.iter().enumerate() {
            let _ = write!(g, "<w{i}> =");
            for (j, pron) in w.prons.iter().enumerate() {
                g.push_str(if j == 0 { " (" } else { " | (" });
                for slot in pattern(pron) {
                    let one = match slot.or {
                        Some(q) => format!("( {} | {} )", token(slot.first), token(q)),
                        None => token(slot.first),
                    };
                    if slot.optional {
                        let _ = write!(g, " [ {one} ]");
                    } else {
                        let _ = write!(g, " {one}");
                    }
                }
                g.push_str(" )");
            }
            g.push_str(";\n");
        }
        g
    }

    /// Aligns 16 kHz samples to words. `offset` (seconds) is added to every time. Returns `None`
    /// when no beam finds a path through the grammar.
    pub fn align(
        &mut self,
        samples: &[i16],
        words: &[Pronounced],
        offset: f64,
    ) -> Result<Option<Alignment>, Error> {
        self.align_prefix(samples, words, words.len(), offset)
    }

    /// Like [`Aligner::align`], but only the first `required` words must be heard; the
    /// alignment's `words` tells how many were.
    pub fn align_prefix(
        &mut self,
        samples: &[i16],
        words: &[Pronounced],
        required: usize,
        offset: f64,
    ) -> Result<Option<Alignment>, Error> {
        if words.is_empty() || samples.is_empty() {
            return Ok(None);
        }
        let grammar = Self::grammar(words, required);
        let needed: usize = words[..required.min(words.len())]
            .iter()
            .map(|w| {
                w.prons
                    .iter()
                    .map(|p| pattern(p).iter().filter(|s| !s.optional).count())
                    .min()
                    .unwrap_or(0)
            })
            .sum();
        let tries = if self.narrow_only { 1 } else { BEAMS.len() };
        for which in 0..tries {
            let decoder = self.decoder(which)?;
            decoder.set_jsgf("align", &grammar)?;
            decoder.set_search("align")?;
            let segs = decoder.decode(samples)?;
            let phones: Vec<(Phone, &Segment)> = segs
                .iter()
                .filter_map(|s| {
                    let name = s.word.strip_prefix("ph_")?;
                    Some((Phone::from_arpabet(name)?, s))
                })
                .collect();
            let speech = phones.iter().filter(|(p, _)| *p != Phone::Pau).count();
            if speech < needed {
                continue; // a partial path: the search did not reach the grammar's end
            }
            let duration = samples.len() as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
            if let Some(a) = build(&phones, words, required, offset, duration, self.shift) {
                return Ok(Some(a));
            }
        }
        Ok(None)
    }
}

/// Turns decoded phone segments into contiguous cuts and recovers the words.
fn build(
    phones: &[(Phone, &Segment)],
    words: &[Pronounced],
    required: usize,
    offset: f64,
    duration: f64,
    shift: f64,
) -> Option<Alignment> {
    let time = |frame: f64| (frame / FRAME_RATE + shift).clamp(0.0, duration);
    let mut cuts: Vec<PhoneCut> = Vec::with_capacity(phones.len() + 2);
    let mut t = 0.0;
    for (i, (phone, seg)) in phones.iter().enumerate() {
        let end = if i + 1 == phones.len() {
            duration
        } else {
            time(f64::from(seg.end) + 1.0).max(t)
        };
        if *phone == Phone::Pau && cuts.last().is_some_and(|c| c.phone == Phone::Pau) {
            if let Some(last) = cuts.last_mut() {
                last.end = end;
            }
        } else {
            cuts.push(PhoneCut::new(*phone, t, end));
        }
        t = end;
    }
    // Leading audio before the first segment belongs to the first cut.
    let spans = (required.min(words.len())..=words.len())
        .rev()
        .find_map(|m| parse_words(&cuts, &words[..m]))?;
    let words = spans
        .into_iter()
        .zip(words)
        .map(|((first, last), w)| {
            WordCut::new(
                w.word.clone(),
                cuts[first].start + offset,
                cuts[last].end + offset,
            )
        })
        .collect();
    for c in &mut cuts {
        c.start += offset;
        c.end += offset;
    }
    Some(Alignment {
        phones: cuts,
        words,
    })
}

/// For each word, the range of cut indices (first, last) of its phones, by matching the decoded
/// phone path against the words' pronunciations (dynamic programming over positions).
fn parse_words(cuts: &[PhoneCut], words: &[Pronounced]) -> Option<Vec<(usize, usize)>> {
    let speech: Vec<usize> = (0..cuts.len())
        .filter(|&i| cuts[i].phone != Phone::Pau)
        .collect();
    let seq: Vec<Phone> = speech.iter().map(|&i| cuts[i].phone).collect();
    // reach[w][k]: word w can start at speech position k; back[w+1][k'] = (k, pron length).
    let n = seq.len();
    let mut from: Vec<Vec<Option<usize>>> = vec![vec![None; n + 1]; words.len() + 1];
    from[0][0] = Some(0);
    for (w, word) in words.iter().enumerate() {
        for k in 0..=n {
            if from[w][k].is_none() {
                continue;
            }
            for pron in &word.prons {
                for end in ends(&pattern(pron), &seq, k) {
                    if end > k && from[w + 1][end].is_none() {
                        from[w + 1][end] = Some(k);
                    }
                }
            }
        }
    }
    from[words.len()][n]?;
    let mut spans = vec![(0, 0); words.len()];
    let mut k = n;
    for w in (0..words.len()).rev() {
        let start = from[w + 1][k]?;
        if start == k {
            return None;
        }
        spans[w] = (speech[start], speech[k - 1]);
        k = start;
    }
    Some(spans)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pron(s: &str) -> Vec<Phone> {
        s.split_whitespace()
            .filter_map(Phone::from_arpabet)
            .collect()
    }

    fn model() -> Model {
        match Model::find() {
            Ok(m) => m,
            Err(e) => panic!("PocketSphinx is part of the build: {e}"),
        }
    }

    fn hide_the_apple() -> (Vec<i16>, Vec<Pronounced>) {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/apple.wav");
        let samples = xsheet_decode::read_all_16k(&path).expect("wav").to_i16();
        let words = [
            ("Hide", "hh ay d"),
            ("the", "dh ah"),
            ("apple", "ae p ah l"),
        ]
        .iter()
        .map(|(w, p)| Pronounced {
            word: w.to_string(),
            prons: vec![pron(p)],
        })
        .collect();
        (samples, words)
    }

    #[test]
    fn the_phone_dictionary_is_private_and_goes_with_the_aligner() {
        // The name the dictionary had before, the same for every run of this process: a file
        // put there (here, one that knows no phone but silence) was read as the dictionary.
        let planted =
            std::env::temp_dir().join(format!("xsheet-phones-{}.dict", std::process::id()));
        std::fs::write(&planted, "ph_pau SIL\n").expect("plant");
        let mut aligner = Aligner::new(model()).expect("aligner");
        let path = aligner.dict.to_path_buf();
        assert_ne!(path, planted);
        assert!(path.starts_with(std::env::temp_dir()), "{}", path.display());
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        assert!(
            name.starts_with("xsheet-phones-") && name.ends_with(".dict"),
            "{name}"
        );
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let mode = std::fs::metadata(&path).expect("dict").permissions().mode();
            assert_eq!(mode & 0o777, 0o600, "{mode:o}");
        }
        // It spells every phone, and the aligner reads it, not the planted file: "Hide the
        // apple" aligns, with both the default and the wide beams' decoder (made later).
        let text = std::fs::read_to_string(&path).expect("dict");
        for phone in Phone::all() {
            assert!(
                text.lines()
                    .any(|l| l.split_whitespace().next() == Some(&token(phone))),
                "{phone:?} missing from {text}"
            );
        }
        let (samples, words) = hide_the_apple();
        let a = aligner.align(&samples, &words, 0.0).expect("aligns");
        let heard: Vec<&str> = a
            .iter()
            .flat_map(|a| &a.words)
            .map(|w| w.word.as_str())
            .collect();
        assert_eq!(heard, ["Hide", "the", "apple"]);
        aligner
            .decoder(1)
            .expect("the wide-beam decoder is made from the same file");
        assert_eq!(
            std::fs::read_to_string(&planted).ok().as_deref(),
            Some("ph_pau SIL\n")
        );
        drop(aligner);
        assert!(!path.exists(), "{} is left behind", path.display());
        let _ = std::fs::remove_file(&planted);
    }

    /// Run by [`no_phone_dictionary_is_left_behind`] in a process of its own.
    #[test]
    #[ignore = "run in a child process by no_phone_dictionary_is_left_behind"]
    fn child_makes_and_drops_an_aligner() {
        let aligner = Aligner::new(model()).expect("aligner");
        println!("dictionary: {}", aligner.dict.display());
    }

    #[test]
    fn no_phone_dictionary_is_left_behind() {
        // A child process with a temporary folder of its own makes an aligner and drops it;
        // when it is done, the folder is empty.
        let dir = tempfile::tempdir().expect("temporary folder");
        let exe = std::env::current_exe().expect("test binary");
        let out = std::process::Command::new(exe)
            .args([
                "--exact",
                "align::tests::child_makes_and_drops_an_aligner",
                "--ignored",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("TMPDIR", dir.path())
            .output()
            .expect("child");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The child did make its dictionary in that folder.
        let made = stdout
            .lines()
            .find_map(|l| l.split_once("dictionary: ").map(|(_, path)| path))
            .unwrap_or_else(|| panic!("the child made no aligner: {stdout}"));
        assert!(made.starts_with(&*dir.path().to_string_lossy()), "{made}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("list")
            .filter_map(|e| e.ok().map(|e| e.file_name()))
            .collect();
        assert!(left.is_empty(), "left in the temporary folder: {left:?}");
    }

    #[test]
    fn grammar_strings_words_with_optional_pauses() {
        let words = vec![
            Pronounced {
                word: "a".into(),
                prons: vec![pron("ah"), pron("ey")],
            },
            Pronounced {
                word: "hide".into(),
                prons: vec![pron("hh ay d")],
            },
        ];
        let g = Aligner::grammar(&words, 2);
        assert!(g.contains("public <utt> = [ ph_pau ] <w0> [ ph_pau ] <w1> [ ph_pau ];"));
        let g = Aligner::grammar(&words, 0);
        assert!(g.contains("public <utt> = [ ph_pau ] [ <w0> [ ph_pau ] [ <w1> [ ph_pau ] ] ];"));
        assert!(g.contains("<w0> = ( ( ph_ah | ph_ih ) ) | ( ph_ey );"));
        assert!(g.contains("<w1> = ( ph_hh ph_ay ph_d );"));
    }

    #[test]
    fn patterns_allow_reduction_flaps_and_dropped_stops() {
        // "water": the t may be a flap; "last": the final t may go; "the": ah may be ih.
        let water = pattern(&pron("w ao t er"));
        assert_eq!(water[2].or, Some(Phone::D));
        let last = pattern(&pron("l ae s t"));
        assert!(last[3].optional);
        assert_eq!(ends(&last, &pron("l ae s"), 0), vec![3]);
        assert_eq!(ends(&last, &pron("l ae s t"), 0), vec![4, 3]);
        assert_eq!(ends(&pattern(&pron("dh ah")), &pron("dh ih"), 0), vec![2]);
        // Not flapped after a consonant; not dropped after a vowel.
        assert_eq!(pattern(&pron("s t aa p"))[1].or, None);
        assert!(!pattern(&pron("b ao t"))[2].optional);
    }

    #[test]
    fn words_are_recovered_from_the_phone_path() {
        let words = vec![
            Pronounced {
                word: "a".into(),
                prons: vec![pron("ah"), pron("ah t")],
            },
            Pronounced {
                word: "tea".into(),
                prons: vec![pron("t iy")],
            },
        ];
        let cuts: Vec<PhoneCut> = ["pau", "ah", "t", "iy", "pau"]
            .iter()
            .enumerate()
            .map(|(i, p)| {
                PhoneCut::new(
                    Phone::from_arpabet(p).unwrap_or(Phone::Pau),
                    i as f64,
                    i as f64 + 1.0,
                )
            })
            .collect();
        // "ah t" + "iy" is not a parse (tea needs its t), so "ah" + "t iy" is found.
        assert_eq!(parse_words(&cuts, &words), Some(vec![(1, 1), (2, 3)]));
    }
}
