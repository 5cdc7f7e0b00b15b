//! The verification set: real sweeps at points the surrogate was not fitted
//! to, and the surrogate's error there.
//!
//! Points ([`verification_points`]): every corner of the box [−1, 1]^n, the
//! nominal (γ = 0, whose sweep the run already has), and `interior`
//! low-discrepancy points (the Halton sequence in bases 2, 3, 5, …, mapped to
//! [−1, 1]^n, skipping any point that coincides with the nominal, a corner
//! or a collocation point). Default interior count: [`DEFAULT_VERIFY`].
//!
//! At every verification point γ_v and angle sample j the surrogate's
//! ρ̃_j(γ_v) is compared with the sample's own ρ_j(γ_v), per rotor:
//! * η = |ρ̃ − ρ| / ρ × 100 % (Eq. 53's ratio, applied sample by sample);
//! * the amplitude-space error at the same speed: the surrogate's curve of
//!   γ_v, interpolated at the speed ω of the sample's point (ω, r), minus r,
//!   in metres and relative to the local amplitude r. It stays meaningful
//!   where ρ is small (near a polar origin, where η is inflated);
//! * how far a verification sample lies outside the surrogate's bounds
//!   (relative, as ISM's `max_outside_percent`).

use std::time::Instant;

use serde::Serialize;

use super::chebyshev::Surrogate;
use super::{Bounds, IntervalModel, Nominal, SampleResult};
use crate::continuation::SweepSettings;
use crate::error::HostError;
use crate::pai::PaiLayout;

/// Default number of interior (Halton) verification points, in addition to
/// the 2^n corners and the nominal.
pub const DEFAULT_VERIFY: usize = 4;

/// Radical inverse of `i` in base `b` (van der Corput).
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

const PRIMES: [u64; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// The 2^n corners of [−1, 1]^n (first variable fastest).
pub fn corners(n: usize) -> Vec<Vec<f64>> {
    (0..1usize << n)
        .map(|c| {
            (0..n)
                .map(|i| if c >> i & 1 == 0 { -1.0 } else { 1.0 })
                .collect()
        })
        .collect()
}

/// The verification points after the nominal: the corners, then `interior`
/// Halton points that coincide with none of `exclude`, the nominal or a
/// corner.
pub fn verification_points(n: usize, interior: usize, exclude: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut pts = corners(n);
    let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    let zero = vec![0.0; n];
    let mut i = 1u64;
    let mut added = 0;
    while added < interior && i < 1_000_000 {
        let g: Vec<f64> = (0..n)
            .map(|d| 2.0 * radical_inverse(i, PRIMES[d % PRIMES.len()]) - 1.0)
            .collect();
        i += 1;
        if same(&g, &zero) || pts.iter().chain(exclude).any(|p| same(p, &g)) {
            continue;
        }
        pts.push(g);
        added += 1;
    }
    pts
}

/// A surrogate of one rotor's radii over the box: ρ̃ at every angle sample
/// at γ. The verification measures any of them: one Chebyshev element
/// ([`Surrogate`]) or the multi-element surrogate of a split box
/// ([`super::element::RotorPiecewise`]).
pub trait RhoAt: Sync {
    /// ρ̃ at every angle sample at `gamma` ∈ [−1, 1]^n.
    fn rho_at(&self, gamma: &[f64]) -> Vec<f64>;
}

impl RhoAt for Surrogate {
    fn rho_at(&self, gamma: &[f64]) -> Vec<f64> {
        self.eval(gamma)
    }
}

/// Where an error maximum occurs.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct At {
    /// The verification point γ.
    pub gamma: Vec<f64>,
    /// Angle-sample index.
    pub sample: usize,
    /// LP speed of the sample's point [rad/s].
    pub omega1: f64,
}

/// The verified error of one rotor's surrogate.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RotorError {
    /// `r_h` or `r_l`.
    pub rotor: &'static str,
    /// max η = |ρ̃ − ρ|/ρ over the verification set [%].
    pub eta_max_percent: f64,
    /// Where.
    pub eta_at: Option<At>,
    /// ρ of the verification sample at `eta_at` (rad/s): a small value
    /// means the point is near a polar origin, where η is inflated.
    pub eta_at_rho: f64,
    /// The relative amplitude error at the same speed at `eta_at` [%]
    /// (`null` where the surrogate curve has no point at that speed): the
    /// metric that stays meaningful where η is inflated.
    pub eta_at_amplitude_rel_percent: Option<f64>,
    /// max |ρ̃ − ρ| over the verification set, in the scaled polar unit
    /// (rad/s): the radial error at the same angle, which an envelope's
    /// polar test sees.
    pub rho_abs_max: f64,
    /// max amplitude error at the same speed \[m\].
    pub amplitude_max_m: f64,
    /// Where.
    pub amplitude_at: Option<At>,
    /// max amplitude error at the same speed relative to the local
    /// amplitude [%].
    pub amplitude_rel_max_percent: f64,
    /// Where.
    pub amplitude_rel_at: Option<At>,
    /// Largest amount by which a verification sample lies outside the
    /// surrogate bounds, relative to its ρ [%] (0 when inside); reported, not folded
    /// into the bounds.
    pub max_outside_percent: f64,
}

/// The verification of a UQ run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Verification {
    /// Interior (Halton) points requested.
    pub interior: usize,
    /// The points γ (the nominal first, then corners, then interior).
    pub points: Vec<Vec<f64>>,
    /// Real sweeps run (the nominal's is reused).
    pub sweeps: usize,
    /// Errors, r_h then r_l.
    pub rotors: [RotorError; 2],
    /// Wall time of the verification sweeps and comparison \[s\].
    pub elapsed_s: f64,
    /// The verified placement of the stable part of the box at fold tips
    /// ([`super::stable::placement`]); `null` when no element places it by
    /// the change surrogate.
    pub stable_placement: Option<Placement>,
}

impl Verification {
    /// The largest verified error over both rotors: (η %, relative
    /// amplitude %).
    pub fn max_percent(&self) -> (f64, f64) {
        self.rotors.iter().fold((0.0f64, 0.0f64), |a, r| {
            (
                a.0.max(r.eta_max_percent),
                a.1.max(r.amplitude_rel_max_percent),
            )
        })
    }
}

/// r of the polyline `s` (points of one sector, path order) at speed `w`,
/// the candidate closest to `r_ref` among the segments within `window`
/// indices of `j` that span `w` and, where point `j` is a turning point of
/// the polyline in ω and `w` lies beyond it by at most `slack` (rad/s),
/// point `j` itself; `None` if there is no candidate.
///
/// The turning-point candidate is what makes the measure well-posed there:
/// two points on one polar ray a polar distance Δρ apart differ by at most
/// Δρ in speed, so a sample's point beyond the surrogate's turning point (a
/// fold tip, or a zigzag of an envelope polyline where the extreme passes
/// from one sample to another) on the same ray by no more than the
/// surrogate's own polar error there is the same feature, not a point of
/// another branch. Without it, case 6's lower bound (ρ 1.4e-5 relative
/// from the ISM's at r_h angle 7002, a turning point 5.6e-3 rad/s from the
/// ISM point) was compared with the segment across the sector join:
/// 0.886 % where the turning point gives 0.025 %. It only adds a
/// candidate, so the error is never larger than without it.
fn r_at_speed(
    s: &[(f64, f64)],
    j: usize,
    w: f64,
    r_ref: f64,
    window: usize,
    slack: f64,
) -> Option<f64> {
    if s.len() < 2 {
        return None;
    }
    let lo = j.saturating_sub(window);
    let hi = (j + window).min(s.len() - 2);
    let mut best: Option<f64> = None;
    let mut offer = |r: f64| {
        if best.is_none_or(|x: f64| (r - r_ref).abs() < (x - r_ref).abs()) {
            best = Some(r);
        }
    };
    for i in lo..=hi {
        let (a, b) = (s[i], s[i + 1]);
        let (w0, w1) = (a.0.min(b.0), a.0.max(b.0));
        if w < w0 || w > w1 {
            continue;
        }
        offer(if w1 - w0 <= 0.0 {
            if (a.1 - r_ref).abs() < (b.1 - r_ref).abs() {
                a.1
            } else {
                b.1
            }
        } else {
            a.1 + (b.1 - a.1) * (w - a.0) / (b.0 - a.0)
        });
    }
    if j >= 1 && j + 1 < s.len() {
        let (p, c, n) = (s[j - 1].0, s[j].0, s[j + 1].0);
        let beyond = if c > p && c > n {
            w > c && w <= c + slack
        } else if c < p && c < n {
            w < c && w >= c - slack
        } else {
            false
        };
        if beyond {
            offer(s[j].1);
        }
    }
    best
}

/// Amplitude errors at the same speed of the surrogate radii `rho_s`
/// against the sample radii `rho`, per angle sample: (|Δr| \[m\], r \[m\]) or
/// `None` where the surrogate's curve has no point at that speed in the
/// sector (a fold tip beyond the surrogate's by more than the polar error
/// at that angle).
///
/// At each angle sample the candidates are the surrogate's segments up to
/// 64 samples away that span the sample's speed and, where the
/// surrogate's point at that angle sample is a turning point in ω that the
/// speed overshoots by no more than the polar error |Δρ| there (two points
/// on one ray |Δρ| apart differ by at most |Δρ| in speed: a fold tip or a
/// zigzag of an envelope polyline), that point; the one closest in
/// amplitude counts.
pub fn amplitude_errors(l: &PaiLayout, rho_s: &[f64], rho: &[f64]) -> Vec<Option<(f64, f64)>> {
    let mut out = vec![None; l.len()];
    for p in &l.parts {
        // The sector's surrogate points and the neighbouring sectors'
        // adjacent ones: the path runs on across a sector join (the last
        // sample of a sector and the first of the next are neighbours on
        // it), and without the segment across the join a sample next to
        // it finds the curve only further away (case 9: 7.2 µm where the
        // join segment gives 0.1 µm).
        let lo = p.offset.saturating_sub(1);
        let hi = (p.offset + p.samples + 1).min(l.len());
        let s: Vec<(f64, f64)> = (lo..hi).map(|j| l.to_cartesian(j, rho_s[j])).collect();
        for j in p.offset..p.offset + p.samples {
            let (w, a) = l.to_cartesian(j, rho[j]);
            // The speed difference of the two points on ray j, and a
            // rounding margin: the surrogate's own point at j is always
            // within it.
            let slack = (rho_s[j] - rho[j]).abs() * (1.0 + 1e-9) + 1e-12 * w.abs();
            if let Some(rs) = r_at_speed(&s, j - lo, w, a, 64, slack) {
                out[j] = Some(((rs - a).abs(), a.abs()));
            }
        }
    }
    out
}

/// The errors of surrogate `sur` of rotor `k` at the verification samples;
/// `unstable[i][j]` (when given) marks angle samples where sample i is
/// unstable: they do not count in `max_outside_percent` (bounds over stable
/// solutions need not hold them).
pub fn rotor_error(
    k: usize,
    l: &PaiLayout,
    sur: &(impl RhoAt + ?Sized),
    bounds: &Bounds,
    points: &[Vec<f64>],
    rhos: &[&[f64]],
    unstable: &[Option<Vec<bool>>],
) -> RotorError {
    let mut e = RotorError {
        rotor: crate::pai::curve_name(crate::pai::CURVES[k]),
        eta_max_percent: 0.0,
        eta_at: None,
        eta_at_rho: 0.0,
        eta_at_amplitude_rel_percent: None,
        rho_abs_max: 0.0,
        amplitude_max_m: 0.0,
        amplitude_at: None,
        amplitude_rel_max_percent: 0.0,
        amplitude_rel_at: None,
        max_outside_percent: 0.0,
    };
    for (i, (g, rho)) in points.iter().zip(rhos).enumerate() {
        let rs = sur.rho_at(g);
        let skip = |j: usize| {
            unstable
                .get(i)
                .and_then(|u| u.as_ref())
                .is_some_and(|u| u[j])
        };
        let at = |j: usize| At {
            gamma: g.clone(),
            sample: j,
            omega1: l.to_cartesian(j, rho[j]).0,
        };
        let amps = amplitude_errors(l, &rs, rho);
        for j in 0..rho.len() {
            e.rho_abs_max = e.rho_abs_max.max((rs[j] - rho[j]).abs());
            let eta = (rs[j] - rho[j]).abs() / rho[j].abs() * 100.0;
            if eta > e.eta_max_percent {
                e.eta_max_percent = eta;
                e.eta_at = Some(at(j));
                e.eta_at_rho = rho[j];
                e.eta_at_amplitude_rel_percent = amps[j].map(|(d, r)| d / r * 100.0);
            }
            if !skip(j) {
                let out = ((bounds.rho_lo[j] - rho[j]).max(rho[j] - bounds.rho_hi[j]))
                    / rho[j].abs()
                    * 100.0;
                e.max_outside_percent = e.max_outside_percent.max(out);
            }
        }
        for (j, a) in amps.into_iter().enumerate() {
            let Some((d, r)) = a else { continue };
            if d > e.amplitude_max_m {
                e.amplitude_max_m = d;
                e.amplitude_at = Some(at(j));
            }
            let rel = d / r * 100.0;
            if rel > e.amplitude_rel_max_percent {
                e.amplitude_rel_max_percent = rel;
                e.amplitude_rel_at = Some(at(j));
            }
        }
    }
    e
}

/// Runs the verification sweeps of `interior` Halton points (plus corners)
/// and measures the surrogates' error there (the nominal's ρ is
/// `nominal_rho`, on the same interpolation as the samples). Returns the
/// verification and the verification samples.
#[allow(clippy::too_many_arguments)]
pub fn verify(
    space: &IntervalModel,
    nom: &Nominal,
    nominal_rho: &[Vec<f64>; 2],
    sweep: &SweepSettings,
    surrogates: &[Surrogate; 2],
    bounds: &[Bounds; 2],
    collocation: &[Vec<f64>],
    interior: usize,
    stability: bool,
) -> Result<(Verification, Vec<SampleResult>), HostError> {
    let t0 = Instant::now();
    let pts = verification_points(space.dim(), interior, collocation);
    let samples = super::run_samples_assessed(space, nom, sweep, &pts, &|_| {}, stability)?;
    let mut v = measure(
        nom,
        nominal_rho,
        &[&surrogates[0], &surrogates[1]],
        bounds,
        interior,
        &pts,
        &samples,
    );
    v.elapsed_s = t0.elapsed().as_secs_f64();
    Ok((v, samples))
}

/// The surrogates' error at verification samples already computed
/// (`samples` at `pts`, sampled on `nom`'s layouts; the nominal, with
/// radii `nominal_rho`, is added first). `elapsed_s` is left 0. The
/// adaptive rounds ([`super::adapt`]) measure every round's surrogate on
/// the same samples this way.
pub fn measure(
    nom: &Nominal,
    nominal_rho: &[Vec<f64>; 2],
    surrogates: &[&dyn RhoAt; 2],
    bounds: &[Bounds; 2],
    interior: usize,
    pts: &[Vec<f64>],
    samples: &[SampleResult],
) -> Verification {
    let n = pts.first().map_or(0, |p| p.len());
    let mut all = vec![vec![0.0; n]];
    all.extend(pts.iter().cloned());
    let rotors = [0, 1].map(|k| {
        let l = &nom.layouts[k];
        let mut rhos: Vec<&[f64]> = vec![&nominal_rho[k]];
        rhos.extend(samples.iter().map(|s| s.rho[k].as_slice()));
        let mask = |u: Option<&Vec<super::stable::Stretch>>, rho: &[f64]| {
            u.and_then(|u| super::stable::intervals(l, k, u, rho))
                .map(|iv| super::stable::unstable_samples(l, &iv))
        };
        let mut unstable = vec![mask(nom.unstable.as_ref(), &nominal_rho[k])];
        unstable.extend(samples.iter().map(|s| mask(s.unstable.as_ref(), &s.rho[k])));
        rotor_error(k, l, surrogates[k], &bounds[k], &all, &rhos, &unstable)
    });
    Verification {
        interior,
        sweeps: pts.len(),
        points: all,
        rotors,
        elapsed_s: 0.0,
        stable_placement: None,
    }
}

/// The verified placement of the stable part of the box
/// ([`super::stable::placement`], which computes it; the report type lives
/// here, with the verification it belongs to).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Placement {
    /// Per rotor (r_h, r_l): the largest difference between a
    /// verification sample's located change coordinate and the change
    /// surrogate's, in path-coordinate units (1 = one sector's angle span);
    /// `null` when no element uses the change surrogate, or a verification
    /// sample's stretches could not be compared (`unverified` > 0: the
    /// bounds there are over the whole element).
    pub error: [Option<f64>; 2],
    /// The same in angle samples of the sector that holds the change.
    pub error_angle_samples: [Option<f64>; 2],
    /// Where (per rotor): the verification point γ of the largest error.
    pub at: [Option<Vec<f64>>; 2],
    /// Verification samples compared (over every element using the change
    /// surrogate; a point on a shared face counts per element).
    pub compared: usize,
    /// Verification samples that could not be compared.
    pub unverified: usize,
    /// Elements whose stable part is placed by the change surrogate.
    pub change_surrogate_elements: usize,
    /// Elements under the conservative rule (`"any-sample"`): there the
    /// verification samples join the collocation samples (a stable
    /// solution exists where any of them is stable).
    pub any_sample_elements: usize,
    /// Per rotor: angle samples whose bounds were widened by the placement
    /// error.
    pub widened: [usize; 2],
    /// Per rotor: angle samples that gained a stable solution (a
    /// verification sample stable there under `"any-sample"`, or a γ
    /// possibly stable within the placement error): each one a miss of
    /// the collocation samples' stable mask that an exported envelope
    /// would have turned into a false alarm.
    pub gained_stable: [usize; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points_are_inside_distinct_and_skip_excluded() {
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        // Halton i = 2 in bases 2, 3: (1/4, 2/3) → γ = (−0.5, 1/3): excluded.
        let ex = vec![vec![-0.5, 1.0 / 3.0]];
        let p = verification_points(2, 6, &ex);
        assert_eq!(p.len(), 4 + 6);
        assert_eq!(&p[..4], &corners(2)[..]);
        for g in &p[4..] {
            assert!(g.iter().all(|x| x.abs() < 1.0), "{g:?}");
            assert!(!close(g, &ex[0]), "{g:?}");
        }
        // i = 1: (1/2, 1/3) → γ = (0, −1/3); after the excluded i = 2,
        // i = 3: (3/4, 1/9) → γ = (0.5, −7/9).
        assert!(close(&p[4], &[0.0, -1.0 / 3.0]), "{:?}", p[4]);
        assert!(close(&p[5], &[0.5, -7.0 / 9.0]), "{:?}", p[5]);
        // Base 2 alone (n = 1): i = 1 gives γ = 0 (the nominal, skipped),
        // then 1/4, 3/4 → γ = −0.5, 0.5.
        let q = verification_points(1, 2, &[]);
        assert!(close(&q[2], &[-0.5]) && close(&q[3], &[0.5]), "{q:?}");
    }

    /// Two sectors of a level layout (r0 = 0, A = 1): a quarter circle
    /// above r0 seen from ω0 = 0, then below r0 from ω0 = 2; every
    /// surrogate radius 1, so the path crosses r0 at ω = 1 between the
    /// last sample of sector 0, (cos π/8, sin π/8), and the first of sector
    /// 1, (1, 0). A sample 5 % further out at that last angle sample lies
    /// at a speed beyond sector 0's own points: its amplitude error at the
    /// same speed is on the segment across the join (linear interpolation,
    /// by hand), not missing.
    #[test]
    fn amplitude_errors_see_the_segment_across_a_sector_join() {
        use std::f64::consts::PI;
        let part =
            |omega0: f64, a0: f64, a1: f64, offset: usize, above: bool| crate::pai::PartLayout {
                omega0,
                alpha_start: a0,
                alpha_end: a1,
                samples: 4,
                offset,
                above,
                r0: 0.0,
            };
        let l = PaiLayout {
            rotor: dualrub_core::envelope::Rotor::Hp,
            a_scale: 1.0,
            r0: 0.0,
            parts: vec![
                part(0.0, PI / 2.0, 0.0, 0, true),
                part(2.0, PI, 1.5 * PI, 4, false),
            ],
        };
        let rho_s = vec![1.0; 8];
        let mut rho = rho_s.clone();
        rho[3] = 1.05;
        let e = amplitude_errors(&l, &rho_s, &rho);
        let (c, s) = ((PI / 8.0).cos(), (PI / 8.0).sin());
        let (w, a) = (1.05 * c, 1.05 * s);
        let on_join = s + (0.0 - s) * (w - c) / (1.0 - c);
        let (d, r) = e[3].expect("the join segment spans the speed");
        assert!(
            (d - (a - on_join)).abs() < 1e-12 && (r - a).abs() < 1e-12,
            "{d} {r}"
        );
        // Elsewhere the curves coincide.
        for (j, x) in e.iter().enumerate().filter(|(j, _)| *j != 3) {
            assert!(x.is_some_and(|(d, _)| d < 1e-12), "{j}: {x:?}");
        }
    }

    /// A polyline r = 2ω sampled coarsely: the interpolated r at a speed
    /// between nodes is exact (linear), and a speed outside has none.
    #[test]
    fn r_at_speed_interpolates_and_picks_the_nearest_branch() {
        let s: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, 2.0 * i as f64)).collect();
        assert_eq!(r_at_speed(&s, 2, 2.5, 0.0, 4, 0.0), Some(5.0));
        assert_eq!(r_at_speed(&s, 2, 9.0, 0.0, 4, 0.0), None);
        // A fold: the path goes back; the candidate nearest r_ref wins.
        let f = vec![(0.0, 0.0), (2.0, 1.0), (1.0, 2.0), (3.0, 3.0)];
        assert_eq!(r_at_speed(&f, 1, 1.5, 2.0, 3, 0.0), Some(2.25));
        assert_eq!(r_at_speed(&f, 1, 1.5, 1.4, 3, 0.0), Some(1.5));
        assert_eq!(r_at_speed(&f, 1, 1.5, 0.0, 3, 0.0), Some(0.75));
        // A turning point in ω at (2, 1): a speed 0.01 beyond it is the
        // turning point's r within a slack of 0.02 (the polar error), and
        // has no point without it.
        let t = vec![(0.0, 0.0), (2.0, 1.0), (1.0, 2.0)];
        assert_eq!(r_at_speed(&t, 1, 2.01, 1.0, 2, 0.02), Some(1.0));
        assert_eq!(r_at_speed(&t, 1, 2.01, 1.0, 2, 0.005), None);
        // Inside a segment the slack changes nothing.
        assert_eq!(r_at_speed(&t, 1, 1.5, 0.0, 2, 0.02), Some(0.75));
        // A zigzag (case 6's lower bound at r_h angle 7002): the segment
        // that spans the speed lies far in r; the turning point within the
        // slack is nearer and wins. Without the slack the far one is all.
        let z = vec![(1.0, 280.1), (2.7, 280.0), (2.4, 277.6), (2.8, 276.4)];
        assert_eq!(r_at_speed(&z, 2, 2.39, 277.6, 3, 0.02), Some(277.6));
        let far = r_at_speed(&z, 2, 2.39, 277.6, 3, 0.0).unwrap();
        assert!((far - (280.1 - 0.1 * 1.39 / 1.7)).abs() < 1e-9, "{far}");
        // Not a turning point (the polyline runs on across a join): no
        // slack candidate.
        let m = vec![(0.0, 1.0), (1.0, 0.9), (2.0, 0.0)];
        assert_eq!(
            r_at_speed(&m, 1, 1.01, 0.9, 1, 0.02),
            Some(0.9 - 0.9 * 0.01)
        );
    }
}
