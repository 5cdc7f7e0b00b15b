//! Output files, written atomically: a reader sees either the old file or
//! the complete new one, never a partial write.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::HostError;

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
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };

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

/// A set of output files in one directory, written all-or-nothing: every
/// file is first staged as a temporary file next to its target; only
/// [`OutputSet::commit`] renames them into place. Dropping an uncommitted
/// set removes the staged files, so a failed run leaves nothing behind.
pub struct OutputSet {
    dir: PathBuf,
    staged: Vec<(PathBuf, PathBuf)>,
}

impl OutputSet {
    /// Creates `dir` if needed and checks that it is writable (by staging
    /// and removing a probe file), before any expensive work is done.
    pub fn new(dir: &Path) -> Result<Self, HostError> {
        let fail = |error: io::Error| HostError::Write {
            path: dir.to_path_buf(),
            error,
        };
        fs::create_dir_all(dir).map_err(fail)?;
        let (probe, file) = create_temp(dir, std::ffi::OsStr::new("probe")).map_err(fail)?;
        drop(file);
        let _ = fs::remove_file(&probe);
        Ok(OutputSet {
            dir: dir.to_path_buf(),
            staged: Vec::new(),
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The final path of file `name` in the set's directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Stages `bytes` as file `name` (not visible until `commit`).
    pub fn stage(&mut self, name: &str, bytes: &[u8]) -> Result<(), HostError> {
        let target = self.dir.join(name);
        let fail = |error: io::Error| HostError::Write {
            path: target.clone(),
            error,
        };
        let (tmp, mut file) = create_temp(&self.dir, std::ffi::OsStr::new(name)).map_err(fail)?;
        // Register first so that a failed write is still cleaned up.
        self.staged.push((tmp, target.clone()));
        file.write_all(bytes)
            .and_then(|()| file.sync_all())
            .map_err(fail)?;
        Ok(())
    }

    /// Renames every staged file into place (each rename is atomic).
    pub fn commit(mut self) -> Result<Vec<PathBuf>, HostError> {
        let staged = std::mem::take(&mut self.staged);
        let mut done = Vec::new();
        let mut rest = staged.into_iter();
        for (tmp, target) in rest.by_ref() {
            if let Err(error) = fs::rename(&tmp, &target) {
                let _ = fs::remove_file(&tmp);
                for (t, _) in rest {
                    let _ = fs::remove_file(&t);
                }
                return Err(HostError::Write {
                    path: target,
                    error,
                });
            }
            done.push(target);
        }
        sync_dir(&self.dir);
        Ok(done)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        for (tmp, _) in self.staged.drain(..) {
            let _ = fs::remove_file(&tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("dualrub-output-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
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
