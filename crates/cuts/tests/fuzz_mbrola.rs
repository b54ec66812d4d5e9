//! Fuzzing the mbrola reader: arbitrary text, token soups and damaged valid files never make it
//! panic, its errors name the line, and whatever it reads, its writer writes readably.

mod mutate;

use proptest::prelude::*;
use xsheet_cuts::mbrola::Mbrola;

/// Valid files to damage.
static SEEDS: &[&str] = &[
    include_str!("../../../fixtures/movie.pho"),
    include_str!("../../../fixtures/tom.pho"),
    "; c\n_ 175\naI 85 50 120\nl 75\nV 90 0 110 100 105\n#\n",
];

proptest! {
    #![proptest_config(mutate::config())]

    #[test]
    fn arbitrary_text(text in any::<String>()) {
        mutate::check(&Mbrola, &Mbrola, &text);
    }

    #[test]
    fn token_soup(text in mutate::token_soup()) {
        mutate::check(&Mbrola, &Mbrola, &text);
    }

    #[test]
    fn damaged_files(text in mutate::mutated(SEEDS)) {
        mutate::check(&Mbrola, &Mbrola, &text);
    }
}

#[test]
fn seeds_read() {
    for seed in SEEDS {
        mutate::check(&Mbrola, &Mbrola, seed);
        let read = xsheet_cuts::read_str(&Mbrola, seed, &xsheet_cuts::ReadOptions::default());
        assert!(read.is_ok(), "{read:?}");
    }
}
