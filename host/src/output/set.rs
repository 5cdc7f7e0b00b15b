//! [`OutputSet`]: the files of one run in one directory, staged in a
//! sibling directory and swapped in all at once (the rules are in the
//! [module documentation](super)).

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use super::{file_kind, process_alive, sync_dir, temp_pid, COUNTER};
use crate::error::HostError;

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
    use crate::output::tests::{entries, scratch};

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
