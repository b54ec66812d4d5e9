//! The three metrics, each a pure function of (reference cuts, hypothesis cuts).
//!
//! All three read a cut list the same way, as a **timeline** from time 0 ([`timeline`]):
//!
//! - time not covered by any cut is silence (`pau`): before the first cut, in a gap longer than
//!   [`MAX_JOINED_GAP`] (1 ms, as the rule engine reads gaps), and after the last cut;
//! - a gap of 1 ms or less is closed by the phone before it (it ends where the next one starts);
//! - a cut that starts before the one before it ends is clipped to start there, and cuts left with
//!   no duration (at most [`TIME_EPSILON`]) are dropped;
//! - neighbouring segments with the same label merge into one.
//!
//! The cuts are expected in time order (as [`xsheet_core::Cuts::validate`] checks); unsorted input
//! gives meaningless numbers, never a panic.
//!
//! | metric | function | unit |
//! |---|---|---|
//! | phone error rate, 39 phones, silence removed | [`phone_errors`] | phones |
//! | boundary accuracy within 20 ms and 50 ms | [`boundary_matches`] | boundaries |
//! | keyframe accuracy on 10 ms frames | [`keyframe_accuracy`] | frames |
//!
//! Each returns counts, not a ratio, so that a corpus's figure is its summed errors over its summed
//! reference size, never a mean of per-utterance ratios.

use serde::Serialize;
use xsheet_core::{Key, KeyMap, Phone, PhoneCut, TIME_EPSILON};

/// A gap between cuts up to this long (seconds) is closed by the phone before it; a longer one is
/// silence. The rule engine's `MAX_JOINED_GAP`, restated so that this crate needs no rule engine.
pub const MAX_JOINED_GAP: f64 = 0.001;

/// The boundary tolerances, in seconds: 20 ms and 50 ms.
pub const BOUNDARY_TOLERANCES: [f64; 2] = [0.020, 0.050];

/// Slack added to a tolerance so that a difference of exactly 20 ms, computed in floating point
/// from times that were written in seconds, still counts as within 20 ms (one nanosecond).
const TOLERANCE_SLACK: f64 = 1e-9;

/// The keyframe metric's frame length: 10 ms.
pub const FRAME_SECONDS: f64 = 0.010;

/// How phones are folded before the phone error rate is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Folding {
    /// The default: CMUdict's 39 phones. Our set is those 39 plus `ax` and `pau`, so the fold is
    /// Lee & Hon's `ax` → `ah`; `pau` is removed. TIMIT's own extra labels were already folded by
    /// the TIMIT reader (METHOD.md 2: closures join their stop, `dx` → `d`, `ix` → `ih`, `ux` →
    /// `uw`, `axr` → `er`, `el` → `l`, `em` → `m`, `en`/`nx` → `n`, `eng` → `ng`, `hv` → `hh`,
    /// `ax-h` → `ax`, `epi`/`h#` → `pau`, `q` → the vowel beside it, else `pau`).
    #[default]
    Cmu39,
    /// Lee & Hon's folding in full on top of [`Folding::Cmu39`]: also `ao` → `aa` and `zh` → `sh`
    /// (37 phones here, since our reader has already folded `dx` into `d` and silence is removed).
    /// Closer to the figures TIMIT papers report; offered for comparison.
    LeeHon,
}

impl Folding {
    /// The scored phone a phone folds to, or `None` for silence (removed before alignment).
    pub fn fold(self, phone: Phone) -> Option<Phone> {
        match (self, phone) {
            (_, Phone::Pau) => None,
            (_, Phone::Ax) => Some(Phone::Ah),
            (Folding::LeeHon, Phone::Ao) => Some(Phone::Aa),
            (Folding::LeeHon, Phone::Zh) => Some(Phone::Sh),
            (_, p) => Some(p),
        }
    }

    /// The label a phone takes on the boundary timeline: its fold, with silence kept as `pau`.
    fn label(self, phone: Phone) -> Phone {
        self.fold(phone).unwrap_or(Phone::Pau)
    }
}

/// Edit counts of a hypothesis phone sequence against a reference: the phone error rate is
/// `(substitutions + deletions + insertions) / reference`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PhoneErrors {
    /// Reference phones replaced by another phone (S).
    pub substitutions: u64,
    /// Reference phones with nothing aligned to them (D).
    pub deletions: u64,
    /// Hypothesis phones with nothing aligned to them (I).
    pub insertions: u64,
    /// Reference phones scored (N): after folding, silence removed.
    pub reference: u64,
    /// Hypothesis phones scored, likewise.
    pub hypothesis: u64,
}

impl PhoneErrors {
    /// S + D + I.
    pub fn errors(&self) -> u64 {
        self.substitutions + self.deletions + self.insertions
    }

    /// (S + D + I) / N, or `None` when the reference has no phones.
    pub fn rate(&self) -> Option<f64> {
        ratio(self.errors(), self.reference)
    }

    /// Adds another utterance's counts.
    pub fn add(&mut self, other: &PhoneErrors) {
        self.substitutions += other.substitutions;
        self.deletions += other.deletions;
        self.insertions += other.insertions;
        self.reference += other.reference;
        self.hypothesis += other.hypothesis;
    }
}

/// `num / den`, or `None` when `den` is 0.
pub(crate) fn ratio(num: u64, den: u64) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

/// The phone sequence that the phone error rate scores: each cut's phone folded, silence removed.
/// Adjacent identical phones are kept (two `n`s across a word boundary are two phones).
pub fn scored_phones(cuts: &[PhoneCut], folding: Folding) -> Vec<Phone> {
    cuts.iter().filter_map(|c| folding.fold(c.phone)).collect()
}

/// The phone error rate's counts, with the default 39-phone folding ([`Folding::Cmu39`]).
///
/// Both sequences are folded ([`scored_phones`]: `ax` → `ah`, silence removed from both), then
/// aligned by Levenshtein distance ([`align`]). Times are ignored.
pub fn phone_errors(reference: &[PhoneCut], hypothesis: &[PhoneCut]) -> PhoneErrors {
    phone_errors_with(reference, hypothesis, Folding::Cmu39)
}

/// [`phone_errors`] with a chosen folding.
pub fn phone_errors_with(
    reference: &[PhoneCut],
    hypothesis: &[PhoneCut],
    folding: Folding,
) -> PhoneErrors {
    align(
        &scored_phones(reference, folding),
        &scored_phones(hypothesis, folding),
    )
}

/// Levenshtein alignment of two phone sequences: the alignment with the fewest substitutions +
/// deletions + insertions (each costs 1, a match 0).
///
/// Where several alignments have that fewest number of errors, the one with the fewest
/// substitutions is taken (so `a b` against `b c` is one deletion and one insertion, not two
/// substitutions), as HTK's HResults and NIST's sclite do with their weights. Since D − I is always
/// N − M, that choice fixes S, D and I.
pub fn align(reference: &[Phone], hypothesis: &[Phone]) -> PhoneErrors {
    // One DP cell: (errors, substitutions, deletions, insertions), compared on the first two.
    #[derive(Clone, Copy)]
    struct Cell {
        errors: u64,
        subs: u64,
        dels: u64,
        ins: u64,
    }
    let better = |a: Cell, b: Cell| (a.errors, a.subs) < (b.errors, b.subs);
    let mut prev: Vec<Cell> = (0..=hypothesis.len() as u64)
        .map(|j| Cell {
            errors: j,
            subs: 0,
            dels: 0,
            ins: j,
        })
        .collect();
    let mut cur = prev.clone();
    for (i, &r) in reference.iter().enumerate() {
        let i = i as u64 + 1;
        cur[0] = Cell {
            errors: i,
            subs: 0,
            dels: i,
            ins: 0,
        };
        for (j, &h) in hypothesis.iter().enumerate() {
            let d = prev[j];
            let mut best = if r == h {
                d
            } else {
                Cell {
                    errors: d.errors + 1,
                    subs: d.subs + 1,
                    ..d
                }
            };
            let up = prev[j + 1];
            let del = Cell {
                errors: up.errors + 1,
                dels: up.dels + 1,
                ..up
            };
            if better(del, best) {
                best = del;
            }
            let left = cur[j];
            let ins = Cell {
                errors: left.errors + 1,
                ins: left.ins + 1,
                ..left
            };
            if better(ins, best) {
                best = ins;
            }
            cur[j + 1] = best;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let last = prev[hypothesis.len()];
    PhoneErrors {
        substitutions: last.subs,
        deletions: last.dels,
        insertions: last.ins,
        reference: reference.len() as u64,
        hypothesis: hypothesis.len() as u64,
    }
}

/// One stretch of a [`timeline`]: a label over `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// The label (`pau` for silence).
    pub phone: Phone,
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
}

/// A cut list read as a timeline from time 0, each cut's phone relabelled by `label`: silence
/// filled in before the first cut and in gaps longer than [`MAX_JOINED_GAP`], shorter gaps closed
/// by the phone before, overlaps clipped, empty segments dropped, neighbours with the same label
/// merged. The result is contiguous from 0 to the end of the last cut (it is empty when there are
/// no cuts of any duration); after that end, the timeline is silence.
pub fn timeline(cuts: &[PhoneCut], label: impl Fn(Phone) -> Phone) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::with_capacity(cuts.len() + 2);
    let mut cursor = 0.0f64;
    let push = |out: &mut Vec<Segment>, phone: Phone, start: f64, end: f64| match out.last_mut() {
        Some(last) if last.phone == phone => last.end = end,
        _ => out.push(Segment { phone, start, end }),
    };
    for cut in cuts {
        if !(cut.start.is_finite() && cut.end.is_finite()) {
            continue;
        }
        let mut start = cut.start.max(cursor);
        if cut.end - start <= TIME_EPSILON {
            continue;
        }
        if start - cursor > MAX_JOINED_GAP {
            push(&mut out, Phone::Pau, cursor, start);
        } else if let Some(last) = out.last_mut() {
            last.end = start;
        } else {
            start = 0.0;
        }
        push(&mut out, label(cut.phone), start, cut.end);
        cursor = cut.end;
    }
    out
}

/// The boundaries of a cut list on the boundary timeline: phones folded as `folding` does
/// (silence kept as `pau`), then read as a [`timeline`]; the boundaries are the starts of its
/// second and later segments, plus its end when the last segment is not silence (speech turning
/// into the silence after the last cut). So a boundary is every change of folded label, including
/// speech↔silence; adjacent identical phones and adjacent pauses merge and have none between them.
/// Sorted, ascending.
pub fn boundaries(cuts: &[PhoneCut], folding: Folding) -> Vec<f64> {
    let line = timeline(cuts, |p| folding.label(p));
    let mut out: Vec<f64> = line.iter().skip(1).map(|s| s.start).collect();
    if let Some(last) = line.last() {
        if last.phone != Phone::Pau {
            out.push(last.end);
        }
    }
    out
}

/// The largest one-to-one matching of two sorted lists of times in which every matched pair is at
/// most `tolerance` apart; returns the number of pairs.
///
/// Two pointers walk the lists in time order: a hypothesis time more than `tolerance` before the
/// current reference time can match no later reference time either, and is skipped; a reference
/// time more than `tolerance` before the current hypothesis time is skipped likewise; otherwise
/// the two are matched. This is optimal (an exchange argument: some maximum matching pairs the
/// earliest reference time with the earliest hypothesis time it can pair with), unlike matching
/// each boundary to its nearest. Both lists must be sorted ascending.
pub fn match_times(reference: &[f64], hypothesis: &[f64], tolerance: f64) -> u64 {
    let tol = tolerance + TOLERANCE_SLACK;
    let (mut i, mut j, mut matched) = (0, 0, 0u64);
    while i < reference.len() && j < hypothesis.len() {
        let (r, h) = (reference[i], hypothesis[j]);
        if h < r - tol {
            j += 1;
        } else if h > r + tol {
            i += 1;
        } else {
            matched += 1;
            i += 1;
            j += 1;
        }
    }
    matched
}

/// Boundary counts: how many reference boundaries a hypothesis matched one-to-one within each
/// tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct BoundaryCounts {
    /// Reference boundaries.
    pub reference: u64,
    /// Hypothesis boundaries.
    pub hypothesis: u64,
    /// Reference boundaries matched within 20 ms.
    pub within_20ms: u64,
    /// Reference boundaries matched within 50 ms.
    pub within_50ms: u64,
}

impl BoundaryCounts {
    /// The share of reference boundaries matched within 20 ms, or `None` with no boundaries.
    pub fn accuracy_20ms(&self) -> Option<f64> {
        ratio(self.within_20ms, self.reference)
    }

    /// The share of reference boundaries matched within 50 ms, or `None` with no boundaries.
    pub fn accuracy_50ms(&self) -> Option<f64> {
        ratio(self.within_50ms, self.reference)
    }

    /// Adds another utterance's counts.
    pub fn add(&mut self, other: &BoundaryCounts) {
        self.reference += other.reference;
        self.hypothesis += other.hypothesis;
        self.within_20ms += other.within_20ms;
        self.within_50ms += other.within_50ms;
    }
}

/// Boundary accuracy: "the share of true phone boundaries matched one-to-one within 20 ms and
/// within 50 ms".
///
/// The boundaries of each side are those of [`boundaries`] with the default folding
/// ([`Folding::Cmu39`], so `ax`|`ah` is no boundary): every change of folded label on the
/// timeline, speech↔silence included, identical neighbours and neighbouring pauses merged. They
/// are matched one-to-one by [`match_times`] (the maximum matching), once per tolerance.
pub fn boundary_matches(reference: &[PhoneCut], hypothesis: &[PhoneCut]) -> BoundaryCounts {
    let r = boundaries(reference, Folding::Cmu39);
    let h = boundaries(hypothesis, Folding::Cmu39);
    let [t20, t50] = BOUNDARY_TOLERANCES;
    BoundaryCounts {
        reference: r.len() as u64,
        hypothesis: h.len() as u64,
        within_20ms: match_times(&r, &h, t20),
        within_50ms: match_times(&r, &h, t50),
    }
}

/// The keyframe a phone is scored as: its first key, with d, l and v in their at-start form
/// (`KeySpec::first(true)`); so a diphthong counts as its first key and `pau` as keyframe 1.
pub fn frame_class(keymap: &KeyMap, phone: Phone) -> Key {
    keymap.spec(phone).first(true)
}

/// Frame counts of the keyframe metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct KeyframeCounts {
    /// 10 ms frames scored.
    pub frames: u64,
    /// Frames whose hypothesis class equals the reference class.
    pub matched: u64,
    /// Frames whose reference class is keyframe 1 (rest: silence): what an all-silence hypothesis
    /// would match.
    pub reference_rest: u64,
    /// `confusion[r - 1][h - 1]`: frames of reference keyframe `r` shown as keyframe `h`.
    pub confusion: [[u64; 8]; 8],
}

impl KeyframeCounts {
    /// The share of frames matched, or `None` with no frames.
    pub fn accuracy(&self) -> Option<f64> {
        ratio(self.matched, self.frames)
    }

    /// The share of rest frames in the reference: the accuracy of the all-silence hypothesis.
    pub fn rest_share(&self) -> Option<f64> {
        ratio(self.reference_rest, self.frames)
    }

    /// Adds another utterance's counts.
    pub fn add(&mut self, other: &KeyframeCounts) {
        self.frames += other.frames;
        self.matched += other.matched;
        self.reference_rest += other.reference_rest;
        for (row, other_row) in self.confusion.iter_mut().zip(&other.confusion) {
            for (cell, o) in row.iter_mut().zip(other_row) {
                *cell += o;
            }
        }
    }
}

/// Walks a timeline in time order, answering "which class covers time t" for rising `t`.
struct Cursor<'a> {
    line: &'a [Segment],
    next: usize,
}

impl Cursor<'_> {
    fn class_at(&mut self, t: f64, keymap: &KeyMap) -> Key {
        while self.next < self.line.len() && self.line[self.next].end <= t {
            self.next += 1;
        }
        match self.line.get(self.next) {
            Some(s) if s.start <= t => frame_class(keymap, s.phone),
            _ => Key::REST,
        }
    }
}

/// The number of 10 ms frames whose centres lie in `[0, end)`.
fn frame_count(end: f64) -> u64 {
    if end.is_finite() && end > 0.0 {
        // Centre of frame k is (k + 0.5) × 10 ms; it must be below `end`.
        (end / FRAME_SECONDS - 0.5).ceil().max(0.0) as u64
    } else {
        0
    }
}

/// Keyframe accuracy on 10 ms frames.
///
/// Frame `k` covers `[k × 10 ms, (k + 1) × 10 ms)` and is classed by the phone covering its
/// centre, `(k + 0.5) × 10 ms`, on the [`timeline`] of the cuts (phones unfolded: `ax` and `ah`
/// take different keys). The class is [`frame_class`]: the METHOD.md section 3 key of the phone
/// from `keymap`, a diphthong's first key, d/l/v at their at-start form, keyframe 1 for `pau` and
/// for time that no cut covers. The frames scored are those whose centres lie between 0 and the
/// end of the last reference cut. Accuracy is `matched / frames`.
pub fn keyframe_accuracy(
    reference: &[PhoneCut],
    hypothesis: &[PhoneCut],
    keymap: &KeyMap,
) -> KeyframeCounts {
    let end = reference
        .iter()
        .map(|c| c.end)
        .filter(|e| e.is_finite())
        .fold(0.0f64, f64::max);
    let r_line = timeline(reference, |p| p);
    let h_line = timeline(hypothesis, |p| p);
    let mut r = Cursor {
        line: &r_line,
        next: 0,
    };
    let mut h = Cursor {
        line: &h_line,
        next: 0,
    };
    let mut counts = KeyframeCounts::default();
    for k in 0..frame_count(end) {
        let t = (k as f64 + 0.5) * FRAME_SECONDS;
        let (rk, hk) = (r.class_at(t, keymap), h.class_at(t, keymap));
        counts.frames += 1;
        counts.matched += u64::from(rk == hk);
        counts.reference_rest += u64::from(rk == Key::REST);
        counts.confusion[usize::from(rk.get() - 1)][usize::from(hk.get() - 1)] += 1;
    }
    counts
}

/// The floor hypothesis: one `pau` over the whole reference span. Its keyframe accuracy is the
/// share of rest frames in the reference ([`KeyframeCounts::rest_share`]).
pub fn all_pause(reference: &[PhoneCut]) -> Vec<PhoneCut> {
    let end = reference
        .iter()
        .map(|c| c.end)
        .filter(|e| e.is_finite())
        .fold(0.0f64, f64::max);
    if end > 0.0 {
        vec![PhoneCut::new(Phone::Pau, 0.0, end)]
    } else {
        Vec::new()
    }
}

/// A perturbed copy of a cut list for sanity checks: every boundary between cuts moved by `shift`
/// seconds (later when positive), the first start and the last end kept, every time clamped to lie
/// between them so that the list stays in order.
pub fn shift_boundaries(cuts: &[PhoneCut], shift: f64) -> Vec<PhoneCut> {
    let (Some(first), Some(last)) = (cuts.first(), cuts.last()) else {
        return Vec::new();
    };
    let (lo, hi) = (first.start, last.end.max(first.start));
    let n = cuts.len();
    cuts.iter()
        .enumerate()
        .map(|(i, c)| {
            let start = if i == 0 {
                c.start
            } else {
                (c.start + shift).clamp(lo, hi)
            };
            let end = if i + 1 == n {
                c.end
            } else {
                (c.end + shift).clamp(lo, hi)
            };
            PhoneCut::new(c.phone, start, end)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use Phone::*;

    /// Cuts from `(phone, start, end)`, times in milliseconds.
    fn cuts(spec: &[(Phone, u32, u32)]) -> Vec<PhoneCut> {
        spec.iter()
            .map(|&(p, s, e)| PhoneCut::new(p, f64::from(s) / 1000.0, f64::from(e) / 1000.0))
            .collect()
    }

    /// Back-to-back cuts from phones and durations in milliseconds, starting at 0.
    fn chain(spec: &[(Phone, u32)]) -> Vec<PhoneCut> {
        let mut t = 0;
        spec.iter()
            .map(|&(p, d)| {
                let c = PhoneCut::new(p, f64::from(t) / 1000.0, f64::from(t + d) / 1000.0);
                t += d;
                c
            })
            .collect()
    }

    #[test]
    fn per_of_abc_against_axcd_is_two_thirds() {
        // "a b c" vs "a x c d": b→x substituted, d inserted: 2 errors over 3.
        let e = align(&[Aa, B, Ch], &[Aa, D, Ch, Iy]);
        assert_eq!(
            (e.substitutions, e.deletions, e.insertions, e.reference),
            (1, 0, 1, 3)
        );
        assert_eq!(e.rate(), Some(2.0 / 3.0));
    }

    #[test]
    fn per_counts_deletions_and_prefers_them_to_double_substitutions() {
        // "a b c d" vs "a d": b and c deleted.
        let e = align(&[Aa, B, Ch, D], &[Aa, D]);
        assert_eq!((e.substitutions, e.deletions, e.insertions), (0, 2, 0));
        // "a b" vs "b c": one deletion + one insertion rather than two substitutions.
        let e = align(&[Aa, B], &[B, Ch]);
        assert_eq!((e.substitutions, e.deletions, e.insertions), (0, 1, 1));
        // Empty sides.
        assert_eq!(align(&[], &[Aa, B]).insertions, 2);
        assert_eq!(align(&[Aa, B], &[]).deletions, 2);
        assert_eq!(align(&[], &[]).rate(), None);
    }

    #[test]
    fn per_folds_ax_to_ah_and_removes_silence() {
        let r = chain(&[(Pau, 100), (Ax, 50), (B, 50), (Pau, 100), (Aa, 50)]);
        let h = chain(&[(Ah, 60), (Pau, 10), (B, 100), (Aa, 50), (Pau, 300)]);
        let e = phone_errors(&r, &h);
        assert_eq!((e.errors(), e.reference, e.hypothesis), (0, 3, 3));
        // Lee & Hon's full fold also merges ao with aa and zh with sh.
        let r = chain(&[(Ao, 50), (Zh, 50)]);
        let h = chain(&[(Aa, 50), (Sh, 50)]);
        assert_eq!(phone_errors(&r, &h).errors(), 2);
        assert_eq!(phone_errors_with(&r, &h, Folding::LeeHon).errors(), 0);
    }

    #[test]
    fn boundaries_merge_identical_phones_and_pauses_and_fill_gaps() {
        // pau | ax ah (one "ah" after folding) | gap (silence) | pau (merges with the gap) | n n
        let c = cuts(&[
            (Pau, 0, 100),
            (Ax, 100, 150),
            (Ah, 150, 200),
            (Pau, 300, 400),
            (N, 400, 450),
            (N, 450, 500),
        ]);
        let b = boundaries(&c, Folding::Cmu39);
        let ms: Vec<u32> = b.iter().map(|t| (t * 1000.0).round() as u32).collect();
        // 100 pau|ah, 200 ah|silence, 400 silence|n, 500 n|trailing silence.
        assert_eq!(ms, [100, 200, 400, 500]);
        // Leading silence without a pau cut; a 0.5 ms gap is closed by the phone before.
        let c = cuts(&[(S, 50, 100)])
            .into_iter()
            .chain([PhoneCut::new(T, 0.1005, 0.2), PhoneCut::new(Pau, 0.2, 0.3)])
            .collect::<Vec<_>>();
        let b = boundaries(&c, Folding::Cmu39);
        assert_eq!(b.len(), 3);
        assert!((b[0] - 0.05).abs() < 1e-12 && (b[1] - 0.1005).abs() < 1e-12);
        assert!((b[2] - 0.2).abs() < 1e-12);
        assert!(boundaries(&[], Folding::Cmu39).is_empty());
    }

    /// The largest order-preserving matching, by dynamic programming over all pairs: an
    /// independent truth for `match_times`.
    fn dp_matching(r: &[f64], h: &[f64], tol: f64) -> u64 {
        let mut best = vec![vec![0u64; h.len() + 1]; r.len() + 1];
        for i in 1..=r.len() {
            for j in 1..=h.len() {
                let pair = u64::from((r[i - 1] - h[j - 1]).abs() <= tol + TOLERANCE_SLACK);
                best[i][j] = best[i - 1][j]
                    .max(best[i][j - 1])
                    .max(best[i - 1][j - 1] + pair);
            }
        }
        best[r.len()][h.len()]
    }

    #[test]
    fn matching_is_optimal_where_nearest_neighbour_greedy_fails() {
        // Reference boundaries at 100 and 130 ms; hypothesis at 119 and 145 ms. Matching each
        // hypothesis boundary to its nearest reference boundary pairs 119 with 130 (11 ms), leaving
        // 145 with only 100 (45 ms): one match. The optimum is 100–119 (19 ms), 130–145 (15 ms).
        let r = [0.100, 0.130];
        let h = [0.119, 0.145];
        assert_eq!(match_times(&r, &h, 0.020), 2);
        assert_eq!(dp_matching(&r, &h, 0.020), 2);
        // One-to-one: two hypothesis boundaries next to one reference boundary match once.
        assert_eq!(match_times(&[0.1], &[0.095, 0.105], 0.020), 1);
        // Exactly at the tolerance counts.
        assert_eq!(match_times(&[0.5], &[0.52], 0.020), 1);
        assert_eq!(match_times(&[0.5], &[0.5201], 0.020), 0);
    }

    #[test]
    fn matching_agrees_with_exhaustive_dp_on_many_random_lists() {
        // A small deterministic generator (xorshift), to keep the crate free of dev-dependencies.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..2000 {
            let mut list = |n: u64| {
                let mut v: Vec<f64> = (0..next() % n)
                    .map(|_| (next() % 400) as f64 / 1000.0)
                    .collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let (r, h) = (list(12), list(12));
            for tol in [0.005, 0.020, 0.050] {
                assert_eq!(
                    match_times(&r, &h, tol),
                    dp_matching(&r, &h, tol),
                    "{r:?} {h:?} {tol}"
                );
            }
        }
    }

    #[test]
    fn boundary_accuracy_counts_reference_boundaries_matched() {
        let r = chain(&[(Pau, 200), (M, 80), (Aa, 120), (Pau, 200)]);
        // Boundaries of r: 200, 280, 400. Hypothesis: 210 (10 ms off), 320 (40 ms off), and 600
        // (aa running into the silence after the last cut), which matches nothing.
        let h = chain(&[(Pau, 210), (M, 110), (Aa, 280)]);
        let b = boundary_matches(&r, &h);
        assert_eq!((b.reference, b.hypothesis), (3, 3));
        assert_eq!((b.within_20ms, b.within_50ms), (1, 2));
        assert_eq!(b.accuracy_20ms(), Some(1.0 / 3.0));
    }

    #[test]
    fn keyframes_with_a_diphthong_an_allophone_and_a_gap() {
        let map = KeyMap::default();
        // Reference, 0–100 ms: ay (8→3, counts as 8) 0–30, gap 30–50 (silence, 1), l (7/3 at
        // start: 7) 50–80, ax (6→3: 6) 80–100. Ten frames: 8 8 8 1 1 7 7 7 6 6.
        let r = cuts(&[(Ay, 0, 30), (L, 50, 80), (Ax, 80, 100)]);
        // Hypothesis: aa (8) 0–20, pau 20–40, d (2/4 at start: 2) 40–60, ah (5) 60–100, then
        // nothing. Frames: 8 8 1 1 2 2 5 5 5 5.
        let h = cuts(&[(Aa, 0, 20), (Pau, 20, 40), (D, 40, 60), (Ah, 60, 100)]);
        let k = keyframe_accuracy(&r, &h, &map);
        // Matches: frames 0, 1 (8=8) and 3 (1=1).
        assert_eq!((k.frames, k.matched, k.reference_rest), (10, 3, 2));
        assert_eq!(k.accuracy(), Some(0.3));
        assert_eq!(k.confusion[7][7], 2);
        // Reference 6 (ax) shown as 5 (ah).
        assert_eq!(k.confusion[5][4], 2);
        // v at the start is 2, like the hypothesis's b; ow counts as 3.
        let r = cuts(&[(V, 0, 20), (Ow, 20, 40)]);
        let h = cuts(&[(B, 0, 20), (R, 20, 35)]);
        let k = keyframe_accuracy(&r, &h, &map);
        // Frames: 2 2 3 3 / 2 2 3 1 (35 ms ends the hypothesis; the last frame is silence).
        assert_eq!((k.frames, k.matched), (4, 3));
    }

    #[test]
    fn frames_span_the_reference_only() {
        assert_eq!(frame_count(0.0), 0);
        assert_eq!(frame_count(0.005), 0);
        assert_eq!(frame_count(0.0051), 1);
        assert_eq!(frame_count(0.1), 10);
        assert_eq!(frame_count(3.417625), 342);
        assert_eq!(frame_count(f64::NAN), 0);
        // A hypothesis longer than the reference is not scored past the reference's end.
        let map = KeyMap::default();
        let r = cuts(&[(Aa, 0, 50)]);
        let h = cuts(&[(Aa, 0, 500)]);
        assert_eq!(keyframe_accuracy(&r, &h, &map).frames, 5);
    }

    #[test]
    fn all_pause_scores_the_share_of_rest_frames() {
        let map = KeyMap::default();
        let r = chain(&[
            (Pau, 300),
            (Hh, 50),
            (Ay, 150),
            (Pau, 100),
            (Aa, 100),
            (Pau, 300),
        ]);
        let k = keyframe_accuracy(&r, &all_pause(&r), &map);
        assert_eq!((k.frames, k.matched, k.reference_rest), (100, 70, 70));
        assert_eq!(k.accuracy(), k.rest_share());
        assert!(all_pause(&[]).is_empty());
    }

    #[test]
    fn shifted_boundaries_hit_the_tolerances_they_should() {
        // Segments of 100 ms or more, so that a 30 ms shift lands no nearer than 70 ms to any
        // other boundary.
        let r = chain(&[
            (Pau, 200),
            (S, 100),
            (Iy, 150),
            (Pau, 120),
            (K, 100),
            (Aa, 200),
            (T, 100),
            (Pau, 300),
        ]);
        for (shift, w20, w50) in [(0.015, 1.0, 1.0), (0.030, 0.0, 1.0), (-0.030, 0.0, 1.0)] {
            let h = shift_boundaries(&r, shift);
            let b = boundary_matches(&r, &h);
            assert_eq!(b.reference, 7);
            assert_eq!(b.accuracy_20ms(), Some(w20), "shift {shift}");
            assert_eq!(b.accuracy_50ms(), Some(w50), "shift {shift}");
            assert_eq!(phone_errors(&r, &h).errors(), 0);
        }
    }
}
