//! A directory of hand-labelled utterances in TIMIT's layout.
//!
//! Each utterance `<id>` is four files side by side: `<id>.wav` (the audio), `<id>.phn` (phones,
//! `start end label`, TIMIT's 61 labels, times in seconds or in samples), `<id>.wrd` (words, the
//! same shape) and `<id>.txt` (the prompt). The id names the speaker before its last `_`:
//! `dr1-fvmh0_sa1` is speaker `dr1-fvmh0`'s utterance `sa1`.
//!
//! The utterances are those listed in `MANIFEST.tsv` (first column, an optional header row
//! starting `utt_id`), when the directory has one, and otherwise every `*.phn` file, in name order.
//! Opening the corpus checks that every utterance has all four files; the files are read when asked
//! for, through the project's readers: the phones through the TIMIT cut reader, which folds the 61
//! labels into our ARPAbet set as METHOD.md section 2 says (closures join their stop, `dx` → `d`,
//! `epi` and `h#` → `pau`, the glottal stop `q` → the vowel beside it or else `pau`, ...).

use std::path::{Path, PathBuf};

use xsheet_core::phoneset::LabelSpan;
use xsheet_core::{Cuts, Error, Location, Result, WordCut, TIME_EPSILON};
use xsheet_cuts::timit::Timit;
use xsheet_cuts::{CutReader, ReadOptions};

use xsheet_decode::{WavInfo, WavSource};

/// The name of the optional list of utterances.
pub const MANIFEST: &str = "MANIFEST.tsv";

/// TIMIT's sample rate, for `.phn` files written in samples.
pub const TIMIT_SAMPLE_RATE: f64 = 16_000.0;

/// A corpus directory and its utterances.
#[derive(Debug, Clone, PartialEq)]
pub struct Corpus {
    dir: PathBuf,
    utterances: Vec<Utterance>,
}

/// One utterance of a corpus: its id, speaker and files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Utterance {
    /// The id, the file names' common stem (`dr1-fvmh0_sa1`).
    pub id: String,
    /// The speaker: the id before its last `_` (`dr1-fvmh0`), or the whole id when it has none.
    pub speaker: String,
    /// The audio.
    pub wav: PathBuf,
    /// The hand-labelled phones.
    pub phn: PathBuf,
    /// The hand-labelled words.
    pub wrd: PathBuf,
    /// The prompt.
    pub txt: PathBuf,
}

/// Everything the hand labels of one utterance say.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The phones (folded into our set) and the words.
    pub cuts: Cuts,
    /// The prompt text, without TIMIT's leading sample numbers.
    pub transcript: String,
    /// The audio's header (read by `xsheet_decode`, as every recording is).
    pub wav: WavInfo,
}

/// The speaker of an utterance id: the part before the last `_`.
pub fn speaker_of(id: &str) -> &str {
    id.rsplit_once('_').map_or(id, |(speaker, _)| speaker)
}

/// A prompt as TIMIT's `.txt` files write it, `0 46797 She had your dark suit...`, without the two
/// leading sample numbers (when both are there) and surrounding white space.
pub fn strip_sample_numbers(text: &str) -> &str {
    let text = text.trim();
    let mut rest = text;
    for _ in 0..2 {
        let Some((first, tail)) = rest.split_once(char::is_whitespace) else {
            return text;
        };
        if first.is_empty() || !first.bytes().all(|b| b.is_ascii_digit()) {
            return text;
        }
        rest = tail.trim_start();
    }
    rest
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::from(e).in_file(path)
}

impl Corpus {
    /// Opens a corpus directory: lists its utterances (from `MANIFEST.tsv`, or every `*.phn`) and
    /// checks that each has its `.wav`, `.phn`, `.wrd` and `.txt`. Errors name the file, and for
    /// the manifest the line.
    pub fn open(dir: impl AsRef<Path>) -> Result<Corpus> {
        let dir = dir.as_ref().to_path_buf();
        let manifest = dir.join(MANIFEST);
        let listed: Vec<(String, Option<usize>)> = if manifest.is_file() {
            read_manifest(&manifest)?
                .into_iter()
                .map(|(id, line)| (id, Some(line)))
                .collect()
        } else {
            scan_phn(&dir)?.into_iter().map(|id| (id, None)).collect()
        };
        if listed.is_empty() {
            return Err(Error::Config(format!(
                "{}: no utterances (no {MANIFEST} rows and no .phn files)",
                dir.display()
            )));
        }
        let mut utterances = Vec::with_capacity(listed.len());
        for (id, line) in listed {
            let file = |ext: &str| dir.join(format!("{id}.{ext}"));
            let utterance = Utterance {
                speaker: speaker_of(&id).to_string(),
                wav: file("wav"),
                phn: file("phn"),
                wrd: file("wrd"),
                txt: file("txt"),
                id,
            };
            for path in [
                &utterance.wav,
                &utterance.phn,
                &utterance.wrd,
                &utterance.txt,
            ] {
                if !path.is_file() {
                    let listed_at = match line {
                        Some(l) => format!("{}:{l}", manifest.display()),
                        None => utterance.phn.display().to_string(),
                    };
                    return Err(Error::Config(format!(
                        "{}: missing; utterance '{}' (listed at {listed_at}) needs a .wav, .phn, \
                         .wrd and .txt",
                        path.display(),
                        utterance.id
                    )));
                }
            }
            utterances.push(utterance);
        }
        Ok(Corpus { dir, utterances })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The utterances, in manifest or name order.
    pub fn utterances(&self) -> &[Utterance] {
        &self.utterances
    }

    /// The speakers, sorted, each once.
    pub fn speakers(&self) -> Vec<&str> {
        let mut out: Vec<&str> = self.utterances.iter().map(|u| u.speaker.as_str()).collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The ids of a manifest, with their lines: the first tab-separated field of every non-empty line,
/// a header row starting `utt_id` skipped.
fn read_manifest(path: &Path) -> Result<Vec<(String, usize)>> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    let mut out: Vec<(String, usize)> = Vec::new();
    for (i, row) in text.lines().enumerate() {
        let line = i + 1;
        let id = row.split('\t').next().unwrap_or("").trim();
        if id.is_empty() || (line == 1 && id.eq_ignore_ascii_case("utt_id")) {
            continue;
        }
        if id.contains(['/', '\\']) || id.starts_with('.') {
            return Err(Error::Parse {
                at: Location {
                    file: Some(path.to_path_buf()),
                    line: Some(line),
                },
                message: format!("utterance id '{id}' is not a plain file name stem"),
            });
        }
        if let Some((_, first)) = out.iter().find(|(seen, _)| seen == id) {
            return Err(Error::Parse {
                at: Location {
                    file: Some(path.to_path_buf()),
                    line: Some(line),
                },
                message: format!("utterance '{id}' is listed twice (first on line {first})"),
            });
        }
        out.push((id.to_string(), line));
    }
    Ok(out)
}

/// Word spans in file order, each starting no earlier than the one before it ends.
fn untangle_words(spans: &[LabelSpan]) -> Result<Vec<WordCut>> {
    let mut out: Vec<WordCut> = Vec::with_capacity(spans.len());
    for span in spans {
        let label = span.label.trim();
        if label.is_empty() {
            continue;
        }
        let mut start = span.start;
        if let Some(prev) = out.last() {
            let problem = if span.start + TIME_EPSILON < prev.start {
                Some("is out of order: it starts before the word before it")
            } else if span.end <= prev.end + TIME_EPSILON {
                Some("lies wholly inside the word before it")
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::InvalidCuts {
                    at: Location::line(span.line),
                    message: format!(
                        "word '{label}' ({} to {} s) {problem}, '{}' ({} to {} s)",
                        span.start, span.end, prev.word, prev.start, prev.end
                    ),
                });
            }
            start = start.max(prev.end);
        }
        out.push(WordCut::new(label, start, span.end));
    }
    Ok(out)
}

/// The stems of every `*.phn` file in a directory, sorted.
fn scan_phn(dir: &Path) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| io_error(dir, e))? {
        let path = entry.map_err(|e| io_error(dir, e))?.path();
        if path.extension().and_then(|e| e.to_str()) == Some("phn") {
            if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                out.push(stem.to_string());
            }
        }
    }
    out.sort();
    Ok(out)
}

impl Utterance {
    /// The hand-labelled phones, through the project's TIMIT reader: folded into our set, closures
    /// joined to their stops. Errors name the file and line.
    pub fn reference_phones(&self) -> Result<Cuts> {
        let options = ReadOptions {
            sample_rate: Some(TIMIT_SAMPLE_RATE),
            ..ReadOptions::default()
        };
        Ok(xsheet_cuts::read_file(&self.phn, Some("timit"), &options)?.cuts)
    }

    /// The hand-labelled words, through the project's TIMIT reader.
    ///
    /// TIMIT's words may overlap where they share a phone ("just saw": the `s` is in both; 11
    /// times in timit-dev). A word that starts before the one before it ends is made to start
    /// there, so that a shared phone belongs to the first word and the words are in order and do
    /// not overlap, as [`Cuts`] requires. Errors name the file and line: a word out of order, or
    /// lying wholly inside the one before it.
    pub fn reference_words(&self) -> Result<Vec<WordCut>> {
        let path = &self.wrd;
        let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
        let text = xsheet_cuts::decode_text(&bytes).map_err(|e| e.in_file(path))?;
        let options = ReadOptions {
            sample_rate: Some(TIMIT_SAMPLE_RATE),
            ..ReadOptions::default()
        };
        let spans = Timit
            .read(&text, &options)
            .map_err(|e| e.in_file(path))?
            .phones;
        untangle_words(&spans).map_err(|e| e.in_file(path))
    }

    /// The prompt: the `.txt` file's text without TIMIT's leading sample numbers.
    pub fn transcript(&self) -> Result<String> {
        let bytes = std::fs::read(&self.txt).map_err(|e| io_error(&self.txt, e))?;
        let text = xsheet_cuts::decode_text(&bytes).map_err(|e| e.in_file(&self.txt))?;
        Ok(strip_sample_numbers(&text).to_string())
    }

    /// The audio's header (its length is the real-time factor's denominator).
    pub fn wav_info(&self) -> Result<WavInfo> {
        Ok(WavSource::open(&self.wav)?.info().clone())
    }

    /// Phones with words, the transcript and the audio's header, all at once.
    pub fn load(&self) -> Result<Reference> {
        let mut cuts = self.reference_phones()?;
        cuts.words = self.reference_words()?;
        cuts.validate().map_err(|e| e.in_file(&self.wrd))?;
        Ok(Reference {
            cuts,
            transcript: self.transcript()?,
            wav: self.wav_info()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speakers_are_the_id_before_the_last_underscore() {
        assert_eq!(speaker_of("dr1-fvmh0_sa1"), "dr1-fvmh0");
        assert_eq!(speaker_of("a_b_c"), "a_b");
        assert_eq!(speaker_of("solo"), "solo");
    }

    #[test]
    fn sample_numbers_are_stripped_only_when_both_are_there() {
        assert_eq!(
            strip_sample_numbers("0 46797 She had your dark suit.\n"),
            "She had your dark suit."
        );
        assert_eq!(strip_sample_numbers("She had.\n"), "She had.");
        assert_eq!(strip_sample_numbers("7 dwarves"), "7 dwarves");
        assert_eq!(strip_sample_numbers("1 2"), "1 2");
        assert_eq!(strip_sample_numbers("  "), "");
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("xsheet-eval-corpus-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn write(dir: &Path, name: &str, text: &[u8]) {
        std::fs::write(dir.join(name), text).expect("write");
    }

    const WAV_HEADER: &[u8] = b"RIFF\0\0\0\0WAVEfmt \x10\0\0\0\x01\0\x01\0\x80\x3e\0\0\0\x7d\0\0\x02\0\x10\0data\x40\x1f\0\0";

    fn utterance(dir: &Path, id: &str) {
        write(
            dir,
            &format!("{id}.phn"),
            b"0 1600 h#\n1600 2400 bcl\n2400 2600 b\n2600 4000 iy\n4000 8000 h#\n",
        );
        write(dir, &format!("{id}.wrd"), b"1600 4000 bee\n");
        write(dir, &format!("{id}.txt"), b"0 8000 Bee.\n");
        let mut wav = WAV_HEADER.to_vec();
        wav.extend(vec![0u8; 8000]);
        write(dir, &format!("{id}.wav"), &wav);
    }

    #[test]
    fn opens_a_directory_without_a_manifest_and_reads_an_utterance() {
        let dir = temp_dir("scan");
        utterance(&dir, "dr9-x0_sa2");
        utterance(&dir, "dr9-x0_sa1");
        let corpus = Corpus::open(&dir).expect("opens");
        let ids: Vec<&str> = corpus.utterances().iter().map(|u| u.id.as_str()).collect();
        assert_eq!(ids, ["dr9-x0_sa1", "dr9-x0_sa2"]);
        assert_eq!(corpus.speakers(), ["dr9-x0"]);
        let r = corpus.utterances()[0].load().expect("loads");
        let phones: Vec<&str> = r.cuts.phones.iter().map(|c| c.phone.name()).collect();
        // Sample numbers at 16 kHz; the closure joins its b.
        assert_eq!(phones, ["pau", "b", "iy", "pau"]);
        assert!((r.cuts.phones[1].start - 0.1).abs() < 1e-12);
        assert_eq!(r.cuts.words.len(), 1);
        assert_eq!(r.transcript, "Bee.");
        assert!((r.wav.duration_secs() - 0.25).abs() < 1e-12);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn manifest_problems_name_the_file_and_line() {
        let dir = temp_dir("manifest");
        utterance(&dir, "s_1");
        write(&dir, MANIFEST, b"utt_id\tspeaker\ns_1\ts\ns_2\ts\n");
        let e = Corpus::open(&dir).expect_err("s_2 is missing");
        let msg = e.to_string();
        assert!(
            msg.contains("s_2.wav") && msg.contains("MANIFEST.tsv:3"),
            "{msg}"
        );
        write(&dir, MANIFEST, b"utt_id\ns_1\ns_1\n");
        let msg = Corpus::open(&dir).expect_err("twice").to_string();
        assert!(
            msg.contains("MANIFEST.tsv:3") && msg.contains("twice"),
            "{msg}"
        );
        write(&dir, MANIFEST, b"s_1\n");
        assert_eq!(Corpus::open(&dir).expect("opens").utterances().len(), 1);
        let _ = std::fs::remove_dir_all(dir);
        let e = Corpus::open(temp_dir("empty")).expect_err("empty");
        assert!(e.to_string().contains("no utterances"), "{e}");
        assert!(Corpus::open("/nonexistent/xsheet-eval").is_err());
    }

    #[test]
    fn overlapping_words_share_their_phone_with_the_first() {
        let dir = temp_dir("words");
        utterance(&dir, "s_1");
        write(
            &dir,
            "s_1.wrd",
            b"0.1 0.5 just\n0.368125 0.655312 saw\n0.7 0.8 jim\n",
        );
        let corpus = Corpus::open(&dir).expect("opens");
        let words = corpus.utterances()[0].reference_words().expect("reads");
        assert_eq!(words.len(), 3);
        assert!((words[1].start - 0.5).abs() < 1e-12 && (words[1].end - 0.655312).abs() < 1e-12);
        write(&dir, "s_1.wrd", b"0.1 0.5 just\n0.2 0.4 us\n");
        let msg = corpus.utterances()[0]
            .reference_words()
            .expect_err("inside")
            .to_string();
        assert!(msg.contains("s_1.wrd:2") && msg.contains("inside"), "{msg}");
        write(&dir, "s_1.wrd", b"0.3 0.5 just\n0.1 0.6 us\n");
        let msg = corpus.utterances()[0]
            .reference_words()
            .expect_err("order")
            .to_string();
        assert!(
            msg.contains("s_1.wrd:2") && msg.contains("out of order"),
            "{msg}"
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn bad_labels_name_the_file_and_line() {
        let dir = temp_dir("badphn");
        utterance(&dir, "s_1");
        write(&dir, "s_1.phn", b"0 1600 h#\n1600 2400 zz\n");
        let corpus = Corpus::open(&dir).expect("opens");
        let msg = corpus.utterances()[0]
            .reference_phones()
            .expect_err("zz")
            .to_string();
        assert!(msg.contains("s_1.phn:2") && msg.contains("'zz'"), "{msg}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
