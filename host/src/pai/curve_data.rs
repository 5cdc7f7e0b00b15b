//! The typed (serde) form of a [`Curve`](super::Curve), and its flat
//! checkpoint encoding.
//!
//! [`CurveData`] is what a curve is made of: the speed range, the segments
//! and, unless the linear response is shared by every sample, that
//! response's knots. It derives `Serialize`/`Deserialize` (JSON, …).
//!
//! The UQ/ISM checkpoints store a curve as a flat list of f64 (their
//! records are f64 vectors): [`CurveData::to_flat`] and
//! [`CurveData::from_flat`] are that layout, unchanged, so checkpoints
//! written before the typed form existed still load:
//!
//! ```text
//! from, to, n_segments,
//!   per segment: 0, w_a, w_b                        (linear)
//!            or: 1, n_points, (ω, r_h, r_l) × n     (contact)
//! n_knots, (ω, r_h, r_l) × n_knots                  (own linear response)
//!      or: −1                                       (shared linear response)
//! ```
//!
//! The reader checks the tags (exactly 0 or 1) and counts (non-negative
//! integers that fit in the remaining values) instead of trusting them.

use serde::{Deserialize, Serialize};

use crate::error::HostError;

/// One segment of a `Curve` (also its serde form, tagged by `kind`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Segment {
    /// On the linear response between these speeds (ω_a ≤ ω_b).
    Linear {
        /// Start speed ω_a \[rad/s\].
        w_a: f64,
        /// End speed ω_b \[rad/s\].
        w_b: f64,
    },
    /// Path points in contact, with the grazing points at both ends.
    Contact {
        /// (ω \[rad/s\], r_h \[m\], r_l \[m\]) in path order.
        pts: Vec<(f64, f64, f64)>,
    },
}

/// Flat tag of a linear segment.
const TAG_LINEAR: f64 = 0.0;
/// Flat tag of a contact segment.
const TAG_CONTACT: f64 = 1.0;
/// Flat marker of a shared linear response.
const SHARED: f64 = -1.0;

/// The typed form of a [`Curve`](super::Curve)
/// ([`Curve::to_data`](super::Curve::to_data),
/// [`Curve::from_data`](super::Curve::from_data)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveData {
    /// Start speed of the sweep \[rad/s\].
    pub from: f64,
    /// End speed of the sweep \[rad/s\].
    pub to: f64,
    /// The segments in path order.
    pub segments: Vec<Segment>,
    /// The linear response's knots (ω, r_h, r_l); `None`: the response
    /// shared by every sample is used.
    pub linear: Option<Vec<(f64, f64, f64)>>,
}

impl CurveData {
    /// The flat checkpoint layout (module docs).
    pub fn to_flat(&self) -> Vec<f64> {
        let mut v = vec![self.from, self.to, self.segments.len() as f64];
        for seg in &self.segments {
            match seg {
                Segment::Linear { w_a, w_b } => v.extend([TAG_LINEAR, *w_a, *w_b]),
                Segment::Contact { pts } => {
                    v.extend([TAG_CONTACT, pts.len() as f64]);
                    for p in pts {
                        v.extend([p.0, p.1, p.2]);
                    }
                }
            }
        }
        match &self.linear {
            None => v.push(SHARED),
            Some(pts) => {
                v.push(pts.len() as f64);
                for p in pts {
                    v.extend([p.0, p.1, p.2]);
                }
            }
        }
        v
    }

    /// Reads the flat checkpoint layout (module docs); values after the
    /// curve are ignored.
    pub fn from_flat(v: &[f64]) -> Result<Self, HostError> {
        let mut r = Flat { v, at: 0 };
        let from = r.next("from")?;
        let to = r.next("to")?;
        let ns = r.count("segment count", 2)?;
        let mut segments = Vec::with_capacity(ns);
        for _ in 0..ns {
            let tag = r.next("segment tag")?;
            if tag == TAG_LINEAR {
                let (w_a, w_b) = (r.next("w_a")?, r.next("w_b")?);
                segments.push(Segment::Linear { w_a, w_b });
            } else if tag == TAG_CONTACT {
                let n = r.count("contact point count", 3)?;
                segments.push(Segment::Contact { pts: r.triples(n)? });
            } else {
                return Err(malformed(format!(
                    "segment tag {tag} at value {} (expected 0 or 1)",
                    r.at - 1
                )));
            }
        }
        let linear = if r.peek() == Some(SHARED) {
            None
        } else {
            let n = r.count("linear knot count", 3)?;
            Some(r.triples(n)?)
        };
        Ok(CurveData {
            from,
            to,
            segments,
            linear,
        })
    }
}

fn malformed(what: String) -> HostError {
    HostError::Pai {
        message: format!("malformed curve encoding: {what}"),
    }
}

/// A cursor over the flat values.
struct Flat<'a> {
    v: &'a [f64],
    at: usize,
}

impl Flat<'_> {
    fn peek(&self) -> Option<f64> {
        self.v.get(self.at).copied()
    }

    fn next(&mut self, what: &str) -> Result<f64, HostError> {
        let x = self
            .peek()
            .ok_or_else(|| malformed(format!("ends before {what} (value {})", self.at)))?;
        self.at += 1;
        Ok(x)
    }

    /// A count of items of `width` values each that must still fit.
    fn count(&mut self, what: &str, width: usize) -> Result<usize, HostError> {
        let x = self.next(what)?;
        let left = (self.v.len() - self.at) / width;
        if !(x >= 0.0 && x.fract() == 0.0 && x <= left as f64) {
            return Err(malformed(format!(
                "{what} {x} at value {} (at most {left} fit)",
                self.at - 1
            )));
        }
        Ok(x as usize)
    }

    fn triples(&mut self, n: usize) -> Result<Vec<(f64, f64, f64)>, HostError> {
        (0..n)
            .map(|_| Ok((self.next("ω")?, self.next("r_h")?, self.next("r_l")?)))
            .collect()
    }
}
