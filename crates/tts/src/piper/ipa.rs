//! eSpeak's IPA: the text's clauses, eSpeak's phoneme groups, and the phones they read as.

use xsheet_core::phoneset::{self, Mapped};
use xsheet_core::{Alphabet, Phone};

/// What one phoneme-id symbol stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Owner {
    /// `^`, `$`, and the clauses' punctuation: silence.
    Silence,
    /// A space between words.
    Space,
    /// Character `.1` of eSpeak's phoneme group `.0` in the sentence.
    Group(usize, usize),
}

/// A clause of the text: its words (indices into the text's words) and its closing mark.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Clause {
    pub(super) words: std::ops::Range<usize>,
    pub(super) mark: Option<char>,
    pub(super) ends_sentence: bool,
}

/// The clause mark a word ends with, if any (closing quotes and brackets looked through).
fn clause_mark(word: &str) -> Option<char> {
    let core = word.trim_end_matches(['"', '\'', '”', '’', ')', ']', '}', '»']);
    let tail: String = core
        .chars()
        .rev()
        .take_while(|c| ".?!,:;…".contains(*c))
        .collect();
    if tail.is_empty() {
        return None;
    }
    ['?', '!', '.', ';', ':', ',']
        .into_iter()
        .find(|m| tail.contains(*m))
        .or(Some('.'))
}

/// The text's words cut into clauses at their punctuation, as eSpeak cuts them.
pub(super) fn clauses(words: &[&str]) -> Vec<Clause> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, w) in words.iter().enumerate() {
        let mark = clause_mark(w);
        if mark.is_some() || i + 1 == words.len() {
            out.push(Clause {
                words: start..i + 1,
                mark,
                ends_sentence: mark.is_none_or(|m| matches!(m, '.' | '?' | '!')),
            });
            start = i + 1;
        }
    }
    out
}

/// eSpeak's `--ipa=1` output as words of phoneme groups (language switches `(fr)` dropped, as
/// Piper drops them).
pub(super) fn ipa_words(output: &str) -> Vec<Vec<String>> {
    let mut clean = String::with_capacity(output.len());
    let mut in_flag = false;
    for c in output.chars() {
        match c {
            '(' => in_flag = true,
            ')' if in_flag => in_flag = false,
            _ if in_flag => {}
            c => clean.push(c),
        }
    }
    clean
        .split_whitespace()
        .map(|w| {
            w.split('_')
                .filter(|g| !g.is_empty())
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .filter(|w| !w.is_empty())
        .collect()
}

/// Marks that name no phone of their own: stress, length, tie.
fn is_mark(c: char) -> bool {
    matches!(
        c,
        'ˈ' | 'ˌ' | 'ː' | 'ˑ' | '\u{361}' | '\u{35c}' | '\u{329}' | '\u{32f}'
    )
}

/// A phoneme group cut into pieces the IPA table reads: the whole group when it has a row,
/// else the fewest pieces that each have one (marks ride with a neighbour). Each piece is
/// `(first char, end char, label)`. `None` when no cut reads.
pub(super) fn pieces(group: &[char]) -> Option<Vec<(usize, usize, String)>> {
    let n = group.len();
    let reads = |s: &[char]| {
        let label: String = s.iter().collect();
        (phoneset::lookup(Alphabet::Ipa, &label).is_some()
            || (!s.is_empty() && s.iter().all(|&c| is_mark(c))))
        .then_some(label)
    };
    // best[i]: the fewest pieces reading group[i..], and where the first ends.
    let mut best: Vec<Option<(usize, usize)>> = vec![None; n + 1];
    best[n] = Some((0, n));
    for i in (0..n).rev() {
        for j in (i + 1..=n.min(i + 6)).rev() {
            if let (Some(_), Some((count, _))) = (reads(&group[i..j]), best[j]) {
                if best[i].is_none_or(|(c, _)| count + 1 < c) {
                    best[i] = Some((count + 1, j));
                }
            }
        }
    }
    best[0]?;
    let mut out: Vec<(usize, usize, String)> = Vec::new();
    let mut i = 0;
    while i < n {
        let (_, j) = best[i]?;
        let label: String = group[i..j].iter().collect();
        // A piece of marks only joins the piece before it (or after it, at the start).
        if group[i..j].iter().all(|&c| is_mark(c)) {
            if let Some(last) = out.last_mut() {
                last.1 = j;
                last.2.push_str(&label);
                i = j;
                continue;
            }
        }
        if let Some(first) = out.last().filter(|p| p.2.chars().all(is_mark)) {
            let start = first.0;
            let mut joined = first.2.clone();
            joined.push_str(&label);
            out.pop();
            out.push((start, j, joined));
        } else {
            out.push((i, j, label));
        }
        i = j;
    }
    Some(out)
}

/// The phones of one group (for matching words; its timing comes from [`pieces`]).
pub(super) fn group_phones(group: &str) -> Vec<Phone> {
    let chars: Vec<char> = group.chars().collect();
    let mut phones = Vec::new();
    for (_, _, label) in pieces(&chars).unwrap_or_default() {
        if let Some(Mapped::Phones(ps)) = phoneset::lookup(Alphabet::Ipa, &label) {
            phones.extend(ps.iter().copied().filter(|&p| p != Phone::Pau));
        }
    }
    phones
}

/// Which of `b`'s labels each of `a`'s items goes with: the two phone strings aligned by edit
/// distance (a match costs nothing, a substitution, insertion or deletion one); an item of `a`
/// that aligns with nothing takes the label before it (or, at the start, after it).
pub(super) fn align_labels(a: &[Phone], b: &[(Phone, usize)]) -> Vec<Option<usize>> {
    let (n, m) = (a.len(), b.len());
    if m == 0 {
        return vec![None; n];
    }
    let mut cost = vec![vec![0u32; m + 1]; n + 1];
    for (i, row) in cost.iter_mut().enumerate() {
        row[0] = i as u32;
    }
    for (j, cell) in cost[0].iter_mut().enumerate() {
        *cell = j as u32;
    }
    for i in 1..=n {
        for j in 1..=m {
            let sub = cost[i - 1][j - 1] + u32::from(a[i - 1] != b[j - 1].0);
            cost[i][j] = sub.min(cost[i - 1][j] + 1).min(cost[i][j - 1] + 1);
        }
    }
    let mut out = vec![None; n];
    let (mut i, mut j) = (n, m);
    while i > 0 && j > 0 {
        let sub = cost[i - 1][j - 1] + u32::from(a[i - 1] != b[j - 1].0);
        if cost[i][j] == sub {
            out[i - 1] = Some(b[j - 1].1);
            i -= 1;
            j -= 1;
        } else if cost[i][j] == cost[i - 1][j] + 1 {
            i -= 1;
        } else {
            j -= 1;
        }
    }
    let mut last = None;
    for o in out.iter_mut() {
        match o {
            Some(w) => last = Some(*w),
            None => *o = last,
        }
    }
    let mut next = None;
    for o in out.iter_mut().rev() {
        match o {
            Some(w) => next = Some(*w),
            None => *o = next,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clauses_end_at_their_punctuation() {
        let words = ["Hello,", "world.", "How", "are", "you?\"", "Fine"];
        let c = clauses(&words);
        let shape: Vec<_> = c
            .iter()
            .map(|c| (c.words.clone(), c.mark, c.ends_sentence))
            .collect();
        assert_eq!(
            shape,
            vec![
                (0..1, Some(','), false),
                (1..2, Some('.'), true),
                (2..5, Some('?'), true),
                (5..6, None, true),
            ]
        );
    }

    #[test]
    fn espeak_groups_are_read_per_phoneme() {
        // `espeak-ng -q --ipa=1 -v en-us "Hide the apple"` (eSpeak NG 1.51), pause marks and all.
        let words = ipa_words("h_ˈaɪ_d ð_ɪ_ ˈæ_p_əl\n aɪ__ l_ˈʌ_v__ (fr)b_o(en)\n");
        assert_eq!(
            words,
            vec![
                vec!["h", "ˈaɪ", "d"],
                vec!["ð", "ɪ"],
                vec!["ˈæ", "p", "əl"],
                vec!["aɪ"],
                vec!["l", "ˈʌ", "v"],
                vec!["b", "o"],
            ]
        );
    }

    #[test]
    fn groups_without_a_row_split_into_pieces_that_have_one() {
        let chars = |s: &str| s.chars().collect::<Vec<_>>();
        assert_eq!(pieces(&chars("ˈaɪ")), Some(vec![(0, 3, "ˈaɪ".to_string())]));
        assert_eq!(
            pieces(&chars("əl")),
            Some(vec![(0, 1, "ə".to_string()), (1, 2, "l".to_string())])
        );
        assert_eq!(group_phones("oːɹ"), vec![Phone::Ao, Phone::R]);
        assert_eq!(group_phones("ˈuː"), vec![Phone::Uw]);
    }

    #[test]
    fn merged_words_are_parted_by_their_phones() {
        use Phone::*;
        // "with the" as eSpeak says it in a sentence (`wɪððə`), against each word alone.
        let sentence = [W, Ih, Dh, Dh, Ax];
        let alone = [(W, 0), (Ih, 0), (Dh, 0), (Dh, 1), (Ax, 1)];
        assert_eq!(
            align_labels(&sentence, &alone),
            vec![Some(0), Some(0), Some(0), Some(1), Some(1)]
        );
        // "42" is two of eSpeak's words; "cats" one.
        let sentence = [F, Ao, R, D, Iy, T, Uw, K, Ae, T, S];
        let alone = [
            (F, 0),
            (Ao, 0),
            (R, 0),
            (T, 0),
            (Iy, 0),
            (T, 0),
            (Uw, 0),
            (K, 1),
            (Ae, 1),
            (T, 1),
            (S, 1),
        ];
        let got = align_labels(&sentence, &alone);
        assert_eq!(got[..7], [Some(0); 7]);
        assert_eq!(got[7..], [Some(1); 4]);
    }
}
