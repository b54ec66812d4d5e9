//! Tunes the acoustic decoder on labelled audio: the network runs once per file, then every
//! decoder setting of a small grid decodes the cached logits; prints, per setting, the frame
//! phone accuracy (10 ms frames) and the keyframe accuracy (30 fps frames, the phone's first
//! key as `xsheet bench latency` counts it) against the labels.
//!
//! ```text
//! cargo run --release -p xsheet-acoustic --example tune -- MODEL.json DIR... [--argmax]
//! ```
//! Each DIR holds `NAME.wav` with `NAME.json` (xsheet cuts) or `NAME.phn` (TIMIT) beside it.

use std::path::{Path, PathBuf};

use xsheet_acoustic::{Decoder, DecoderConfig, FrontEnd, Network};
use xsheet_core::{KeyMap, Phone, PhoneCut};

struct File {
    logits: Vec<Vec<f32>>,
    reference: Vec<PhoneCut>,
    duration: f64,
}

fn labels(wav: &Path) -> Option<Vec<PhoneCut>> {
    for (ext, format) in [("json", None), ("phn", Some("timit"))] {
        let p = wav.with_extension(ext);
        if p.is_file() {
            return match xsheet_cuts::read_file(&p, format, &Default::default()) {
                Ok(r) => Some(r.cuts.phones),
                Err(e) => {
                    eprintln!("{}: {e}", p.display());
                    None
                }
            };
        }
    }
    None
}

fn phone_at(cuts: &[PhoneCut], t: f64) -> Phone {
    cuts.iter()
        .find(|c| c.start <= t && t < c.end)
        .map_or(Phone::Pau, |c| c.phone)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(model) = args.first() else {
        return Err("usage: tune MODEL.json DIR...".into());
    };
    let mut net = Network::load(Path::new(model))?;
    let mut files = Vec::new();
    for dir in &args[1..] {
        let mut wavs: Vec<PathBuf> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "wav"))
            .collect();
        wavs.sort();
        for wav in wavs {
            let Some(reference) = labels(&wav) else {
                continue;
            };
            let audio = xsheet_decode::read_all_16k(&wav)?;
            let mut fe = FrontEnd::new();
            net.reset();
            let mut logits = Vec::new();
            fe.push(&audio.samples, |f| net.push(f, |l| logits.push(l.to_vec())));
            net.finish(|l| logits.push(l.to_vec()));
            files.push(File {
                logits,
                reference,
                duration: audio.duration_secs(),
            });
        }
    }
    eprintln!("{} files", files.len());
    let keymap = KeyMap::default();
    let key = |p: Phone| keymap.spec(p).first(true).get();
    let score = |labels_of: &dyn Fn(&File) -> Vec<Phone>| {
        let (mut ok, mut n, mut kok, mut kn) = (0usize, 0usize, 0usize, 0usize);
        for f in &files {
            let lab = labels_of(f);
            for (t, &p) in lab.iter().enumerate() {
                let c = (160.0 * t as f64 + 200.0) / 16_000.0;
                if c < f.duration {
                    n += 1;
                    ok += usize::from(p == phone_at(&f.reference, c));
                }
            }
            let frames = (f.duration * 30.0).round() as usize;
            for i in 0..frames {
                let t = (i as f64 + 0.5) / 30.0;
                let fr = (((t - 0.0075) / 0.01).floor().max(0.0) as usize)
                    .min(lab.len().saturating_sub(1));
                let Some(&p) = lab.get(fr) else { continue };
                kn += 1;
                kok += usize::from(key(p) == key(phone_at(&f.reference, t)));
            }
        }
        (
            100.0 * ok as f64 / n.max(1) as f64,
            100.0 * kok as f64 / kn.max(1) as f64,
        )
    };
    let classes = net.classes().to_vec();
    let (a, k) = score(&|f: &File| {
        f.logits
            .iter()
            .map(|l| {
                let i = l
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(i, _)| i);
                classes[i]
            })
            .collect()
    });
    println!("argmax\t\t\t\tphone {a:.1}%\tkeyframe {k:.1}%");
    // The keyframe with the most posterior mass, then its likeliest phone.
    let (a, k) = score(&|f: &File| {
        f.logits
            .iter()
            .map(|l| {
                let mut mass = [0.0f32; 16];
                let m = l.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                for (i, &x) in l.iter().enumerate() {
                    mass[usize::from(key(classes[i])) % 16] += (x - m).exp();
                }
                let best = (0..16)
                    .max_by(|&a, &b| mass[a].total_cmp(&mass[b]))
                    .unwrap_or(0);
                let i = l
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| usize::from(key(classes[*i])) % 16 == best)
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(i, _)| i);
                classes[i]
            })
            .collect()
    });
    println!("key-mass argmax\t\t\tphone {a:.1}%\tkeyframe {k:.1}%");
    // Posteriors over priors (the mean posterior over these files, no labels used).
    let mut prior = vec![0.0f64; classes.len()];
    let mut frames = 0usize;
    for f in &files {
        for l in &f.logits {
            let m = l.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let z: f32 = l.iter().map(|&x| (x - m).exp()).sum();
            for (p, &x) in prior.iter_mut().zip(l) {
                *p += f64::from((x - m).exp() / z);
            }
            frames += 1;
        }
    }
    let log_prior: Vec<f32> = prior
        .iter()
        .map(|p| ((p / frames.max(1) as f64).max(1e-6)).ln() as f32)
        .collect();
    for alpha in [0.25f32, 0.5, 0.75, 1.0] {
        let (a, k) = score(&|f: &File| {
            f.logits
                .iter()
                .map(|l| {
                    let i = l
                        .iter()
                        .zip(&log_prior)
                        .map(|(x, p)| x - alpha * p)
                        .enumerate()
                        .max_by(|a, b| a.1.total_cmp(&b.1))
                        .map_or(0, |(i, _)| i);
                    classes[i]
                })
                .collect()
        });
        println!("argmax over prior^{alpha}\t\t\tphone {a:.1}%\tkeyframe {k:.1}%");
    }
    println!("lag\tmin\tpenalty\tscale\tphone\tkeyframe");
    for lag in [3usize, 6, 10] {
        for min in [1usize, 2, 3, 4] {
            for penalty in [0.0f32, 2.0, 4.0, 8.0] {
                for scale in [0.5f32, 1.0] {
                    let config = DecoderConfig {
                        lag,
                        min_frames: min,
                        switch_penalty: penalty,
                        scale,
                    };
                    let (a, k) = score(&|f: &File| {
                        let mut d = match Decoder::new(&classes, config) {
                            Ok(d) => d,
                            Err(_) => return Vec::new(),
                        };
                        let mut out = Vec::new();
                        for l in &f.logits {
                            d.push(l, |_, p| out.push(p));
                        }
                        d.finish(|_, p| out.push(p));
                        out
                    });
                    println!("{lag}\t{min}\t{penalty}\t{scale}\t{a:.1}%\t{k:.1}%");
                }
            }
        }
    }
    Ok(())
}
