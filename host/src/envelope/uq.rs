//! Envelopes from a UQ run (PAI + Chebyshev surrogate, docs/model.md
//! §4–5): the rub envelope from the surrogate bounds on the PAI grid, the
//! healthy band from the interval model's linear responses.

use dualrub_core::envelope::{BandId, Kind, Precision, Rotor};
use dualrub_core::{Field, RotorModel};

use super::{polar_sectors, BandData, EnvelopeSet, SectorData, DEFAULT_A_SCALE, NO_RUB_CLEARANCE};
use crate::continuation::{sweep, Silent, SweepSettings};
use crate::error::HostError;

// From a UQ run (PAI + Chebyshev surrogate, docs/model.md §4–5)
// ---------------------------------------------------------------------------

/// One PAI sector from its angle samples (uniform, in path order, α_end
/// not included) and bounds: reversed if α decreases, and closed at α_end
/// by linear extrapolation of the last two samples (clamped to
/// 0 ≤ ρ_lo ≤ ρ_hi), so that neighbouring sectors meet on r = r0 without
/// the one-step gap the PAI's sampling leaves.
pub(super) fn pai_sector(
    omega0: f64,
    r0: f64,
    a_scale: f64,
    mut alpha: Vec<f64>,
    mut rho_lo: Vec<f64>,
    mut rho_hi: Vec<f64>,
    alpha_end: f64,
) -> SectorData {
    let extend = |v: &mut Vec<f64>| {
        let e = match v.as_slice() {
            [.., a, b] => 2.0 * b - a,
            [b] => *b,
            [] => 0.0,
        };
        v.push(e);
    };
    if alpha.last() != Some(&alpha_end) {
        alpha.push(alpha_end);
        extend(&mut rho_lo);
        extend(&mut rho_hi);
        let n = rho_lo.len() - 1;
        rho_lo[n] = rho_lo[n].max(0.0);
        rho_hi[n] = rho_hi[n].max(rho_lo[n]);
    }
    if alpha.len() >= 2 && alpha[alpha.len() - 1] < alpha[0] {
        alpha.reverse();
        rho_lo.reverse();
        rho_hi.reverse();
    }
    SectorData {
        omega0,
        r0,
        a_scale,
        alpha,
        rho_lo,
        rho_hi,
    }
}

/// The sectors of one PAI part (origin ω0, r0 and the layout's A) from its
/// angle samples `alpha` and bounds ρ_lo, ρ_hi ([`rub_sectors`]); the one
/// route of the in-memory result ([`band_from_uq`]) and of a run's
/// directory ([`super::uq_dir`]). When the layout's origins lie at
/// different heights (`level` false), neighbouring sectors meet on a
/// sloped line, where both edge cells can miss a point of the line by
/// round-off; the part then starts 1e-9 rad before its first sample (the
/// first sample's bounds repeated).
pub(super) fn part_sectors(
    (omega0, r0, a_scale): (f64, f64, f64),
    alpha: &[f64],
    (rho_lo, rho_hi): (&[f64], &[f64]),
    alpha_end: f64,
    stable: Option<&[bool]>,
    guard: f64,
    level: bool,
) -> Vec<SectorData> {
    if level || alpha.is_empty() {
        return rub_sectors(
            omega0, r0, a_scale, alpha, rho_lo, rho_hi, alpha_end, stable, guard,
        );
    }
    let first = |v: &[f64]| {
        let mut w = Vec::with_capacity(v.len() + 1);
        w.push(v[0]);
        w.extend_from_slice(v);
        w
    };
    let mut a = first(alpha);
    a[0] = alpha[0] - 1e-9 * (alpha_end - alpha[0]).signum();
    let st = stable.filter(|s| !s.is_empty()).map(|s| {
        let mut w = Vec::with_capacity(s.len() + 1);
        w.push(s[0]);
        w.extend_from_slice(s);
        w
    });
    rub_sectors(
        omega0,
        r0,
        a_scale,
        &a,
        &first(rho_lo),
        &first(rho_hi),
        alpha_end,
        st.as_deref(),
        guard,
    )
}

/// The sectors of one PAI part from its uniform angle samples `alpha`
/// (path order) and bounds, widened by the guard band `guard` (ρ units:
/// ρ_lo − guard, clamped at 0, and ρ_hi + guard) and, where `stable` is
/// given, without the angle samples that have no stable solution: the part
/// becomes one sector per run of stable samples. A run that borders such
/// a gap is extended by one angle step into it (radii extrapolated
/// linearly from the run's two nearest samples), as the part's end is
/// closed at α_end ([`pai_sector`]): the stability change lies between the
/// last stable and the first unstable sample, and a stable response there
/// must stay inside.
pub(super) fn rub_sectors(
    omega0: f64,
    r0: f64,
    a_scale: f64,
    alpha: &[f64],
    rho_lo: &[f64],
    rho_hi: &[f64],
    alpha_end: f64,
    stable: Option<&[bool]>,
    guard: f64,
) -> Vec<SectorData> {
    let n = alpha.len();
    let lo: Vec<f64> = rho_lo.iter().map(|v| (v - guard).max(0.0)).collect();
    let hi: Vec<f64> = rho_hi.iter().map(|v| v + guard).collect();
    let ok = |j: usize| stable.is_none_or(|s| s.get(j).copied().unwrap_or(true));
    let step = if n >= 2 {
        alpha[n - 1] - alpha[n - 2]
    } else {
        0.0
    };
    let extrapolate = |v: &[f64], a: usize, b: usize| 2.0 * v[a] - v[b];
    let mut out = Vec::new();
    let mut j = 0;
    while j < n {
        if !ok(j) {
            j += 1;
            continue;
        }
        let j0 = j;
        while j < n && ok(j) {
            j += 1;
        }
        let (mut a, mut l, mut h): (Vec<f64>, Vec<f64>, Vec<f64>) =
            (Vec::new(), Vec::new(), Vec::new());
        if j0 > 0 {
            // After a gap: one step back into it.
            let b = (j0 + 1).min(j - 1);
            a.push(alpha[j0] - step);
            l.push(if b > j0 {
                extrapolate(&lo, j0, b).max(0.0)
            } else {
                lo[j0]
            });
            h.push(if b > j0 {
                extrapolate(&hi, j0, b)
            } else {
                hi[j0]
            });
        }
        a.extend_from_slice(&alpha[j0..j]);
        l.extend_from_slice(&lo[j0..j]);
        h.extend_from_slice(&hi[j0..j]);
        for i in 0..l.len() {
            h[i] = h[i].max(l[i]);
        }
        // Closed at α_end (the part's end) or one step into the gap.
        let end = if j == n {
            alpha_end
        } else {
            alpha[j - 1] + step
        };
        out.push(pai_sector(omega0, r0, a_scale, a, l, h, end));
    }
    out
}

/// The rub envelope of one rotor from a UQ result: one sector per PAI part
/// (origin ω0, r0 and A of the layout), the part's angle samples with the
/// surrogate bounds ρ_lo, ρ_hi. The PAI samples a part at
/// α_start + i·(α_end − α_start)/N, i < N, so α_end (where the part meets
/// the next one on r = r0, or the curve's end) is not a sample; the sector
/// is closed there by linear extrapolation (`pai_sector`).
///
/// The bands are widened by the verified guard band
/// ([`crate::uq::guard_band_rho`], none without a verification), and the
/// angle samples without a stable solution (bounds over stable solutions,
/// [`crate::uq::stable`]) are left out (`rub_sectors`).
pub fn band_from_uq(res: &crate::uq::UqResult, rotor: Rotor) -> Result<BandData, HostError> {
    let k = crate::pai::curve_index(rotor);
    let layout = &res.nominal.layouts[k];
    let bounds = &res.bounds[k];
    let guard = crate::uq::guard_band_rho(res).map_or(0.0, |g| g[k]);
    let stable = res.stable.as_ref().map(|m| m.stable[k].as_slice());
    let mut sectors = Vec::with_capacity(layout.parts.len());
    for (pi, part) in layout.parts.iter().enumerate() {
        let range = part.offset..part.offset + part.samples;
        let (Some(lo), Some(hi)) = (bounds.rho_lo.get(range.clone()), bounds.rho_hi.get(range))
        else {
            return Err(HostError::EnvelopeBuild {
                message: format!(
                    "UQ bounds of {} part {pi}: fewer samples than the layout",
                    rotor.name()
                ),
            });
        };
        let n = part.samples;
        let step = (part.alpha_end - part.alpha_start) / n as f64;
        let alpha: Vec<f64> = (0..n).map(|i| part.alpha_start + i as f64 * step).collect();
        let st = stable.and_then(|s| s.get(part.offset..part.offset + n));
        sectors.extend(part_sectors(
            (part.omega0, part.r0, layout.a_scale),
            &alpha,
            (lo, hi),
            part.alpha_end,
            st,
            guard,
            layout.is_level(),
        ));
    }
    Ok(BandData {
        id: BandId::new(rotor, Kind::Rub),
        sectors,
    })
}

/// The healthy (no-rub) band for a UQ case: the linear responses (clearance
/// [`NO_RUB_CLEARANCE`]) of the nominal parameters and of every vertex of
/// the interval box (2^n + 1 sweeps), merged ray by ray ([`polar_sectors`]:
/// the band is their radial span, as the PAI's bounds are of the samples).
/// Exact for responses monotone in each parameter over the interval (the
/// eccentricities, damping), an inner approximation otherwise.
pub fn healthy_band_for_uq(
    space: &crate::uq::IntervalModel,
    rotor: Rotor,
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<BandData, HostError> {
    healthy_band_at_levels(space, rotor, &[r0], a_scale, samples)
}

/// [`healthy_band_for_uq`] with the first of `levels` (polar-origin
/// ordinates r0 \[m\], tried in order) that every linear response crosses
/// like the nominal. The healthy band's polar layout is its own: when the
/// rub layout's origins lie at different heights (`r0_origins`), no single
/// one of them need suit all linear responses, and the others are tried.
/// The error is the last level's when none does.
pub fn healthy_band_at_levels(
    space: &crate::uq::IntervalModel,
    rotor: Rotor,
    levels: &[f64],
    a_scale: f64,
    samples: usize,
) -> Result<BandData, HostError> {
    let n = space.dim();
    let mut gammas = vec![vec![0.0; n]];
    for mask in 0..(1usize << n) {
        gammas.push(
            (0..n)
                .map(|i| if mask >> i & 1 == 1 { 1.0 } else { -1.0 })
                .collect(),
        );
    }
    let settings = SweepSettings::paper();
    let mut curves = Vec::with_capacity(gammas.len());
    for g in &gammas {
        let mut p = space.params(g);
        *p.get_mut(Field::Delta) = NO_RUB_CLEARANCE;
        let m = RotorModel::new(p).map_err(HostError::InvalidParams)?;
        let branch = sweep(&m, &settings, &mut Silent);
        if !branch.termination.is_success() {
            return Err(HostError::Sweep {
                message: format!(
                    "no-rub sweep at gamma = [{}]: {}",
                    g.iter()
                        .map(|x| format!("{x:.6}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    branch.termination
                ),
            });
        }
        curves.push(
            branch
                .points
                .iter()
                .map(|q| (q.omega1, if rotor == Rotor::Hp { q.r_h } else { q.r_l }))
                .collect::<Vec<_>>(),
        );
    }
    let names: Vec<String> = gammas
        .iter()
        .map(|g| format!("linear at gamma = {g:?}"))
        .collect();
    let list: Vec<(&str, &[(f64, f64)])> = names
        .iter()
        .zip(&curves)
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    let mut last = None;
    for &r0 in levels {
        match polar_sectors(&list, r0, a_scale, samples) {
            Ok(sectors) => {
                return Ok(BandData {
                    id: BandId::new(rotor, Kind::Healthy),
                    sectors,
                })
            }
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| HostError::EnvelopeBuild {
        message: format!(
            "healthy band of {}: no polar-origin level given",
            rotor.name()
        ),
    }))
}

/// Options of [`from_uq_case`] and `from_uq_dir`.
#[derive(Debug, Clone, PartialEq)]
pub struct UqEnvelopeOptions {
    /// File precision.
    pub precision: Precision,
    /// Rotors to include.
    pub rotors: Vec<Rotor>,
    /// Angle samples per sector of the healthy band (the rub envelope keeps
    /// the PAI's grid).
    pub samples: usize,
}

/// Envelopes of the paper's UQ case `case` (1..=9) for `model`: per rotor
/// the rub envelope from the surrogate bounds ([`band_from_uq`], default
/// [`crate::uq::UqSettings`]) and the healthy band ([`healthy_band_for_uq`]).
pub fn from_uq_case(
    model: &RotorModel,
    case: u32,
    opts: &UqEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    let space = crate::uq::IntervalModel::new(*model.params(), crate::uq::case(case)?)?;
    let res = crate::uq::run_uq(&space, &crate::uq::UqSettings::default(), &|_, _| {})?;
    from_uq_result(&res, opts)
}

/// Envelopes of a finished UQ run: per rotor the rub envelope from its
/// surrogate bounds ([`band_from_uq`]) and the healthy band
/// ([`healthy_band_for_uq`]) of its interval model (what [`from_uq_case`]
/// does after running the case). Format v2 when the run was verified or
/// has the indicator interval: each rub band's guard band is the verified
/// guard band by which it was widened
/// ([`crate::uq::guard_band_rho`] / A, metres), and, with the HP rotor, the
/// predicted rub-indicator table is the run's
/// ([`crate::uq::indicator::IndicatorBounds`], in cells: [`super::spectrum::table_of_cells`]).
pub fn from_uq_result(
    res: &crate::uq::UqResult,
    opts: &UqEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    let space = &res.space;
    let model = &res.nominal.model;
    let mut bands = Vec::new();
    for &rotor in &opts.rotors {
        let rub = band_from_uq(res, rotor)?;
        let (r0, a) = rub
            .sectors
            .first()
            .map_or((model.params().delta, DEFAULT_A_SCALE), |s| {
                (s.r0, s.a_scale)
            });
        let mut levels = vec![r0];
        for s in &rub.sectors {
            if !levels.contains(&s.r0) {
                levels.push(s.r0);
            }
        }
        bands.push(rub);
        bands.push(healthy_band_at_levels(
            space,
            rotor,
            &levels,
            a,
            opts.samples,
        )?);
    }
    let mut set = EnvelopeSet::new(opts.precision, bands)?;
    if let Some(g) = crate::uq::guard_band_rho(res) {
        for &rotor in &opts.rotors {
            let k = crate::pai::curve_index(rotor);
            let a = res.nominal.layouts[k].a_scale;
            set.set_guard_band(BandId::new(rotor, Kind::Rub), g[k] / a)?;
        }
    }
    if let Some(t) = res
        .indicator
        .as_ref()
        .filter(|_| opts.rotors.contains(&Rotor::Hp))
    {
        set.set_indicator(super::spectrum::table_of_cells(
            &t.grid.edges(),
            &t.lo,
            &t.hi,
            super::DEFAULT_INDICATOR_THRESHOLD,
        ))?;
    }
    Ok(set)
}
