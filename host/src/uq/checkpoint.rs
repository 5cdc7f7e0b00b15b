//! An append-only, crash-safe results file for long sample runs (ISM).
//!
//! Layout (little endian), version 2 (written by new runs):
//! * header: the magic line `DUALRUB-CHECKPOINT 2\n`, the run key's length
//!   (u32), the key (UTF-8 JSON describing the run: variables, grid,
//!   nominal parameters, PAI and sweep settings) and its CRC-32 (u32, the
//!   core's [`dualrub_core::envelope::crc::crc32`], the one checksum of the
//!   project);
//! * records, one per finished sample: magic `u32 0x3253_5244` ("DRS2"),
//!   the sample index (u64), the payload length in f64 (u32), the payload,
//!   and the CRC-32 (u32) of index, length and payload.
//!
//! Version 1 files (magic line `DUALRUB-CHECKPOINT 1\n`, record magic
//! "DRS1", FNV-1a 64 checksums, u64) written by earlier releases are still
//! read, and a run resumed on one keeps appending version-1 records, so a
//! file never mixes the two.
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

use dualrub_core::envelope::crc::crc32;

/// The record format of a checkpoint file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Earlier releases: FNV-1a 64 checksums (read and resumed only).
    V1,
    /// Current: CRC-32 checksums.
    V2,
}

impl Format {
    fn magic(self) -> &'static [u8] {
        match self {
            Format::V1 => b"DUALRUB-CHECKPOINT 1\n",
            Format::V2 => b"DUALRUB-CHECKPOINT 2\n",
        }
    }

    fn record(self) -> u32 {
        match self {
            Format::V1 => 0x3153_5244,
            Format::V2 => 0x3253_5244,
        }
    }

    /// Bytes of a checksum.
    fn sum_len(self) -> usize {
        match self {
            Format::V1 => 8,
            Format::V2 => 4,
        }
    }

    /// The checksum of `bytes`, little endian.
    fn sum(self, bytes: &[u8]) -> Vec<u8> {
        match self {
            Format::V1 => legacy_fnv1a(bytes).to_le_bytes().to_vec(),
            Format::V2 => crc32(bytes).to_le_bytes().to_vec(),
        }
    }

    /// The format whose magic line `bytes` starts with.
    fn of(bytes: &[u8]) -> Option<Format> {
        [Format::V2, Format::V1]
            .into_iter()
            .find(|f| bytes.starts_with(f.magic()))
    }
}

/// FNV-1a 64 of version-1 files (kept only to read them).
fn legacy_fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    h
}

const MAGIC: &[u8] = b"DUALRUB-CHECKPOINT ";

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
    format: Format,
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
        let torn_header = |f: Format| {
            let h = header_bytes_v(key, f);
            bytes.len() < h.len() && h.starts_with(&bytes)
        };
        let format = if torn_header(Format::V2) || torn_header(Format::V1) {
            Format::V2
        } else {
            Format::of(&bytes).ok_or_else(|| fail("not a dualrub checkpoint file".into()))?
        };
        let header = header_bytes_v(key, format);
        let mut records = Vec::new();
        let mut corrupt = 0;
        if torn_header(Format::V2) || torn_header(Format::V1) {
            // New (or torn while writing the header): start afresh.
            file.set_len(0).map_err(io)?;
            file.seek(SeekFrom::Start(0)).map_err(io)?;
            file.write_all(&header).map_err(io)?;
            file.sync_all().map_err(io)?;
        } else {
            if !bytes.starts_with(&header) {
                let other = parse_key(&bytes).unwrap_or_else(|| "unreadable".into());
                return Err(fail(format!(
                    "belongs to another run (its key: {other}); delete it or choose another checkpoint path"
                )));
            }
            let mut pos = header.len();
            let mut seen = std::collections::HashSet::new();
            loop {
                if let Some((rec, next)) = read_record(&bytes, pos, format) {
                    if !seen.insert(rec.index) {
                        return Err(fail(format!("sample {} is recorded twice", rec.index)));
                    }
                    records.push(rec);
                    pos = next;
                    continue;
                }
                // Not a valid record at `pos`: a corrupt record if a valid
                // one follows (skip to it), else the torn tail.
                match next_valid(&bytes, pos + 1, format) {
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
                format,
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

    /// The record format of the file (new files: [`Format::V2`]).
    pub fn format(&self) -> Format {
        self.format
    }

    /// Appends a record (in the file's format) and makes it durable.
    pub fn append(&self, rec: &Record) -> Result<(), HostError> {
        let bytes = record_bytes_v(rec, self.format);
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
    let format = Format::of(&bytes).unwrap_or(Format::V2);
    let magic = format.magic().len();
    match parse_key(&bytes) {
        Some(key) => bytes.len() <= magic + 4 + key.len() + format.sum_len(),
        None => bytes.len() <= magic + 4,
    }
}

#[cfg(test)]
fn header_bytes(key: &str) -> Vec<u8> {
    header_bytes_v(key, Format::V2)
}

fn header_bytes_v(key: &str, format: Format) -> Vec<u8> {
    let mut h = format.magic().to_vec();
    h.extend((key.len() as u32).to_le_bytes());
    h.extend(key.as_bytes());
    h.extend(format.sum(key.as_bytes()));
    h
}

fn parse_key(bytes: &[u8]) -> Option<String> {
    if !bytes.starts_with(MAGIC) {
        return None;
    }
    let p = Format::of(bytes).unwrap_or(Format::V2).magic().len();
    let n = u32::from_le_bytes(bytes.get(p..p + 4)?.try_into().ok()?) as usize;
    let k = bytes.get(p + 4..p + 4 + n)?;
    Some(String::from_utf8_lossy(k).into_owned())
}

/// The bytes of one record (current format, [`Format::V2`]).
pub fn record_bytes(rec: &Record) -> Vec<u8> {
    record_bytes_v(rec, Format::V2)
}

/// The bytes of one record in `format`.
pub fn record_bytes_v(rec: &Record, format: Format) -> Vec<u8> {
    let mut b = Vec::with_capacity(24 + 8 * rec.payload.len());
    b.extend(format.record().to_le_bytes());
    let start = b.len();
    b.extend(rec.index.to_le_bytes());
    b.extend((rec.payload.len() as u32).to_le_bytes());
    for v in &rec.payload {
        b.extend(v.to_le_bytes());
    }
    let sum = format.sum(&b[start..]);
    b.extend(sum);
    b
}

/// The position of the next valid record at or after `from`.
fn next_valid(bytes: &[u8], from: usize, format: Format) -> Option<usize> {
    let magic = format.record().to_le_bytes();
    (from..bytes.len().saturating_sub(3))
        .filter(|&p| bytes[p..p + 4] == magic)
        .find(|&p| read_record(bytes, p, format).is_some())
}

fn read_record(bytes: &[u8], pos: usize, format: Format) -> Option<(Record, usize)> {
    let u32_at = |p: usize| -> Option<u32> {
        Some(u32::from_le_bytes(bytes.get(p..p + 4)?.try_into().ok()?))
    };
    let u64_at = |p: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(p..p + 8)?.try_into().ok()?))
    };
    if u32_at(pos)? != format.record() {
        return None;
    }
    let index = u64_at(pos + 4)?;
    let n = u32_at(pos + 12)? as usize;
    let data = pos + 16;
    let end = data.checked_add(n.checked_mul(8)?)?;
    let sum = bytes.get(end..end + format.sum_len())?;
    if format.sum(bytes.get(pos + 4..end)?) != sum {
        return None;
    }
    let payload = bytes[data..end]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    Some((Record { index, payload }, end + format.sum_len()))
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

    /// A version-1 file (FNV-1a checksums) written by the code before the
    /// switch to CRC-32 (`testdata/checkpoint_v1.bin`: key
    /// `{"fixture":"v1"}`, records 4, 0, 2 with payload [i, 0.25, -1e-300,
    /// 1e300]) loads with all its records, is resumed in its own format,
    /// and a flipped payload bit in it is still detected.
    #[test]
    fn version1_files_still_load_and_resume() {
        let v1: &[u8] = include_bytes!("testdata/checkpoint_v1.bin");
        let p = tmp("v1");
        std::fs::write(&p, v1).unwrap();
        let key = "{\"fixture\":\"v1\"}";
        let want = |i: u64| vec![i as f64, 0.25, -1e-300, 1e300];
        {
            let (c, r) = Checkpoint::open(&p, key).unwrap();
            assert_eq!(c.format(), Format::V1);
            assert_eq!(r.iter().map(|x| x.index).collect::<Vec<_>>(), vec![4, 0, 2]);
            for x in &r {
                assert_eq!(x.payload, want(x.index));
            }
            c.append(&Record {
                index: 1,
                payload: want(1),
            })
            .unwrap();
        }
        let (c, r) = Checkpoint::open(&p, key).unwrap();
        assert_eq!(c.format(), Format::V1);
        assert_eq!(r.len(), 4);
        assert_eq!(r[3].payload, want(1));
        drop(c);
        // One flipped payload bit in the second record: skipped, others kept.
        let mut bytes = v1.to_vec();
        let rec_len = 4 + 8 + 4 + 8 * 4 + 8;
        let second = v1.len() - 2 * rec_len;
        bytes[second + 16 + 3] ^= 0x01;
        std::fs::write(&p, &bytes).unwrap();
        let (c, r) = Checkpoint::open(&p, key).unwrap();
        assert_eq!(r.iter().map(|x| x.index).collect::<Vec<_>>(), vec![4, 2]);
        assert_eq!(c.corrupt_records(), 1);
        drop(c);
        let _ = std::fs::remove_file(&p);
    }

    /// New files are version 2 and their checksums are the core's CRC-32
    /// (whose check value is tested in core): recomputed here from the
    /// bytes on disk.
    #[test]
    fn new_files_are_version2_with_crc32() {
        let p = tmp("v2");
        let key = "{\"run\":\"v2\"}";
        {
            let (c, _) = Checkpoint::open(&p, key).unwrap();
            assert_eq!(c.format(), Format::V2);
            c.append(&Record {
                index: 7,
                payload: vec![1.5, -2.0],
            })
            .unwrap();
        }
        let b = std::fs::read(&p).unwrap();
        let magic = b"DUALRUB-CHECKPOINT 2\n";
        assert!(b.starts_with(magic));
        let k = magic.len() + 4;
        let h_end = k + key.len();
        assert_eq!(&b[k..h_end], key.as_bytes());
        assert_eq!(
            u32::from_le_bytes(b[h_end..h_end + 4].try_into().unwrap()),
            crc32(key.as_bytes())
        );
        let r = h_end + 4;
        assert_eq!(&b[r..r + 4], b"DRS2");
        let end = r + 4 + 8 + 4 + 16;
        assert_eq!(b.len(), end + 4);
        assert_eq!(
            u32::from_le_bytes(b[end..end + 4].try_into().unwrap()),
            crc32(&b[r + 4..end])
        );
        let (_c, recs) = Checkpoint::open(&p, key).unwrap();
        assert_eq!(recs[0].payload, vec![1.5, -2.0]);
        drop(_c);
        let _ = std::fs::remove_file(&p);
    }
}
