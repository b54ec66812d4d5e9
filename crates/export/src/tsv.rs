//! A plain per-frame listing as tab-separated values.

use std::io::Write;

use xsheet_core::{Animation, Error};

use crate::util::{self, dec4};
use crate::{ExportOptions, Exporter};

/// The header row.
pub const HEADER: &str = "frame\ttime\tfrom\tto\toffset\tphone";

/// `tsv`: one row per frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct TsvExporter;

impl Exporter for TsvExporter {
    fn name(&self) -> &'static str {
        "tsv"
    }

    fn description(&self) -> &'static str {
        "TSV, one row per frame: frame, time, from key, to key, strip offset, phone"
    }

    fn write(
        &self,
        animation: &Animation,
        _options: &ExportOptions,
        out: &mut dyn Write,
    ) -> Result<(), Error> {
        let fps = util::fps(animation)?;
        let mut w = util::buffered(out);
        writeln!(w, "{HEADER}")?;
        for frame in &animation.frames {
            writeln!(
                w,
                "{}\t{}\t{}\t{}\t{}\t{}",
                frame.index,
                dec4(frame.time(fps)),
                frame.from,
                frame.to,
                frame.offset,
                frame.phone,
            )?;
        }
        util::finish(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture;

    fn export(animation: &Animation) -> String {
        let mut out = Vec::new();
        TsvExporter
            .write(animation, &ExportOptions::default(), &mut out)
            .expect("write");
        String::from_utf8(out).expect("utf-8")
    }

    #[test]
    fn one_row_per_frame() {
        let animation = fixture::animation();
        let text = export(&animation);
        let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split('\t').collect()).collect();
        assert_eq!(rows[0].join("\t"), HEADER);
        assert_eq!(rows.len(), 1 + animation.frames.len());
        for (row, frame) in rows[1..].iter().zip(&animation.frames) {
            assert_eq!(row.len(), 6);
            assert_eq!(row[0], frame.index.to_string());
            let time: f64 = row[1].parse().expect("time");
            assert!((time - f64::from(frame.index) / 30.0).abs() <= 5e-5);
            assert_eq!(row[2], frame.from.get().to_string());
            assert_eq!(row[3], frame.to.get().to_string());
            assert_eq!(row[4], frame.offset.to_string());
            assert_eq!(row[5], frame.phone.name());
        }
        assert_eq!(rows[1], ["0", "0", "1", "1", "0", "pau"]);
        assert_eq!(rows[5], ["4", "0.1333", "3", "8", "3", "hh"]);
    }

    #[test]
    fn empty_animation_is_a_header() {
        assert_eq!(export(&Animation::default()), format!("{HEADER}\n"));
    }
}
