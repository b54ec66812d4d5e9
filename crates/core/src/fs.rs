//! Writing a file whole or not at all: [`write_atomic`].

use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why [`write_atomic`] failed: the step that failed, the path it was given, and the cause.
///
/// The messages are the `xsheet` command's; a caller with messages of its own (the Rhubarb
/// drop-in) matches on the step.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AtomicError {
    /// `path` is a symbolic link whose target cannot be resolved.
    #[error("{} is a link to nowhere", path.display())]
    Link {
        /// The path given.
        path: PathBuf,
        /// Why the link could not be resolved.
        source: io::Error,
    },
    /// `path` is a folder.
    #[error("{} is a folder", path.display())]
    Folder {
        /// The path given.
        path: PathBuf,
    },
    /// `path` ends in no file name (`/`, `..`).
    #[error("{} is not a file name", path.display())]
    NoFileName {
        /// The path given.
        path: PathBuf,
    },
    /// `path` is not a regular file (a FIFO, a device) and could not be opened for writing.
    #[error("cannot open {}", path.display())]
    Open {
        /// The path given.
        path: PathBuf,
        /// Why it could not be opened.
        source: io::Error,
    },
    /// The temporary file beside the target could not be created.
    #[error("cannot create {}", temp.display())]
    Create {
        /// The path given.
        path: PathBuf,
        /// The temporary file.
        temp: PathBuf,
        /// Why it could not be created.
        source: io::Error,
    },
    /// Writing failed: the writer's own error, or flushing what it wrote.
    #[error("cannot write {}", path.display())]
    Write {
        /// The path given.
        path: PathBuf,
        /// The temporary file written (removed again), or `None` when `path` is not a regular
        /// file and was written directly.
        temp: Option<PathBuf>,
        /// What failed.
        source: io::Error,
    },
    /// The temporary file could not be renamed over the target (it is removed again).
    #[error("cannot move {} to {}", temp.display(), target.display())]
    Rename {
        /// The path given.
        path: PathBuf,
        /// The temporary file.
        temp: PathBuf,
        /// The file it was to replace (`path`, or the file a link at `path` points to).
        target: PathBuf,
        /// Why the rename failed.
        source: io::Error,
    },
}

impl AtomicError {
    /// The path [`write_atomic`] was given.
    pub fn path(&self) -> &Path {
        match self {
            AtomicError::Link { path, .. }
            | AtomicError::Folder { path }
            | AtomicError::NoFileName { path }
            | AtomicError::Open { path, .. }
            | AtomicError::Create { path, .. }
            | AtomicError::Write { path, .. }
            | AtomicError::Rename { path, .. } => path,
        }
    }
}

/// The temporary file [`write_atomic`] writes for `target`: `.NAME.partial` beside it.
fn partial_path(target: &Path) -> Option<PathBuf> {
    let name = target.file_name()?;
    let mut temp = OsString::from(".");
    temp.push(name);
    temp.push(".partial");
    Some(target.with_file_name(temp))
}

/// Writes a file through a temporary file beside it (`.NAME.partial`), renamed into place, so
/// that a failed run leaves the old file whole and a program polling for the file never reads
/// half of it. The new file keeps the old one's permissions.
///
/// A symbolic link is written through (the file it points to is replaced, the link stays);
/// something there that is not a regular file (`/dev/stdout`, a FIFO, a device) is written into
/// directly, never replaced. A folder is refused.
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("xsheet-core-doc-fs-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir)?;
/// let path = dir.join("out.txt");
/// xsheet_core::fs::write_atomic(&path, |w| w.write_all(b"whole"))?;
/// assert_eq!(std::fs::read(&path)?, b"whole");
/// // A writer that fails leaves the old file as it was.
/// let failed = xsheet_core::fs::write_atomic(&path, |w| {
///     w.write_all(b"half")?;
///     Err(std::io::Error::other("stopped"))
/// });
/// assert!(failed.is_err());
/// assert_eq!(std::fs::read(&path)?, b"whole");
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn write_atomic(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), AtomicError> {
    let path = path.as_ref();
    let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
    let target = if is_link {
        std::fs::canonicalize(path).map_err(|source| AtomicError::Link {
            path: path.to_path_buf(),
            source,
        })?
    } else {
        path.to_path_buf()
    };
    let existing = std::fs::metadata(&target).ok();
    if let Some(m) = existing.as_ref().filter(|m| !m.is_file()) {
        if m.is_dir() {
            return Err(AtomicError::Folder {
                path: path.to_path_buf(),
            });
        }
        let file = OpenOptions::new()
            .write(true)
            .open(&target)
            .map_err(|source| AtomicError::Open {
                path: path.to_path_buf(),
                source,
            })?;
        return write_all(file, write).map_err(|source| AtomicError::Write {
            path: path.to_path_buf(),
            temp: None,
            source,
        });
    }
    let Some(temp) = partial_path(&target) else {
        return Err(AtomicError::NoFileName {
            path: path.to_path_buf(),
        });
    };
    let file = File::create(&temp).map_err(|source| AtomicError::Create {
        path: path.to_path_buf(),
        temp: temp.clone(),
        source,
    })?;
    if let Some(m) = &existing {
        // The new file keeps the old one's permissions.
        let _ = std::fs::set_permissions(&temp, m.permissions());
    }
    if let Err(source) = write_all(file, write) {
        let _ = std::fs::remove_file(&temp);
        return Err(AtomicError::Write {
            path: path.to_path_buf(),
            temp: Some(temp),
            source,
        });
    }
    std::fs::rename(&temp, &target).map_err(|source| {
        let _ = std::fs::remove_file(&temp);
        AtomicError::Rename {
            path: path.to_path_buf(),
            temp,
            target,
            source,
        }
    })
}

/// Runs the writer on `file`, buffered, and flushes it.
fn write_all(file: File, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let mut out = BufWriter::new(file);
    write(&mut out)?;
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("xsheet-core-fs-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn a_file_is_replaced_whole_and_keeps_its_permissions() {
        let dir = temp_dir("replace");
        let path = dir.join("out.txt");
        write_atomic(&path, |w| w.write_all(b"one")).expect("new file");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).expect("chmod");
            write_atomic(&path, |w| w.write_all(b"two")).expect("replaced");
            let mode = std::fs::metadata(&path).expect("meta").permissions().mode();
            assert_eq!(mode & 0o777, 0o640);
        }
        write_atomic(&path, |w| w.write_all(b"three")).expect("replaced");
        assert_eq!(std::fs::read(&path).expect("read"), b"three");
        assert!(!dir.join(".out.txt.partial").exists());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_failed_writer_leaves_the_old_file_and_no_partial_one() {
        let dir = temp_dir("fail");
        let path = dir.join("out.txt");
        std::fs::write(&path, b"old").expect("write");
        let e = write_atomic(&path, |w| {
            w.write_all(b"new")?;
            Err(io::Error::other("stopped"))
        })
        .expect_err("fails");
        assert!(
            matches!(&e, AtomicError::Write { temp: Some(t), source, .. }
                if t.ends_with(".out.txt.partial") && source.to_string() == "stopped"),
            "{e:?}"
        );
        assert_eq!(e.to_string(), format!("cannot write {}", path.display()));
        assert_eq!(e.path(), path);
        assert_eq!(std::fs::read(&path).expect("read"), b"old");
        assert!(!dir.join(".out.txt.partial").exists());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn folders_and_nameless_paths_are_refused() {
        let dir = temp_dir("refused");
        let e = write_atomic(&dir, |w| w.write_all(b"x")).expect_err("a folder");
        assert!(matches!(e, AtomicError::Folder { .. }), "{e:?}");
        assert_eq!(e.to_string(), format!("{} is a folder", dir.display()));
        let e = write_atomic(dir.join("missing/out.txt"), |w| w.write_all(b"x"))
            .expect_err("no folder");
        assert!(matches!(e, AtomicError::Create { .. }), "{e:?}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[cfg(unix)]
    #[test]
    fn links_are_written_through_and_devices_into() {
        let dir = temp_dir("links");
        let real = dir.join("real.txt");
        let link = dir.join("link.txt");
        std::fs::write(&real, b"old").expect("write");
        std::os::unix::fs::symlink(&real, &link).expect("symlink");
        write_atomic(&link, |w| w.write_all(b"new")).expect("through the link");
        assert!(std::fs::symlink_metadata(&link)
            .expect("meta")
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).expect("read"), b"new");
        let dangling = dir.join("dangling.txt");
        std::os::unix::fs::symlink(dir.join("nowhere"), &dangling).expect("symlink");
        let e = write_atomic(&dangling, |w| w.write_all(b"x")).expect_err("dangling");
        assert!(matches!(e, AtomicError::Link { .. }), "{e:?}");
        write_atomic("/dev/null", |w| w.write_all(b"into the device")).expect("/dev/null");
        assert!(std::fs::metadata("/dev/null").is_ok_and(|m| !m.is_file()));
        let _ = std::fs::remove_dir_all(dir);
    }
}
