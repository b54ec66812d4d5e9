//! How long Whisper's encoder takes for one window, and a whole decode of the same window:
//! `cargo run --release -p xsheet-whisper --example enc_bench -- MODEL.bin CLIP.wav`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        return Err("usage: enc_bench MODEL.bin CLIP.wav".into());
    }
    whisper_rs::install_logging_hooks();
    let ctx = whisper_rs::WhisperContext::new_with_params(&args[0], Default::default())?;
    let mut state = ctx.create_state()?;
    let pcm = xsheet_decode::read_all_16k(&args[1])?.quantized();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        state.pcm_to_mel(&pcm, 1)?;
        let mel = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        state.encode(0, 1)?;
        let enc = t.elapsed().as_secs_f64();
        let mut p =
            whisper_rs::FullParams::new(whisper_rs::SamplingStrategy::Greedy { best_of: 1 });
        p.set_language(Some("en"));
        p.set_n_threads(1);
        let t = std::time::Instant::now();
        state.full(p, &pcm)?;
        let full = t.elapsed().as_secs_f64();
        let tokens: i32 = state.as_iter().map(|s| s.n_tokens()).sum();
        println!("mel {mel:.3} s, encode {enc:.3} s, full {full:.3} s ({tokens} tokens)");
    }
    Ok(())
}
