//! The same bad inputs through every reader: empty, binary, truncated, huge numbers, unsorted and
//! overlapping. Each must be an error that says what was wrong and where, never a panic.

use std::path::PathBuf;

use xsheet_cuts::{read_file, read_str, reader_for, readers, CutReader, ReadOptions};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

/// A real file of every format, made by tools/make-fixtures.
const SAMPLES: [(&str, &str); 8] = [
    ("textgrid", "movie.TextGrid"),
    ("json", "movie.json"),
    ("tsv", "movie.tsv"),
    ("timit", "movie.phn"),
    ("htk", "movie.lab"),
    ("festival", "movie.segs"),
    ("mbrola", "movie.pho"),
    ("sphinx", "movie.sphinx"),
];

fn reader(name: &str) -> &'static dyn CutReader {
    reader_for(Some(name), None, "").unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn sample(file: &str) -> String {
    std::fs::read_to_string(fixture(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn error(format: &str, text: &str) -> String {
    match read_str(reader(format), text, &ReadOptions::default()) {
        Ok(cuts) => panic!(
            "{format}: expected an error, read {} phones from {text:?}",
            cuts.cuts.phones.len()
        ),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_format_has_a_sample_and_reads_it() {
    assert_eq!(readers().len(), SAMPLES.len());
    for (format, file) in SAMPLES {
        let text = sample(file);
        let read = read_str(reader(format), &text, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{format}: {e}"));
        assert_eq!(read.cuts.phones.len(), 24, "{format}");
    }
}

#[test]
fn empty_input_is_an_error() {
    for (format, _) in SAMPLES {
        for text in ["", "\n\n", "   \n"] {
            let e = error(format, text);
            assert!(!e.is_empty(), "{format}");
        }
    }
}

#[test]
fn binary_input_is_an_error_naming_a_line() {
    let dir = std::env::temp_dir().join(format!("xsheet-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    // A WAV header is what people pass by mistake.
    let wav = std::fs::read(fixture("love.wav")).expect("wav");
    for (format, _) in SAMPLES {
        let path = dir.join(format!("audio.{format}"));
        std::fs::write(&path, &wav[..4096]).expect("write");
        let e = read_file(&path, Some(format), &ReadOptions::default())
            .map(|_| ())
            .expect_err(format);
        let msg = e.to_string();
        assert!(msg.contains("audio."), "{format}: names the file: {msg}");
        assert!(
            msg.contains("binary") || msg.contains("UTF-8"),
            "{format}: says it is not text: {msg}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn truncated_input_never_panics_and_errors_say_where() {
    for (format, file) in SAMPLES {
        let text = sample(file);
        for cut in (1..text.len()).step_by(7) {
            if !text.is_char_boundary(cut) {
                continue;
            }
            if let Err(e) = read_str(reader(format), &text[..cut], &ReadOptions::default()) {
                let has_place = e.location().is_some_and(|l| l.line.is_some())
                    || e.to_string().contains("phones[")
                    || e.to_string().contains("end of");
                assert!(has_place, "{format} cut at {cut}: {e}");
            }
        }
    }
}

/// Replaces the `n`-th time-like number of the sample (counting from 0) with `with`.
fn replace_number(text: &str, n: usize, with: &str) -> String {
    let mut seen = 0;
    let mut out = String::new();
    let mut rest = text;
    while let Some(pos) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(pos);
        let len = from
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(from.len());
        out.push_str(before);
        if seen == n {
            out.push_str(with);
        } else {
            out.push_str(&from[..len]);
        }
        seen += 1;
        rest = &from[len..];
    }
    out.push_str(rest);
    out
}

#[test]
fn huge_numbers_are_errors() {
    for (format, file) in SAMPLES {
        let text = sample(file);
        // The 30th number is a time well inside the data in every sample; in MBROLA's
        // `phone duration pos pitch` lines it is a pitch, which is ignored, so take the duration
        // after it.
        let n = if format == "mbrola" { 31 } else { 30 };
        for huge in ["1e308", "99999999999999999999", "1e999"] {
            let bad = replace_number(&text, n, huge);
            let e = error(format, &bad);
            assert!(
                [
                    "large", "longest", "finite", "number", "order", "overlap", "before", "after",
                    "beyond", "range"
                ]
                .iter()
                .any(|w| e.contains(w)),
                "{format} with {huge}: {e}"
            );
        }
    }
}

/// The sample with two data lines swapped: unsorted, overlapping, or both.
fn swap_lines(text: &str, a: usize, b: usize) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(a, b);
    lines.join("\n") + "\n"
}

#[test]
fn unsorted_and_overlapping_lines_are_errors_naming_the_line() {
    for (format, file) in SAMPLES {
        if format == "textgrid" || format == "mbrola" || format == "festival" {
            continue; // Covered below: their order is implied or nested.
        }
        let text = sample(file);
        let data = text
            .lines()
            .position(|l| {
                l.trim_start()
                    .starts_with(|c: char| c.is_ascii_digit() || c == '{' || c.is_ascii_uppercase())
                    && l.contains(char::is_whitespace)
            })
            .unwrap_or(0)
            + 3;
        let bad = swap_lines(&text, data, data + 2);
        let e = error(format, &bad);
        assert!(
            ["order", "overlap", "before"].iter().any(|w| e.contains(w)),
            "{format}: {e}"
        );
        assert!(e.contains("line"), "{format}: {e}");
    }
    // Festival's end-time lists: an end before the one before it.
    let e = error("festival", "#\n0.5 100 aa\n0.3 100 b\n");
    assert!(e.contains("line 3") && e.contains("order"), "{e}");
    // MBROLA durations cannot be negative.
    let e = error("mbrola", "aa 100\nb -20\n");
    assert!(e.contains("line 2"), "{e}");
    // TextGrid intervals that overlap.
    let tg = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = 1\n\
              tiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n\
              name = \"phones\"\n        xmin = 0\n        xmax = 1\n        intervals: size = 2\n\
              intervals [1]:\n            xmin = 0\n            xmax = 0.6\n            text = \"aa\"\n\
              intervals [2]:\n            xmin = 0.4\n            xmax = 1\n            text = \"b\"\n";
    let e = error("textgrid", tg);
    assert!(
        e.contains("line") && ["overlap", "before", "order"].iter().any(|w| e.contains(w)),
        "{e}"
    );
}
