//! Small helpers the exporters share: number formatting, field cleaning, checks.

use std::fmt;
use std::io::{BufWriter, Write};

use xsheet_core::{Animation, Error, WordCut, WordRecord};

/// The size of the buffer every exporter writes through. The callers may hand us an unbuffered
/// file; an hour of speech is some 108,000 small writes.
const BUFFER: usize = 64 * 1024;

/// A buffered writer over the caller's output.
pub(crate) fn buffered(out: &mut dyn Write) -> BufWriter<&mut dyn Write> {
    BufWriter::with_capacity(BUFFER, out)
}

/// Flushes the buffer into the caller's output, so that write errors surface as [`Error::Io`]
/// rather than being lost when the buffer is dropped.
pub(crate) fn finish(mut w: BufWriter<&mut dyn Write>) -> Result<(), Error> {
    w.flush()?;
    Ok(())
}

/// A number with at most `places` decimals and no trailing zeros, as the thesis's Table 5.1 prints
/// times: `1.701`, `0.0883`, `3`. Non-finite values print as Rust prints them (`NaN`, `inf`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decimal {
    value: f64,
    places: u32,
}

/// [`Decimal`] with up to 4 places.
pub(crate) fn dec4(value: f64) -> Decimal {
    Decimal { value, places: 4 }
}

impl fmt::Display for Decimal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let scale = 10u64.pow(self.places);
        let scaled = (self.value * scale as f64).round();
        // Beyond 2^53 the scaled integer is no longer exact; such values are not times anyway.
        if !scaled.is_finite() || scaled.abs() >= 9.0e15 {
            return write!(f, "{}", self.value);
        }
        let negative = scaled < 0.0;
        let magnitude = scaled.abs() as u64;
        let (int, mut frac) = (magnitude / scale, magnitude % scale);
        if negative && magnitude != 0 {
            f.write_str("-")?;
        }
        write!(f, "{int}")?;
        if frac != 0 {
            let mut digits = self.places as usize;
            while frac % 10 == 0 {
                frac /= 10;
                digits -= 1;
            }
            write!(f, ".{frac:0digits$}")?;
        }
        Ok(())
    }
}

/// Rounds to 6 decimals (a microsecond) for the JSON export, so that `1/30` is written
/// `0.033333` and sums of cut times lose their binary noise (`1.7010000000000001`).
pub(crate) fn round6(value: f64) -> f64 {
    if value.is_finite() {
        (value * 1e6).round() / 1e6
    } else {
        value
    }
}

/// A text for one TSV field: tabs and line breaks, which would break the row, become spaces.
pub(crate) struct Field<'a>(pub(crate) &'a str);

impl fmt::Display for Field<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for part in self.0.split(['\t', '\n', '\r']).enumerate() {
            if part.0 > 0 {
                f.write_str(" ")?;
            }
            f.write_str(part.1)?;
        }
        Ok(())
    }
}

/// The frame rate, checked: positive and finite. Only needed, and so only checked, when there are
/// frames to place in time, so that an empty default [`Animation`] still exports.
pub(crate) fn fps(animation: &Animation) -> Result<f64, Error> {
    let fps = animation.fps;
    if animation.frames.is_empty() || (fps.is_finite() && fps > 0.0) {
        Ok(fps)
    } else {
        Err(Error::Config(format!(
            "cannot export an animation at {fps} fps: the frame rate must be positive"
        )))
    }
}

/// The word a record belongs to.
pub(crate) fn word_of<'a>(
    animation: &'a Animation,
    record: &WordRecord,
) -> Result<&'a WordCut, Error> {
    animation.words.get(record.index as usize).ok_or_else(|| {
        Error::Config(format!(
            "word record {} has no word: the animation holds {} words",
            record.index,
            animation.words.len()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_print_like_table_5_1() {
        let cases = [
            (1.3473, "1.3473"),
            (1.701, "1.701"),
            (0.1 + 0.2, "0.3"),
            (2.466 - 2.0172, "0.4488"),
            (3.0, "3"),
            (0.0, "0"),
            (-0.0, "0"),
            (-0.00001, "0"),
            (-1.25, "-1.25"),
            (0.00005, "0.0001"),
            (1.0 / 30.0, "0.0333"),
            (0.99999, "1"),
        ];
        for (value, text) in cases {
            assert_eq!(dec4(value).to_string(), text, "{value}");
        }
        assert_eq!(dec4(f64::NAN).to_string(), "NaN");
    }

    #[test]
    fn fields_lose_tabs_and_newlines() {
        assert_eq!(Field("a\tb\nc\r\nd").to_string(), "a b c  d");
        assert_eq!(Field("plain").to_string(), "plain");
    }

    #[test]
    fn round6_drops_binary_noise() {
        assert_eq!(round6(0.1 + 0.2), 0.3);
        assert_ne!(0.1 + 0.2, 0.3);
        assert_eq!(round6(1.0 / 30.0), 0.033333);
    }
}
