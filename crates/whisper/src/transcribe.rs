//! Whisper's words for utterances, short ones packed into one 30 s window.
//!
//! Whisper always encodes a 30 s window: a 3 s clip costs as much as 30 s. So utterances (from
//! one long file, or from many short ones) are laid end to end in one window, each after a gap
//! of [`GAP`] of silence, up to [`WINDOW_FILL`]; the window is decoded once with timestamps, and
//! each word goes back to the utterance its tokens' times fall in (the gaps split the window
//! into one stretch per utterance). Words never move backwards: a word cannot go to an
//! utterance before the one the word before it went to.
//!
//! Decoding is greedy, English, with whisper.cpp's temperature fallback (its guard against the
//! decoder repeating itself), and with no text carried from one window to the next.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use whisper_rs::{
    FullParams, SamplingStrategy, WhisperContext, WhisperContextParameters, WhisperState,
};
use xsheet_core::words::normalize;
use xsheet_core::{Heard, Transcriber, Utterance};

use crate::models::{self, ModelName};
use crate::Error;

/// Silence before each utterance in a packed window.
pub const GAP: f64 = 1.0;
/// Silence after the last utterance of a packed window, as far as the 30 s allow.
pub const TAIL: f64 = 1.5;
/// How much of the 30 s window is filled with utterances and the gaps between them.
pub const WINDOW_FILL: f64 = 29.5;
use xsheet_core::audio::SAMPLE_RATE_F64 as RATE;

/// How Whisper runs.
#[derive(Debug, Clone)]
pub struct WhisperOptions {
    /// The model: a name (`tiny.en`, `base`) or a path to a ggml file.
    pub model: String,
    /// CPU threads for whisper.cpp.
    pub threads: usize,
    /// How utterances meet Whisper's 30 s window.
    pub window: Window,
}

/// How utterances meet Whisper's 30 s window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Window {
    /// Several utterances in one full window, a second of silence apart (none between the
    /// pieces of one long recording), the words given back by their segments and token times.
    /// The default: the fastest per second of speech, and as Whisper was trained.
    #[default]
    Pack,
    /// Each utterance alone, the encoder shortened to its length (`audio_ctx`) and guarded
    /// against the loops a short window brings.
    Fit,
    /// Each utterance alone in a full 30 s window: the slowest, as Whisper was trained.
    Full,
}

impl Default for WhisperOptions {
    fn default() -> Self {
        WhisperOptions {
            model: ModelName::TinyEn.as_str().to_string(),
            threads: 1,
            window: Window::default(),
        }
    }
}

/// Whisper, loaded.
pub struct Whisper {
    state: WhisperState,
    // Kept alive for the state.
    _context: WhisperContext,
    name: String,
    path: PathBuf,
    options: WhisperOptions,
    eot: i32,
    window: Vec<f32>,
    /// Encodings whisper.cpp asked for in the current packed pass (see `one_encoding`).
    encodings: AtomicU32,
}

impl std::fmt::Debug for Whisper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Whisper")
            .field("model", &self.path)
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

impl Whisper {
    /// Loads the model named in the options (an error says how to install a missing one).
    pub fn new(options: WhisperOptions) -> Result<Whisper, Error> {
        let (path, name) = models::resolve(&options.model)?;
        Self::load(&path, name, options)
    }

    /// Loads a model file.
    pub fn load(
        path: &Path,
        name: Option<ModelName>,
        options: WhisperOptions,
    ) -> Result<Whisper, Error> {
        // whisper.cpp logs every load and decode on stderr; keep it quiet.
        if std::env::var_os("XSHEET_WHISPER_LOG").is_none() {
            whisper_rs::install_logging_hooks();
        }
        // The header first: a file that is no model gets a clear error before whisper.cpp
        // sees it.
        crate::ggml::GgmlModel::read_hparams(path)?;
        let path_str = path
            .to_str()
            .ok_or_else(|| Error::Invalid(format!("{}: not a UTF-8 path", path.display())))?;
        let mut cparams = WhisperContextParameters::default();
        // Flash attention: the encoder's 1500 × 1500 attention is never held whole (134 MB less
        // at the peak), and it is faster on one core (28.6 s file: 3.2 s instead of 5.3-5.8 s).
        // whisper.cpp gives no DTW token times with it; the tokens' own times place the words
        // of a segment that spans clips (measured on timit-dev: keyframes within 0.1 point of DTW's).
        cparams.flash_attn(true);
        let context =
            WhisperContext::new_with_params(path_str, cparams).map_err(|e| Error::Format {
                path: path.to_path_buf(),
                message: format!("whisper.cpp cannot load it ({e})"),
            })?;
        let state = context
            .create_state()
            .map_err(|e| Error::Whisper(format!("cannot create a decoder state: {e}")))?;
        let eot = context.token_eot();
        let label = match name {
            Some(n) => format!("whisper-{n}"),
            None => format!(
                "whisper-{}",
                path.file_stem().and_then(|s| s.to_str()).unwrap_or("model")
            ),
        };
        Ok(Whisper {
            state,
            _context: context,
            name: label,
            path: path.to_path_buf(),
            options,
            eot,
            window: Vec::with_capacity((30.0 * RATE) as usize),
            encodings: AtomicU32::new(0),
        })
    }

    /// The model file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One utterance alone with a shortened encoder, guarded against the loops a short window
    /// brings: a loop is decoded again with more context after the speech, and a loop that
    /// persists is cut where it starts repeating.
    fn transcribe_fit(&mut self, utterance: &[f32]) -> Result<Vec<Heard>, Error> {
        let seconds = utterance.len() as f64 / RATE;
        let margins = [FIT_MARGIN, FIT_RETRY];
        let mut last = Vec::new();
        for (attempt, margin) in margins.iter().enumerate() {
            let ctx = (((seconds + margin) * 50.0).ceil() as usize).clamp(1, FULL_CTX);
            let (words, hit_limit) = self.transcribe_alone(utterance, ctx)?;
            let Some(why) = guard(&words, seconds, hit_limit) else {
                return Ok(words);
            };
            if std::env::var_os("XSHEET_DEBUG").is_some() {
                eprintln!(
                    "xsheet: whisper guard (attempt {}): {why}: {:?}",
                    attempt + 1,
                    words
                        .iter()
                        .map(|w| w.word.as_str())
                        .collect::<Vec<_>>()
                        .join(" ")
                );
            }
            last = words;
        }
        Ok(cut_repeat(last))
    }

    /// One utterance alone, no timestamps, the encoder over `ctx` positions (20 ms each). Also
    /// says whether decoding stopped at the token limit.
    fn transcribe_alone(
        &mut self,
        utterance: &[f32],
        ctx: usize,
    ) -> Result<(Vec<Heard>, bool), Error> {
        self.window.clear();
        self.window.extend_from_slice(utterance);
        let seconds = utterance.len() as f64 / RATE;
        let limit = max_tokens(seconds);
        let tokens = self.decode(Pass::Alone { ctx, limit })?;
        let hit = tokens.len() >= limit;
        Ok((
            words_of(&tokens).into_iter().map(|w| w.heard).collect(),
            hit,
        ))
    }

    /// Decodes the window as it is, giving back each token with its time (seconds from the
    /// window's start), text and probability.
    fn decode(&mut self, pass: Pass) -> Result<Vec<Token>, Error> {
        let mut params = FullParams::new(SamplingStrategy::Greedy { best_of: 1 });
        params.set_n_threads(i32::try_from(self.options.threads.max(1)).unwrap_or(1));
        // Always English: without a language whisper.cpp detects one, which costs a full
        // 30 s encoding even for an English-only model.
        params.set_language(Some("en"));
        params.set_translate(false);
        params.set_no_context(true);
        match pass {
            Pass::Alone { ctx, limit } => {
                params.set_no_timestamps(true);
                params.set_single_segment(true);
                params.set_audio_ctx(i32::try_from(ctx).unwrap_or(FULL_CTX as i32));
                params.set_max_tokens(i32::try_from(limit).unwrap_or(i32::MAX));
            }
            Pass::Packed { speech_end, fitted } => {
                params.set_token_timestamps(true);
                // What a decoder that stopped early left is encoded over its own length and a
                // margin, not the whole 30 s: the encoder's cost goes with its positions. (Not
                // every short window: on several short clips a fitted encoder runs them into
                // one segment, and words near a gap go to the wrong clip.)
                if fitted {
                    let ctx =
                        ((self.window.len() as f64 / RATE + PACK_MARGIN) * 50.0).ceil() as usize;
                    params.set_audio_ctx(i32::try_from(ctx.min(FULL_CTX)).unwrap_or(1500));
                }
                // whisper.cpp decodes again from its last timestamp whenever more than 0.1 s
                // of audio is left after it: a second 30 s encoding. Telling it where the
                // speech ends keeps the silent tail from costing one; and a decoder that stops
                // early is not followed by a second encoding here (see `one_encoding`): the
                // utterances it did not reach are heard alone, with a window fitted to them.
                let ms = (speech_end * 1000.0).ceil();
                params.set_duration_ms(if ms.is_finite() && ms > 0.0 {
                    ms as i32
                } else {
                    0
                });
                // SAFETY: `one_encoding` only reads and writes the `AtomicU32` its user data
                // points to, which is `self.encodings`; it outlives the `full` call below, the
                // only place whisper.cpp calls it, and `full` runs on this thread.
                self.encodings.store(0, Ordering::Relaxed);
                #[allow(unsafe_code)]
                unsafe {
                    params.set_start_encoder_callback(Some(one_encoding));
                    params.set_start_encoder_callback_user_data(
                        std::ptr::from_ref(&self.encodings).cast_mut().cast(),
                    );
                }
            }
        }
        params.set_print_special(false);
        params.set_print_progress(false);
        params.set_print_realtime(false);
        params.set_print_timestamps(false);
        params.set_suppress_blank(true);
        if std::env::var_os("XSHEET_DEBUG").is_some() {
            // One line per pass over the window: a second one means a second encoding.
            params.set_progress_callback_safe(|pct: i32| {
                eprintln!("xsheet: whisper progress {pct}%");
            });
        }
        let started = std::time::Instant::now();
        self.state
            .full(params, &self.window)
            .map_err(|e| Error::Whisper(e.to_string()))?;
        if std::env::var_os("XSHEET_WHISPER_LOG").is_some() {
            self._context.print_timings();
            self._context.reset_timings();
        }
        if std::env::var_os("XSHEET_DEBUG").is_some() {
            eprintln!(
                "xsheet: whisper decoded {:.2} s of audio ({pass:?}) in {:.3} s, {} segments",
                self.window.len() as f64 / RATE,
                started.elapsed().as_secs_f64(),
                self.state.full_n_segments()
            );
        }
        let mut tokens = Vec::new();
        for segment in self.state.as_iter() {
            let (s0, s1) = (
                segment.start_timestamp() as f64 / 100.0,
                segment.end_timestamp() as f64 / 100.0,
            );
            for k in 0..segment.n_tokens() {
                let Some(token) = segment.get_token(k) else {
                    continue;
                };
                let data = token.token_data();
                if data.id >= self.eot {
                    continue;
                }
                let text = match token.to_bytes() {
                    Ok(b) => String::from_utf8_lossy(b).into_owned(),
                    Err(_) => continue,
                };
                let (t0, t1) = (data.t0 as f64 / 100.0, data.t1 as f64 / 100.0);
                if std::env::var_os("XSHEET_DEBUG").is_some() {
                    eprintln!("xsheet:   segment {s0:.2}-{s1:.2} token {t0:.2}-{t1:.2}");
                }
                // The token's own span, if it lies in its segment; else the segment's middle
                // (no DTW times: whisper.cpp has none with flash attention).
                let t = if t1 >= t0 && t0 >= s0 - 0.01 && t1 <= s1 + 0.01 && t1 > 0.0 {
                    (t0 + t1) / 2.0
                } else {
                    (s0 + s1) / 2.0
                };
                tokens.push(Token {
                    time: t,
                    text,
                    p: data.p,
                    segment: (s0, s1),
                });
            }
        }
        Ok(tokens)
    }

    /// Transcribes one packed window of utterances (sample slices), giving each its words.
    /// `again`: this window holds what an earlier one did not reach.
    fn transcribe_window(
        &mut self,
        utterances: &[Utterance<'_>],
        again: bool,
    ) -> Result<Vec<Vec<Heard>>, Error> {
        self.window.clear();
        // Each utterance's stretch of the window: from the middle of the gap before it to the
        // middle of the gap after it.
        let mut spans = Vec::with_capacity(utterances.len());
        for (k, u) in utterances.iter().enumerate() {
            let gap = if k > 0 && !u.joined { GAP } else { 0.0 };
            self.window
                .extend(std::iter::repeat_n(0.0f32, (gap * RATE) as usize));
            let start = self.window.len() as f64 / RATE;
            self.window.extend_from_slice(u.samples);
            let end = self.window.len() as f64 / RATE;
            spans.push((start, end));
        }
        // Silence after the last utterance, so that Whisper's last segment ends inside the
        // window rather than at its edge, where it is taken for cut off.
        let speech_end = self.window.len() as f64 / RATE;
        let room = (30.0 - self.window.len() as f64 / RATE).clamp(0.0, TAIL);
        self.window
            .extend(std::iter::repeat_n(0.0f32, (room * RATE) as usize));
        let tokens = self.decode(Pass::Packed {
            speech_end,
            fitted: again,
        })?;
        if std::env::var_os("XSHEET_DEBUG").is_some() {
            eprintln!("xsheet: whisper window spans {spans:?}");
            for t in &tokens {
                eprintln!("xsheet:   {:.2} {:?} p={:.2}", t.time, t.text, t.p);
            }
        }
        let words = words_of(&tokens);
        let mut out: Vec<Vec<Heard>> = vec![Vec::new(); utterances.len()];
        let owners = assign(&words, &spans);
        for (word, k) in words.into_iter().zip(owners) {
            out[k].push(word.heard);
        }
        // The decoder stopped before the speech ended and whisper.cpp wanted a second 30 s
        // encoding from there: the utterances it did not finish are heard alone instead, each
        // with an encoder fitted to its length (a fraction of the cost).
        let mut redone = vec![false; utterances.len()];
        if self.encodings.load(Ordering::Relaxed) > 1 {
            let reached = tokens.iter().map(|t| t.segment.1).fold(0.0, f64::max);
            if let Some(first) = spans
                .iter()
                .position(|&(_, end)| end > reached + UNREACHED_SLACK)
            {
                if std::env::var_os("XSHEET_DEBUG").is_some() {
                    eprintln!(
                        "xsheet: whisper stopped at {reached:.2} s: utterances {first}.. of the window heard again"
                    );
                }
                // Once in a shorter window of their own; if that stops early too, each alone.
                let rest = if again {
                    let mut rest = Vec::new();
                    for u in &utterances[first..] {
                        rest.push(self.transcribe_fit(u.samples)?);
                    }
                    rest
                } else {
                    let mut head = utterances[first..].to_vec();
                    if let Some(u) = head.first_mut() {
                        u.joined = false;
                    }
                    self.transcribe_window(&head, true)?
                };
                for (k, words) in (first..).zip(rest) {
                    out[k] = words;
                    redone[k] = true;
                }
            }
        }
        // The guard: an utterance given no words, or more than a fast talker says, may have
        // lost its words to a neighbour or taken theirs; it and its neighbours are heard again
        // alone.
        let lengths: Vec<f64> = spans.iter().map(|(a, b)| b - a).collect();
        for k in implausible(&out, &lengths)
            .into_iter()
            .filter(|&k| !redone[k])
        {
            if std::env::var_os("XSHEET_DEBUG").is_some() {
                eprintln!(
                    "xsheet: whisper pack guard: utterance {k} of the window ({:.2} s, {} words) heard again alone",
                    lengths[k],
                    out[k].len()
                );
            }
            out[k] = self.transcribe_alone(utterances[k].samples, FULL_CTX)?.0;
        }
        Ok(out)
    }
}

/// An utterance that ends more than this after the last segment whisper.cpp decoded in a packed
/// pass was not reached.
const UNREACHED_SLACK: f64 = 0.3;
/// Seconds of encoder context beyond the audio of a window fitted to what was not reached.
const PACK_MARGIN: f64 = 1.0;
/// The encoder's positions in a full 30 s window.
const FULL_CTX: usize = 1500;
/// Seconds of encoder context beyond a fitted utterance's end.
const FIT_MARGIN: f64 = 1.0;
/// The same, when the first decoding looped.
const FIT_RETRY: f64 = 4.0;

/// At most this many tokens for an utterance: 6 a second and 10 more. Read speech runs 3-4
/// tokens a second; a decoder that loops runs into the limit.
fn max_tokens(seconds: f64) -> usize {
    (seconds * 6.0).ceil() as usize + 10
}

/// Why the words of a fitted window are not to be trusted, if they are not: the decoder hit its
/// token limit, or repeated itself ([`repeat_at`]), or said more than 6 words a second.
fn guard(words: &[Heard], seconds: f64, hit_limit: bool) -> Option<String> {
    if hit_limit {
        return Some("the token limit was reached".to_string());
    }
    if words.len() as f64 > 6.0 * seconds.max(0.5) {
        return Some(format!("{} words in {seconds:.2} s", words.len()));
    }
    let norm: Vec<String> = words.iter().map(|w| normalize(&w.word)).collect();
    repeat_at(&norm).map(|(i, n)| format!("\"{}\" repeated", norm[i..i + n].join(" ")))
}

/// Where the words start to repeat, as (start, length) of the first run said again: a run of
/// two or more words said twice in a row, or of [`LOOP_RUN`] or more said again anywhere after
/// (a decoder that loops starts the sentence over).
fn repeat_at(norm: &[String]) -> Option<(usize, usize)> {
    for i in 0..norm.len() {
        for n in 2..=(norm.len() - i) / 2 {
            if norm[i..i + n] == norm[i + n..i + 2 * n] {
                return Some((i, n));
            }
        }
        if i + LOOP_RUN <= norm.len() {
            let run = &norm[i..i + LOOP_RUN];
            if (i + LOOP_RUN..=norm.len() - LOOP_RUN).any(|j| &norm[j..j + LOOP_RUN] == run) {
                // The first copy reaches up to where the second starts.
                let again = (i + LOOP_RUN..=norm.len() - LOOP_RUN)
                    .find(|&j| &norm[j..j + LOOP_RUN] == run)
                    .unwrap_or(norm.len());
                return Some((i, again - i));
            }
        }
    }
    None
}

/// Words that, said again in the same utterance, mean the decoder looped.
const LOOP_RUN: usize = 5;

/// The words up to where they start to repeat (see [`repeat_at`]), or all of them.
fn cut_repeat(words: Vec<Heard>) -> Vec<Heard> {
    let norm: Vec<String> = words.iter().map(|w| normalize(&w.word)).collect();
    match repeat_at(&norm) {
        Some((i, n)) => {
            let mut words = words;
            words.truncate(i + n);
            words
        }
        None => words,
    }
}

/// whisper.cpp's encoder callback: the first encoding goes ahead, any later one of the same
/// call is refused (whisper.cpp then stops, keeping what it decoded). Counts the encodings
/// asked for in the `AtomicU32` that `user_data` points to.
#[allow(unsafe_code)]
unsafe extern "C" fn one_encoding(
    _ctx: *mut whisper_rs::whisper_rs_sys::whisper_context,
    _state: *mut whisper_rs::whisper_rs_sys::whisper_state,
    user_data: *mut std::ffi::c_void,
) -> bool {
    // SAFETY: `decode` sets `user_data` to its `AtomicU32`, alive for the whole call.
    let Some(count) = (unsafe { user_data.cast::<AtomicU32>().as_ref() }) else {
        return true;
    };
    count.fetch_add(1, Ordering::Relaxed) == 0
}

/// One call of whisper.cpp over the window.
#[derive(Debug, Clone, Copy)]
enum Pass {
    /// One utterance, no timestamps, the encoder over `ctx` positions, at most `limit` tokens.
    Alone { ctx: usize, limit: usize },
    /// Packed utterances, with timestamps; the last one ends at `speech_end` seconds. `fitted`:
    /// the encoder over the window's length, not 30 s.
    Packed { speech_end: f64, fitted: bool },
}

/// A decoded token.
#[derive(Debug, Clone)]
struct Token {
    time: f64,
    text: String,
    p: f32,
    /// Its segment's start and end, seconds.
    segment: (f64, f64),
}

/// Tokens joined into words (a token that starts with a space starts a word), each with the
/// mean time and the mean probability of its tokens. Words of punctuation alone are joined to
/// the word before.
fn words_of(tokens: &[Token]) -> Vec<Word> {
    let mut words: Vec<(f64, Heard, usize, (f64, f64))> = Vec::new();
    for t in tokens {
        let new_segment = words.last().is_some_and(|w| w.3 != t.segment);
        let starts = t.text.starts_with(' ') || words.is_empty() || new_segment;
        let text = t.text.trim();
        if text.is_empty() {
            continue;
        }
        let is_punct = !text.chars().any(char::is_alphanumeric);
        match words.last_mut() {
            Some((time, w, n, _)) if !starts || (is_punct && !new_segment) => {
                w.word.push_str(text);
                if !is_punct {
                    *time = (*time * *n as f64 + t.time) / (*n + 1) as f64;
                    let c = w.confidence.unwrap_or(0.0);
                    w.confidence = Some((c * *n as f32 + t.p) / (*n + 1) as f32);
                    *n += 1;
                }
            }
            _ => words.push((
                t.time,
                Heard {
                    word: text.to_string(),
                    confidence: Some(t.p),
                },
                1,
                t.segment,
            )),
        }
    }
    words
        .into_iter()
        .filter(|(_, w, _, _)| w.word.chars().any(char::is_alphanumeric))
        .map(|(time, heard, _, segment)| Word {
            time,
            segment,
            heard,
        })
        .collect()
}

/// A word of a decoded window.
#[derive(Debug, Clone)]
struct Word {
    /// The mean time of its tokens, seconds from the window's start.
    time: f64,
    /// Its segment's start and end.
    segment: (f64, f64),
    heard: Heard,
}

/// Most words a second a packed utterance may be given (fast read speech runs near 4).
const MAX_WORDS_PER_SECOND: f64 = 5.0;

/// The utterances of a packed window whose words are not to be trusted: those given none,
/// or more than [`MAX_WORDS_PER_SECOND`], and their neighbours (where their words went, or came
/// from). Only in a window of several.
fn implausible(words: &[Vec<Heard>], seconds: &[f64]) -> Vec<usize> {
    let n = words.len();
    if n < 2 {
        return Vec::new();
    }
    let mut bad = vec![false; n];
    for k in 0..n {
        let rate = words[k].len() as f64 / seconds[k].max(0.5);
        if words[k].is_empty() || rate > MAX_WORDS_PER_SECOND {
            bad[k] = true;
            if k > 0 {
                bad[k - 1] = true;
            }
            if k + 1 < n {
                bad[k + 1] = true;
            }
        }
    }
    (0..n).filter(|&k| bad[k]).collect()
}

/// Which utterance each word of a packed window belongs to. `spans` are the utterances' start
/// and end in the window; each owns the stretch from the middle of the gap before it to the
/// middle of the gap after it. A segment that lies mostly (60%) in one stretch gives all its
/// words to it (Whisper ends segments at the gaps); the words of a segment spread over several
/// go by their tokens' times. An utterance never gets a word after a later one has.
fn assign(words: &[Word], spans: &[(f64, f64)]) -> Vec<usize> {
    let stretch = |k: usize| {
        let lo = if k == 0 {
            f64::NEG_INFINITY
        } else {
            (spans[k - 1].1 + spans[k].0) / 2.0
        };
        let hi = if k + 1 == spans.len() {
            f64::INFINITY
        } else {
            (spans[k].1 + spans[k + 1].0) / 2.0
        };
        (lo, hi)
    };
    let mut floor = 0;
    words
        .iter()
        .map(|w| {
            let (s0, s1) = w.segment;
            let len = (s1 - s0).max(1e-6);
            let best = (0..spans.len())
                .map(|k| {
                    let (lo, hi) = stretch(k);
                    (k, (s1.min(hi) - s0.max(lo)).max(0.0) / len)
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let by_time = (0..spans.len())
                .find(|&k| w.time < stretch(k).1)
                .unwrap_or(spans.len().saturating_sub(1));
            let k = match best {
                Some((k, share)) if share >= 0.6 => k,
                _ => by_time,
            };
            floor = floor.max(k);
            floor
        })
        .collect()
}

impl Transcriber for Whisper {
    fn name(&self) -> &str {
        &self.name
    }

    fn hear_alone(&mut self, samples: &[f32]) -> Result<Vec<Heard>, xsheet_core::Error> {
        // The shortened window: a check needs the words, not the best of them.
        Ok(self.transcribe_fit(samples)?)
    }

    fn batch_seconds(&self) -> f64 {
        match self.options.window {
            Window::Pack => WINDOW_FILL,
            Window::Fit | Window::Full => 0.0,
        }
    }

    fn gap_seconds(&self) -> f64 {
        match self.options.window {
            Window::Pack => GAP,
            Window::Fit | Window::Full => 0.0,
        }
    }

    fn transcribe(
        &mut self,
        utterances: &[Utterance<'_>],
    ) -> Result<Vec<Vec<Heard>>, xsheet_core::Error> {
        let mut out = Vec::with_capacity(utterances.len());
        let mut i = 0;
        while i < utterances.len() {
            // As many as fit in one window, at least one.
            let mut j = i;
            let mut filled = 0.0;
            while j < utterances.len() {
                let u = &utterances[j];
                let gap = if j > i && !u.joined { GAP } else { 0.0 };
                let len = u.samples.len() as f64 / RATE + gap;
                if j > i && (self.options.window != Window::Pack || filled + len > WINDOW_FILL) {
                    break;
                }
                filled += len;
                j += 1;
            }
            // Whisper reads at most 30 s; longer utterances are cut by the caller.
            match self.options.window {
                Window::Pack => out.extend(self.transcribe_window(&utterances[i..j], false)?),
                Window::Fit => out.push(self.transcribe_fit(utterances[i].samples)?),
                Window::Full => out.push(self.transcribe_alone(utterances[i].samples, FULL_CTX)?.0),
            }
            i = j;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tok(time: f64, text: &str, p: f32) -> Token {
        Token {
            time,
            text: text.to_string(),
            p,
            segment: (0.0, 1.0),
        }
    }

    #[test]
    fn tokens_join_into_words_with_their_punctuation() {
        let w = words_of(&[
            tok(0.1, " Hel", 0.5),
            tok(0.3, "lo", 1.0),
            tok(0.35, ",", 0.9),
            tok(0.6, " world", 0.8),
            tok(0.7, ".", 0.9),
        ]);
        assert_eq!(w.len(), 2);
        assert_eq!(w[0].heard.word, "Hello,");
        assert!((w[0].time - 0.2).abs() < 1e-9);
        assert_eq!(w[0].heard.confidence, Some(0.75));
        assert_eq!(w[1].heard.word, "world.");
    }

    fn heard(words: &str) -> Vec<Heard> {
        words
            .split_whitespace()
            .map(|w| Heard {
                word: w.to_string(),
                confidence: None,
            })
            .collect()
    }

    fn word(time: f64, segment: (f64, f64), text: &str) -> Word {
        Word {
            time,
            segment,
            heard: Heard {
                word: text.to_string(),
                confidence: None,
            },
        }
    }

    #[test]
    fn segments_inside_a_clip_go_to_it_and_late_token_times_do_not_move_them() {
        // The fixtures' window: movie 1.00-3.15, love 4.15-5.13 (1 s gaps). Whisper's segment
        // for "I love you." ran 4.32-6.32 with "you" timed at 6.14, past love's stretch: the
        // segment lies 66% in love's stretch (3.65-5.64), so all three words stay with love.
        let spans = [(1.0, 3.15), (4.15, 5.13), (6.13, 7.35)];
        let words = [
            word(2.0, (0.0, 4.32), "me?"),
            word(4.48, (4.32, 6.32), "I"),
            word(4.74, (4.32, 6.32), "love"),
            word(6.14, (4.32, 6.32), "you."),
            word(6.8, (6.32, 8.6), "Hide"),
        ];
        assert_eq!(assign(&words, &spans), vec![0, 1, 1, 1, 2]);
    }

    #[test]
    fn a_segment_across_two_clips_is_split_by_token_times_and_never_backwards() {
        let spans = [(0.0, 3.0), (4.0, 7.0)];
        // One segment over both clips (0.2-6.8): its words go by their times.
        let words = [
            word(1.0, (0.2, 6.8), "one"),
            word(2.5, (0.2, 6.8), "two"),
            word(4.5, (0.2, 6.8), "three"),
            // A token time that jumps back cannot take a word back to the first clip.
            word(3.2, (0.2, 6.8), "four"),
            word(6.0, (0.2, 6.8), "five"),
        ];
        assert_eq!(assign(&words, &spans), vec![0, 0, 1, 1, 1]);
    }

    #[test]
    fn the_pack_guard_flags_empty_and_crowded_clips_and_their_neighbours() {
        let words = vec![heard("a b c"), Vec::new(), heard("d e f"), heard("g h")];
        assert_eq!(implausible(&words, &[2.0, 2.0, 2.0, 2.0]), vec![0, 1, 2]);
        // 12 words in 2 s is more than 5 a second.
        let words = vec![heard("a b"), heard("a b c d e f g h i j k l"), heard("x y")];
        assert_eq!(implausible(&words, &[2.0, 2.0, 2.0]), vec![0, 1, 2]);
        let words = vec![heard("a b"), heard("c d e"), heard("f")];
        assert!(implausible(&words, &[1.0, 2.0, 1.0]).is_empty());
        // A window of one clip has no neighbour to trade words with.
        assert!(implausible(&[Vec::new()], &[2.0]).is_empty());
    }

    #[test]
    fn the_fit_guard_sees_loops_and_cut_repeat_keeps_the_first_pass() {
        let looped = heard("Don't ask me to carry an oily rag like that. Don't ask me to carry an");
        assert!(guard(&looped, 3.0, false).is_some_and(|w| w.contains("repeated")));
        let kept: Vec<String> = cut_repeat(looped).into_iter().map(|w| w.word).collect();
        assert_eq!(
            kept.join(" "),
            "Don't ask me to carry an oily rag like that."
        );
        let fine = heard("She had your dark suit in greasy wash water all year.");
        assert!(guard(&fine, 3.4, false).is_none());
        assert!(guard(&fine, 3.4, true).is_some(), "the token limit");
        assert!(
            guard(&heard("a b c d e f g h"), 1.0, false).is_some(),
            "8 words in 1 s"
        );
    }
}
