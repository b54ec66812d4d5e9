//! Fuzzing the htk reader: arbitrary text, token soups and damaged valid files never make it
//! panic, its errors name the line, and whatever it reads, its writer writes readably.

mod mutate;

use proptest::prelude::*;
use xsheet_cuts::htk::Htk;

/// Valid files to damage.
static SEEDS: &[&str] = &[
    include_str!("../../../fixtures/movie.lab"),
    include_str!("../../../fixtures/apple.lab"),
    "#!MLF!#\n\"*/a.rec\"\n0.0 0.2 sil -50.5 SIL\n0.2 0.3 hh -12 hello\n0.3 0.4 ax -3.5\n0.4 0.5 l\n0.5 0.6 ow\n0.6 0.9 sil\n.\n",
    "0 1750000 x^x-pau+w=uh@x_x/A:0_0_0\n1750000 2400000 x^pau-w+uh=d@1_2/A:0_0_0\n",
];

proptest! {
    #![proptest_config(mutate::config())]

    #[test]
    fn arbitrary_text(text in any::<String>()) {
        mutate::check(&Htk, &Htk, &text);
    }

    #[test]
    fn token_soup(text in mutate::token_soup()) {
        mutate::check(&Htk, &Htk, &text);
    }

    #[test]
    fn damaged_files(text in mutate::mutated(SEEDS)) {
        mutate::check(&Htk, &Htk, &text);
    }
}

#[test]
fn seeds_read() {
    for seed in SEEDS {
        mutate::check(&Htk, &Htk, seed);
        let read = xsheet_cuts::read_str(&Htk, seed, &xsheet_cuts::ReadOptions::default());
        assert!(read.is_ok(), "{read:?}");
    }
}
