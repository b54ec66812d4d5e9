//! Fuzzing the timit reader: arbitrary text, token soups and damaged valid files never make it
//! panic, its errors name the line, and whatever it reads, its writer writes readably.

mod mutate;

use proptest::prelude::*;
use xsheet_cuts::timit::Timit;

/// Valid files to damage.
static SEEDS: &[&str] = &[
    include_str!("../../../fixtures/movie.phn"),
    include_str!("../../../fixtures/tom.phn"),
    "0 3050 h#\n3050 4559 sh\n4559 5723 ix\n5723 6642 hv\n6642 8772 eh\n8772 9190 dcl\n9190 10337 jh\n10337 12500 h#\n",
    "0 0.5 h#\n0.5 1.0 aa\n",
];

proptest! {
    #![proptest_config(mutate::config())]

    #[test]
    fn arbitrary_text(text in any::<String>()) {
        mutate::check(&Timit, &Timit, &text);
    }

    #[test]
    fn token_soup(text in mutate::token_soup()) {
        mutate::check(&Timit, &Timit, &text);
    }

    #[test]
    fn damaged_files(text in mutate::mutated(SEEDS)) {
        mutate::check(&Timit, &Timit, &text);
    }
}

#[test]
fn seeds_read() {
    for seed in SEEDS {
        mutate::check(&Timit, &Timit, seed);
        let read = xsheet_cuts::read_str(&Timit, seed, &xsheet_cuts::ReadOptions::default());
        assert!(read.is_ok(), "{read:?}");
    }
}
