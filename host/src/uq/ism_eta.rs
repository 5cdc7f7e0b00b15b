//! η (Eq. 53) of surrogate bounds against an ISM envelope, with the
//! stability-boundary angle samples left out of it and checked instead by
//! containment and the amplitude difference at the same speed (see the
//! parent module's docs, "η at a stability boundary").

use super::{Envelope, IsmResult};
use crate::uq::Bounds;

/// The stability-boundary angle samples of one rotor (module docs): left
/// out of η, and checked by containment and the amplitude error at the same
/// speed instead. All zero for an ISM over all solutions.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BoundaryReport {
    /// Angle samples where some ISM samples are stable and others are not
    /// (no η there).
    pub angles: usize,
    /// Their consecutive runs, as \[first, last\] angle-sample indices.
    pub angle_ranges: Vec<[usize; 2]>,
    /// The LP speed span \[rad/s\] of each run (of the nominal response at
    /// those angle samples, the η plot's axis).
    pub omega1_ranges: Vec<[f64; 2]>,
    /// Containment: the largest relative amount [%] by which a stable ISM
    /// sample lies outside the bounds there (0: the bounds hold every one).
    pub max_outside_percent: f64,
    /// Largest amplitude difference at the same speed between the ISM
    /// envelope (either side) and the bound on that side there \[m\]
    /// ([`crate::uq::verify::amplitude_errors`]).
    pub amplitude_max_m: f64,
    /// The same relative to the local amplitude [%].
    pub amplitude_rel_max_percent: f64,
    /// The pointwise ratio |ρ̃ − ρ_ISM|/ρ_ISM there [%]: what η would be,
    /// for reference (it measures the sample spacing, module docs).
    pub pointwise_eta_max_percent: f64,
    /// Angle samples (among all, not only these) where an ISM sample is
    /// stable but the bounds have no stable solution (`stable` = 0 in
    /// `bounds.csv`: left out of exported envelopes): a miss of the bounds'
    /// stable mask.
    pub stable_without_bounds: usize,
}

/// Error ratios of surrogate bounds against an ISM envelope, one rotor.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EtaReport {
    /// `r_h` or `r_l`.
    pub rotor: &'static str,
    /// max η of the lower bound [%].
    pub lower_max_percent: f64,
    /// Angle-sample index of that maximum.
    pub lower_index: usize,
    /// max η of the upper bound [%].
    pub upper_max_percent: f64,
    /// Angle-sample index of that maximum.
    pub upper_index: usize,
    /// Largest amount by which an ISM sample lies outside the surrogate
    /// bounds, relative [%] (0 when the bounds enclose every sample), at
    /// every angle sample with a stable ISM sample (stability-boundary
    /// angles included).
    pub max_outside_percent: f64,
    /// The stability-boundary angle samples (left out of η).
    pub boundary: BoundaryReport,
    /// η of the lower bound per angle sample [%] (NaN where not defined:
    /// no stable ISM sample, or a stability-boundary angle).
    #[serde(skip)]
    pub eta_lo: Vec<f64>,
    /// η of the upper bound per angle sample [%] (as `eta_lo`).
    #[serde(skip)]
    pub eta_hi: Vec<f64>,
    /// Per angle sample: a stability-boundary angle.
    #[serde(skip)]
    pub on_boundary: Vec<bool>,
}

/// η = |ρ_surrogate − ρ_ISM| / ρ_ISM × 100 % (Eq. 53) for both bounds, at
/// every angle sample. Where the ISM envelope is empty (no stable ISM sample
/// at that angle, [`Envelope::empty_angles`]) η is NaN and left out of the
/// maxima. No stability-boundary angles (see [`eta_over`]).
pub fn eta(rotor: &'static str, sur: &Bounds, ism_lo: &[f64], ism_hi: &[f64]) -> EtaReport {
    eta_except(rotor, sur, ism_lo, ism_hi, &vec![false; ism_lo.len()])
}

/// [`eta`] with the angle samples marked in `skip` left out of η (NaN
/// there) but kept in `max_outside_percent`.
fn eta_except(
    rotor: &'static str,
    sur: &Bounds,
    ism_lo: &[f64],
    ism_hi: &[f64],
    skip: &[bool],
) -> EtaReport {
    let e = |a: &[f64], b: &[f64]| -> Vec<f64> {
        a.iter()
            .zip(b)
            .zip(skip)
            .map(|((s, i), &k)| {
                if i.is_finite() && !k {
                    (s - i).abs() / i.abs() * 100.0
                } else {
                    f64::NAN
                }
            })
            .collect()
    };
    let eta_lo = e(&sur.rho_lo, ism_lo);
    let eta_hi = e(&sur.rho_hi, ism_hi);
    let arg = |v: &[f64]| {
        v.iter().enumerate().fold(
            (0usize, 0.0f64),
            |b, (i, &x)| if x > b.1 { (i, x) } else { b },
        )
    };
    let (li, lm) = arg(&eta_lo);
    let (ui, um) = arg(&eta_hi);
    let out = outside(sur, ism_lo, ism_hi, |_| true);
    EtaReport {
        rotor,
        lower_max_percent: lm,
        lower_index: li,
        upper_max_percent: um,
        upper_index: ui,
        max_outside_percent: out,
        boundary: BoundaryReport::default(),
        eta_lo,
        eta_hi,
        on_boundary: skip.to_vec(),
    }
}

/// The largest relative amount [%] by which the envelope (lo, hi) lies
/// outside `sur` at the angle samples `at(j)` with a stable ISM sample (0
/// when inside).
fn outside(sur: &Bounds, lo: &[f64], hi: &[f64], at: impl Fn(usize) -> bool) -> f64 {
    let mut out = 0.0f64;
    for j in 0..lo.len() {
        if !(lo[j].is_finite() && hi[j].is_finite() && at(j)) {
            continue;
        }
        out = out.max((sur.rho_lo[j] - lo[j]) / lo[j].abs() * 100.0);
        out = out.max((hi[j] - sur.rho_hi[j]) / hi[j].abs() * 100.0);
    }
    out.max(0.0)
}

/// η of bounds `sur` of rotor `k` (layout `l`, nominal radii `nominal_rho`
/// for the speeds of the report) against the envelope `env`, with the
/// stability-boundary angles left out and checked instead (module docs).
/// `bounds_stable` is the bounds' stable mask of that rotor
/// ([`crate::uq::stable::StableMask::stable`]), `None` for bounds over all
/// solutions.
pub fn eta_over(
    rotor: &'static str,
    k: usize,
    l: &crate::pai::PaiLayout,
    nominal_rho: &[f64],
    sur: &Bounds,
    env: &Envelope,
    bounds_stable: Option<&[bool]>,
) -> EtaReport {
    let (lo, hi) = (&env.lo[k], &env.hi[k]);
    let n = env.count as u32;
    let on: Vec<bool> = env.unstable_at[k].iter().map(|&u| u > 0 && u < n).collect();
    let mut e = eta_except(rotor, sur, lo, hi, &on);
    let mut b = BoundaryReport {
        angles: on.iter().filter(|v| **v).count(),
        max_outside_percent: outside(sur, lo, hi, |j| on[j]),
        ..Default::default()
    };
    let omega = |j: usize| l.to_cartesian(j, nominal_rho[j]).0;
    let mut j = 0;
    while j < on.len() {
        if !on[j] {
            j += 1;
            continue;
        }
        let j0 = j;
        let (mut w0, mut w1) = (f64::INFINITY, f64::NEG_INFINITY);
        while j < on.len() && on[j] {
            w0 = w0.min(omega(j));
            w1 = w1.max(omega(j));
            j += 1;
        }
        b.angle_ranges.push([j0, j - 1]);
        b.omega1_ranges.push([w0, w1]);
    }
    // The envelope at the same speed as each bound: the amplitude metric
    // of the verification (non-finite envelope radii replaced by the
    // bound's, and not counted).
    for (bound, env_side) in [(&sur.rho_lo, lo), (&sur.rho_hi, hi)] {
        let filled: Vec<f64> = env_side
            .iter()
            .zip(bound)
            .map(|(&v, &s)| if v.is_finite() { v } else { s })
            .collect();
        let amps = crate::uq::verify::amplitude_errors(l, bound, &filled);
        for (j, a) in amps.into_iter().enumerate() {
            if !on[j] {
                continue;
            }
            let ratio = (bound[j] - env_side[j]).abs() / env_side[j].abs() * 100.0;
            b.pointwise_eta_max_percent = b.pointwise_eta_max_percent.max(ratio);
            if let Some((d, r)) = a {
                b.amplitude_max_m = b.amplitude_max_m.max(d);
                b.amplitude_rel_max_percent = b.amplitude_rel_max_percent.max(d / r * 100.0);
            }
        }
    }
    if let Some(st) = bounds_stable {
        b.stable_without_bounds = (0..lo.len())
            .filter(|&j| lo[j].is_finite() && !st[j])
            .count();
    }
    e.boundary = b;
    e
}

/// η of the surrogate bounds of `res` against the ISM envelope of `ir`,
/// r_h then r_l ([`eta_over`], with the bounds' stable mask when they are
/// over stable solutions).
pub fn eta_reports(res: &crate::uq::UqResult, ir: &IsmResult) -> [EtaReport; 2] {
    [0, 1].map(|k| {
        eta_over(
            crate::pai::curve_name(crate::pai::CURVES[k]),
            k,
            &res.nominal.layouts[k],
            &res.nominal.rho[k],
            &res.bounds[k],
            &ir.envelope,
            res.stable.as_ref().map(|m| m.stable[k].as_slice()),
        )
    })
}
