//! The polar (PAI) transform of a sector: the one place in the workspace
//! that maps (ω1, r) to (α, ρ) around an origin and back
//! ([`SectorParams::to_polar`], [`SectorParams::to_plane`]), and the
//! straight-chord interpolation of a radius between two angle samples
//! ([`chord_radius`]) that defines a band's edges between samples.

/// The polar origin of one sector.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SectorParams {
    /// Origin speed ω0 \[rad/s\].
    pub omega0: f64,
    /// Origin amplitude r0 \[m\].
    pub r0: f64,
    /// Amplitude factor A [rad/s per m] (> 0): y = (r − r0)·A.
    pub a_scale: f64,
}

impl SectorParams {
    /// Polar coordinates (θ ∈ (−π, π], ρ ≥ 0) of the point (ω1, r) around
    /// this origin.
    pub fn to_polar(&self, omega1: f64, amplitude: f64) -> (f64, f64) {
        let x = omega1 - self.omega0;
        let y = (amplitude - self.r0) * self.a_scale;
        (libm::atan2(y, x), libm::hypot(x, y))
    }

    /// The back-transform: (ω1, r) = (ω0 + ρ cos α, r0 + ρ sin α / A).
    pub fn to_plane(&self, alpha: f64, rho: f64) -> (f64, f64) {
        let (s, c) = libm::sincos(alpha);
        (self.omega0 + rho * c, self.r0 + rho * s / self.a_scale)
    }
}

/// Radius at which the ray at angle `theta` meets the straight chord (in the
/// scaled plane) from the polar point (`a1`, `r1`) to (`a2`, `r2`): the
/// band edge between two angle samples, and the ρ of a polyline of polar
/// points (the PAI's interpolation between samples).
///
/// Requires α1 < α2 with α2 − α1 < π (so the chord is seen from the origin
/// under an angle below π) and ρ1, ρ2 ≥ 0. `theta` outside [α1, α2] is
/// clamped: ρ1 for θ ≤ α1, ρ2 for θ ≥ α2. With the ray direction
/// (cos θ, sin θ) the intersection is
///
/// ```text
/// ρ(θ) = ρ1 ρ2 sin(α2 − α1) / (ρ1 sin(θ − α1) + ρ2 sin(α2 − θ)),
/// ```
///
/// and 0 where the denominator is not positive (a chord through the origin,
/// ρ1 = ρ2 = 0). Never panics.
///
/// ```
/// use dualrub_core::envelope::chord_radius;
/// use core::f64::consts::FRAC_PI_2;
/// // The chord from (1, 0) to (0, 1) meets the 45° ray at 1/√2.
/// let r = chord_radius(0.0, 1.0, FRAC_PI_2, 1.0, FRAC_PI_2 / 2.0);
/// assert!((r - 0.5f64.sqrt()).abs() < 1e-15);
/// ```
pub fn chord_radius(a1: f64, r1: f64, a2: f64, r2: f64, theta: f64) -> f64 {
    if theta <= a1 {
        return r1;
    }
    if theta >= a2 {
        return r2;
    }
    let den = r1 * libm::sin(theta - a1) + r2 * libm::sin(a2 - theta);
    if den > 0.0 {
        r1 * r2 * libm::sin(a2 - a1) / den
    } else {
        0.0
    }
}

/// ρ at angle `theta` of the polyline through the polar points
/// (`alpha[j]`, `rho[j]`) (strictly increasing angles, steps < π): the
/// [`chord_radius`] of the bracketing pair α_j ≤ θ ≤ α_{j+1}, found by
/// bisection. Outside the span the first (last) segment is used, which
/// clamps to ρ_0 (ρ_{n−1}). `None` if fewer than 2 points or the slices
/// differ in length.
///
/// ```
/// use dualrub_core::envelope::polyline_radius;
/// // A circle of radius 2 sampled at 0, π/2, π: exact at the samples.
/// let alpha = [0.0, core::f64::consts::FRAC_PI_2, core::f64::consts::PI];
/// let rho = [2.0; 3];
/// assert_eq!(polyline_radius(&alpha, &rho, alpha[1]), Some(2.0));
/// assert_eq!(polyline_radius(&alpha, &rho[..2], 0.3), None);
/// ```
pub fn polyline_radius(alpha: &[f64], rho: &[f64], theta: f64) -> Option<f64> {
    let n = alpha.len();
    if n < 2 || rho.len() != n {
        return None;
    }
    let i = match alpha.partition_point(|&x| x <= theta) {
        0 => 0,
        i if i >= n => n - 2,
        i => i - 1,
    };
    let (a1, a2) = (*alpha.get(i)?, *alpha.get(i + 1)?);
    let (r1, r2) = (*rho.get(i)?, *rho.get(i + 1)?);
    Some(chord_radius(a1, r1, a2, r2, theta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    /// The chord's intersection checked against the Cartesian line
    /// intersection (an independent route): the point ρ(θ)(cos θ, sin θ)
    /// lies on the segment between the two vertices.
    #[test]
    fn chord_radius_lies_on_the_chord() {
        let (a1, r1, a2, r2) = (0.3, 2.0, 2.1, 5.0);
        let (p1, p2) = (
            (r1 * libm::cos(a1), r1 * libm::sin(a1)),
            (r2 * libm::cos(a2), r2 * libm::sin(a2)),
        );
        for k in 1..20 {
            let t = a1 + (a2 - a1) * k as f64 / 20.0;
            let r = chord_radius(a1, r1, a2, r2, t);
            let (x, y) = (r * libm::cos(t), r * libm::sin(t));
            // Cross product of (p2 − p1) and (q − p1): 0 on the line; scale ~ |p|².
            let cross = (p2.0 - p1.0) * (y - p1.1) - (p2.1 - p1.1) * (x - p1.0);
            assert!(libm::fabs(cross) < 1e-12 * 25.0, "θ = {t}: cross = {cross}");
        }
        assert_eq!(chord_radius(a1, r1, a2, r2, a1 - 1.0), r1);
        assert_eq!(chord_radius(a1, r1, a2, r2, a2 + 1.0), r2);
    }

    #[test]
    fn polyline_radius_uses_the_bracketing_chord() {
        let alpha = [-1.0, 0.0, 1.0, 2.0];
        let rho = [1.0, 3.0, 2.0, 4.0];
        for t in [-1.0, -0.5, 0.0, 0.25, 1.0, 1.7, 2.0] {
            let j = if t < 0.0 {
                0
            } else if t < 1.0 {
                1
            } else {
                2
            };
            let want = chord_radius(alpha[j], rho[j], alpha[j + 1], rho[j + 1], t);
            assert_eq!(polyline_radius(&alpha, &rho, t), Some(want), "θ = {t}");
        }
        assert_eq!(polyline_radius(&alpha, &rho, -PI), Some(rho[0]));
        assert_eq!(polyline_radius(&alpha, &rho, PI), Some(rho[3]));
        assert_eq!(polyline_radius(&alpha[..1], &rho[..1], 0.0), None);
    }
}
