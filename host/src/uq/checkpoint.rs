//! An append-only, crash-safe results file for long sample runs (ISM).
//!
//! Layout (little endian):
//! * header: the magic line `DUALRUB-CHECKPOINT 1\n`, the run key's length
//!   (u32), the key (UTF-8 JSON describing the run: variables, grid,
//!   nominal parameters, PAI and sweep settings) and its FNV-1a 64 checksum;
//! * records, one per finished sample: magic `u32 0x3153_5244` ("DRS1"),
//!   the sample index (u64), the payload length in f64 (u32), the payload,
//!   and the FNV-1a 64 checksum of index, length and payload.
//!
//! Every record is written with one `write_all` and made durable with
//! `sync_data` before the sample counts as done. On opening, the records are
//! read back; a torn tail (a run killed mid-write: no valid record after
//! it) is truncated away, so the sample it held is simply not done yet. A
//! corrupt record followed by valid ones (a flipped bit) is skipped and
//! counted, with a warning: the records after it are kept, and only the
//! corrupt record's sample is computed again.
//!
//! An open checkpoint holds an exclusive advisory lock on the file (`flock`
//! via `std::fs::File::try_lock`): a second run on the same checkpoint fails
//! at once instead of recomputing and interleaving records. A key that differs
//! from the current run's is an error (the file belongs to another run).
//! Hence a killed run that is started again computes exactly the samples
//! without a record: none twice, none lost.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::HostError;

const MAGIC: &[u8] = b"DUALRUB-CHECKPOINT 1\n";
const RECORD: u32 = 0x3153_5244;

/// FNV-1a 64.
fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}
const FNV0: u64 = 0xCBF2_9CE4_8422_2325;

/// One finished sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Sample index in the grid.
    pub index: u64,
    /// The sample's data.
    pub payload: Vec<f64>,
}

/// An open checkpoint (appends are serialised by a lock; the file is
/// locked against other processes while it is open).
#[derive(Debug)]
pub struct Checkpoint {
    path: PathBuf,
    file: Mutex<File>,
    corrupt: usize,
}

/// Takes the exclusive lock of `file` (the checkpoint at `path`) or fails
/// at once naming the path.
fn lock(file: &File, path: &Path) -> Result<(), HostError> {
    match file.try_lock() {
        Ok(()) => Ok(()),
        Err(std::fs::TryLockError::WouldBlock) => Err(HostError::Checkpoint {
            path: path.to_path_buf(),
            message: "is in use by another running dualrub (it is locked); wait for that run \
                      to finish or choose another --checkpoint"
                .into(),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(HostError::Checkpoint {
            path: path.to_path_buf(),
            message: format!("cannot lock: {e}"),
        }),
    }
}

/// Fails at once if the checkpoint at `path` is locked by a running
/// process (call it before expensive work; [`Checkpoint::open`] takes the
/// lock for the run). A missing file is not locked.
pub fn check_unlocked(path: &Path) -> Result<(), HostError> {
    match File::open(path) {
        Ok(f) => lock(&f, path),
        Err(_) => Ok(()),
    }
}

impl Checkpoint {
    /// Opens (or creates) the checkpoint at `path` for the run `key`, and
    /// returns the records already in it (a torn tail is truncated away).
    pub fn open(path: &Path, key: &str) -> Result<(Checkpoint, Vec<Record>), HostError> {
        let fail = |message: String| HostError::Checkpoint {
            path: path.to_path_buf(),
            message,
        };
        let io = |e: std::io::Error| fail(e.to_string());
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(io)?;
        lock(&file, path)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let header = header_bytes(key);
        let mut records = Vec::new();
        let mut corrupt = 0;
        if bytes.len() < header.len() && header.starts_with(&bytes) {
            // New (or torn while writing the header): start afresh.
            file.set_len(0).map_err(io)?;
            file.seek(SeekFrom::Start(0)).map_err(io)?;
            file.write_all(&header).map_err(io)?;
            file.sync_all().map_err(io)?;
        } else {
            if !bytes.starts_with(MAGIC) {
                return Err(fail("not a dualrub checkpoint file".into()));
            }
            if !bytes.starts_with(&header) {
                let other = parse_key(&bytes).unwrap_or_else(|| "unreadable".into());
                return Err(fail(format!(
                    "belongs to another run (its key: {other}); delete it or choose another checkpoint path"
                )));
            }
            let mut pos = header.len();
            let mut seen = std::collections::HashSet::new();
            loop {
                if let Some((rec, next)) = read_record(&bytes, pos) {
                    if !seen.insert(rec.index) {
                        return Err(fail(format!("sample {} is recorded twice", rec.index)));
                    }
                    records.push(rec);
                    pos = next;
                    continue;
                }
                // Not a valid record at `pos`: a corrupt record if a valid
                // one follows (skip to it), else the torn tail.
                match next_valid(&bytes, pos + 1) {
                    Some(next) => {
                        corrupt += 1;
                        pos = next;
                    }
                    None => break,
                }
            }
            if corrupt > 0 {
                eprintln!(
                    "dualrub: warning: checkpoint `{}`: skipped {corrupt} corrupt record{} (the \
                     records after {} are kept; {} computed again)",
                    path.display(),
                    if corrupt == 1 { "" } else { "s" },
                    if corrupt == 1 { "it" } else { "them" },
                    if corrupt == 1 {
                        "its sample is"
                    } else {
                        "their samples are"
                    }
                );
            }
            if pos < bytes.len() {
                // Torn tail of a killed run: drop it.
                file.set_len(pos as u64).map_err(io)?;
                file.sync_all().map_err(io)?;
            }
            file.seek(SeekFrom::Start(pos as u64)).map_err(io)?;
        }
        Ok((
            Checkpoint {
                path: path.to_path_buf(),
                file: Mutex::new(file),
                corrupt,
            },
            records,
        ))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Corrupt records skipped when the file was opened.
    pub fn corrupt_records(&self) -> usize {
        self.corrupt
    }

    /// Appends a record and makes it durable.
    pub fn append(&self, rec: &Record) -> Result<(), HostError> {
        let bytes = record_bytes(rec);
        let mut f = self.file.lock().map_err(|_| HostError::Checkpoint {
            path: self.path.clone(),
            message: "a writer panicked".into(),
        })?;
        f.write_all(&bytes)
            .and_then(|()| f.sync_data())
            .map_err(|e| HostError::Checkpoint {
                path: self.path.clone(),
                message: e.to_string(),
            })
    }
}

/// Whether the checkpoint at `path` holds a header (or less) and no
/// record (a run that failed before its first sample).
pub fn holds_no_records(path: &Path) -> bool {
    let Ok(bytes) = std::fs::read(path) else {
        return false;
    };
    match parse_key(&bytes) {
        Some(key) => bytes.len() <= MAGIC.len() + 4 + key.len() + 8,
        None => bytes.len() <= MAGIC.len() + 4,
    }
}

fn header_bytes(key: &str) -> Vec<u8> {
    let mut h = MAGIC.to_vec();
    h.extend((key.len() as u32).to_le_bytes());
    h.extend(key.as_bytes());
    h.extend(fnv(key.as_bytes(), FNV0).to_le_bytes());
    h
}

fn parse_key(bytes: &[u8]) -> Option<String> {
    let p = MAGIC.len();
    let n = u32::from_le_bytes(bytes.get(p..p + 4)?.try_into().ok()?) as usize;
    let k = bytes.get(p + 4..p + 4 + n)?;
    Some(String::from_utf8_lossy(k).into_owned())
}

/// The bytes of one record.
pub fn record_bytes(rec: &Record) -> Vec<u8> {
    let mut b = Vec::with_capacity(24 + 8 * rec.payload.len());
    b.extend(RECORD.to_le_bytes());
    let start = b.len();
    b.extend(rec.index.to_le_bytes());
    b.extend((rec.payload.len() as u32).to_le_bytes());
    for v in &rec.payload {
        b.extend(v.to_le_bytes());
    }
    let sum = fnv(&b[start..], FNV0);
    b.extend(sum.to_le_bytes());
    b
}

/// The position of the next valid record at or after `from`.
fn next_valid(bytes: &[u8], from: usize) -> Option<usize> {
    let magic = RECORD.to_le_bytes();
    (from..bytes.len().saturating_sub(3))
        .filter(|&p| bytes[p..p + 4] == magic)
        .find(|&p| read_record(bytes, p).is_some())
}

fn read_record(bytes: &[u8], pos: usize) -> Option<(Record, usize)> {
    let u32_at = |p: usize| -> Option<u32> {
        Some(u32::from_le_bytes(bytes.get(p..p + 4)?.try_into().ok()?))
    };
    let u64_at = |p: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(p..p + 8)?.try_into().ok()?))
    };
    if u32_at(pos)? != RECORD {
        return None;
    }
    let index = u64_at(pos + 4)?;
    let n = u32_at(pos + 12)? as usize;
    let data = pos + 16;
    let end = data.checked_add(n.checked_mul(8)?)?;
    let sum = u64_at(end)?;
    if fnv(bytes.get(pos + 4..end)?, FNV0) != sum {
        return None;
    }
    let payload = bytes[data..end]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    Some((Record { index, payload }, end + 8))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dualrub-ckpt-{}-{name}", std::process::id()));
        let _ = std::fs::remove_file(&d);
        d
    }

    #[test]
    fn append_reopen_and_torn_tail() {
        let p = tmp("a");
        {
            let (c, r) = Checkpoint::open(&p, "{\"run\":1}").unwrap();
            assert!(r.is_empty());
            for i in [3u64, 1, 7] {
                c.append(&Record {
                    index: i,
                    payload: vec![i as f64, 0.5, -1e-300],
                })
                .unwrap();
            }
        }
        // A torn record at the end (killed mid-write).
        let full = record_bytes(&Record {
            index: 9,
            payload: vec![1.0; 10],
        });
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(&full[..full.len() - 5]).unwrap();
        drop(f);
        let len_torn = std::fs::metadata(&p).unwrap().len();
        let (c, r) = Checkpoint::open(&p, "{\"run\":1}").unwrap();
        assert_eq!(r.iter().map(|x| x.index).collect::<Vec<_>>(), vec![3, 1, 7]);
        assert_eq!(r[2].payload, vec![7.0, 0.5, -1e-300]);
        assert!(std::fs::metadata(&p).unwrap().len() < len_torn);
        c.append(&Record {
            index: 9,
            payload: vec![2.0],
        })
        .unwrap();
        drop(c);
        let (_c, r) = Checkpoint::open(&p, "{\"run\":1}").unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r[3].payload, vec![2.0]);
        // Another run's key.
        let e = Checkpoint::open(&p, "{\"run\":2}").unwrap_err().to_string();
        assert!(e.contains("another run"), "{e}");
        let _ = std::fs::remove_file(&p);
    }

    /// Issue 9 item 5: one bit flipped in record 3 of 21 used to truncate
    /// the 18 good records after it (the run then recomputed 19 samples).
    #[test]
    fn item5_a_corrupt_record_is_skipped_and_the_rest_kept() {
        let p = tmp("flip");
        let key = "{\"run\":5}";
        let rec = |i: u64| Record {
            index: i,
            payload: vec![i as f64; 40],
        };
        {
            let (c, _) = Checkpoint::open(&p, key).unwrap();
            for i in 0..21 {
                c.append(&rec(i)).unwrap();
            }
        }
        let mut bytes = std::fs::read(&p).unwrap();
        let len = bytes.len();
        let one = record_bytes(&rec(0)).len();
        let third = header_bytes(key).len() + 2 * one; // record 3 (index 2)
        bytes[third + 16 + 8 * 7] ^= 0x10; // a bit of its payload
        std::fs::write(&p, &bytes).unwrap();
        let (c, r) = Checkpoint::open(&p, key).unwrap();
        let got: Vec<u64> = r.iter().map(|x| x.index).collect();
        let want: Vec<u64> = (0..21).filter(|&i| i != 2).collect();
        assert_eq!(got, want);
        assert_eq!(c.corrupt_records(), 1);
        assert_eq!(std::fs::metadata(&p).unwrap().len() as usize, len);
        // The sample is computed again and appended; the next open has all.
        c.append(&rec(2)).unwrap();
        drop(c);
        let (c, r) = Checkpoint::open(&p, key).unwrap();
        assert_eq!(r.len(), 21);
        assert_eq!(c.corrupt_records(), 1);
        drop(c);
        let _ = std::fs::remove_file(&p);
    }

    /// Issue 9 item 4: two runs on one checkpoint; the second fails at once.
    #[test]
    fn item4_a_second_open_of_a_checkpoint_fails_while_the_first_holds_it() {
        let p = tmp("lock");
        let (c, _) = Checkpoint::open(&p, "{}").unwrap();
        let e = Checkpoint::open(&p, "{}").unwrap_err().to_string();
        assert!(e.contains("locked"), "{e}");
        assert!(check_unlocked(&p).is_err());
        drop(c);
        assert!(check_unlocked(&p).is_ok());
        let (_c, _) = Checkpoint::open(&p, "{}").unwrap();
        let _ = std::fs::remove_file(&p);
    }
}
