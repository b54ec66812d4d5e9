//! Running an engine's program: found on the PATH, given arguments (never a shell), its output
//! read with a time limit.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use xsheet_core::Error;

/// The program's path on the PATH, or a clear error naming the Debian package.
pub fn find(program: &str, package: &str) -> Result<PathBuf, Error> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let candidate = dir.join(program);
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    Err(Error::Model(format!(
        "{program} is not installed (Debian: apt-get install {package}; tools/setup installs it)"
    )))
}

/// Runs the command to its end within `limit`, `input` on its standard input, giving back its
/// standard output; a failure quotes its standard error.
pub fn output(
    mut command: Command,
    input: &[u8],
    what: &str,
    limit: Duration,
) -> Result<Vec<u8>, Error> {
    command
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = command
        .spawn()
        .map_err(|e| Error::engine_message(format!("cannot run {what}: {e}")))?;
    if let Some(mut stdin) = child.stdin.take() {
        use std::io::Write;
        let input = input.to_vec();
        // A thread, so that a program that writes before it has read everything cannot
        // deadlock against us.
        std::thread::spawn(move || {
            let _ = stdin.write_all(&input);
        });
    }
    read_all(&mut child, what, limit)
}

fn read_all(child: &mut Child, what: &str, limit: Duration) -> Result<Vec<u8>, Error> {
    let mut stdout = child.stdout.take();
    let mut stderr = child.stderr.take();
    let out = std::thread::spawn(move || {
        let mut buf = Vec::new();
        if let Some(s) = stdout.as_mut() {
            let _ = s.read_to_end(&mut buf);
        }
        buf
    });
    let err = std::thread::spawn(move || {
        let mut buf = Vec::new();
        if let Some(s) = stderr.as_mut() {
            let _ = s.read_to_end(&mut buf);
        }
        buf
    });
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if started.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Error::engine_message(format!(
                    "{what} did not finish within {} s, and was stopped",
                    limit.as_secs()
                )));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(Error::engine_message(format!("{what}: {e}"))),
        }
    };
    let out = out.join().unwrap_or_default();
    let err = err.join().unwrap_or_default();
    if !status.success() {
        return Err(Error::engine_message(format!(
            "{what} failed ({status}): {}",
            String::from_utf8_lossy(&err).trim()
        )));
    }
    Ok(out)
}
