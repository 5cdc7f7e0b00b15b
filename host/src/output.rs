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

/// The file (in a staging directory) listing the names a set owns; present
/// in `DIR` only between the swap and the end of the carry-over.
const MARKER: &str = ".dualrub-set";

/// A set of output files in one directory `DIR`, written all-or-nothing.
///
/// Every file is staged in a fresh sibling directory; [`OutputSet::commit`]
/// swaps it with `DIR` in one step and carries over the entries of the old
/// `DIR` that the set does not own. Dropping an uncommitted set removes the
/// staging directory, so a failed run leaves `DIR` as it was.
///
/// The set owns the names it stages plus those declared with
/// [`OutputSet::owns`] (files a previous run may have written, such as
/// plots skipped now): owned names of the old `DIR` are dropped, every
/// other entry is kept.
pub struct OutputSet {
    /// `DIR` as given (for the reported paths).
    dir: PathBuf,
    /// `DIR` with a symbolic link resolved (the directory swapped).
    real: PathBuf,
    /// The staging directory (sibling of `real`).
    stage: PathBuf,
    /// Prefix of staged names (a subdirectory of the set, e.g. `case1/`).
    prefix: String,
    /// Top-level names the set owns.
    owned: std::collections::BTreeSet<String>,
    /// Staged files, relative to `DIR`.
    staged: Vec<String>,
    committed: bool,
}

impl OutputSet {
    /// Prepares the set for `dir` before any expensive work: checks that
    /// `dir` is a directory or a new path, recovers what a killed earlier
    /// run left (carry-over, stale staging directories) and creates the
    /// staging directory (which also shows that the parent is writable).
    pub fn new(dir: &Path) -> Result<Self, HostError> {
        let fail = |error: io::Error| HostError::Write {
            path: dir.to_path_buf(),
            error,
        };
        let real = match fs::symlink_metadata(dir) {
            Ok(m) if m.is_dir() => dir.to_path_buf(),
            Ok(m) if m.file_type().is_symlink() => {
                let target = fs::canonicalize(dir).map_err(fail)?;
                if !target.is_dir() {
                    return Err(HostError::NotRegular {
                        path: dir.to_path_buf(),
                        kind: "a symbolic link to something that is not a directory",
                    });
                }
                target
            }
            Ok(m) => {
                return Err(HostError::NotRegular {
                    path: dir.to_path_buf(),
                    kind: if m.is_file() {
                        "a file, not a directory"
                    } else {
                        file_kind(&m.file_type())
                    },
                })
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => dir.to_path_buf(),
            Err(e) => return Err(fail(e)),
        };
        let name = real
            .file_name()
            .filter(|n| *n != "." && *n != "..")
            .map(|n| n.to_string_lossy().into_owned());
        let absolute = std::path::absolute(&real).map_err(fail)?;
        let cwd = std::env::current_dir().ok();
        let name = match name {
            Some(n) if !cwd.is_some_and(|c| c.starts_with(&absolute)) => n,
            _ => {
                return Err(HostError::InvalidOption {
                    option: "--out",
                    message: format!(
                        "`{}` is (or contains) the current directory; the output directory is \
                         replaced as a whole, so choose a subdirectory",
                        dir.display()
                    ),
                })
            }
        };
        let parent = match absolute.parent() {
            Some(p) => p.to_path_buf(),
            None => {
                return Err(fail(io::Error::other(
                    "the root cannot be an output directory",
                )))
            }
        };
        fs::create_dir_all(&parent).map_err(fail)?;
        let prefix = format!(".{name}.dualrub-stage.");
        recover(&absolute, &parent, &prefix);
        let stage = create_stage(&parent, &prefix).map_err(fail)?;
        Ok(OutputSet {
            dir: dir.to_path_buf(),
            real: absolute,
            stage,
            prefix: String::new(),
            owned: Default::default(),
            staged: Vec::new(),
            committed: false,
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The final path of file `name` in the set's directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(&self.prefix).join(name)
    }

    /// Whether `path` is (or will be) a file of this set: a name the set
    /// owns in its directory.
    pub fn is_output(&self, path: &Path) -> bool {
        let (Some(parent), Some(name)) = (path.parent(), path.file_name()) else {
            return false;
        };
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        let same_dir = match (fs::canonicalize(parent), fs::canonicalize(&self.real)) {
            (Ok(a), Ok(b)) => a == b,
            _ => std::path::absolute(parent).is_ok_and(|a| a == self.real),
        };
        same_dir && is_owned(&self.owned, &name.to_string_lossy())
    }

    /// Declares top-level names the set owns although this run may not
    /// write them (an old file of that name is removed by the commit); a
    /// name ending in `*` owns every name with that prefix.
    pub fn owns(&mut self, names: &[&str]) {
        self.owned.extend(names.iter().map(|n| n.to_string()));
    }

    /// Stages files from now on under the subdirectory `prefix` of the set
    /// (`""`: the set's top level).
    pub fn set_prefix(&mut self, prefix: &str) {
        self.prefix = if prefix.is_empty() || prefix.ends_with('/') {
            prefix.to_string()
        } else {
            format!("{prefix}/")
        };
    }

    /// Stages `bytes` as file `name` (not visible until `commit`).
    pub fn stage(&mut self, name: &str, bytes: &[u8]) -> Result<(), HostError> {
        let rel = format!("{}{name}", self.prefix);
        let target = self.dir.join(&rel);
        let fail = |error: io::Error| HostError::Write {
            path: target.clone(),
            error,
        };
        let path = self.stage.join(&rel);
        if let Some(p) = path.parent() {
            fs::create_dir_all(p).map_err(fail)?;
        }
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(fail)?;
        file.write_all(bytes)
            .and_then(|()| file.sync_all())
            .map_err(fail)?;
        let top = rel.split('/').next().unwrap_or(&rel).to_string();
        self.owned.insert(top);
        self.staged.push(rel);
        Ok(())
    }

    /// Switches the staged set in (one atomic directory swap), carries
    /// over the old directory's entries the set does not own, and removes
    /// the old set. Returns the paths of the staged files.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, HostError> {
        let fail = |error: io::Error| HostError::Write {
            path: self.dir.clone(),
            error,
        };
        let owned: Vec<&str> = self.owned.iter().map(String::as_str).collect();
        let mut marker = owned.join("\n");
        marker.push('\n');
        fs::write(self.stage.join(MARKER), marker).map_err(fail)?;
        sync_dir(&self.stage);
        let existed = match fs::symlink_metadata(&self.real) {
            Ok(m) => {
                // The new directory keeps the old one's permissions.
                let _ = fs::set_permissions(&self.stage, m.permissions());
                true
            }
            Err(_) => false,
        };
        if existed {
            swap(&self.stage, &self.real).map_err(fail)?;
        } else {
            fs::rename(&self.stage, &self.real).map_err(fail)?;
        }
        self.committed = true;
        if existed {
            // self.stage now holds the old set.
            carry_over(&self.stage, &self.real, &self.owned);
        }
        let _ = fs::remove_file(self.real.join(MARKER));
        if let Some(p) = self.real.parent() {
            sync_dir(p);
        }
        sync_dir(&self.real);
        if existed {
            if let Err(e) = fs::remove_dir_all(&self.stage) {
                eprintln!(
                    "dualrub: warning: cannot remove the old output set `{}`: {e} (the new set is complete in `{}`)",
                    self.stage.display(),
                    self.dir.display()
                );
            }
        }
        Ok(self.staged.iter().map(|r| self.dir.join(r)).collect())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.stage);
        }
    }
}

/// Creates a fresh staging directory `<parent>/<prefix><pid>.<n>`.
fn create_stage(parent: &Path, prefix: &str) -> io::Result<PathBuf> {
    let pid = std::process::id();
    let mut last = None;
    for _ in 0..16 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let p = parent.join(format!("{prefix}{pid}.{n}"));
        match fs::create_dir(&p) {
            Ok(()) => return Ok(p),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("cannot create a staging directory")))
}

/// Exchanges the directories `a` and `b` (both exist) in one step.
fn swap(a: &Path, b: &Path) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
            Ok(()) => return Ok(()),
            // Not supported by this kernel or file system: two renames.
            Err(rustix::io::Errno::INVAL) | Err(rustix::io::Errno::NOSYS) => {}
            Err(e) => return Err(e.into()),
        }
    }
    // `b` moves aside to a name next to `a`, then `a` takes its place:
    // `b` is briefly absent, never mixed.
    let aside = a.with_extension("old");
    fs::rename(b, &aside)?;
    if let Err(e) = fs::rename(a, b) {
        let _ = fs::rename(&aside, b);
        return Err(e);
    }
    fs::rename(&aside, a)
}

/// Moves every entry of `old` whose name is not in `owned` and does not
/// exist in `new` into `new` (the files of `DIR` that are not the set's).
fn carry_over(old: &Path, new: &Path, owned: &std::collections::BTreeSet<String>) {
    let Ok(entries) = fs::read_dir(old) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let s = name.to_string_lossy();
        if s == MARKER || is_owned(owned, &s) {
            continue;
        }
        let to = new.join(&name);
        if fs::symlink_metadata(&to).is_err() {
            if let Err(err) = fs::rename(e.path(), &to) {
                eprintln!(
                    "dualrub: warning: cannot carry `{}` over into `{}`: {err}",
                    e.path().display(),
                    new.display()
                );
            }
        }
    }
}

/// Whether `name` is in `owned` (exactly, or by a `prefix*` entry).
fn is_owned(owned: &std::collections::BTreeSet<String>, name: &str) -> bool {
    owned.iter().any(|o| match o.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => o == name,
    })
}

/// Repairs what a killed run left next to `real`: if it died during the
/// carry-over (`real` still has the marker), finishes it from its old set;
/// then removes the staging directories of runs that no longer exist.
fn recover(real: &Path, parent: &Path, prefix: &str) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let stale: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| {
            let n = e.file_name();
            temp_pid(&n.to_string_lossy(), prefix, "").is_some_and(|p| !process_alive(p))
        })
        .map(|e| e.path())
        .collect();
    if let Ok(text) = fs::read_to_string(real.join(MARKER)) {
        let owned = text.lines().map(str::to_string).collect();
        for old in stale.iter().filter(|d| !d.join(MARKER).exists()) {
            carry_over(old, real, &owned);
        }
        let _ = fs::remove_file(real.join(MARKER));
    }
    for d in stale {
        let _ = fs::remove_dir_all(d);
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

    /// A pid that no longer runs (a child that has exited).
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[test]
    fn set_swaps_in_whole_and_carries_over_foreign_entries() {
        let root = scratch("set");
        let dir = root.join("M");
        fs::create_dir(&dir).unwrap();
        for (n, v) in [
            ("a.csv", "old a"),
            ("a.png", "old plot"),
            ("mine.txt", "keep"),
        ] {
            fs::write(dir.join(n), v).unwrap();
        }
        fs::create_dir(dir.join("sub")).unwrap();
        fs::write(dir.join("sub").join("x"), "x").unwrap();
        let mut set = OutputSet::new(&dir).unwrap();
        set.owns(&["a.*"]);
        set.stage("a.csv", b"new a").unwrap();
        set.set_prefix("case1");
        set.stage("b.json", b"{}").unwrap();
        assert_eq!(set.path("b.json"), dir.join("case1").join("b.json"));
        // Nothing visible before the commit.
        assert_eq!(entries(&dir), ["a.csv", "a.png", "mine.txt", "sub"]);
        let written = set.commit().unwrap();
        assert_eq!(written, [dir.join("a.csv"), dir.join("case1/b.json")]);
        // The owned old plot is gone, foreign entries are kept.
        assert_eq!(entries(&dir), ["a.csv", "case1", "mine.txt", "sub"]);
        assert_eq!(fs::read(dir.join("a.csv")).unwrap(), b"new a");
        assert_eq!(fs::read(dir.join("mine.txt")).unwrap(), b"keep");
        assert_eq!(fs::read(dir.join("sub/x")).unwrap(), b"x");
        assert_eq!(entries(&root), ["M"], "staging left behind");
        // Dropped without commit: nothing changes, nothing is left.
        let mut set = OutputSet::new(&dir).unwrap();
        set.stage("a.csv", b"newer").unwrap();
        drop(set);
        assert_eq!(fs::read(dir.join("a.csv")).unwrap(), b"new a");
        assert_eq!(entries(&root), ["M"]);
        fs::remove_dir_all(&root).unwrap();
    }

    /// A run killed between the swap and the end of the carry-over leaves
    /// the marker in `DIR` and the old set (with the foreign entries not
    /// yet moved) in its staging directory: the next run finishes the
    /// carry-over, so no foreign file is lost.
    #[test]
    fn a_run_killed_during_the_carry_over_is_completed_by_the_next() {
        let root = scratch("recover");
        let dir = root.join("M");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("a.csv"), "new").unwrap();
        fs::write(dir.join(MARKER), "a.csv\na.png\n").unwrap();
        let old = root.join(format!(".M.dualrub-stage.{}.0", dead_pid()));
        fs::create_dir(&old).unwrap();
        fs::write(old.join("a.csv"), "old").unwrap();
        fs::write(old.join("a.png"), "old plot").unwrap();
        fs::write(old.join("ism.checkpoint"), "precious").unwrap();
        // A killed run that had not swapped yet: its staging has a marker.
        let unswapped = root.join(format!(".M.dualrub-stage.{}.1", dead_pid()));
        fs::create_dir(&unswapped).unwrap();
        fs::write(unswapped.join(MARKER), "a.csv\n").unwrap();
        fs::write(unswapped.join("a.csv"), "never committed").unwrap();
        let set = OutputSet::new(&dir).unwrap();
        assert_eq!(entries(&dir), ["a.csv", "ism.checkpoint"]);
        assert_eq!(fs::read(dir.join("a.csv")).unwrap(), b"new");
        assert_eq!(fs::read(dir.join("ism.checkpoint")).unwrap(), b"precious");
        drop(set);
        assert_eq!(entries(&root), ["M"]);
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn the_current_directory_and_files_are_refused_as_set_directories() {
        assert!(OutputSet::new(Path::new(".")).is_err());
        let root = scratch("notdir");
        let f = root.join("f");
        fs::write(&f, "x").unwrap();
        let e = OutputSet::new(&f).err().unwrap().to_string();
        assert!(e.contains("not a directory"), "{e}");
        assert_eq!(fs::read(&f).unwrap(), b"x");
        fs::remove_dir_all(&root).unwrap();
    }
}
