//! Stored probe records: a window of quantised x/y probe samples of both
//! rotors (what a 16-bit ADC delivers) with its sample rate and speeds, in
//! a small binary file the host writes and the firmware reads in place.
//!
//! ```text
//!  0  [u8; 4] magic "DRPR"
//!  4  u16     version = 1
//!  6  u16     channels = 4 (x_l, y_l, x_h, y_h)
//!  8  u32     N: samples per channel (≥ 64)
//! 12  f64     fs [Hz]
//! 20  f64     ω1 [rad/s]
//! 28  f64     ω2 [rad/s]
//! 36  f64     t0: time of the first sample [s]
//! 44  f64     scale [m per count] (> 0)
//! 52  i16 × 4 × N   samples, channel-interleaved: sample n = counts · scale
//! L−4 u32     CRC-32/ISO-HDLC of bytes 0 .. L−4
//! ```
//!
//! Little-endian. [`ProbeRecord::parse`] validates everything (length, magic,
//! version, CRC, fields) and never panics; [`write_record`] is the writer.

use super::{Config, Measure, MeasureError, Summary, CHANNELS};
use crate::crc::crc32;
use crate::layout::Dims;

/// Magic bytes.
pub const MAGIC: [u8; 4] = *b"DRPR";
/// Header length.
pub const HEADER_LEN: usize = 52;

/// Why a record is rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordError {
    /// Shorter than its header, or the length does not match N.
    Length,
    /// Not "DRPR".
    Magic,
    /// Not version 1 or not 4 channels.
    Version,
    /// CRC mismatch.
    Crc,
    /// fs, speeds, t0 or scale not finite / not positive.
    Field,
    /// The caller's buffer is too small ([`write_record`]).
    Buffer,
}

impl core::fmt::Display for RecordError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            RecordError::Length => "probe record length does not match its sample count",
            RecordError::Magic => "not a probe record (magic)",
            RecordError::Version => "unsupported probe record version or channel count",
            RecordError::Crc => "probe record CRC mismatch",
            RecordError::Field => "probe record field out of range",
            RecordError::Buffer => "buffer too small for the probe record",
        })
    }
}

/// A validated record, read in place.
#[derive(Clone, Copy, Debug)]
pub struct ProbeRecord<'a> {
    /// Window configuration (len = N).
    pub config: Config,
    /// Metres per count.
    pub scale: f64,
    data: &'a [u8],
}

fn f64_at(b: &[u8], at: usize) -> Option<f64> {
    let s = b.get(at..at + 8)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(s);
    Some(f64::from_le_bytes(a))
}

/// Total length of a record of `n` samples per channel.
pub const fn record_len(n: usize) -> usize {
    HEADER_LEN + 2 * CHANNELS * n + 4
}

impl<'a> ProbeRecord<'a> {
    /// Validates `bytes` as a record.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, RecordError> {
        if bytes.len() < HEADER_LEN + 4 {
            return Err(RecordError::Length);
        }
        if bytes.get(0..4) != Some(&MAGIC[..]) {
            return Err(RecordError::Magic);
        }
        let u16_at = |at: usize| u16::from_le_bytes([bytes[at], bytes[at + 1]]);
        if u16_at(4) != 1 || u16_at(6) != CHANNELS as u16 {
            return Err(RecordError::Version);
        }
        let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if (n as usize)
            .checked_mul(2 * CHANNELS)
            .map(|d| HEADER_LEN + d + 4)
            != Some(bytes.len())
        {
            return Err(RecordError::Length);
        }
        let body = bytes.len() - 4;
        let stored = u32::from_le_bytes([
            bytes[body],
            bytes[body + 1],
            bytes[body + 2],
            bytes[body + 3],
        ]);
        if crc32(&bytes[..body]) != stored {
            return Err(RecordError::Crc);
        }
        let g = |at| f64_at(bytes, at).ok_or(RecordError::Length);
        let (fs, omega1, omega2, t0, scale) = (g(12)?, g(20)?, g(28)?, g(36)?, g(44)?);
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(pos(fs) && pos(omega1) && pos(omega2) && t0.is_finite() && pos(scale)) {
            return Err(RecordError::Field);
        }
        Ok(ProbeRecord {
            config: Config {
                fs,
                omega1,
                omega2,
                len: n,
                t0,
            },
            scale,
            data: &bytes[HEADER_LEN..body],
        })
    }

    /// Sample `n` in metres, `[x_l, y_l, x_h, y_h]` (`None` past the end).
    pub fn sample(&self, n: u32) -> Option<[f64; CHANNELS]> {
        let at = n as usize * 2 * CHANNELS;
        let s = self.data.get(at..at + 2 * CHANNELS)?;
        let mut v = [0.0; CHANNELS];
        for (ch, x) in v.iter_mut().enumerate() {
            *x = i16::from_le_bytes([s[2 * ch], s[2 * ch + 1]]) as f64 * self.scale;
        }
        Some(v)
    }
}

/// Runs `m` over every sample of `rec` (start, push, finish).
pub fn measure_record<D: Dims>(
    m: &mut Measure<D>,
    rec: &ProbeRecord<'_>,
) -> Result<Summary, MeasureError> {
    m.start(rec.config)?;
    for n in 0..rec.config.len {
        if let Some(s) = rec.sample(n) {
            m.push(s)?;
        }
    }
    m.finish()
}

/// Writes a record of `counts` (interleaved, length 4 N) into `out`;
/// returns the length used.
pub fn write_record(
    config: &Config,
    scale: f64,
    counts: &[[i16; CHANNELS]],
    out: &mut [u8],
) -> Result<usize, RecordError> {
    let len = record_len(counts.len());
    if out.len() < len {
        return Err(RecordError::Buffer);
    }
    if counts.len() != config.len as usize {
        return Err(RecordError::Length);
    }
    out[0..4].copy_from_slice(&MAGIC);
    out[4..6].copy_from_slice(&1u16.to_le_bytes());
    out[6..8].copy_from_slice(&(CHANNELS as u16).to_le_bytes());
    out[8..12].copy_from_slice(&config.len.to_le_bytes());
    for (i, v) in [config.fs, config.omega1, config.omega2, config.t0, scale]
        .iter()
        .enumerate()
    {
        out[12 + 8 * i..20 + 8 * i].copy_from_slice(&v.to_le_bytes());
    }
    for (n, c) in counts.iter().enumerate() {
        for (ch, v) in c.iter().enumerate() {
            let at = HEADER_LEN + n * 2 * CHANNELS + 2 * ch;
            out[at..at + 2].copy_from_slice(&v.to_le_bytes());
        }
    }
    let body = len - 4;
    let crc = crc32(&out[..body]);
    out[body..len].copy_from_slice(&crc.to_le_bytes());
    Ok(len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejections() {
        let cfg = Config {
            fs: 2300.0,
            omega1: 885.0,
            omega2: 1062.0,
            len: 64,
            t0: 1.0,
        };
        let counts: [[i16; 4]; 64] = core::array::from_fn(|n| {
            [
                n as i16,
                -(n as i16),
                i16::MAX - n as i16,
                i16::MIN + n as i16,
            ]
        });
        let mut buf = [0u8; record_len(64)];
        assert_eq!(write_record(&cfg, 2e-8, &counts, &mut buf), Ok(buf.len()));
        let r = ProbeRecord::parse(&buf).unwrap();
        assert_eq!(r.config, cfg);
        assert_eq!(
            r.sample(3),
            Some([3.0 * 2e-8, -3.0 * 2e-8, 32764.0 * 2e-8, -32765.0 * 2e-8])
        );
        assert_eq!(r.sample(64), None);
        let mut bad = buf;
        bad[100] ^= 1;
        assert_eq!(ProbeRecord::parse(&bad).unwrap_err(), RecordError::Crc);
        assert_eq!(
            ProbeRecord::parse(&buf[..100]).unwrap_err(),
            RecordError::Length
        );
        let mut bad = buf;
        bad[0] = b'X';
        assert_eq!(ProbeRecord::parse(&bad).unwrap_err(), RecordError::Magic);
        let mut small = [0u8; 10];
        assert_eq!(
            write_record(&cfg, 2e-8, &counts, &mut small),
            Err(RecordError::Buffer)
        );
    }
}
