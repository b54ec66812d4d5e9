//! A small, safe binding to CMU PocketSphinx 0.8 (Debian's `libpocketsphinx-dev`, 5prealpha).
//!
//! The crates.io `pocketsphinx` crate binds an older API and drops the first segment, so xsheet
//! declares the dozen C functions it uses by hand ([`ffi`], private) and wraps them here once:
//! a [`Decoder`] owns its C decoder, every call checks its return code, and strings cross the
//! boundary as owned Rust strings. Nothing unsafe is exported.

use std::ffi::{CStr, CString};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use xsheet_core::Error;

mod ffi;

/// Frames per second of PocketSphinx's features (`-frate`, 100 by default).
pub const FRAME_RATE: f64 = 100.0;

/// Where the acoustic model, the dictionary and the language models are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Model {
    /// The acoustic model folder (`-hmm`).
    pub hmm: PathBuf,
    /// The pronouncing dictionary (`cmudict-en-us.dict`).
    pub dict: PathBuf,
    /// The word trigram language model (`en-us.lm.bin`).
    pub lm: PathBuf,
    /// The phone language model for allphone decoding (`en-us-phone.lm.bin`).
    pub phone_lm: PathBuf,
}

impl Model {
    /// The model that Debian's `pocketsphinx-en-us` installs, or the folder named by
    /// `XSHEET_SPHINX_MODEL` (which holds `en-us/`, `cmudict-en-us.dict`, `en-us.lm.bin` and
    /// `en-us-phone.lm.bin`).
    pub fn find() -> Result<Model, Error> {
        let base = std::env::var_os("XSHEET_SPHINX_MODEL")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("/usr/share/pocketsphinx/model/en-us"));
        let model = Model {
            hmm: base.join("en-us"),
            dict: base.join("cmudict-en-us.dict"),
            lm: base.join("en-us.lm.bin"),
            phone_lm: base.join("en-us-phone.lm.bin"),
        };
        for path in [
            &model.hmm.join("mdef"),
            &model.dict,
            &model.lm,
            &model.phone_lm,
        ] {
            if !path.exists() {
                return Err(Error::Model(format!(
                    "the PocketSphinx model is not installed: {} is missing (Debian: apt-get install pocketsphinx-en-us; or set XSHEET_SPHINX_MODEL)",
                    path.display()
                )));
            }
        }
        Ok(model)
    }
}

/// One segment of a hypothesis: a word (or a phone, in allphone and phone-grammar searches) and
/// its first and last 10 ms frames, inclusive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// The word as the dictionary spells it (`<sil>`, `the(2)`, `++NOISE++`).
    pub word: String,
    /// The first frame.
    pub start: u32,
    /// The last frame (inclusive).
    pub end: u32,
}

fn cstring(what: &str, s: &str) -> Result<CString, Error> {
    CString::new(s).map_err(|_| Error::Config(format!("{what} contains a NUL byte: {s:?}")))
}

fn path_str(p: &Path) -> Result<&str, Error> {
    p.to_str()
        .ok_or_else(|| Error::Config(format!("{} is not valid UTF-8", p.display())))
}

/// A PocketSphinx decoder. It is `Send` but not `Sync`: the C decoder may move between threads
/// but is never shared.
pub struct Decoder {
    ps: NonNull<ffi::ps_decoder_t>,
    in_utt: bool,
    _not_sync: PhantomData<std::cell::Cell<()>>,
}

#[allow(unsafe_code)]
// SAFETY: the decoder's state is only reached through `&mut self`; PocketSphinx keeps no
// thread-local state tied to the thread that created it.
unsafe impl Send for Decoder {}

impl std::fmt::Debug for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decoder").finish_non_exhaustive()
    }
}

#[allow(unsafe_code)]
impl Decoder {
    /// A decoder configured with `-name value` pairs, as `pocketsphinx_continuous` takes them
    /// (`[("-hmm", "..."), ("-dict", "...")]`). Logging goes to `/dev/null` unless `-logfn` is
    /// given (the log is the process's, not the decoder's: `-logfn` moves it for all).
    pub fn new(args: &[(&str, &str)]) -> Result<Decoder, Error> {
        let mut owned: Vec<CString> = Vec::with_capacity(args.len() * 2 + 2);
        let mut has_log = false;
        for (name, value) in args {
            has_log |= *name == "-logfn";
            owned.push(cstring("option name", name)?);
            owned.push(cstring("option value", value)?);
        }
        if !has_log {
            quiet_log();
        }
        let argv: Vec<*const std::os::raw::c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        let argc = i32::try_from(argv.len())
            .map_err(|_| Error::Config("too many PocketSphinx options".into()))?;
        // SAFETY: argv points to `argc` valid C strings that outlive the call; an even argc makes
        // cmd_ln_parse_r read them as name/value pairs. It copies what it keeps.
        let config = unsafe {
            ffi::cmd_ln_parse_r(std::ptr::null_mut(), ffi::ps_args(), argc, argv.as_ptr(), 1)
        };
        if config.is_null() {
            return Err(Error::Config(format!(
                "PocketSphinx rejected its options: {}",
                args.iter()
                    .map(|(n, v)| format!("{n} {v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )));
        }
        // One decoder starts or ends at a time: ps_init points PocketSphinx's one, global log
        // at `-logfn`, closing the file it wrote to before, so two threads starting decoders
        // at once closed the same FILE twice and hung in glibc's stdio locks.
        let _one_at_a_time = lifecycle_lock();
        // SAFETY: `config` is a valid configuration; ps_init retains it, so we release ours.
        let ps = unsafe {
            let ps = ffi::ps_init(config);
            ffi::cmd_ln_free_r(config);
            ps
        };
        let ps = NonNull::new(ps).ok_or_else(|| {
            Error::engine_message(
                "PocketSphinx could not start (is the model complete? run with -logfn \
                 /dev/stderr to see why)",
            )
        })?;
        Ok(Decoder {
            ps,
            in_utt: false,
            _not_sync: PhantomData,
        })
    }

    fn check(&self, rc: i32, what: impl FnOnce() -> String) -> Result<(), Error> {
        if rc < 0 {
            Err(Error::engine_message(format!("PocketSphinx: {}", what())))
        } else {
            Ok(())
        }
    }

    /// Adds a word to the dictionary: `phones` is space-separated, upper case (`"HH AY D"`).
    pub fn add_word(&mut self, word: &str, phones: &str) -> Result<(), Error> {
        let w = cstring("word", word)?;
        let p = cstring("pronunciation", phones)?;
        // SAFETY: valid decoder and C strings; the library copies them.
        let rc = unsafe { ffi::ps_add_word(self.ps.as_ptr(), w.as_ptr(), p.as_ptr(), 1) };
        self.check(rc, || format!("cannot add the word {word} /{phones}/"))
    }

    /// Adds a JSGF grammar as the search `name`.
    pub fn set_jsgf(&mut self, name: &str, grammar: &str) -> Result<(), Error> {
        let n = cstring("search name", name)?;
        let g = cstring("grammar", grammar)?;
        // SAFETY: valid decoder and C strings; the grammar is parsed and copied.
        let rc = unsafe { ffi::ps_set_jsgf_string(self.ps.as_ptr(), n.as_ptr(), g.as_ptr()) };
        self.check(rc, || format!("the grammar for '{name}' was refused"))
    }

    /// Adds a word n-gram language model from a file as the search `name`.
    pub fn set_lm_file(&mut self, name: &str, path: &Path) -> Result<(), Error> {
        let n = cstring("search name", name)?;
        let p = cstring("path", path_str(path)?)?;
        // SAFETY: valid decoder and C strings.
        let rc = unsafe { ffi::ps_set_lm_file(self.ps.as_ptr(), n.as_ptr(), p.as_ptr()) };
        self.check(rc, || {
            format!("cannot load the language model {}", path.display())
        })
    }

    /// Adds an allphone search with a phone language model from a file, as the search `name`.
    pub fn set_allphone_file(&mut self, name: &str, path: &Path) -> Result<(), Error> {
        let n = cstring("search name", name)?;
        let p = cstring("path", path_str(path)?)?;
        // SAFETY: valid decoder and C strings.
        let rc = unsafe { ffi::ps_set_allphone_file(self.ps.as_ptr(), n.as_ptr(), p.as_ptr()) };
        self.check(rc, || {
            format!("cannot load the phone model {}", path.display())
        })
    }

    /// Makes the search `name` the active one.
    pub fn set_search(&mut self, name: &str) -> Result<(), Error> {
        let n = cstring("search name", name)?;
        // SAFETY: valid decoder and C string.
        let rc = unsafe { ffi::ps_set_search(self.ps.as_ptr(), n.as_ptr()) };
        self.check(rc, || format!("no search named '{name}'"))
    }

    /// Starts an utterance.
    pub fn start(&mut self) -> Result<(), Error> {
        if self.in_utt {
            self.end()?;
        }
        // SAFETY: valid decoder.
        let rc = unsafe { ffi::ps_start_utt(self.ps.as_ptr()) };
        self.check(rc, || "cannot start an utterance".into())?;
        self.in_utt = true;
        Ok(())
    }

    /// Feeds 16 kHz mono samples. `full` says this is the whole utterance at once (better
    /// cepstral mean normalisation).
    pub fn process(&mut self, samples: &[i16], full: bool) -> Result<(), Error> {
        if !self.in_utt {
            self.start()?;
        }
        if samples.is_empty() {
            return Ok(());
        }
        // SAFETY: the slice is valid for `len` samples during the call; the library copies.
        let rc = unsafe {
            ffi::ps_process_raw(
                self.ps.as_ptr(),
                samples.as_ptr(),
                samples.len(),
                0,
                i32::from(full),
            )
        };
        self.check(rc, || "cannot process audio".into())
    }

    /// Ends the utterance.
    pub fn end(&mut self) -> Result<(), Error> {
        if !self.in_utt {
            return Ok(());
        }
        self.in_utt = false;
        // SAFETY: valid decoder in an utterance.
        let rc = unsafe { ffi::ps_end_utt(self.ps.as_ptr()) };
        self.check(rc, || "cannot end the utterance".into())
    }

    /// The best hypothesis so far (partial during an utterance), as text.
    pub fn hypothesis(&mut self) -> Option<String> {
        let mut score = 0i32;
        // SAFETY: valid decoder; the returned string is owned by the decoder and copied at once.
        unsafe {
            let p = ffi::ps_get_hyp(self.ps.as_ptr(), &mut score);
            (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
        }
    }

    /// The segments of the best hypothesis so far (partial during an utterance), first to last.
    pub fn segments(&mut self) -> Vec<Segment> {
        let mut out = Vec::new();
        // SAFETY: the iterator is valid until ps_seg_next returns null (which frees it) or we
        // free it; strings are copied before the next step.
        unsafe {
            let mut seg = ffi::ps_seg_iter(self.ps.as_ptr());
            while !seg.is_null() {
                let word = ffi::ps_seg_word(seg);
                let (mut sf, mut ef) = (0, 0);
                ffi::ps_seg_frames(seg, &mut sf, &mut ef);
                if !word.is_null() {
                    out.push(Segment {
                        word: CStr::from_ptr(word).to_string_lossy().into_owned(),
                        start: u32::try_from(sf).unwrap_or(0),
                        end: u32::try_from(ef).unwrap_or(0),
                    });
                }
                seg = ffi::ps_seg_next(seg);
            }
        }
        out
    }

    /// Decodes one whole utterance and returns its segments.
    ///
    /// Each utterance starts from nearly the same decoder state: `WARM_UP`, 0.2 s of fixed
    /// quiet noise, is decoded first. Without it, what PocketSphinx carries from the utterance
    /// before (its Gaussian selection, among others) moves boundaries by a frame and changes the
    /// words its language model hears, so a file's cuts depend on the files heard before it by
    /// the same decoder. It removes most of that, not all: on timit-dev heard in two interleaved
    /// halves instead of in one run, 5 of the 80 clips still got other cuts (1 s did no better);
    /// the fixtures none. For cuts that never depend on it, use a decoder per file.
    pub fn decode(&mut self, samples: &[i16]) -> Result<Vec<Segment>, Error> {
        self.start()?;
        self.process(&WARM_UP, true)?;
        self.end()?;
        self.start()?;
        self.process(samples, true)?;
        self.end()?;
        Ok(self.segments())
    }
}

/// What every utterance is preceded by (see [`Decoder::decode`]): 0.2 s of quiet white noise,
/// the same every time (a fixed linear congruential sequence), so that every Gaussian's score
/// is defined (digital silence leaves them tied).
static WARM_UP: std::sync::LazyLock<Vec<i16>> = std::sync::LazyLock::new(|| {
    let mut x: u32 = 12_345;
    (0..3_200)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            ((x >> 16) as i16) >> 6
        })
        .collect()
});

#[allow(unsafe_code)]
impl Drop for Decoder {
    fn drop(&mut self) {
        if self.in_utt {
            let _ = self.end();
        }
        let _one_at_a_time = lifecycle_lock();
        // SAFETY: we own the one reference to the decoder.
        unsafe {
            ffi::ps_free(self.ps.as_ptr());
        }
    }
}

/// Sends PocketSphinx's process-wide log to `/dev/null`, once. Given to every decoder as
/// `-logfn`, each `ps_init` closed the file the others were still writing to.
#[allow(unsafe_code)]
fn quiet_log() {
    static QUIET: std::sync::Once = std::sync::Once::new();
    QUIET.call_once(|| {
        let _one_at_a_time = lifecycle_lock();
        // SAFETY: a valid C string; the library opens the file and keeps its own handle.
        unsafe {
            ffi::err_set_logfile(c"/dev/null".as_ptr());
        }
    });
}

/// Held while a decoder starts or is freed: PocketSphinx's log file is process-wide state.
fn lifecycle_lock() -> std::sync::MutexGuard<'static, ()> {
    static LIFECYCLE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // The guarded data is `()`: a panic while it was held leaves nothing to repair.
    LIFECYCLE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}
