//! Experiment: recognise every utterance (no transcript) and align the recognised words.
use std::time::Instant;

use xsheet_core::Phone;
use xsheet_recognize::align::{Aligner, Pronounced};
use xsheet_recognize::dict::Dictionary;
use xsheet_recognize::recognize::{PhoneRecognizer, WordRecognizer};

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/corpora/timit-dev".into());
    let mode = std::env::var("MODE").unwrap_or_else(|_| "words".into());
    let fast = std::env::var("FAST").is_ok();
    let model = xsheet_sphinx::Model::find().expect("model");
    let t0 = Instant::now();
    let dict = Dictionary::load(&model.dict).expect("dict");
    let mut aligner = Aligner::new(model.clone()).expect("aligner");
    let mut words_rec = if mode == "words" {
        {
            let extra = std::env::var("ARGS").unwrap_or_default();
            let parts: Vec<&str> = extra.split_whitespace().collect();
            let pairs: Vec<(&str, &str)> = parts
                .chunks(2)
                .filter(|c| c.len() == 2)
                .map(|c| (c[0], c[1]))
                .collect();
            Some(WordRecognizer::with_args(&model, fast, &pairs).expect("rec"))
        }
    } else {
        None
    };
    let mut phones_rec = if mode == "phones" {
        Some(PhoneRecognizer::new(&model).expect("rec"))
    } else {
        None
    };
    println!("load: {:.3} s", t0.elapsed().as_secs_f64());
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    entries.sort();
    let (mut n, mut m20, mut m50) = (0usize, 0usize, 0usize);
    let (mut kf_ok, mut kf_n) = (0usize, 0usize);
    let mut audio_s = 0.0;
    let mut proc_s = 0.0;
    let keymap = xsheet_core::KeyMap::default();
    for wav in entries {
        let mut reader = hound::WavReader::open(&wav).expect("wav");
        let samples: Vec<i16> = reader.samples::<i16>().map(|s| s.unwrap_or(0)).collect();
        let t = Instant::now();
        let phones = if let Some(rec) = words_rec.as_mut() {
            let heard = rec.words(&samples).expect("words");
            let words: Vec<Pronounced> = heard
                .iter()
                .filter_map(|w| {
                    dict.get(&w.word).map(|p| Pronounced {
                        word: w.word.clone(),
                        prons: p.to_vec(),
                    })
                })
                .collect();
            match aligner.align(&samples, &words, 0.0).expect("align") {
                Some(a) => a.phones,
                None => {
                    eprintln!("{}: align failed", wav.display());
                    vec![]
                }
            }
        } else {
            phones_rec
                .as_mut()
                .expect("rec")
                .phones(&samples, 0.0)
                .expect("phones")
        };
        proc_s += t.elapsed().as_secs_f64();
        let dur = samples.len() as f64 / 16000.0;
        audio_s += dur;
        let reference = xsheet_cuts::read_file(
            &wav.with_extension("phn"),
            Some("timit"),
            &Default::default(),
        )
        .expect("phn")
        .cuts;
        let bounds = |cuts: &[xsheet_core::PhoneCut]| -> Vec<f64> {
            cuts.windows(2)
                .filter(|w| w[0].phone != w[1].phone)
                .map(|w| w[0].end)
                .collect()
        };
        let fold = |p: Phone| if p == Phone::Ax { Phone::Ah } else { p };
        let r: Vec<_> = reference
            .phones
            .iter()
            .map(|c| xsheet_core::PhoneCut::new(fold(c.phone), c.start, c.end))
            .collect();
        let rb = bounds(&r);
        let hb = bounds(&phones);
        for b in &rb {
            n += 1;
            let d = hb
                .iter()
                .map(|h| (h - b).abs())
                .fold(f64::INFINITY, f64::min);
            if d <= 0.02 {
                m20 += 1;
            }
            if d <= 0.05 {
                m50 += 1;
            }
        }
        let key_at = |cuts: &[xsheet_core::PhoneCut], t: f64| -> u8 {
            cuts.iter()
                .find(|c| c.start <= t && t < c.end)
                .map_or(1, |c| keymap.spec(c.phone).first(true).get())
        };
        let end = reference.phones.last().map_or(0.0, |c| c.end);
        let mut k = 0;
        while (k as f64 + 0.5) * 0.01 < end {
            let t = (k as f64 + 0.5) * 0.01;
            kf_n += 1;
            if key_at(&reference.phones, t) == key_at(&phones, t) {
                kf_ok += 1;
            }
            k += 1;
        }
    }
    println!("{mode} fast={fast}: boundaries (nearest): {n}, 20 ms {:.1}%, 50 ms {:.1}%; keyframe {:.1}%; RTF {:.4}", 100.0 * m20 as f64 / n as f64, 100.0 * m50 as f64 / n as f64, 100.0 * kf_ok as f64 / kf_n as f64, proc_s / audio_s);
}
