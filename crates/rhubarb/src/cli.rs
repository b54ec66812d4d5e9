//! Rhubarb Lip Sync 1.14's command line (`xsheet rhubarb ...`, and the `xsheet` binary called
//! `rhubarb`), parsed as Rhubarb's TCLAP 1.2.1 parses it (docs/RHUBARB.md §1), over [`run`].
//!
//! Values follow their option (`-f json`) or share its argument after one space (`"-f json"`);
//! `--name=value` is not an option; names are case-sensitive and enum values are not; each option
//! once; one input file, anywhere; `--` ends the options. Parse errors print TCLAP's text and
//! exit 1, never as JSON (as Rhubarb).

use std::ffi::OsString;
use std::io::Write;
use std::str::FromStr;

use crate::{run, Console, NotAValue, Options};

/// How an option takes its value.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Switch,
    Value,
}

/// Every option: short name, long name, kind, the value's name in the usage, description.
const OPTIONS: &[(Option<char>, &str, Kind, &str, &str)] = &[
    (Some('r'), "recognizer", Kind::Value, "<pocketSphinx|phonetic>", "The dialog recognizer. xsheet: pocketSphinx runs its auto recogniser (Whisper's words when its model is installed, else PocketSphinx's, timed by the PocketSphinx aligner), phonetic PocketSphinx's allphone decoder."),
    (Some('f'), "exportFormat", Kind::Value, "<dat|tsv|xml|json>", "The export format."),
    (None, "datFrameRate", Kind::Value, "<number>", "Only for dat exporter: the desired frame rate."),
    (None, "datUsePrestonBlair", Kind::Switch, "", "Only for dat exporter: uses the Preston Blair mouth shape names."),
    (Some('d'), "dialogFile", Kind::Value, "<string>", "A file containing the text of the dialog."),
    (None, "extendedShapes", Kind::Value, "<string>", "All extended, optional shapes to use."),
    (None, "threads", Kind::Value, "<number>", "The maximum number of worker threads to use."),
    (Some('q'), "quiet", Kind::Switch, "", "Suppresses all output to stderr except for warnings and error messages."),
    (None, "machineReadable", Kind::Switch, "", "Formats all output to stderr in a structured JSON format."),
    (None, "consoleLevel", Kind::Value, "<Trace|Debug|Info|Warn|Error|Fatal>", "The minimum log level that will be printed on the console (stderr). xsheet's default: Warn."),
    (None, "logFile", Kind::Value, "<string>", "The log file path."),
    (None, "logLevel", Kind::Value, "<Trace|Debug|Info|Warn|Error|Fatal>", "The minimum log level that will be written to the log file"),
    (Some('o'), "output", Kind::Value, "<string>", "The output file path."),
    (None, "ignore_rest", Kind::Switch, "", "Ignores the rest of the labeled arguments following this flag."),
    (None, "version", Kind::Switch, "", "Displays version information and exits."),
    (Some('h'), "help", Kind::Switch, "", "Displays usage information and exits."),
];

/// What the command line asked for.
enum Parsed {
    Run(Box<Options>),
    Help,
    Version,
}

/// A TCLAP parse error: the argument it concerns (TCLAP's id) and its message.
struct ParseError {
    argument: String,
    message: String,
}

/// An enum value error, reported without usage as Rhubarb does.
enum Failure {
    Parse(ParseError),
    Value(String),
}

fn id(short: Option<char>, long: &str) -> String {
    match short {
        Some(c) => format!("-{c} (--{long})"),
        None => format!("(--{long})"),
    }
}

fn parse_error(argument: impl Into<String>, message: impl Into<String>) -> Failure {
    Failure::Parse(ParseError {
        argument: argument.into(),
        message: message.into(),
    })
}

/// An enumerated option's value, when given, parsed as Rhubarb's `EnumConverter` does.
fn enum_value<T: FromStr<Err = NotAValue>>(given: Option<String>) -> Result<Option<T>, Failure> {
    given
        .map(|v| {
            v.parse()
                .map_err(|e: NotAValue| Failure::Value(e.to_string()))
        })
        .transpose()
}

/// Parses Rhubarb's arguments (without the program name).
fn parse(args: &[String]) -> Result<Parsed, Failure> {
    let mut given = Given::default();
    let mut rest = false;
    let mut args = args.iter();
    while let Some(arg) = args.next() {
        if rest {
            given.input.get_or_insert_with(|| arg.clone());
            continue;
        }
        if arg == "--" || arg == "--ignore_rest" {
            rest = true;
            continue;
        }
        if let Some(stop) = given.take(arg, &mut args)? {
            return Ok(stop);
        }
    }
    given.options().map(|o| Parsed::Run(Box::new(o)))
}

/// TCLAP's id of the option at `k` in [`OPTIONS`].
fn id_of(k: usize) -> String {
    id(OPTIONS[k].0, OPTIONS[k].1)
}

/// Where the option of this long name is in [`OPTIONS`].
fn index(long: &str) -> Option<usize> {
    OPTIONS.iter().position(|o| o.1 == long)
}

/// Where the option `flag` (`--long` or `-s`) is in [`OPTIONS`].
fn find(flag: &str) -> Option<usize> {
    if let Some(long) = flag.strip_prefix("--") {
        index(long)
    } else if let Some(short) = flag.strip_prefix('-').filter(|s| s.chars().count() == 1) {
        OPTIONS
            .iter()
            .position(|o| o.0.is_some_and(|c| short.starts_with(c)))
    } else {
        None
    }
}

/// Combined single-letter switches (`-qh`): where each is in [`OPTIONS`], when all are switches.
fn combined_switches(flag: &str) -> Option<Vec<usize>> {
    if flag.len() <= 2 || flag.starts_with("--") {
        return None;
    }
    flag.strip_prefix('-')?
        .chars()
        .map(|c| {
            OPTIONS
                .iter()
                .position(|o| o.0 == Some(c) && o.2 == Kind::Switch)
        })
        .collect()
}

/// What the arguments gave, by [`OPTIONS`] index, before it is read into [`Options`].
struct Given {
    values: Vec<Option<String>>,
    switches: Vec<bool>,
    input: Option<String>,
}

impl Default for Given {
    fn default() -> Self {
        Given {
            values: vec![None; OPTIONS.len()],
            switches: vec![false; OPTIONS.len()],
            input: None,
        }
    }
}

impl Given {
    /// Takes one argument `arg`, and the one after it from `next` when it is an option's value.
    /// `Some` when it asks for help or the version, which end the parse.
    fn take(
        &mut self,
        arg: &str,
        next: &mut std::slice::Iter<'_, String>,
    ) -> Result<Option<Parsed>, Failure> {
        // "flag value" in one argument: the part before the first space names the option.
        let (flag, inline) = match arg.split_once(' ') {
            Some((f, v)) if f.starts_with('-') => (f, Some(v.to_string())),
            _ => (arg, None),
        };
        let found = find(flag);
        if found.is_none() && inline.is_none() {
            if let Some(all) = combined_switches(flag) {
                for k in all {
                    if let Some(stop) = self.switch_on(k)? {
                        return Ok(Some(stop));
                    }
                }
                return Ok(None);
            }
        }
        let Some(k) = found.filter(|&k| inline.is_none() || OPTIONS[k].2 == Kind::Value) else {
            if self.input.is_none() {
                self.input = Some(arg.to_string());
                return Ok(None);
            }
            return Err(parse_error(arg, "Couldn't find match for argument"));
        };
        match OPTIONS[k].2 {
            Kind::Switch => self.switch_on(k),
            Kind::Value => {
                let value = match inline {
                    Some(v) => v,
                    None => next.next().cloned().ok_or_else(|| {
                        parse_error(id_of(k), "Missing a value for this argument!")
                    })?,
                };
                self.set_value(k, value)?;
                Ok(None)
            }
        }
    }

    /// Sets the switch at `k`; `Some` for `--help` and `--version`.
    fn switch_on(&mut self, k: usize) -> Result<Option<Parsed>, Failure> {
        if self.switches[k] {
            return Err(parse_error(id_of(k), "Argument already set!"));
        }
        self.switches[k] = true;
        Ok(match OPTIONS[k].1 {
            "help" => Some(Parsed::Help),
            "version" => Some(Parsed::Version),
            _ => None,
        })
    }

    fn set_value(&mut self, k: usize, value: String) -> Result<(), Failure> {
        if self.values[k].is_some() {
            return Err(parse_error(id_of(k), "Argument already set!"));
        }
        self.values[k] = Some(value);
        Ok(())
    }

    fn value(&self, long: &str) -> Option<String> {
        index(long).and_then(|k| self.values[k].clone())
    }

    fn switch(&self, long: &str) -> bool {
        index(long).is_some_and(|k| self.switches[k])
    }

    /// The value of `long`, unless it is empty: an empty value leaves the default (TCLAP reads
    /// nothing from it).
    fn given(&self, long: &str) -> Option<String> {
        self.value(long).filter(|v| !v.is_empty())
    }

    /// A number option's value, when given.
    fn number<T: FromStr>(&self, long: &str) -> Result<Option<T>, Failure> {
        self.given(long)
            .map(|v| {
                v.trim().parse::<T>().map_err(|_| {
                    parse_error(
                        index(long).map_or_else(|| id(None, long), id_of),
                        format!("Couldn't read argument value from string '{v}'"),
                    )
                })
            })
            .transpose()
    }

    /// The options, over Rhubarb's defaults.
    fn options(self) -> Result<Options, Failure> {
        let Some(input) = self.input.clone() else {
            return Err(parse_error(" ", "Required argument missing: inputFile"));
        };
        let mut options = Options {
            input,
            ..Options::default()
        };
        if let Some(v) = enum_value(self.given("exportFormat"))? {
            options.format = v;
        }
        if let Some(v) = enum_value(self.given("recognizer"))? {
            options.recognizer = v;
        }
        if let Some(v) = enum_value(self.given("consoleLevel"))? {
            options.console_level = v;
        }
        if let Some(v) = enum_value(self.given("logLevel"))? {
            options.log_level = v;
        }
        if let Some(fps) = self.number("datFrameRate")? {
            options.dat_frame_rate = fps;
        }
        options.threads = self.number("threads")?;
        // Unlike the others, an empty --extendedShapes is a value: no extended shapes.
        if let Some(v) = self.value("extendedShapes") {
            options.extended_shapes = v;
        }
        options.output = self.value("output");
        options.dialog_file = self.value("dialogFile");
        options.log_file = self.value("logFile");
        options.dat_use_preston_blair = self.switch("datUsePrestonBlair");
        // Rhubarb checks quiet first: -q wins over --machineReadable.
        options.console = if self.switch("quiet") {
            Console::Quiet
        } else if self.switch("machineReadable") {
            Console::MachineReadable
        } else {
            Console::Nice
        };
        Ok(options)
    }
}

fn short_usage(program: &str) -> String {
    let mut s = format!("{program} ");
    for (short, long, kind, value, _) in OPTIONS {
        let name = match short {
            Some(c) => format!("-{c}"),
            None => format!("--{long}"),
        };
        let name = if *long == "ignore_rest" {
            "--".to_string()
        } else {
            name
        };
        s.push_str(&match kind {
            Kind::Switch => format!(" [{name}]"),
            Kind::Value => format!(" [{name} {value}]"),
        });
    }
    s.push_str(" <string>");
    s
}

fn help(program: &str) -> String {
    let mut s = format!(
        "\nxsheet's drop-in for Rhubarb Lip Sync {} (its options and output formats; the lip sync \
         is xsheet's). See docs/RHUBARB.md.\n\nShort usage:\n{}\n\nLong usage:\n\n",
        crate::RHUBARB_VERSION,
        short_usage(program)
    );
    for (short, long, kind, value, what) in OPTIONS {
        let mut name = match short {
            Some(c) => format!("-{c}"),
            None => String::new(),
        };
        let long_name = if *long == "ignore_rest" {
            "--,  --ignore_rest".to_string()
        } else {
            format!("--{long}")
        };
        if name.is_empty() {
            name = long_name;
        } else {
            name = format!("{name},  {long_name}");
        }
        if *kind == Kind::Value {
            name = format!("{name} {value}");
        }
        s.push_str(&format!("{name}\n    {what}\n"));
    }
    s.push_str(
        "<string>\n    The input file. Must be a sound file in WAVE or Ogg Vorbis format.\n\n",
    );
    s
}

/// The program name Rhubarb's messages use: the file name of the running executable.
fn program_name(argv0: &str) -> String {
    std::path::Path::new(argv0).file_name().map_or_else(
        || "rhubarb".to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Runs Rhubarb's command line: `argv0` as called, `args` after it. Returns the exit code.
pub fn main(argv0: OsString, args: Vec<OsString>) -> u8 {
    let argv0 = argv0.to_string_lossy().into_owned();
    let args: Vec<String> = args
        .into_iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let program = program_name(&argv0);
    let fatal = |reason: &str| {
        eprintln!("[Fatal] Application terminating with error: {reason}");
        1
    };
    match parse(&args) {
        Ok(Parsed::Help) => {
            print!("{}", help(&program));
            let _ = std::io::stdout().flush();
            0
        }
        Ok(Parsed::Version) => {
            print!("{}", crate::version_text());
            let _ = std::io::stdout().flush();
            0
        }
        Ok(Parsed::Run(mut options)) => {
            options.command_line = std::iter::once(argv0).chain(args).collect();
            let stdout = std::io::stdout();
            let code = run(&options, &mut stdout.lock(), Box::new(std::io::stderr()));
            u8::try_from(code).unwrap_or(1)
        }
        Err(Failure::Value(reason)) => fatal(&reason),
        Err(Failure::Parse(e)) => {
            eprintln!(
                "Invalid command-line arguments. Argument: {}\n{}\n\nShort usage:\n{}\n\nFor complete usage and help, type `{program} --help`\n",
                e.argument,
                e.message,
                short_usage(&program)
            );
            fatal("Invalid command line.")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ExportFormat, Level, RecognizerType};

    fn run(args: &[&str]) -> Result<Parsed, Failure> {
        parse(&args.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    }

    fn options(args: &[&str]) -> Options {
        match run(args) {
            Ok(Parsed::Run(o)) => *o,
            Ok(_) => panic!("help or version"),
            Err(Failure::Parse(e)) => panic!("{}: {}", e.argument, e.message),
            Err(Failure::Value(v)) => panic!("{v}"),
        }
    }

    fn parse_failure(args: &[&str]) -> (String, String) {
        match run(args) {
            Err(Failure::Parse(e)) => (e.argument, e.message),
            _ => panic!("expected a parse error for {args:?}"),
        }
    }

    #[test]
    fn blender_ng_and_godot_command_lines() {
        // Rhubarb Lip Sync NG (Blender).
        let o = options(&[
            "-f",
            "json",
            "--machineReadable",
            "--extendedShapes",
            "",
            "-r",
            "phonetic",
            "--dialogFile",
            "d.txt",
            "/a/b.ogg",
        ]);
        assert_eq!(o.format, ExportFormat::Json);
        assert_eq!(o.console, Console::MachineReadable);
        assert_eq!(o.extended_shapes, "");
        assert_eq!(o.recognizer, RecognizerType::Phonetic);
        assert_eq!(o.dialog_file.as_deref(), Some("d.txt"));
        assert_eq!(o.input, "/a/b.ogg");
        // Godot 4: input first, long names.
        let o = options(&[
            "a.wav",
            "--output",
            "o.tsv",
            "--recognizer",
            "pocketSphinx",
            "--extendedShapes",
            "GHX",
            "--exportFormat",
            "tsv",
        ]);
        assert_eq!(
            (o.input.as_str(), o.output.as_deref()),
            ("a.wav", Some("o.tsv"))
        );
        assert_eq!(o.extended_shapes, "GHX");
    }

    #[test]
    fn tclap_details() {
        // Flag and value in one argument; enum values in any case.
        let o = options(&[
            "-o /tmp/out.json",
            "-f JSON",
            "--consoleLevel",
            "WARN",
            "x.wav",
        ]);
        assert_eq!(o.output.as_deref(), Some("/tmp/out.json"));
        assert_eq!(o.format, ExportFormat::Json);
        assert_eq!(o.console_level, Level::Warn);
        // -q wins over --machineReadable; --threads and --datFrameRate read numbers.
        let o = options(&[
            "--machineReadable",
            "-q",
            "--threads",
            "2",
            "--datFrameRate",
            "29.97",
            "x.wav",
        ]);
        assert_eq!(o.console, Console::Quiet);
        assert_eq!(o.threads, Some(2));
        assert_eq!(o.dat_frame_rate, 29.97);
        // An empty enum or number keeps the default.
        let o = options(&["-f", "", "--threads", "", "x.wav"]);
        assert_eq!((o.format, o.threads), (ExportFormat::Tsv, None));
        // `--` ends the options.
        let o = options(&["--", "-f", "x.wav"]);
        assert_eq!(o.input, "-f");
        // --name=value is no option: it becomes the input.
        let o = options(&["--output=x"]);
        assert_eq!(o.input, "--output=x");
        assert!(matches!(run(&["-qh"]), Ok(Parsed::Help)));
        assert!(matches!(
            run(&["x.wav", "--version", "--bogus"]),
            Ok(Parsed::Version)
        ));
    }

    #[test]
    fn errors_are_tclaps() {
        assert_eq!(
            parse_failure(&["-o"]),
            (
                "-o (--output)".into(),
                "Missing a value for this argument!".into()
            )
        );
        assert_eq!(
            parse_failure(&["-f", "json", "-f", "tsv", "x.wav"]).1,
            "Argument already set!"
        );
        assert_eq!(
            parse_failure(&["x.wav", "--bogus"]),
            ("--bogus".into(), "Couldn't find match for argument".into())
        );
        assert_eq!(
            parse_failure(&["x.wav", "y.wav"]).1,
            "Couldn't find match for argument"
        );
        assert_eq!(
            parse_failure(&[]),
            (" ".into(), "Required argument missing: inputFile".into())
        );
        assert_eq!(
            parse_failure(&["--threads", "two", "x.wav"]),
            (
                "(--threads)".into(),
                "Couldn't read argument value from string 'two'".into()
            )
        );
        assert!(
            matches!(run(&["-f", "csv", "x.wav"]), Err(Failure::Value(v)) if v == "csv is not a valid ExportFormat value.")
        );
        // Names are case-sensitive: --exportformat is no option; it becomes the input, and then
        // "json" is one argument too many.
        assert_eq!(
            parse_failure(&["--exportformat", "json"]).1,
            "Couldn't find match for argument"
        );
    }
}
