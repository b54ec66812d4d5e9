//! Golden tests from the thesis's own numbers (METHOD.md; thesis Tables 5.1, 5.2, 6.1 and
//! sections 6-7).

use xsheet_core::{Cuts, Emotion, EmotionScope, Eyes, Frame, Key, Keys, Phone, PhoneCut, WordCut};
use xsheet_rules::{animate, Config, Rounding, Rules};

fn phone(name: &str) -> Phone {
    Phone::from_arpabet(name).unwrap_or_else(|| panic!("not a phone: {name}"))
}

/// Cuts from the thesis's end-time-only form: `(end, label)` pairs, starts chained from 0.
fn chain(pairs: &[(f64, &str)]) -> Vec<PhoneCut> {
    let mut start = 0.0;
    pairs
        .iter()
        .map(|&(end, label)| {
            let cut = PhoneCut::new(phone(label), start, end);
            start = end;
            cut
        })
        .collect()
}

fn words(pairs: &[(f64, &str)], first_start: f64) -> Vec<WordCut> {
    let mut start = first_start;
    pairs
        .iter()
        .map(|&(end, w)| {
            let cut = WordCut::new(w, start, end);
            start = end;
            cut
        })
        .collect()
}

/// Section 5.1's cuts for "Would you like to see a movie with me" (the OCR's `1` is `l`, `av` is
/// `ay`).
fn movie() -> Cuts {
    let phones = chain(&[
        (0.2200, "pau"),
        (0.2771, "w"),
        (0.3367, "uh"),
        (0.3893, "d"),
        (0.4396, "y"),
        (0.5658, "uw"),
        (0.6372, "l"),
        (0.7608, "ay"),
        (0.8181, "k"),
        (0.8963, "t"),
        (0.9473, "ax"),
        (1.0875, "s"),
        (1.2219, "iy"),
        (1.2590, "ax"),
        (1.3473, "m"),
        (1.4645, "uw"),
        (1.5144, "v"),
        (1.5993, "iy"),
        (1.6576, "w"),
        (1.7010, "ax"),
        (1.7339, "dh"),
        (1.8064, "m"),
        (2.0172, "iy"),
        (2.4660, "pau"),
    ]);
    // The word file gives end times only; the first word starts after the pause.
    let words = words(
        &[
            (0.3893, "Would"),
            (0.5658, "you"),
            (0.8181, "like"),
            (0.9473, "to"),
            (1.2219, "see"),
            (1.2590, "a"),
            (1.5993, "movie"),
            (1.7339, "with"),
            (2.0172, "me"),
        ],
        0.22,
    );
    Cuts {
        phones,
        words,
        ..Cuts::default()
    }
}

fn config(rounding: Rounding, rules: Rules) -> Config {
    Config {
        rounding,
        rules,
        ..Config::default()
    }
}

fn key(n: u8) -> Key {
    Key::new(n).unwrap_or_else(|| panic!("key {n}"))
}

/// Table 5.1, row by row: (phone, frames, keyframe); `1` stands for "Blink" (pau). The one known
/// exception: the final pau is 13 frames (0.4488 s × 30 = 13.46), not the table's 14.
const TABLE_5_1: [(&str, u32, u8); 24] = [
    ("pau", 7, 1),
    ("w", 2, 3),
    ("uh", 2, 3),
    ("d", 2, 4),
    ("y", 2, 3),
    ("uw", 4, 6),
    ("l", 2, 7),
    ("ay", 4, 8),
    ("k", 2, 4),
    ("t", 2, 2),
    ("ax", 2, 6),
    ("s", 4, 4),
    ("iy", 4, 4),
    ("ax", 1, 6),
    ("m", 3, 2),
    ("uw", 4, 6),
    ("v", 1, 4),
    ("iy", 3, 4),
    ("w", 2, 3),
    ("ax", 1, 6),
    ("dh", 1, 7),
    ("m", 2, 2),
    ("iy", 6, 4),
    ("pau", 13, 1),
];

#[test]
fn table_5_1_in_thesis_rounding() {
    for rules in [Rules::simple(), Rules::all()] {
        let anim = animate(&movie(), &config(Rounding::Thesis, rules)).expect("animates");
        assert_eq!(anim.phones.len(), TABLE_5_1.len());
        for (row, (p, (name, frames, k))) in anim.phones.iter().zip(TABLE_5_1).enumerate() {
            assert_eq!(p.phone.name(), name, "row {row}");
            assert_eq!(p.sheet_frames, frames, "row {row} ({name}) frames");
            assert_eq!(p.keys.first(), key(k), "row {row} ({name}) keyframe");
        }
        let total: u32 = anim.phones.iter().map(|p| p.sheet_frames).sum();
        assert_eq!(
            total, 76,
            "77 in the table, less the final pau's extra frame"
        );
        assert_eq!(anim.frames.len(), 76);
    }
    // Simple rules show one key per phone, exactly the table's column.
    let anim = animate(&movie(), &config(Rounding::Thesis, Rules::simple())).expect("animates");
    assert!(anim.phones.iter().all(|p| matches!(p.keys, Keys::One(_))));
}

#[test]
fn cumulative_rounding_gives_74_frames() {
    let anim = animate(&movie(), &Config::default()).expect("animates");
    assert_eq!(anim.frames.len(), 74, "round(2.466 × 30)");
    // Boundaries sit at round(end × fps) unless a rule moved them; the X-sheet frames add up.
    let total: u32 = anim.phones.iter().map(|p| p.sheet_frames).sum();
    assert_eq!(total, 74);
    // Table 5.2: the first and last words take the pauses next to them.
    let first = anim.word_records[0];
    assert_eq!((first.first_frame, first.frames), (0, 12));
    let last = anim.word_records[8];
    assert_eq!(last.first_frame + last.frames, 74);
    assert_eq!(last.frames, 74 - 52);
}

#[test]
fn the_first_pause_blinks() {
    let anim = animate(&movie(), &Config::default()).expect("animates");
    let eyes: Vec<Eyes> = anim.frames.iter().take(5).map(|f| f.eyes).collect();
    assert_eq!(
        eyes,
        [Eyes::Half, Eyes::Blink, Eyes::Blink, Eyes::Half, Eyes::Open]
    );
    let simple = animate(&movie(), &config(Rounding::Cumulative, Rules::simple())).expect("ok");
    assert!(simple.frames.iter().all(|f| f.eyes == Eyes::Open));
}

/// Cuts from `(phone, frames)` at 30 fps, so that every phone gets exactly its frames.
fn by_frames(rows: &[(&str, u32)]) -> Vec<PhoneCut> {
    let mut f = 0u32;
    rows.iter()
        .map(|&(name, n)| {
            let cut = PhoneCut::new(phone(name), f64::from(f) / 30.0, f64::from(f + n) / 30.0);
            f += n;
            cut
        })
        .collect()
}

fn frames_of(anim: &xsheet_core::Animation, phone_index: u32) -> Vec<Frame> {
    anim.frames
        .iter()
        .filter(|f| f.phone_index == phone_index)
        .copied()
        .collect()
}

fn triples(frames: &[Frame]) -> Vec<(u8, u8, u8)> {
    frames
        .iter()
        .map(|f| (f.from.get(), f.to.get(), f.offset))
        .collect()
}

#[test]
fn i_love_you_table_6_1() {
    let phones = by_frames(&[
        ("ay", 4),
        ("l", 3),
        ("ah", 5),
        ("v", 2),
        ("y", 2),
        ("uw", 6),
    ]);
    let t = |f: u32| f64::from(f) / 30.0;
    let with_words = Cuts {
        phones: phones.clone(),
        words: vec![
            WordCut::new("I", t(0), t(4)),
            WordCut::new("love", t(4), t(14)),
            WordCut::new("you", t(14), t(22)),
        ],
        ..Cuts::default()
    };
    let without = Cuts {
        phones,
        ..Cuts::default()
    };
    for cuts in [with_words, without] {
        let anim = animate(&cuts, &config(Rounding::Cumulative, Rules::simple())).expect("ok");
        let keys: Vec<u8> = anim.phones.iter().map(|p| p.keys.first().get()).collect();
        assert_eq!(keys, [8, 7, 5, 4, 3, 6], "Table 6.1 keys");
        let frames: Vec<u32> = anim.phones.iter().map(|p| p.frames).collect();
        assert_eq!(frames, [4, 3, 5, 2, 2, 6], "Table 6.1 frames to hold");
        // Simple blending (6.1): each phone blends toward the next; the last toward rest.
        assert_eq!(
            triples(&frames_of(&anim, 0)),
            [(8, 7, 0), (8, 7, 2), (8, 7, 3), (8, 7, 4)]
        );
        assert_eq!(
            triples(&frames_of(&anim, 1)),
            [(7, 5, 0), (7, 5, 2), (7, 5, 4)]
        );
        assert_eq!(
            triples(&frames_of(&anim, 5)),
            [
                (6, 1, 0),
                (6, 1, 0),
                (6, 1, 1),
                (6, 1, 2),
                (6, 1, 3),
                (6, 1, 4)
            ]
        );
    }
}

#[test]
fn diphthong_blends_within_hide() {
    // "hide": hh ay d, with ay long enough for both keys.
    let cuts = Cuts {
        phones: by_frames(&[("hh", 2), ("ay", 6), ("d", 3)]),
        words: vec![WordCut::new("hide", 0.0, 11.0 / 30.0)],
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    assert_eq!(anim.phones[1].keys, Keys::Two(key(8), key(3)));
    // Blend(8, 3, 2) then Blend(3, next = d's key 4, n - 2 = 4).
    assert_eq!(
        triples(&frames_of(&anim, 1)),
        [
            (8, 3, 0),
            (8, 3, 3),
            (3, 4, 0),
            (3, 4, 2),
            (3, 4, 3),
            (3, 4, 4)
        ]
    );
    // The final d (after the vowel) is 4, and blends to rest.
    assert_eq!(anim.phones[2].keys, Keys::One(key(4)));
    // With two frames, only the first key: Blend(8, next, 2).
    let short = Cuts {
        phones: by_frames(&[("hh", 2), ("ay", 2), ("d", 3)]),
        ..Cuts::default()
    };
    let anim = animate(&short, &Config::default()).expect("ok");
    assert_eq!(anim.phones[1].keys, Keys::One(key(8)));
    assert_eq!(triples(&frames_of(&anim, 1)), [(8, 4, 0), (8, 4, 3)]);
    // Switched off, the diphthong is one key whatever its length.
    let off = animate(
        &cuts,
        &config(
            Rounding::Cumulative,
            "all,-diphthongs".parse().expect("rules"),
        ),
    )
    .expect("ok");
    assert_eq!(off.phones[1].keys, Keys::One(key(8)));
}

#[test]
fn stealing_frames_in_hit_tom() {
    let cuts = Cuts {
        phones: by_frames(&[
            ("hh", 2),
            ("ih", 3),
            ("t", 3),
            ("t", 2),
            ("aa", 5),
            ("m", 3),
        ]),
        words: vec![
            WordCut::new("hit", 0.0, 8.0 / 30.0),
            WordCut::new("tom", 8.0 / 30.0, 18.0 / 30.0),
        ],
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    let keys: Vec<u8> = anim.phones.iter().map(|p| p.keys.first().get()).collect();
    assert_eq!(keys, [3, 5, 2, 2, 8, 2]);
    let frames: Vec<u32> = anim.phones.iter().map(|p| p.frames).collect();
    // The first t keeps one frame, the second takes the rest.
    assert_eq!(frames, [2, 3, 1, 4, 5, 3]);
    assert_eq!(
        triples(&frames_of(&anim, 3)),
        [(2, 8, 0), (2, 8, 2), (2, 8, 3), (2, 8, 4)]
    );
    // Without the rule the first t holds its three frames.
    let off = animate(
        &cuts,
        &config(Rounding::Cumulative, "all,-steal".parse().expect("rules")),
    )
    .expect("ok");
    let frames: Vec<u32> = off.phones.iter().map(|p| p.frames).collect();
    assert_eq!(frames, [2, 3, 3, 2, 5, 3]);
}

#[test]
fn bpm_hold_at_least_two_frames() {
    // "a map": ax m ae p; m has one frame, so it takes one from the ax before it.
    let cuts = Cuts {
        phones: by_frames(&[("pau", 3), ("ax", 4), ("m", 1), ("ae", 5), ("p", 3)]),
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    let m = anim.phones[2];
    assert_eq!(m.frames, 2);
    assert_eq!(anim.phones[1].frames, 3);
    assert_eq!(triples(&frames_of(&anim, 2)), [(2, 8, 0), (2, 8, 0)]);
    // Longer b/p/m: the first two frames hold key 2, then the blend goes on.
    let cuts = Cuts {
        phones: by_frames(&[("pau", 3), ("b", 5), ("iy", 5)]),
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    assert_eq!(
        triples(&frames_of(&anim, 1)),
        [(2, 4, 0), (2, 4, 0), (2, 4, 2), (2, 4, 3), (2, 4, 4)]
    );
    // At 60 fps the hold is 4 frames.
    let cuts = Cuts {
        phones: vec![
            PhoneCut::new(Phone::Ax, 0.0, 0.2),
            PhoneCut::new(Phone::M, 0.2, 0.22),
            PhoneCut::new(Phone::Ae, 0.22, 0.4),
        ],
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::at_fps(60.0)).expect("ok");
    assert_eq!(anim.phones[1].frames, 4);
    // Not before a vowel: no accent.
    let cuts = Cuts {
        phones: by_frames(&[("ax", 4), ("m", 1), ("pau", 5)]),
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    assert_eq!(anim.phones[1].frames, 1);
}

fn keys_of(cuts: Cuts) -> Vec<u8> {
    animate(&cuts, &Config::default())
        .expect("ok")
        .phones
        .iter()
        .map(|p| p.keys.first().get())
        .collect()
}

fn word_cuts(word: &str, phones: &[(&str, u32)]) -> Cuts {
    let cuts = by_frames(phones);
    let end = cuts.last().map_or(0.0, |c| c.end);
    Cuts {
        phones: cuts,
        words: vec![WordCut::new(word, 0.0, end)],
        ..Cuts::default()
    }
}

#[test]
fn allophones_d_l_v() {
    // l: 7 at the start of "like", 3 at the end of "apple".
    assert_eq!(
        keys_of(word_cuts("like", &[("l", 3), ("ay", 2), ("k", 3)]))[0],
        7
    );
    assert_eq!(
        keys_of(word_cuts(
            "apple",
            &[("ae", 3), ("p", 3), ("ax", 2), ("l", 3)]
        ))[3],
        3
    );
    // d: 4 at the end of "would"; 2 at the start of "dee".
    assert_eq!(
        keys_of(word_cuts("would", &[("w", 2), ("uh", 2), ("d", 2)]))[2],
        4
    );
    assert_eq!(keys_of(word_cuts("dee", &[("d", 2), ("iy", 4)]))[0], 2);
    // v: 4 in "love" and "movie".
    assert_eq!(
        keys_of(word_cuts("love", &[("l", 3), ("ah", 5), ("v", 2)])),
        [7, 5, 4]
    );
    assert_eq!(
        keys_of(word_cuts(
            "movie",
            &[("m", 3), ("uw", 4), ("v", 2), ("iy", 3)]
        ))[2],
        4
    );
    // Without word boundaries: a consonant before a vowel, or after a pause, is at the start.
    let no_words = |rows: &[(&str, u32)]| Cuts {
        phones: by_frames(rows),
        ..Cuts::default()
    };
    assert_eq!(keys_of(no_words(&[("l", 3), ("ay", 2), ("k", 3)]))[0], 7);
    assert_eq!(
        keys_of(no_words(&[("ae", 3), ("p", 3), ("ax", 2), ("l", 3)]))[3],
        3
    );
    assert_eq!(
        keys_of(no_words(&[("w", 2), ("uh", 2), ("d", 2), ("y", 2)]))[2],
        4
    );
    assert_eq!(keys_of(no_words(&[("pau", 3), ("v", 2), ("s", 2)]))[1], 2);
    // "movie" without words: v stands before iy, so it reads as at the start.
    assert_eq!(
        keys_of(no_words(&[("m", 3), ("uw", 4), ("v", 2), ("iy", 3)]))[2],
        2
    );
    // Switched off: always the table's first (at-start) form.
    let anim = animate(
        &word_cuts("would", &[("w", 2), ("uh", 2), ("d", 2)]),
        &config(Rounding::Cumulative, Rules::none()),
    )
    .expect("ok");
    assert_eq!(anim.phones[2].keys.first().get(), 2);
}

#[test]
fn movie_allophones_match_table_5_1() {
    // Table 5.1's keys come from the word-aware decision: d in "would" 4, l in "like" 7, v in
    // "movie" 4. Checked above row by row; here without the words, v before iy becomes 2.
    let mut cuts = movie();
    cuts.words.clear();
    let anim = animate(&cuts, &config(Rounding::Thesis, Rules::simple())).expect("ok");
    assert_eq!(anim.phones[16].phone, Phone::V);
    assert_eq!(anim.phones[16].keys.first().get(), 2);
}

#[test]
fn emotions_play_as_an_overlay() {
    let mut cuts = Cuts {
        phones: by_frames(&[
            ("pau", 6),
            ("ay", 4),
            ("l", 3),
            ("ah", 5),
            ("v", 2),
            ("y", 2),
            ("uw", 6),
            ("pau", 40),
        ]),
        words: vec![
            WordCut::new("I", 0.2, 10.0 / 30.0),
            WordCut::new("love", 10.0 / 30.0, 20.0 / 30.0),
            WordCut::new("you", 20.0 / 30.0, 28.0 / 30.0),
        ],
        ..Cuts::default()
    };
    cuts.words[1].emotion = Some((Emotion::Love, EmotionScope::Word));
    cuts.words[2].emotion = Some((Emotion::Question, EmotionScope::SentenceEnd));
    cuts.words[2].sentence_end = true;
    let anim = animate(&cuts, &Config::default()).expect("ok");
    let at = |f: usize| anim.frames[f].emotion;
    assert_eq!(at(7), None, "I");
    assert_eq!(at(11), Some(Emotion::Love), "love");
    assert_eq!(at(21), Some(Emotion::Question), "you");
    assert_eq!(
        at(28 + 29),
        Some(Emotion::Question),
        "a second into the pause"
    );
    assert_eq!(at(28 + 31), None, "played out");
    assert_eq!(anim.word_records[1].emotion, Some(Emotion::Love));
    // The pause after the sentence blinks at once.
    assert_eq!(anim.frames[28].eyes, Eyes::Half);
    let off = animate(
        &cuts,
        &config(Rounding::Cumulative, "all,-emotions".parse().expect("r")),
    )
    .expect("ok");
    assert!(off.frames.iter().all(|f| f.emotion.is_none()));
}

#[test]
fn pauses_hold_rest_then_open() {
    let cuts = Cuts {
        phones: by_frames(&[("pau", 20), ("aa", 5)]),
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    let pau = frames_of(&anim, 0);
    assert!(pau[..15]
        .iter()
        .all(|f| f.offset == 0 && f.from == Key::REST));
    assert_eq!(
        triples(&pau[15..]),
        [(1, 8, 0), (1, 8, 1), (1, 8, 2), (1, 8, 3), (1, 8, 4)]
    );
    // Chapter 6's simple blending opens over the whole pause instead.
    let simple = animate(&cuts, &config(Rounding::Cumulative, Rules::simple())).expect("ok");
    assert_eq!(frames_of(&simple, 0)[4].offset, 1);
}

#[test]
fn long_pauses_blink_now_and_then() {
    let cuts = Cuts {
        phones: by_frames(&[("aa", 5), ("pau", 30 * 30), ("aa", 5)]),
        ..Cuts::default()
    };
    let anim = animate(&cuts, &Config::default()).expect("ok");
    let starts: Vec<usize> = anim
        .frames
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0].eyes == Eyes::Open && w[1].eyes != Eyes::Open)
        .map(|(i, _)| i + 1)
        .collect();
    // 30 s of pause, one blink every 2 to 6 s.
    assert!((6..=16).contains(&starts.len()), "{starts:?}");
    let gaps: Vec<usize> = starts.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(gaps.iter().all(|&g| (60..=180).contains(&g)), "{gaps:?}");
    assert!(gaps.windows(2).any(|w| w[0] != w[1]), "irregular: {gaps:?}");
}
