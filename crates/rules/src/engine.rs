//! The one rule engine. It takes cuts one at a time and emits each frame as soon as the rules for
//! that frame are decided; batch use ([`crate::animate`]) is the same engine fed everything and
//! flushed.
//!
//! # How a phone moves through the engine
//!
//! The master structure of METHOD.md 5 is a row of frame boundaries: phone `j` shows the frames
//! from `b[j]` to `b[j + 1]`. Every rule that changes timing moves one boundary between two
//! neighbours, so the total never changes. A phone passes three steps:
//!
//! 1. **appended**: its X-sheet boundaries are computed from its end time (cumulative rounding) or
//!    its duration (thesis rounding);
//! 2. **decided**, once the phone after it has arrived: a phone that rounded to zero frames takes
//!    one from its longer neighbour (5), the phone before it gives up frames if both show the same
//!    key (6.4, stealing), and a b/p/m before a vowel takes what it lacks of its hold from the
//!    phone before it (6.5). Each of these moves only the boundaries next to the phone;
//! 3. **emitted**, once the phone after it is decided (so both its boundaries are final): its keys
//!    are resolved (3, 6.6), and its frames are blended toward the next phone's key (6.1, 6.2),
//!    with the eyes and emotion overlays (6.3, 7).
//!
//! So a phone is emitted when the second phone after it arrives: the engine needs
//! [`Engine::LOOKAHEAD_PHONES`] = 2 phones of lookahead, and holds at most three phones at a time.

use std::collections::VecDeque;

use xsheet_core::{
    Emotion, EmotionScope, Error, Eyes, Frame, Key, KeySpec, Keys, Location, Phone, PhoneCut,
    PhoneRecord, WordCut, WordRecord, TIME_EPSILON,
};

use crate::blend;
use crate::config::{Config, Rounding, Rule};

/// What the engine emits, in order: the frames of a phone, then that phone's record; a word's
/// record once all its phones are out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// One frame.
    Frame(Frame),
    /// A phone whose frames have all been emitted.
    Phone(PhoneRecord),
    /// A word whose phones have all been emitted.
    Word(WordRecord),
}

/// A gap between cuts up to this long (seconds) is closed by the cut before it; a longer gap is a
/// pause. Files written with millisecond times leave such slivers, and a pause would blink.
pub const MAX_JOINED_GAP: f64 = 0.001;

/// Pauses shorter than this carry no blink: a glottal stop or a short breath is not a rest.
pub const BLINK_MIN_PAUSE: f64 = 0.15;

/// No blink starts within this time of the start of the one before.
pub const BLINK_REFRACTORY: f64 = 0.6;

/// A sentence-end emotion plays on for this long after the sentence's last word (seconds).
pub const EMOTION_TAIL: f64 = 1.0;

/// The fixed timings of the rules, in frames at the configured fps.
#[derive(Debug, Clone, Copy)]
struct Timing {
    /// 6.5: frames a b/p/m holds keyframe 2 (2 at 30 fps).
    accent_hold: u32,
    /// 6.3: the last frames of a pause, in which it opens toward the next phone (5 at 30 fps).
    anticipation: u32,
    /// Frames of one blink (4 at 30 fps, about 130 ms).
    blink: u32,
    /// Frames of [`BLINK_REFRACTORY`].
    refractory: u32,
    /// Frames of [`EMOTION_TAIL`].
    emotion_tail: u32,
    /// Frames of [`BLINK_MIN_PAUSE`], as seconds.
    min_blink_pause: f64,
}

impl Timing {
    fn new(fps: f64) -> Self {
        let frames = |seconds: f64, min: u32| ((seconds * fps).round() as u32).max(min);
        Timing {
            accent_hold: frames(2.0 / 30.0, 1),
            anticipation: frames(5.0 / 30.0, 1),
            blink: frames(0.13, 3),
            refractory: frames(BLINK_REFRACTORY, 1),
            emotion_tail: frames(EMOTION_TAIL, 0),
            min_blink_pause: BLINK_MIN_PAUSE,
        }
    }
}

/// A phone in the engine's window.
#[derive(Debug, Clone, Copy)]
struct Slot {
    index: u32,
    phone: Phone,
    start: f64,
    end: f64,
    sheet_start: u32,
    sheet_end: u32,
    b_start: u32,
    b_end: u32,
    word: Option<u32>,
    /// A vowel came before this phone in its word (6.6 with word boundaries).
    vowel_before_in_word: bool,
    /// The phone before this one is a pause, or there is none (6.6 without word boundaries).
    after_pause: bool,
}

impl Slot {
    fn frames(&self) -> u32 {
        self.b_end - self.b_start
    }
}

/// A word in the engine's window.
#[derive(Debug, Clone, Copy)]
struct WordSlot {
    index: u32,
    start: f64,
    end: f64,
    emotion: Option<(Emotion, EmotionScope)>,
    sentence_end: bool,
    first_phone: Option<u32>,
    last_phone: Option<u32>,
    phones: u32,
    first_frame: Option<u32>,
    end_frame: Option<u32>,
}

/// What the eyes and emotion layers carry from one phone to the next.
#[derive(Debug, Clone, Copy, Default)]
struct Overlay {
    blink_start: Option<u32>,
    /// Blink after the sentence that the last emitted phone ended.
    sentence_blink: bool,
    /// A sentence-end emotion still playing, and the frame it stops at.
    tail: Option<(Emotion, u32)>,
}

/// The streaming rule engine.
///
/// ```
/// use xsheet_core::{Phone, PhoneCut};
/// use xsheet_rules::{Config, Engine, Event};
///
/// let mut engine = Engine::new(Config::default())?;
/// let mut frames = Vec::new();
/// let mut sink = |e: Event| if let Event::Frame(f) = e { frames.push(f) };
/// for (phone, start, end) in [(Phone::Hh, 0.0, 0.1), (Phone::Ay, 0.1, 0.3), (Phone::D, 0.3, 0.4)] {
///     engine.push_phone(PhoneCut::new(phone, start, end), &mut sink)?;
/// }
/// engine.finish(&mut sink)?;
/// assert_eq!(frames.len(), 12); // round(0.4 s × 30 fps)
/// # Ok::<(), xsheet_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Engine {
    config: Config,
    timing: Timing,
    slots: VecDeque<Slot>,
    words: VecDeque<WordSlot>,
    /// Index into `words` of the first word that phones may still fall into.
    word_cursor: usize,
    words_pushed: u32,
    first_word_emitted: bool,
    next_phone: u32,
    last_end: f64,
    last_word_end: f64,
    /// The word of the last appended phone, and whether a vowel was seen in it so far.
    word_state: (Option<u32>, bool),
    overlay: Overlay,
    frames_emitted: u32,
    finished: bool,
}

impl Engine {
    /// How many phones after a phone the engine must see before it emits that phone's frames.
    pub const LOOKAHEAD_PHONES: usize = 2;

    /// A new engine.
    pub fn new(config: Config) -> Result<Engine, Error> {
        config.validate()?;
        let timing = Timing::new(config.fps);
        Ok(Engine {
            config,
            timing,
            slots: VecDeque::with_capacity(Self::LOOKAHEAD_PHONES + 2),
            words: VecDeque::with_capacity(8),
            word_cursor: 0,
            words_pushed: 0,
            first_word_emitted: false,
            next_phone: 0,
            last_end: 0.0,
            last_word_end: 0.0,
            word_state: (None, false),
            overlay: Overlay::default(),
            frames_emitted: 0,
            finished: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// How many phones of lookahead the engine needs ([`Engine::LOOKAHEAD_PHONES`]).
    pub fn lookahead_phones(&self) -> usize {
        Self::LOOKAHEAD_PHONES
    }

    /// Frames emitted so far.
    pub fn frames_emitted(&self) -> u32 {
        self.frames_emitted
    }

    /// The end, in seconds, of the last cut pushed.
    pub fn time_pushed(&self) -> f64 {
        self.last_end
    }

    /// Gives the engine a word. Words must come in order, and before the phones that fall in
    /// them (a phone belongs to the word that contains its midpoint; pauses belong to none).
    pub fn push_word(&mut self, word: &WordCut) -> Result<(), Error> {
        let at = || Location::default();
        xsheet_core::cut::check_span(word.start, word.end, at)?;
        if word.start + TIME_EPSILON < self.last_word_end {
            return Err(Error::InvalidCuts {
                at: at(),
                message: format!(
                    "word '{}' starts at {} s, before the word before it ends ({} s)",
                    word.word, word.start, self.last_word_end
                ),
            });
        }
        self.last_word_end = word.end;
        self.words.push_back(WordSlot {
            index: self.words_pushed,
            start: word.start,
            end: word.end,
            emotion: word.emotion,
            sentence_end: word.sentence_end,
            first_phone: None,
            last_phone: None,
            phones: 0,
            first_frame: None,
            end_frame: None,
        });
        self.words_pushed += 1;
        Ok(())
    }

    /// Gives the engine the next phone cut, and emits every frame that it makes final.
    pub fn push_phone(&mut self, cut: PhoneCut, out: &mut impl FnMut(Event)) -> Result<(), Error> {
        if self.finished {
            return Err(Error::Config("the engine was already finished".into()));
        }
        let at = || Location::default();
        xsheet_core::cut::check_span(cut.start, cut.end, at)?;
        if cut.start + TIME_EPSILON < self.last_end {
            return Err(Error::InvalidCuts {
                at: at(),
                message: format!(
                    "phone '{}' starts at {} s, before the phone before it ends ({} s): cuts must be in order and not overlap",
                    cut.phone, cut.start, self.last_end
                ),
            });
        }
        let mut cut = cut;
        if cut.start > self.last_end + MAX_JOINED_GAP {
            self.append(PhoneCut::new(Phone::Pau, self.last_end, cut.start), out);
        } else {
            cut.start = self.last_end;
        }
        cut.end = cut.end.max(cut.start);
        self.append(cut, out);
        Ok(())
    }

    /// Emits everything still held, as if the utterance ended here. The engine accepts no more
    /// cuts afterwards.
    pub fn finish(&mut self, out: &mut impl FnMut(Event)) -> Result<(), Error> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        if let Some(last) = self.slots.len().checked_sub(1) {
            self.decide(last);
        }
        while !self.slots.is_empty() {
            self.emit_front(out);
        }
        // Words left: phones have all been emitted. The last word takes the pause after it.
        let total = self.frames_emitted;
        while let Some(word) = self.words.pop_front() {
            let is_last = self.words.is_empty();
            self.emit_word(word, is_last, total, out);
        }
        Ok(())
    }

    // ---- step 1: append -------------------------------------------------------------------

    fn append(&mut self, cut: PhoneCut, out: &mut impl FnMut(Event)) {
        self.last_end = cut.end;
        // A pause straight after a pause is one pause.
        if cut.phone == Phone::Pau {
            if let Some(last) = self.slots.back_mut() {
                if last.phone == Phone::Pau {
                    last.end = cut.end;
                    let end = sheet_end(
                        self.config.rounding,
                        self.config.fps,
                        last.sheet_start,
                        last.start,
                        last.end,
                    );
                    last.sheet_end = end;
                    last.b_end = end;
                    return;
                }
            }
        }
        let prev = self.slots.back().copied();
        let sheet_start = prev.map_or(0, |p| p.sheet_end);
        let b_start = prev.map_or(0, |p| p.b_end);
        let end = sheet_end(
            self.config.rounding,
            self.config.fps,
            sheet_start,
            cut.start,
            cut.end,
        );
        // Keep the shared boundary shared: a rule may already have moved the previous phone's end.
        let end = end.max(b_start);
        let word = if cut.phone == Phone::Pau {
            None
        } else {
            self.assign_word(&cut)
        };
        let vowel_before_in_word = match (word, self.word_state) {
            (Some(w), (Some(cur), seen)) if w == cur => seen,
            _ => false,
        };
        self.word_state = (word, vowel_before_in_word || cut.phone.is_vowel());
        let index = self.next_phone;
        self.next_phone += 1;
        self.slots.push_back(Slot {
            index,
            phone: cut.phone,
            start: cut.start,
            end: cut.end,
            sheet_start,
            sheet_end: end,
            b_start,
            b_end: end,
            word,
            vowel_before_in_word,
            after_pause: prev.is_none_or(|p| p.phone == Phone::Pau),
        });
        let n = self.slots.len();
        if n >= 2 {
            self.decide(n - 2);
        }
        if n >= 3 {
            self.emit_front(out);
        }
    }

    fn assign_word(&mut self, cut: &PhoneCut) -> Option<u32> {
        let mid = 0.5 * (cut.start + cut.end);
        while let Some(w) = self.words.get_mut(self.word_cursor) {
            if w.end <= mid {
                self.word_cursor += 1;
                continue;
            }
            if w.start <= mid {
                w.first_phone.get_or_insert(self.next_phone);
                w.last_phone = Some(self.next_phone);
                w.phones += 1;
                return Some(w.index);
            }
            return None;
        }
        None
    }

    // ---- step 2: decide --------------------------------------------------------------------

    /// Applies the timing rules of the phone at `i` in the window; `i + 1`, if present, is its
    /// lookahead and `i - 1`, if present, is not emitted yet.
    fn decide(&mut self, i: usize) {
        let rules = self.config.rules;
        let has_prev = i > 0;
        let next = self.slots.get(i + 1).copied();
        // 5: a phone that rounded to zero frames takes one from its longer neighbour.
        if self.slots[i].frames() == 0 {
            let prev_frames = if has_prev {
                self.slots[i - 1].frames()
            } else {
                0
            };
            let next_frames = next.map_or(0, |n| n.frames());
            if prev_frames >= next_frames && prev_frames >= 2 {
                self.move_start(i, -1);
            } else if next_frames >= 2 {
                self.move_end(i, 1);
            }
        }
        let key_here = self.first_key(i);
        // 6.4: of two phones on the same key, the first keeps one frame.
        if rules.has(Rule::Steal) && has_prev {
            let prev = self.slots[i - 1];
            let here = self.slots[i];
            let prev_single = self
                .shown_keys(i - 1)
                .is_some_and(|k| matches!(k, Keys::One(_)));
            if prev.phone != Phone::Pau
                && here.phone != Phone::Pau
                && prev_single
                && self.first_key(i - 1) == key_here
                && prev.frames() >= 2
            {
                let by = prev.frames() - 1;
                self.move_start(i, -(by as i64));
            }
        }
        // 6.5: b, p, m before a vowel hold keyframe 2; a short one takes frames from before it.
        if rules.has(Rule::Accent) && has_prev && self.accented(i, next) {
            let lack = self
                .timing
                .accent_hold
                .saturating_sub(self.slots[i].frames());
            let spare = self.slots[i - 1].frames().saturating_sub(1);
            let by = lack.min(spare);
            if by > 0 {
                self.move_start(i, -(by as i64));
            }
        }
    }

    fn accented(&self, i: usize, next: Option<Slot>) -> bool {
        matches!(self.slots[i].phone, Phone::B | Phone::P | Phone::M)
            && next.is_some_and(|n| n.phone.is_vowel())
    }

    /// Moves the start of slot `i` (and the end of slot `i - 1`) by `by` frames.
    fn move_start(&mut self, i: usize, by: i64) {
        let b = (i64::from(self.slots[i].b_start) + by).max(0) as u32;
        self.slots[i].b_start = b;
        if i > 0 {
            self.slots[i - 1].b_end = b;
        }
    }

    /// Moves the end of slot `i` (and the start of slot `i + 1`) by `by` frames.
    fn move_end(&mut self, i: usize, by: i64) {
        let b = (i64::from(self.slots[i].b_end) + by).max(0) as u32;
        self.slots[i].b_end = b;
        if let Some(next) = self.slots.get_mut(i + 1) {
            next.b_start = b;
        }
    }

    // ---- keys ------------------------------------------------------------------------------

    /// The phone's keys as the table and the allophone rule give them.
    fn spec(&self, i: usize) -> (KeySpec, bool) {
        let slot = self.slots[i];
        let spec = self.config.keymap.spec(slot.phone);
        let at_start = if !self.config.rules.has(Rule::Allophones) {
            true
        } else if slot.word.is_some() {
            !slot.vowel_before_in_word
        } else {
            slot.after_pause || self.slots.get(i + 1).is_some_and(|n| n.phone.is_vowel())
        };
        (spec, at_start)
    }

    fn first_key(&self, i: usize) -> Key {
        let (spec, at_start) = self.spec(i);
        spec.first(at_start)
    }

    /// The keys the phone shows with its current frames.
    fn shown_keys(&self, i: usize) -> Option<Keys> {
        let slot = self.slots.get(i)?;
        let (spec, at_start) = self.spec(i);
        Some(match spec {
            KeySpec::Diphthong(a, b)
                if self.config.rules.has(Rule::Diphthongs) && slot.frames() > 2 =>
            {
                Keys::Two(a, b)
            }
            other => Keys::One(other.first(at_start)),
        })
    }

    // ---- step 3: emit ----------------------------------------------------------------------

    fn emit_front(&mut self, out: &mut impl FnMut(Event)) {
        let Some(keys) = self.shown_keys(0) else {
            return;
        };
        let slot = self.slots[0];
        let next = self.slots.get(1).copied();
        // 6.1: blend toward the next phone's key; toward rest at the end and before a pause.
        let target = match next {
            Some(n) if n.phone != Phone::Pau => self.first_key(1),
            _ => Key::REST,
        };
        let rules = self.config.rules;
        let n = slot.frames();
        let mut pieces = [Piece::EMPTY; 2];
        match keys {
            Keys::Two(a, b) => {
                pieces[0] = Piece::blend(a, b, 2, 0);
                pieces[1] = Piece::blend(b, target, n - 2, 0);
            }
            Keys::One(k) if slot.phone == Phone::Pau && rules.has(Rule::Pauses) => {
                let open = if target == Key::REST {
                    0
                } else {
                    n.min(self.timing.anticipation)
                };
                pieces[0] = Piece::blend(k, k, n - open, 0);
                pieces[1] = Piece::blend(k, target, open, 0);
            }
            Keys::One(k) => {
                let hold = if rules.has(Rule::Accent) && self.accented(0, next) {
                    self.timing.accent_hold
                } else {
                    0
                };
                pieces[0] = Piece::blend(k, target, n, hold);
            }
        }
        self.overlay_enter(&slot);
        let emotion = self.emotion_of(&slot);
        let mut f = slot.b_start;
        for piece in pieces {
            for i in 0..piece.n {
                let offset = if piece.from == piece.to || i < piece.hold {
                    0
                } else {
                    blend::offset(piece.n, i)
                };
                let eyes = self.eyes_at(f, &slot);
                out(Event::Frame(Frame {
                    index: f,
                    from: piece.from,
                    to: if piece.from == piece.to {
                        piece.from
                    } else {
                        piece.to
                    },
                    offset,
                    phone: slot.phone,
                    phone_index: slot.index,
                    eyes,
                    emotion: emotion.or_else(|| self.tail_at(f)),
                }));
                f += 1;
            }
        }
        self.frames_emitted = slot.b_end;
        out(Event::Phone(PhoneRecord {
            index: slot.index,
            phone: slot.phone,
            start: slot.start,
            end: slot.end,
            sheet_frames: slot.sheet_end - slot.sheet_start,
            first_frame: slot.b_start,
            frames: n,
            keys,
            word: slot.word,
        }));
        self.slots.pop_front();
        self.overlay_leave(&slot);
        self.word_progress(&slot, out);
    }

    fn word_progress(&mut self, slot: &Slot, out: &mut impl FnMut(Event)) {
        if let Some(w) = slot.word {
            if let Some(ws) = self.word_mut(w) {
                ws.first_frame.get_or_insert(slot.b_start);
                ws.end_frame = Some(slot.b_end);
            }
        }
        // A word is done once phones have moved past it; it is written once a word follows it,
        // since the last word takes the pause after it.
        while self.words.len() >= 2 && self.word_cursor >= 1 {
            let Some(front) = self.words.front().copied() else {
                break;
            };
            let done = front.last_phone.is_none_or(|p| p <= slot.index);
            if !done {
                break;
            }
            self.words.pop_front();
            self.word_cursor -= 1;
            self.emit_word(front, false, self.frames_emitted, out);
        }
    }

    fn emit_word(&mut self, w: WordSlot, is_last: bool, total: u32, out: &mut impl FnMut(Event)) {
        let fps = self.config.fps;
        let own_start = w
            .first_frame
            .unwrap_or_else(|| ((w.start * fps).round() as u32).min(total));
        let first_frame = if self.first_word_emitted {
            own_start
        } else {
            0
        };
        let end_frame = if is_last {
            total
        } else {
            w.end_frame.unwrap_or(own_start)
        };
        self.first_word_emitted = true;
        out(Event::Word(WordRecord {
            index: w.index,
            start: w.start,
            end: w.end,
            first_phone: w.first_phone,
            phones: w.phones,
            first_frame,
            frames: end_frame.saturating_sub(first_frame),
            emotion: w.emotion.map(|(e, _)| e),
        }));
    }

    fn word(&self, index: u32) -> Option<&WordSlot> {
        let front = self.words.front()?.index;
        self.words.get(index.checked_sub(front)? as usize)
    }

    fn word_mut(&mut self, index: u32) -> Option<&mut WordSlot> {
        let front = self.words.front()?.index;
        self.words.get_mut(index.checked_sub(front)? as usize)
    }

    // ---- overlays --------------------------------------------------------------------------

    fn overlay_enter(&mut self, slot: &Slot) {
        let rules = self.config.rules;
        if rules.has(Rule::Blinks) {
            let long_pause =
                slot.phone == Phone::Pau && slot.end - slot.start >= self.timing.min_blink_pause;
            if long_pause || self.overlay.sentence_blink {
                self.start_blink(slot.b_start);
            }
        }
        self.overlay.sentence_blink = false;
        if slot.word.is_some() {
            self.overlay.tail = None;
        }
    }

    fn overlay_leave(&mut self, slot: &Slot) {
        let Some(w) = slot.word.and_then(|w| self.word(w)).copied() else {
            return;
        };
        if w.last_phone != Some(slot.index) {
            return;
        }
        if w.sentence_end {
            self.overlay.sentence_blink = true;
        }
        if let Some((e, EmotionScope::SentenceEnd)) = w.emotion {
            if self.config.rules.has(Rule::Emotions) {
                self.overlay.tail = Some((e, slot.b_end + self.timing.emotion_tail));
            }
        }
    }

    fn start_blink(&mut self, at: u32) {
        if let Some(last) = self.overlay.blink_start {
            if at < last + self.timing.refractory {
                return;
            }
        }
        self.overlay.blink_start = Some(at);
    }

    /// The eyes at frame `f`. Inside a long pause, idle blinks follow at irregular intervals of
    /// 2 to 6 seconds, drawn from a hash of the frame number so that every run agrees.
    fn eyes_at(&mut self, f: u32, slot: &Slot) -> Eyes {
        if !self.config.rules.has(Rule::Blinks) {
            return Eyes::Open;
        }
        if slot.phone == Phone::Pau {
            if let Some(last) = self.overlay.blink_start {
                let gap = idle_interval(last, self.config.fps);
                if f >= last + gap && f + self.timing.blink <= slot.b_end {
                    self.overlay.blink_start = Some(f);
                }
            }
        }
        let Some(start) = self.overlay.blink_start else {
            return Eyes::Open;
        };
        let k = match f.checked_sub(start) {
            Some(k) if k < self.timing.blink => k,
            _ => return Eyes::Open,
        };
        let edge = (self.timing.blink / 4).max(1);
        if k < edge || k + edge >= self.timing.blink {
            Eyes::Half
        } else {
            Eyes::Blink
        }
    }

    fn emotion_of(&self, slot: &Slot) -> Option<Emotion> {
        if !self.config.rules.has(Rule::Emotions) {
            return None;
        }
        slot.word
            .and_then(|w| self.word(w))
            .and_then(|w| w.emotion)
            .map(|(e, _)| e)
    }

    fn tail_at(&self, f: u32) -> Option<Emotion> {
        match self.overlay.tail {
            Some((e, until)) if f < until => Some(e),
            _ => None,
        }
    }
}

/// The X-sheet's end boundary of a phone.
fn sheet_end(rounding: Rounding, fps: f64, sheet_start: u32, start: f64, end: f64) -> u32 {
    match rounding {
        Rounding::Cumulative => (end * fps).round() as u32,
        Rounding::Thesis => sheet_start + (((end - start) * fps).round() as u32).max(1),
    }
}

/// Frames until the next idle blink after a blink at `from`: 2 to 6 seconds, irregular.
fn idle_interval(from: u32, fps: f64) -> u32 {
    // SplitMix64 of the frame number: cheap, and the same in every run.
    let mut z = u64::from(from).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = (z >> 11) as f64 / (1u64 << 53) as f64;
    (((2.0 + 4.0 * unit) * fps).round() as u32).max(1)
}

/// A run of frames blending from one key to another, the first `hold` of them held at offset 0.
#[derive(Debug, Clone, Copy)]
struct Piece {
    from: Key,
    to: Key,
    n: u32,
    hold: u32,
}

impl Piece {
    const EMPTY: Piece = Piece {
        from: Key::REST,
        to: Key::REST,
        n: 0,
        hold: 0,
    };

    fn blend(from: Key, to: Key, n: u32, hold: u32) -> Piece {
        Piece { from, to, n, hold }
    }
}
