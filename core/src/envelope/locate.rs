//! Where a point lies in a band: sector, sample interval and polar
//! coordinates ([`locate`] → [`Location`]).

use super::{chord_radius, BandSource, SectorSource};
use core::f64::consts::TAU;

/// Where a point lies in a sector's band (from [`locate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Location {
    /// Sector index.
    pub sector: usize,
    /// j with α_j ≤ θ ≤ α_{j+1}.
    pub sample: usize,
    /// The point's polar angle θ in this sector \[rad\] (unwrapped into the
    /// sector's span).
    pub alpha: f64,
    /// The point's polar radius ρ \[rad/s\].
    pub rho: f64,
    /// ρ_lo(θ): where the ray at θ meets the lower chord.
    pub rho_lo: f64,
    /// ρ_hi(θ): where the ray at θ meets the upper chord.
    pub rho_hi: f64,
}

/// sample interval, the point's polar coordinates there and the band's
/// radii on its ray; `None` if no sector's band contains it. This is the
/// sector-and-angle view of `check`'s `Inside` (the two agree except for
/// rounding on the band's edges). Cost: O(sectors · log samples).
pub fn locate<B: BandSource + ?Sized>(band: &B, omega1: f64, amplitude: f64) -> Option<Location> {
    if !(omega1.is_finite() && amplitude.is_finite()) {
        return None;
    }
    for k in 0..band.sector_count() {
        let Some(s) = band.sector(k) else { continue };
        let n = s.len();
        let (Some(first), Some(last)) = (s.sample(0), s.sample(n.wrapping_sub(1))) else {
            continue;
        };
        let p = s.params();
        let (mut theta, rho) = p.to_polar(omega1, amplitude);
        if theta < first.alpha {
            theta += TAU;
        } else if theta > last.alpha {
            theta -= TAU;
        }
        if !(first.alpha <= theta && theta <= last.alpha) {
            continue;
        }
        // Largest j < n−1 with α_j ≤ θ.
        let (mut lo, mut hi) = (0usize, n - 1);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            match s.sample(mid) {
                Some(q) if q.alpha <= theta => lo = mid,
                Some(_) => hi = mid,
                None => break,
            }
        }
        let (Some(a), Some(b)) = (s.sample(lo), s.sample(lo + 1)) else {
            continue;
        };
        let rho_lo = chord_radius(a.alpha, a.rho_lo, b.alpha, b.rho_lo, theta);
        let rho_hi = chord_radius(a.alpha, a.rho_hi, b.alpha, b.rho_hi, theta);
        if rho_lo <= rho && rho <= rho_hi {
            return Some(Location {
                sector: k,
                sample: lo,
                alpha: theta,
                rho,
                rho_lo,
                rho_hi,
            });
        }
    }
    None
}
