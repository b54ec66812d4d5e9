//! `Blend(a, b, n)`: which strip offsets a phone of `n` frames shows (METHOD.md 6.0).

/// The offsets for `n` of 1 to 6 frames, as the thesis tabulates them.
const SHORT: [&[u8]; 7] = [
    &[0],
    &[0],
    &[0, 3],
    &[0, 2, 4],
    &[0, 2, 3, 4],
    &[0, 1, 2, 3, 4],
    &[0, 0, 1, 2, 3, 4],
];

/// The number of offsets a blend walks through: 0 to 4 (index 5 is the next phone's index 0).
const SPAN: u32 = 5;

/// The offset shown at frame `i` (from 0) of a blend over `n` frames.
///
/// For `n > 6`, offset `k` is shown `n / 5` times, plus once more for each of the first `n % 5`
/// offsets. Computed per frame so that no blend needs a buffer.
pub fn offset(n: u32, i: u32) -> u8 {
    if n <= 6 {
        let row = SHORT[n as usize];
        return row.get(i as usize).copied().unwrap_or(0);
    }
    let q = n / SPAN;
    let r = n % SPAN;
    let long = r * (q + 1);
    let k = if i < long {
        i / (q + 1)
    } else {
        r + (i - long) / q
    };
    k.min(SPAN - 1) as u8
}

/// All offsets of a blend over `n` frames (at least one, as the thesis's `n <= 1` gives `{0}`).
pub fn offsets(n: u32) -> impl Iterator<Item = u8> {
    (0..n.max(1)).map(move |i| offset(n, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// METHOD.md 6.0, n = 1 to 12, written out by hand from the rule.
    #[test]
    fn blend_table_1_to_12() {
        let expected: [&[u8]; 12] = [
            &[0],
            &[0, 3],
            &[0, 2, 4],
            &[0, 2, 3, 4],
            &[0, 1, 2, 3, 4],
            &[0, 0, 1, 2, 3, 4],
            &[0, 0, 1, 1, 2, 3, 4],
            &[0, 0, 1, 1, 2, 2, 3, 4],
            &[0, 0, 1, 1, 2, 2, 3, 3, 4],
            &[0, 0, 1, 1, 2, 2, 3, 3, 4, 4],
            &[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4],
            &[0, 0, 0, 1, 1, 1, 2, 2, 3, 3, 4, 4],
        ];
        for (n, want) in (1..=12).zip(expected) {
            let got: Vec<u8> = offsets(n).collect();
            assert_eq!(got, want, "n = {n}");
        }
        assert_eq!(offsets(0).collect::<Vec<_>>(), [0]);
    }

    #[test]
    fn long_blends_are_monotone_and_reach_4() {
        for n in 5..500 {
            let v: Vec<u8> = offsets(n).collect();
            assert_eq!(v.len(), n as usize);
            assert!(v.windows(2).all(|w| w[0] <= w[1]));
            assert_eq!(v[0], 0);
            assert_eq!(*v.last().unwrap_or(&0), 4);
        }
    }
}
