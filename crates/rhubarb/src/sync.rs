//! One Rhubarb run: checks, the `start` event, audio and dialog in, cues out, `success` or
//! `failure` — in Rhubarb's order (`rhubarb/src/rhubarb/main.cpp`).

use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use xsheet_core::fs::{write_atomic, AtomicError};
use xsheet_export::rhubarb::{self as cues_of, dat, json, tsv, xml, ShapeSet};
use xsheet_pipeline::{EarsOptions, Job, Progress, RecognizerName, SyncOptions, Syncer};

use crate::events::{Events, Level};
use crate::options::{ExportFormat, Options, RecognizerType};

type Shared = Arc<Mutex<Events>>;

fn lock(events: &Shared) -> MutexGuard<'_, Events> {
    // A panic while it was held leaves the events as usable as before.
    events.lock().unwrap_or_else(|p| p.into_inner())
}

/// Runs `rhubarb` with these options: the result to `-o` or `stdout`, the events to `stderr`.
/// Returns the exit code, 0 or 1, as Rhubarb's.
pub fn run(options: &Options, stdout: &mut dyn Write, stderr: Box<dyn Write + Send>) -> i32 {
    let events: Shared = Arc::new(Mutex::new(Events::new(
        options.console,
        options.console_level,
        stderr,
    )));
    // Checks Rhubarb makes once its console is set up, before `start`.
    if let Some(path) = &options.log_file {
        match std::fs::File::create(path) {
            Ok(file) => lock(&events).set_log_file(Box::new(file), options.log_level),
            Err(e) => {
                lock(&events).failure(&format!("Could not create log file {path}.\n{e}"));
                return 1;
            }
        }
    }
    let failed = |reason: &str| {
        lock(&events).failure(reason);
        1
    };
    if options.threads.is_some_and(|t| t < 1) {
        return failed("Thread count must be 1 or higher.");
    }
    let set = match ShapeSet::parse(&options.extended_shapes) {
        Ok(set) => set,
        Err(c) => return failed(&format!("{c} is not a valid Shape value.")),
    };
    if options.format == ExportFormat::Dat
        && !(dat::MIN_FRAME_RATE..=dat::MAX_FRAME_RATE).contains(&options.dat_frame_rate)
    {
        return failed("Frame rate must be between 24 and 100 fps.");
    }

    lock(&events).start(&options.input);
    let quoted: Vec<String> = options
        .command_line
        .iter()
        .map(|a| format!("\"{a}\""))
        .collect();
    lock(&events).log(Level::Debug, &format!("Command line: {}", quoted.join(" ")));
    match process(options, set, &events, stdout) {
        Ok(()) => {
            lock(&events).success();
            0
        }
        Err(reason) => failed(&format!(
            "Error processing file {}.\n{reason}",
            options.input
        )),
    }
}

/// The input made absolute against the working directory, not normalised, as Rhubarb's
/// `std::filesystem::absolute` makes the `soundFile` it writes.
fn absolute(input: &str) -> String {
    let path = Path::new(input);
    if path.is_absolute() {
        return input.to_string();
    }
    match std::env::current_dir() {
        Ok(cwd) => cwd.join(path).display().to_string(),
        Err(_) => input.to_string(),
    }
}

/// Reads the dialog file as Rhubarb does: it must exist and be UTF-8 (ASCII included).
fn read_dialog(path: &str) -> Result<String, String> {
    if !Path::new(path).exists() {
        return Err(format!("File {path} does not exist."));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("Error reading file {path}.\n{e}"))?;
    String::from_utf8(bytes)
        .map_err(|_| format!("Error reading file {path}.\nFile encoding is not ASCII or UTF-8."))
}

/// Writes `-o`'s file with [`write_atomic`]: through a temporary file beside it, renamed into
/// place, so that a failed run leaves the old file whole and a program polling for the file (the
/// Godot 3 plugin does) never reads half of it. A link is written through (its target replaced),
/// and something there that is not a regular file (`/dev/stdout`, a FIFO, a device) is written
/// into as Rhubarb writes it, never replaced.
fn write_file(path: &str, bytes: &[u8]) -> Result<(), String> {
    write_atomic(path, |w| w.write_all(bytes)).map_err(|e| match e {
        AtomicError::Link { source, .. } => {
            format!("Could not write {path}: it is a link to nowhere.\n{source}")
        }
        AtomicError::Folder { .. } => format!("Could not write {path}: it is a folder."),
        AtomicError::NoFileName { .. } => format!("{path} is not a file name."),
        AtomicError::Create { temp, source, .. }
        | AtomicError::Write {
            temp: Some(temp),
            source,
            ..
        } => format!("Could not write {}.\n{source}", temp.display()),
        AtomicError::Open { source, .. }
        | AtomicError::Write { source, .. }
        | AtomicError::Rename { source, .. } => format!("Could not write {path}.\n{source}"),
        other => format!("Could not write {path}.\n{other}"),
    })
}

fn process(
    options: &Options,
    set: ShapeSet,
    events: &Shared,
    stdout: &mut dyn Write,
) -> Result<(), String> {
    let say = |level: Level, message: &str| lock(events).log(level, message);
    let transcript = match (&options.dialog_file, options.recognizer) {
        (Some(path), RecognizerType::PocketSphinx) => Some(read_dialog(path)?),
        (Some(path), RecognizerType::Phonetic) => {
            say(
                Level::Info,
                &format!("The phonetic recognizer does not use the dialog file {path}."),
            );
            None
        }
        (None, _) => None,
    };
    // The audio's length, and whether it opens at all, before any model loads.
    let input = Path::new(&options.input);
    if !input.exists() {
        // Rhubarb's last line is the C library's strerror text.
        return Err(format!(
            "Could not open sound file {}.\nNo such file or directory",
            options.input
        ));
    }
    let info = xsheet_decode::WavSource::open(input)
        .map(|s| s.info().clone())
        .map_err(|e| format!("Could not open sound file {}.\n{e}", options.input))?;
    for w in &info.warnings {
        say(Level::Warn, &w.to_string());
    }

    let argv0 = options.command_line.first().map(Path::new);
    for line in crate::resources::beside_executable(argv0).apply() {
        say(Level::Debug, &line);
    }
    let threads = options.threads.map_or_else(
        || std::thread::available_parallelism().map_or(4, |n| n.get()),
        |t| usize::try_from(t).unwrap_or(1),
    );
    let options_of_sync = SyncOptions {
        ears: EarsOptions {
            recognizer: match options.recognizer {
                RecognizerType::PocketSphinx => RecognizerName::Auto,
                RecognizerType::Phonetic => RecognizerName::Allphone,
            },
            threads,
            ..EarsOptions::default()
        },
        config: xsheet_rules::Config::default(),
    };
    let mut syncer = Syncer::new(&options_of_sync).map_err(|e| e.to_string())?;
    let rhubarb_name = match options.recognizer {
        RecognizerType::PocketSphinx => "pocketSphinx",
        RecognizerType::Phonetic => "phonetic",
    };
    let how = if transcript.is_some() {
        "the dialog aligned by PocketSphinx"
    } else {
        "recognised"
    };
    say(
        Level::Info,
        &format!(
            "xsheet: recognizer {rhubarb_name} runs xsheet's {} ({how}), then xsheet's keyframe rules.",
            syncer.source_name()
        ),
    );
    for notice in syncer.notices() {
        say(Level::Warn, notice);
    }

    // Hearing is nearly all of the time: it runs from 0 to 95 %, the rest is the animation.
    lock(events).progress(0.0);
    let progress = Arc::clone(events);
    syncer.set_progress(move |p| {
        if let Progress::Hearing {
            done_seconds,
            total_seconds,
            ..
        } = p
        {
            if total_seconds > 0.0 {
                lock(&progress).progress(0.95 * (done_seconds / total_seconds).min(1.0));
            }
        }
    });
    let job = Job {
        audio: input.to_path_buf(),
        transcript,
    };
    let mut result = None;
    syncer.sync_files(std::slice::from_ref(&job), |_, synced, warnings| {
        for w in &warnings {
            say(Level::Warn, w);
        }
        result = Some(synced);
    });
    let mut animation = result
        .ok_or_else(|| format!("{}: no result", options.input))?
        .map_err(|e| e.to_string())?
        .animation;
    // Rhubarb's cues cover the whole recording.
    animation.duration = info.duration_secs();
    let cues = cues_of::cues(&animation)
        .map_err(|e| e.to_string())?
        .restricted(set);
    let sound_file = absolute(&options.input);
    let mut out = Vec::new();
    let written = match options.format {
        ExportFormat::Tsv => tsv::write_tsv(&cues, &mut out),
        ExportFormat::Json => json::write_json(&cues, &sound_file, &mut out),
        ExportFormat::Xml => xml::write_xml(&cues, &sound_file, &mut out),
        ExportFormat::Dat => dat::write_dat(
            &cues,
            options.dat_frame_rate,
            options.dat_use_preston_blair,
            &mut out,
        ),
    };
    written.map_err(|e| e.to_string())?;
    lock(events).progress(1.0);
    match &options.output {
        Some(path) => write_file(path, &out)?,
        None => stdout
            .write_all(&out)
            .and_then(|()| stdout.flush())
            .map_err(|e| format!("Could not write to standard output.\n{e}"))?,
    }
    Ok(())
}
