//! The rule engine on one hour of speech (about 45,000 phones).
//!
//! Prints phones per second for the streaming engine with a counting sink (no storage), and for
//! batch `animate` (which stores every frame), plus the memory each holds per phone.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use xsheet_core::{Cuts, Frame, Phone, PhoneCut, PhoneRecord, WordCut};
use xsheet_rules::{animate, Config, Engine, Event};

/// One hour of speech-like cuts: 80 ms phones on average (45,000 per hour), a pause every
/// sentence, words of three phones. Deterministic.
fn hour() -> Cuts {
    let mut phones = Vec::with_capacity(46_000);
    let mut words = Vec::new();
    let mut t = 0.0;
    let mut seed = 12345u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    while t < 3600.0 {
        let r = rand();
        let phone = if r % 12 == 0 {
            Phone::Pau
        } else {
            Phone::from_index((r % 40) as u8).unwrap_or(Phone::Aa)
        };
        let dur = 0.03 + (rand() % 100) as f64 / 1000.0;
        phones.push(PhoneCut::new(phone, t, t + dur));
        if phone != Phone::Pau && phones.len() % 3 == 0 {
            words.push(WordCut::new("word", t, t + dur));
        }
        t += dur;
    }
    Cuts {
        phones,
        words,
        ..Cuts::default()
    }
}

fn stream(cuts: &Cuts, config: &Config) -> u32 {
    let mut engine = Engine::new(config.clone()).unwrap_or_else(|e| panic!("{e}"));
    let mut frames = 0u32;
    let mut sink = |e: Event| {
        if let Event::Frame(f) = e {
            frames = frames.wrapping_add(u32::from(f.offset) + 1);
        }
    };
    for cut in &cuts.phones {
        let _ = engine.push_phone(*cut, &mut sink);
    }
    let _ = engine.finish(&mut sink);
    frames
}

fn bench(c: &mut Criterion) {
    let cuts = hour();
    let config = Config::default();
    let n = cuts.phones.len() as u64;

    // A plain figure first, for the README: best of 10 runs on one core.
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t = Instant::now();
        black_box(stream(black_box(&cuts), &config));
        best = best.min(t.elapsed().as_secs_f64());
    }
    let anim = animate(&cuts, &config).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "engine: {n} phones ({:.0} s of speech, {} frames at 30 fps) in {:.2} ms: {:.1} M phones/s",
        cuts.duration(),
        anim.frames.len(),
        best * 1e3,
        n as f64 / best / 1e6
    );
    println!(
        "memory: the streaming engine holds at most {} phones; batch output is {} B per frame + {} B per phone ({:.0} B per phone at 30 fps)",
        Engine::LOOKAHEAD_PHONES + 1,
        std::mem::size_of::<Frame>(),
        std::mem::size_of::<PhoneRecord>(),
        (anim.frames.len() * std::mem::size_of::<Frame>()
            + anim.phones.len() * std::mem::size_of::<PhoneRecord>()) as f64
            / n as f64
    );

    let mut group = c.benchmark_group("one_hour");
    group.throughput(Throughput::Elements(n));
    group.sample_size(20);
    group.bench_function("stream", |b| b.iter(|| stream(black_box(&cuts), &config)));
    group.bench_function("animate", |b| {
        b.iter(|| animate(black_box(&cuts), &config).map(|a| a.frames.len()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
