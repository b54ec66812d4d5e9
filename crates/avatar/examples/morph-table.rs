//! Measures the morph against the default avatar's exact in-betweens, and against a plain
//! cross-dissolve, per strip and on average; prints the Markdown table of `MORPH.md`.
//!
//! `cargo run --release -p xsheet-avatar --example morph-table [-- SIZE]` (256 by default).
//! `XSHEET_MOUTH=1` measures the mouth region only; other settings can be tried with
//! `XSHEET_FLOW="alpha warps iterations levels median(0/1) edge robust(0/1)"`.

use std::process::ExitCode;
use std::time::Instant;

use xsheet_avatar::flow::FlowParams;
use xsheet_avatar::measure::{markdown, morph_table, Region};

fn main() -> ExitCode {
    let size = match std::env::args().nth(1).map(|s| s.parse::<u32>()) {
        None => 256,
        Some(Ok(n)) if (16..=1024).contains(&n) => n,
        Some(_) => {
            eprintln!("morph-table: SIZE must be a number from 16 to 1024");
            return ExitCode::FAILURE;
        }
    };
    let mut params = FlowParams::default();
    if let Ok(s) = std::env::var("XSHEET_FLOW") {
        let v: Vec<f32> = s
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if let [alpha, warps, iterations, levels, median, edge, robust] = v[..] {
            params.alpha = alpha;
            params.warps = warps as usize;
            params.iterations = iterations as usize;
            params.max_levels = levels as usize;
            params.median = median != 0.0;
            params.edge = edge;
            params.robust = robust != 0.0;
        }
    }
    let start = Instant::now();
    let region = if std::env::var("XSHEET_MOUTH").is_ok() {
        Region::Mouth
    } else {
        Region::Full
    };
    let rows = morph_table(size, region, &params, true, &mut |r| {
        eprintln!(
            "  {}-{}: morph {:.2} dB, dissolve {:.2} dB",
            r.low, r.high, r.morph_psnr, r.dissolve_psnr
        )
    });
    println!(
        "Default avatar at {size}x{size}, {params:?}, {:.1} s\n",
        start.elapsed().as_secs_f64()
    );
    print!("{}", markdown(&rows));
    ExitCode::SUCCESS
}
