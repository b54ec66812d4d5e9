//! Fuzzing the festival reader: arbitrary text, token soups and damaged valid files never make it
//! panic, its errors name the line, and whatever it reads, its writer writes readably.

mod mutate;

use proptest::prelude::*;
use xsheet_cuts::festival::Festival;

/// Valid files to damage.
static SEEDS: &[&str] = &[
    include_str!("../../../fixtures/movie.segs"),
    include_str!("../../../fixtures/love.segs"),
    include_str!("../../../fixtures/thesis/movie.phones"),
    "signal a\nnfields 1\n#\n0.1750 125 pau ; x\n0.3 125 aa\n",
];

proptest! {
    #![proptest_config(mutate::config())]

    #[test]
    fn arbitrary_text(text in any::<String>()) {
        mutate::check(&Festival, &Festival, &text);
    }

    #[test]
    fn token_soup(text in mutate::token_soup()) {
        mutate::check(&Festival, &Festival, &text);
    }

    #[test]
    fn damaged_files(text in mutate::mutated(SEEDS)) {
        mutate::check(&Festival, &Festival, &text);
    }
}

#[test]
fn seeds_read() {
    for seed in SEEDS {
        mutate::check(&Festival, &Festival, seed);
        let read = xsheet_cuts::read_str(&Festival, seed, &xsheet_cuts::ReadOptions::default());
        assert!(read.is_ok(), "{read:?}");
    }
}
