//! Fuzzing the sphinx reader: arbitrary text, token soups and damaged valid files never make it
//! panic, its errors name the line, and whatever it reads, its writer writes readably.

mod mutate;

use proptest::prelude::*;
use xsheet_cuts::sphinx::Sphinx;

/// Valid files to damage.
static SEEDS: &[&str] = &[
    include_str!("../../../fixtures/movie.sphinx"),
    include_str!("../../../fixtures/apple.sphinx"),
    include_str!("../../../fixtures/movie.words.sphinx"),
    "INFO: x.c(1): y\n<s> 0.000 0.160 1.000000\nwould 0.170 0.320 0.992\nyou(2) 0.330 0.440 0.981\n++NOISE++ 0.450 0.500 1.000000\n</s> 0.510 0.960 1.000000\nwould you\n",
];

proptest! {
    #![proptest_config(mutate::config())]

    #[test]
    fn arbitrary_text(text in any::<String>()) {
        mutate::check(&Sphinx, &Sphinx, &text);
    }

    #[test]
    fn token_soup(text in mutate::token_soup()) {
        mutate::check(&Sphinx, &Sphinx, &text);
    }

    #[test]
    fn damaged_files(text in mutate::mutated(SEEDS)) {
        mutate::check(&Sphinx, &Sphinx, &text);
    }
}

#[test]
fn seeds_read() {
    for seed in SEEDS {
        mutate::check(&Sphinx, &Sphinx, seed);
        let read = xsheet_cuts::read_str(&Sphinx, seed, &xsheet_cuts::ReadOptions::default());
        assert!(read.is_ok(), "{read:?}");
    }
}
