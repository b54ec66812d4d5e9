//! Experiment: align every utterance of a corpus directory and print rough boundary accuracy.
use std::time::Instant;

use xsheet_core::Phone;
use xsheet_recognize::align::{Aligner, Pronounced};
use xsheet_recognize::dict::Dictionary;

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/corpora/timit-dev".into());
    let model = xsheet_sphinx::Model::find().expect("model");
    let t0 = Instant::now();
    let dict = Dictionary::load(&model.dict).expect("dict");
    println!(
        "dict: {} words in {:.3} s",
        dict.len(),
        t0.elapsed().as_secs_f64()
    );
    let t0 = Instant::now();
    let mut aligner = Aligner::new(model).expect("aligner");
    if let Some(s) = std::env::var("SHIFT").ok().and_then(|s| s.parse().ok()) {
        aligner.shift = s;
    }
    println!("aligner: {:.3} s", t0.elapsed().as_secs_f64());
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    entries.sort();
    let (mut n, mut m20, mut m50) = (0usize, 0usize, 0usize);
    let mut audio_s = 0.0;
    let mut proc_s = 0.0;
    for wav in entries {
        let mut reader = hound::WavReader::open(&wav).expect("wav");
        let samples: Vec<i16> = reader.samples::<i16>().map(|s| s.unwrap_or(0)).collect();
        let text = std::fs::read_to_string(wav.with_extension("txt")).expect("txt");
        let mut words = Vec::new();
        for w in text.split_whitespace() {
            let prons = dict.get(w).map(|p| p.to_vec()).unwrap_or_default();
            if prons.is_empty() {
                eprintln!("OOV {w}");
                continue;
            }
            words.push(Pronounced {
                word: w.to_string(),
                prons,
            });
        }
        let t = Instant::now();
        let a = aligner.align(&samples, &words, 0.0).expect("align");
        proc_s += t.elapsed().as_secs_f64();
        audio_s += samples.len() as f64 / 16000.0;
        let Some(a) = a else {
            eprintln!("{}: no alignment", wav.display());
            continue;
        };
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
        let hb = bounds(&a.phones);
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
    }
    println!(
        "boundaries (nearest, not 1:1): {n}, within 20 ms {:.1}%, within 50 ms {:.1}%; RTF {:.4}",
        100.0 * m20 as f64 / n as f64,
        100.0 * m50 as f64 / n as f64,
        proc_s / audio_s
    );
}
