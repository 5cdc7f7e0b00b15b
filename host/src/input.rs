//! Input files read with a size cap: a path such as `/dev/urandom` or a
//! huge file is an error naming the path and the limit, never an
//! unbounded read; and the one parser of a numeric CSV field.

use std::io::Read;
use std::path::Path;

use crate::error::HostError;

/// Cap of a parameter file (`--params`) \[bytes\]; the reference file is
/// about 1 KB.
pub const PARAMS_MAX_BYTES: u64 = 1 << 20;

/// Cap of a text file of a UQ output directory (`bounds.csv`, `uq.json`)
/// \[bytes\]; `bounds.csv` of the default 2 × 8000 samples is about 3 MB.
pub const UQ_TEXT_MAX_BYTES: u64 = 256 << 20;

/// Reads at most `limit` bytes of `path`; a longer input is
/// [`HostError::TooLarge`].
pub fn read_capped(path: &Path, limit: u64) -> Result<Vec<u8>, HostError> {
    let err = |error| HostError::Read {
        path: path.to_path_buf(),
        error,
    };
    let file = std::fs::File::open(path).map_err(err)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(err)?;
    if bytes.len() as u64 > limit {
        return Err(HostError::TooLarge {
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text.
pub fn read_text_capped(path: &Path, limit: u64) -> Result<String, HostError> {
    String::from_utf8(read_capped(path, limit)?).map_err(|_| HostError::Read {
        path: path.to_path_buf(),
        error: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ),
    })
}

/// The header fields (trimmed) and the numbered data lines (0-based line
/// numbers) of a CSV text; blank lines and `#` comments are skipped.
pub fn csv_lines(text: &str) -> Result<(Vec<&str>, impl Iterator<Item = (usize, &str)>), String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines.next().ok_or("the file is empty")?;
    Ok((header.split(',').map(|s| s.trim()).collect(), lines))
}

/// Field `c` (column `name`) of a CSV data row on 0-based line `ln`, as a
/// finite number; the error names the line, the column and the text.
pub fn csv_number(fields: &[&str], c: usize, name: &str, ln: usize) -> Result<f64, String> {
    let s = fields
        .get(c)
        .ok_or_else(|| format!("line {}: missing column `{name}`", ln + 1))?;
    let v: f64 = s
        .parse()
        .map_err(|_| format!("line {}: column `{name}`: `{s}` is not a number", ln + 1))?;
    if !v.is_finite() {
        return Err(format!(
            "line {}: column `{name}` = {v} is not finite",
            ln + 1
        ));
    }
    Ok(v)
}
