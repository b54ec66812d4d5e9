//! Properties over random cut lists: frame counts, partition of frames into phones, offsets in
//! the strip, and streaming equal to batch.

use proptest::prelude::*;
use xsheet_core::{Animation, Cuts, Emotion, EmotionScope, Phone, PhoneCut, WordCut};
use xsheet_rules::{animate, Config, Engine, Event, Rounding, Rule, Rules};

/// Random utterances: phones with durations from 0 to 400 ms, sometimes with gaps, and words
/// over runs of non-pause phones.
fn utterance() -> impl Strategy<Value = Cuts> {
    let phone = (0u8..41).prop_map(|i| Phone::from_index(i).unwrap_or(Phone::Pau));
    let seg = (
        phone,
        0.0f64..0.4,
        prop_oneof![4 => Just(0.0), 1 => 0.0f64..0.3],
        0u8..4,
    );
    prop::collection::vec(seg, 0..80).prop_map(|segs| {
        let mut t = 0.0;
        let mut phones = Vec::new();
        let mut words: Vec<WordCut> = Vec::new();
        let mut open: Option<WordCut> = None;
        for (phone, dur, gap, word_mark) in segs {
            t += gap;
            let cut = PhoneCut::new(phone, t, t + dur);
            t += dur;
            if phone == Phone::Pau || gap > 0.0 || word_mark == 0 {
                words.extend(open.take());
            }
            if phone != Phone::Pau {
                let w = open.get_or_insert_with(|| WordCut::new("w", cut.start, cut.end));
                w.end = cut.end;
                if word_mark == 1 {
                    w.emotion = Some((Emotion::Love, EmotionScope::Word));
                } else if word_mark == 2 {
                    w.emotion = Some((Emotion::Scared, EmotionScope::SentenceEnd));
                    w.sentence_end = true;
                }
            }
            phones.push(cut);
        }
        words.extend(open.take());
        Cuts {
            phones,
            words,
            ..Cuts::default()
        }
    })
}

fn config() -> impl Strategy<Value = Config> {
    let fps = prop_oneof![
        Just(30.0),
        Just(24.0),
        Just(60.0),
        Just(12.0),
        5.0f64..120.0
    ];
    let rounding = prop_oneof![Just(Rounding::Cumulative), Just(Rounding::Thesis)];
    (fps, rounding, 0u8..128).prop_map(|(fps, rounding, bits)| {
        let rules = Rule::ALL
            .iter()
            .enumerate()
            .fold(Rules::none(), |r, (i, rule)| {
                r.with(*rule, bits & (1 << i) != 0)
            });
        Config {
            fps,
            rounding,
            rules,
            ..Config::default()
        }
    })
}

/// The cuts through the engine in chunks of the given sizes, collecting events after each chunk.
fn streamed(cuts: &Cuts, config: &Config, chunks: &[usize]) -> Animation {
    let mut engine = Engine::new(config.clone()).expect("config");
    let mut anim = Animation {
        fps: config.fps,
        duration: cuts.duration(),
        alphabet: cuts.alphabet,
        words: cuts.words.clone(),
        ..Animation::default()
    };
    let mut events = Vec::new();
    let mut words = cuts.words.iter().peekable();
    let mut phones = cuts.phones.iter();
    let mut sizes = chunks.iter().cycle();
    loop {
        let size = sizes.next().copied().unwrap_or(1).max(1);
        let chunk: Vec<&PhoneCut> = phones.by_ref().take(size).collect();
        if chunk.is_empty() {
            break;
        }
        for cut in chunk {
            let mid = 0.5 * (cut.start + cut.end);
            while let Some(w) = words.next_if(|w| w.start <= mid) {
                engine.push_word(w).expect("word");
            }
            engine
                .push_phone(*cut, &mut |e| events.push(e))
                .expect("phone");
        }
    }
    for w in words {
        engine.push_word(w).expect("word");
    }
    engine.finish(&mut |e| events.push(e)).expect("finish");
    for e in events {
        match e {
            Event::Frame(f) => anim.frames.push(f),
            Event::Phone(p) => anim.phones.push(p),
            Event::Word(w) => anim.word_records.push(w),
        }
    }
    anim
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn cumulative_frame_count_is_round_total_times_fps(cuts in utterance(), mut config in config()) {
        config.rounding = Rounding::Cumulative;
        let anim = animate(&cuts, &config).expect("animates");
        let total = cuts.phones.last().map_or(0.0, |c| c.end);
        prop_assert_eq!(anim.frames.len() as f64, (total * config.fps).round());
    }

    #[test]
    fn every_frame_belongs_to_exactly_one_phone(cuts in utterance(), config in config()) {
        let anim = animate(&cuts, &config).expect("animates");
        // Frames are numbered 0.. without gaps.
        for (i, f) in anim.frames.iter().enumerate() {
            prop_assert_eq!(f.index as usize, i);
        }
        // Phone ranges tile the frames in order, and each frame names the phone whose range holds it.
        let mut next = 0u32;
        for p in &anim.phones {
            prop_assert_eq!(p.first_frame, next);
            next += p.frames;
            for f in &anim.frames[p.first_frame as usize..next as usize] {
                prop_assert_eq!(f.phone_index, p.index);
                prop_assert_eq!(f.phone, p.phone);
            }
        }
        prop_assert_eq!(next as usize, anim.frames.len());
        // In cumulative mode a phone is left without frames only when no neighbour had one to
        // spare; in thesis mode every phone has at least one... unless a rule moved it away.
        for w in anim.phones.windows(3) {
            if w[1].frames == 0 {
                prop_assert!(w[0].frames <= 1 || w[2].frames <= 2, "{:?}", w);
            }
        }
    }

    #[test]
    fn offsets_stay_within_the_strip(cuts in utterance(), config in config()) {
        let anim = animate(&cuts, &config).expect("animates");
        for f in &anim.frames {
            prop_assert!(f.offset <= 4);
            if f.from == f.to {
                prop_assert_eq!(f.offset, 0);
            }
        }
    }

    #[test]
    fn streaming_equals_batch(
        cuts in utterance(),
        config in config(),
        chunks in prop::collection::vec(1usize..7, 1..5),
    ) {
        let batch = animate(&cuts, &config).expect("animates");
        let stream = streamed(&cuts, &config, &chunks);
        prop_assert_eq!(batch, stream);
    }

    #[test]
    fn frames_come_out_two_phones_behind(cuts in utterance(), config in config()) {
        // With contiguous cuts and no pause next to a pause, every pushed cut is one phone, and
        // phone k is out once phone k + 2 is in.
        let mut phones: Vec<PhoneCut> = Vec::new();
        let mut t = 0.0;
        for c in &cuts.phones {
            if c.phone == Phone::Pau && phones.last().is_some_and(|p| p.phone == Phone::Pau) {
                continue;
            }
            phones.push(PhoneCut::new(c.phone, t, t + c.duration()));
            t += c.duration();
        }
        let mut engine = Engine::new(config).expect("config");
        let mut out = 0usize;
        for (k, cut) in phones.iter().enumerate() {
            engine.push_phone(*cut, &mut |e| if let Event::Phone(_) = e { out += 1 }).expect("push");
            prop_assert!(out + Engine::LOOKAHEAD_PHONES > k, "pushed {} emitted {}", k + 1, out);
        }
    }
}

#[test]
fn empty_input_gives_an_empty_animation() {
    let anim = animate(&Cuts::default(), &Config::default()).expect("animates");
    assert!(anim.frames.is_empty() && anim.phones.is_empty());
}

#[test]
fn bad_cuts_are_errors_not_panics() {
    let mut engine = Engine::new(Config::default()).expect("config");
    let mut sink = |_| {};
    engine
        .push_phone(PhoneCut::new(Phone::Aa, 0.0, 1.0), &mut sink)
        .expect("ok");
    let e = engine
        .push_phone(PhoneCut::new(Phone::B, 0.5, 1.2), &mut sink)
        .expect_err("overlap");
    assert!(
        e.to_string().contains("before the phone before it ends"),
        "{e}"
    );
    let e = engine
        .push_phone(PhoneCut::new(Phone::B, 1.0, f64::INFINITY), &mut sink)
        .expect_err("inf");
    assert!(e.to_string().contains("finite"), "{e}");
    let e = engine
        .push_phone(PhoneCut::new(Phone::B, 1.0, 1e12), &mut sink)
        .expect_err("huge");
    assert!(e.to_string().contains("longest"), "{e}");
    assert!(Engine::new(Config::at_fps(0.0)).is_err());
}
