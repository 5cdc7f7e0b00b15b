//! Output files, written atomically: a reader sees either the old file or
//! the complete new one, never a partial write; output sets (the files of
//! one run in one directory) are switched in all at once.
//!
//! Rules (see README.md, "Output files"):
//! * A single output file ([`write_atomic`]) may be a new path or an
//!   existing regular file. Anything else (device node, FIFO, socket,
//!   directory, symbolic link) is refused before any work: symbolic links
//!   are not written through.
//! * An output set ([`OutputSet`]) is staged in a fresh sibling directory
//!   `.<DIR>.dualrub-stage.<pid>.<n>` and swapped with `DIR` in one atomic
//!   step (Linux `renameat2(RENAME_EXCHANGE)`; elsewhere two renames, so
//!   that `DIR` is briefly absent but never mixed). Files in `DIR` that are
//!   not part of the set (other commands' outputs, checkpoints,
//!   subdirectories) are carried over into the new `DIR`. A run that fails
//!   before its commit leaves `DIR` untouched.
//! * Temporary files and staging directories left by a killed run (its
//!   process no longer exists) are removed by the next run that writes
//!   to the same place.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::HostError;

mod set;

pub use set::OutputSet;

/// Distinguishes temporary files of concurrent writes within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: the data go to a new temporary file
/// `.<name>.<pid>.<n>.tmp` in the same directory (same file system), which
/// is flushed to disk and then renamed over `path`. On any error the
/// temporary file is removed and `path` is left untouched; the error names
/// `path`.
///
/// An existing `path` is replaced (its permissions are not carried over:
/// the new file gets the default permissions of a newly created file).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), HostError> {
    let fail = |error: io::Error| HostError::Write {
        path: path.to_path_buf(),
        error,
    };
    let name = path.file_name().ok_or_else(|| {
        fail(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    check_output_file(path)?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };

    remove_stale_temps(dir, name);
    let (tmp, mut file) = create_temp(dir, name).map_err(fail)?;
    let result = write_and_rename(&mut file, bytes, &tmp, path);
    drop(file);
    if let Err(error) = result {
        let _ = fs::remove_file(&tmp);
        return Err(fail(error));
    }
    sync_dir(dir);
    Ok(())
}

/// Checks that `path` may be written as an output file: it does not exist
/// or is a regular file (not a symbolic link, device, FIFO, socket or
/// directory). Call it before expensive work; [`write_atomic`] calls it
/// again.
pub fn check_output_file(path: &Path) -> Result<(), HostError> {
    let kind = match fs::symlink_metadata(path) {
        Ok(m) => m.file_type(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(error) => {
            return Err(HostError::Write {
                path: path.to_path_buf(),
                error,
            })
        }
    };
    if kind.is_file() {
        return Ok(());
    }
    Err(HostError::NotRegular {
        path: path.to_path_buf(),
        kind: file_kind(&kind),
    })
}

/// A readable name of a non-regular file type.
fn file_kind(kind: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_fifo() {
            return "a FIFO";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_symlink() {
        "a symbolic link"
    } else if kind.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Whether the process `pid` (which left a temporary file) may still run.
/// Unknown means alive: a file is only removed when its writer is gone.
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Some(p) = i32::try_from(pid)
            .ok()
            .and_then(rustix::process::Pid::from_raw)
        else {
            return true;
        };
        if p == rustix::process::Pid::from_raw(std::process::id() as i32).unwrap_or(p) {
            return true;
        }
        !matches!(
            rustix::process::test_kill_process(p),
            Err(rustix::io::Errno::SRCH)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// The writer's pid of a temporary name `<prefix><pid>.<n><suffix>`.
fn temp_pid(entry: &str, prefix: &str, suffix: &str) -> Option<u32> {
    let mid = entry.strip_prefix(prefix)?.strip_suffix(suffix)?;
    let (pid, n) = mid.split_once('.')?;
    n.parse::<u64>().ok()?;
    pid.parse().ok()
}

/// Removes temporary files `.<name>.<pid>.<n>.tmp` in `dir` whose writer
/// no longer runs (left by a killed run).
fn remove_stale_temps(dir: &Path, name: &std::ffi::OsStr) {
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let n = e.file_name();
        let n = n.to_string_lossy();
        if let Some(pid) = temp_pid(&n, &prefix, ".tmp") {
            if !process_alive(pid) && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

/// Creates a fresh temporary file next to the target (never reuses one).
fn create_temp(dir: &Path, name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    let mut last = None;
    for _ in 0..16 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{pid}.{n}.tmp"));
        let tmp = dir.join(tmp_name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("cannot create a temporary file")))
}

fn write_and_rename(file: &mut File, bytes: &[u8], tmp: &Path, path: &Path) -> io::Result<()> {
    file.write_all(bytes)?;
    file.sync_all()?;
    fs::rename(tmp, path)
}

/// Best effort: persist the rename (directory entry) on Unix.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test.
    pub(super) fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("dualrub-output-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    pub(super) fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn creates_a_new_file_without_leftovers() {
        let dir = scratch("new");
        let path = dir.join("out.json");
        write_atomic(&path, b"{\"a\":1}\n").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"{\"a\":1}\n");
        assert_eq!(entries(&dir), ["out.json"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn replaces_an_existing_file() {
        let dir = scratch("replace");
        let path = dir.join("out.csv");
        fs::write(&path, b"old contents, longer than the new ones\n").unwrap();
        write_atomic(&path, b"new\n").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new\n");
        write_atomic(&path, b"").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"");
        assert_eq!(entries(&dir), ["out.csv"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path() {
        let dir = scratch("missing");
        let path = dir.join("no_such_dir").join("out.json");
        let err = write_atomic(&path, b"x").unwrap_err();
        assert!(matches!(err, HostError::Write { .. }));
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        assert!(entries(&dir).is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_rename_removes_the_temporary_file() {
        // Renaming a file over a non-empty directory fails after the
        // temporary file was written: it must be cleaned up.
        let dir = scratch("rename");
        let target = dir.join("target");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"k").unwrap();
        let err = write_atomic(&target, b"data").unwrap_err();
        assert!(err.to_string().contains("target"), "{err}");
        assert_eq!(entries(&dir), ["target"]);
        assert_eq!(entries(&target), ["keep"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn path_without_file_name_is_rejected() {
        let err = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert!(matches!(err, HostError::Write { .. }), "{err}");
    }

    #[test]
    fn concurrent_writes_end_with_one_complete_file() {
        let dir = scratch("concurrent");
        let path = dir.join("out.txt");
        std::thread::scope(|s| {
            for i in 0..8u8 {
                let path = &path;
                s.spawn(move || {
                    let data = vec![b'a' + i; 4096];
                    write_atomic(path, &data).unwrap();
                });
            }
        });
        let data = fs::read(&path).unwrap();
        assert_eq!(data.len(), 4096);
        assert!(data.iter().all(|&b| b == data[0]));
        assert_eq!(entries(&dir), ["out.txt"]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
