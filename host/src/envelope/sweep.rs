//! Envelopes from a deterministic sweep: the response ± a relative margin
//! (`dualrub envelope export --from-sweep`).

use dualrub_core::envelope::{BandId, Kind, Precision, Rotor};
use dualrub_core::{Field, RotorModel};

use super::{BandData, EnvelopeSet, SectorData, DEFAULT_A_SCALE, NO_RUB_CLEARANCE};
use crate::continuation::{sweep, Branch, Silent, SweepSettings};
use crate::error::HostError;

/// Response curves into envelope sectors: [`crate::pai::polar_sectors`]
/// (the PAI's polyline transform; `curves[0]` defines the parts and
/// origins, ρ_lo/ρ_hi are the curves' radial span on each ray) as
/// [`SectorData`].
pub fn polar_sectors(
    curves: &[(&str, &[(f64, f64)])],
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<Vec<SectorData>, HostError> {
    Ok(crate::pai::polar_sectors(curves, r0, a_scale, samples)?
        .into_iter()
        .map(SectorData::from)
        .collect())
}

/// Options of [`from_sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepEnvelopeOptions {
    /// Relative half-width m of the band: r·(1 − m) .. r·(1 + m); 0 < m < 1.
    pub margin: f64,
    /// Angle samples per sector (≥ 4).
    pub samples: usize,
    /// Amplitude factor A [rad/s per m].
    pub a_scale: f64,
    /// File precision.
    pub precision: Precision,
    /// Rotors to include (bands: rub and healthy for each).
    pub rotors: Vec<Rotor>,
    /// Sweep start speed \[rad/s\].
    pub from: f64,
    /// Sweep end speed \[rad/s\].
    pub to: f64,
    /// Also put the unstable solutions of the rub model (Hill exponents,
    /// [`crate::stability`]) into the rub envelope. Default `false`: the
    /// rub envelope covers the stable stretches only, each closed at its
    /// located stability change ([`stable_runs`]).
    pub include_unstable: bool,
    /// Also store the predicted rub-indicator table (format v2,
    /// [`super::spectrum::indicator_table`]) of the rub model's steady
    /// states (the stable ones unless `include_unstable`), widened by
    /// `margin`. Default `true`.
    pub indicator: bool,
    /// Cell width of the indicator table \[rad/s\] (default 5).
    pub indicator_cell: f64,
}

impl Default for SweepEnvelopeOptions {
    fn default() -> Self {
        SweepEnvelopeOptions {
            margin: 0.05,
            samples: 256,
            a_scale: DEFAULT_A_SCALE,
            precision: Precision::F64,
            rotors: vec![Rotor::Hp, Rotor::Lp],
            from: 0.0,
            to: 1500.0,
            include_unstable: false,
            indicator: true,
            indicator_cell: 5.0,
        }
    }
}

/// One point of a deterministic response path: (ω1 \[rad/s\], r_l \[m\], r_h \[m\]).
pub type ResponsePoint = (f64, f64, f64);

/// The deterministic response paths of [`sweep_curves`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCurves {
    /// The rub model's path (continuation, folds included), in path order.
    pub rub: Vec<ResponsePoint>,
    /// The no-rub (linear) model's path.
    pub linear: Vec<ResponsePoint>,
}

/// The deterministic response paths of `model` over `from..=to`: the rub
/// model's, and the no-rub (linear) model's — the same rotor with the
/// clearance [`NO_RUB_CLEARANCE`], so the sweep never leaves the linear
/// march.
pub fn sweep_curves(model: &RotorModel, from: f64, to: f64) -> Result<SweepCurves, HostError> {
    let (rub, linear) = sweep_branches(model, from, to)?;
    Ok(SweepCurves {
        rub: points_of(&rub),
        linear: points_of(&linear),
    })
}

/// The (ω1, r_l, r_h) of a branch's points.
fn points_of(branch: &Branch) -> Vec<ResponsePoint> {
    branch
        .points
        .iter()
        .map(|p| (p.omega1, p.r_l, p.r_h))
        .collect()
}

/// The rub model's and the no-rub model's branches over `from..=to`.
fn sweep_branches(model: &RotorModel, from: f64, to: f64) -> Result<(Branch, Branch), HostError> {
    let settings = SweepSettings::new(from, to).map_err(|e| HostError::InvalidOption {
        option: "--from/--to",
        message: e.to_string(),
    })?;
    let mut params = *model.params();
    *params.get_mut(Field::Delta) = NO_RUB_CLEARANCE;
    let linear = RotorModel::new(params).map_err(HostError::InvalidParams)?;
    let run = |m: &RotorModel| -> Result<Branch, HostError> {
        let branch = sweep(m, &settings, &mut Silent);
        if !branch.termination.is_success() {
            return Err(HostError::Sweep {
                message: branch.termination.to_string(),
            });
        }
        Ok(branch)
    };
    Ok((run(model)?, run(&linear)?))
}

/// The stable stretches of a rub-model branch, in path order: runs of
/// points whose Hill exponents ([`crate::stability::assess_path_tracked`])
/// are all in the left half-plane. A run that ends (starts) at a change of
/// stability is closed there by the change located by a root solve on the
/// path ([`crate::stability::changes::locate_changes_from`]): its ω1 and
/// r_h are the located ones, r_l is interpolated linearly between the two
/// bracketing path points at the fraction of r_h (of ω1 where r_h does not
/// change between them).
pub fn stable_runs(
    model: &RotorModel,
    branch: &Branch,
) -> Result<Vec<Vec<ResponsePoint>>, HostError> {
    let (st, trackers) = crate::stability::assess_path_tracked(model, &branch.points)?;
    let changes =
        crate::stability::changes::locate_changes_from(model, &branch.points, &st, &trackers)?;
    let pts = &branch.points;
    let at_change = |i: usize| -> Option<ResponsePoint> {
        let c = changes.iter().find(|c| c.after_point == i)?;
        let (a, b) = (&pts[i], &pts[i + 1]);
        let t = if (b.r_h - a.r_h).abs() > 1e-9 * a.r_h.abs().max(b.r_h.abs()) {
            (c.r_h - a.r_h) / (b.r_h - a.r_h)
        } else if b.omega1 != a.omega1 {
            (c.omega1 - a.omega1) / (b.omega1 - a.omega1)
        } else {
            0.5
        };
        let t = t.clamp(0.0, 1.0);
        Some((c.omega1, a.r_l + t * (b.r_l - a.r_l), c.r_h))
    };
    let mut runs = Vec::new();
    let mut cur: Vec<ResponsePoint> = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        let stable = st.get(i).is_some_and(|s| s.stable);
        if stable {
            if cur.is_empty() && i > 0 {
                cur.extend(at_change(i - 1));
            }
            cur.push((p.omega1, p.r_l, p.r_h));
        } else if !cur.is_empty() {
            cur.extend(at_change(i - 1));
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs.retain(|r| r.len() >= 2);
    Ok(runs)
}

/// The unstable stretches between consecutive stable runs
/// ([`stable_runs`]): (change point where stability is lost, change point
/// where it is regained). An unstable stretch at the start or the end of
/// the sweep is an error (not handled: the envelope would have to end
/// inside a sector).
fn unstable_cuts(
    runs: &[Vec<ResponsePoint>],
    branch: &Branch,
) -> Result<Vec<(ResponsePoint, ResponsePoint)>, HostError> {
    let (first, last) = match (branch.points.first(), branch.points.last()) {
        (Some(f), Some(l)) => (f.omega1, l.omega1),
        _ => return Ok(Vec::new()),
    };
    let ends = |r: &Vec<ResponsePoint>| (r[0], r[r.len() - 1]);
    let unsupported = |message: String| HostError::EnvelopeBuild {
        message: format!("{message}; export with --include-unstable"),
    };
    match (runs.first().map(ends), runs.last().map(ends)) {
        (Some((s, _)), Some((_, e))) => {
            if s.0 != first || e.0 != last {
                return Err(unsupported(format!(
                    "the rub response is unstable at the start or end of the sweep (stable from {:.3} to {:.3} rad/s of {first}..{last})",
                    s.0, e.0
                )));
            }
        }
        _ => {
            return Err(unsupported(
                "the rub response has no stable stretch".to_string(),
            ))
        }
    }
    Ok(runs
        .windows(2)
        .map(|w| (w[0][w[0].len() - 1], w[1][0]))
        .collect())
}

/// Removes from `sectors` the angles between the change points `a` and `b`
/// (ω1, r) of one unstable stretch. Both lie on the response, so in the
/// band of the sector that holds that part of the curve: the sector (seen
/// from its origin, on its side of r0, within its angle span) whose band
/// on the points' rays is nearest to them (in band widths; up to one, as
/// the chords between samples cut the corner at a fold tip) is cut. Its
/// samples strictly between the two angles are dropped; the sector becomes
/// two (same origin), each closed at a change point's angle with the
/// band's radii there ([`chord_radius`](dualrub_core::envelope::chord_radius)
/// between the neighbouring samples: the band as the check sees it). The
/// response is single-valued in the polar angle of each sector, so those
/// angles hold the unstable stretch and nothing else.
fn cut_sectors(
    sectors: Vec<SectorData>,
    a: (f64, f64),
    b: (f64, f64),
) -> Result<Vec<SectorData>, String> {
    use dualrub_core::envelope::chord_radius;
    let above = |s: &SectorData| 0.5 * (s.alpha[0] + s.alpha[s.alpha.len() - 1]) > 0.0;
    // Band radii of sector s at angle t: the chord between the bracketing
    // samples.
    let at = |s: &SectorData, t: f64| {
        let n = s.alpha.len();
        let j = s.alpha.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
        let r = |v: &[f64]| chord_radius(s.alpha[j], v[j], s.alpha[j + 1], v[j + 1], t);
        (r(&s.rho_lo), r(&s.rho_hi))
    };
    let polar =
        |s: &SectorData, p: (f64, f64)| crate::pai::parts::polar(&s.params(), p.0, p.1, above(s));
    // Distance of p from sector s's band on its ray, in band widths.
    let distance = |s: &SectorData, p: (f64, f64)| {
        let n = s.alpha.len();
        let side = if above(s) { p.1 >= s.r0 } else { p.1 <= s.r0 };
        let (t, rho) = polar(s, p);
        if n < 2 || !side || !(t > s.alpha[0] && t < s.alpha[n - 1]) {
            return f64::INFINITY;
        }
        let (l, h) = at(s, t);
        (l - rho).max(rho - h).max(0.0) / (h - l).max(f64::MIN_POSITIVE)
    };
    let best = sectors
        .iter()
        .enumerate()
        .map(|(k, s)| (k, distance(s, a).max(distance(s, b))))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .filter(|x| x.1 <= 1.0)
        .map(|x| x.0)
        .ok_or_else(|| {
            format!(
                "the unstable stretch from ({:.3} rad/s, {:e} m) to ({:.3} rad/s, {:e} m) does not lie within one sector; export with --include-unstable",
                a.0, a.1, b.0, b.1
            )
        })?;
    let mut out = Vec::with_capacity(sectors.len() + 1);
    for (k, s) in sectors.into_iter().enumerate() {
        if k != best {
            out.push(s);
            continue;
        }
        let (ta, tb) = (polar(&s, a).0, polar(&s, b).0);
        let (t0, t1) = (ta.min(tb), ta.max(tb));
        let piece = |keep: &dyn Fn(f64) -> bool, close: f64, at_end: bool| {
            let (cl, ch) = at(&s, close);
            let mut pts: Vec<(f64, f64, f64)> = (0..s.alpha.len())
                .filter(|&j| keep(s.alpha[j]))
                .map(|j| (s.alpha[j], s.rho_lo[j], s.rho_hi[j]))
                .collect();
            if at_end {
                pts.push((close, cl, ch));
            } else {
                pts.insert(0, (close, cl, ch));
            }
            SectorData {
                omega0: s.omega0,
                r0: s.r0,
                a_scale: s.a_scale,
                alpha: pts.iter().map(|p| p.0).collect(),
                rho_lo: pts.iter().map(|p| p.1).collect(),
                rho_hi: pts.iter().map(|p| p.2).collect(),
            }
        };
        out.push(piece(&|x| x < t0, t0, true));
        out.push(piece(&|x| x > t1, t1, false));
    }
    Ok(out)
}

/// Bands from the deterministic response ± a relative margin (no UQ): for
/// each rotor a rub envelope (the rub model's response) and a healthy band
/// (the linear response), r0 = the model's clearance δ, origins from the
/// crossings of r = δ ([`polar_sectors`]). Unless
/// [`SweepEnvelopeOptions::include_unstable`], the rub envelope is built
/// over the stable solutions only: the sectors are built from the whole
/// path, then the angles of each unstable stretch between two stable ones
/// ([`stable_runs`]) are cut out of the sector that holds it, so that a
/// point on the unstable middle branch of the hysteresis loop is not
/// `rub`. The no-rub
/// response is linear and damped, stable throughout.
pub fn from_sweep(
    model: &RotorModel,
    opts: &SweepEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    if !(opts.margin > 0.0 && opts.margin < 1.0) {
        return Err(HostError::InvalidOption {
            option: "--margin",
            message: format!("must be in (0, 100%), got {}", opts.margin),
        });
    }
    let (rub_branch, linear_branch) = sweep_branches(model, opts.from, opts.to)?;
    let cuts = if opts.include_unstable {
        Vec::new()
    } else {
        let runs = stable_runs(model, &rub_branch)?;
        unstable_cuts(&runs, &rub_branch)?
    };
    let (rub, linear) = (points_of(&rub_branch), points_of(&linear_branch));
    let delta = model.params().delta;
    let mut bands = Vec::new();
    for &rotor in &opts.rotors {
        for (kind, pts) in [(Kind::Rub, &rub), (Kind::Healthy, &linear)] {
            let pick = |&(w, rl, rh): &ResponsePoint| (w, if rotor == Rotor::Hp { rh } else { rl });
            let det: Vec<(f64, f64)> = pts.iter().map(pick).collect();
            let lo: Vec<(f64, f64)> = det
                .iter()
                .map(|&(w, r)| (w, r * (1.0 - opts.margin)))
                .collect();
            let hi: Vec<(f64, f64)> = det
                .iter()
                .map(|&(w, r)| (w, r * (1.0 + opts.margin)))
                .collect();
            let id = BandId { rotor, kind };
            let mut sectors = polar_sectors(
                &[("response", &det), ("lower edge", &lo), ("upper edge", &hi)],
                delta,
                opts.a_scale,
                opts.samples,
            )
            .map_err(|e| HostError::EnvelopeBuild {
                message: format!("band {id}: {e}"),
            })?;
            if kind == Kind::Rub {
                for (a, b) in &cuts {
                    sectors = cut_sectors(sectors, pick(a), pick(b)).map_err(|message| {
                        HostError::EnvelopeBuild {
                            message: format!("band {id}: {message}"),
                        }
                    })?;
                }
            }
            bands.push(BandData { id, sectors });
        }
    }
    let mut set = EnvelopeSet::new(opts.precision, bands)?;
    if opts.indicator {
        let kept: Vec<bool> = if opts.include_unstable {
            vec![true; rub_branch.points.len()]
        } else {
            crate::stability::assess_path(model, &rub_branch.points)?
                .iter()
                .map(|s| s.stable)
                .collect()
        };
        let pts: Vec<super::spectrum::IndicatorPoint> = rub_branch
            .points
            .iter()
            .zip(&kept)
            .map(|(p, &k)| (p.omega1, crate::uq::indicator::of_condensed(&p.u), k))
            .collect();
        let table = super::spectrum::indicator_table(
            &pts,
            opts.from,
            opts.to,
            opts.indicator_cell,
            opts.margin,
            super::DEFAULT_INDICATOR_THRESHOLD,
        )
        .map_err(|message| HostError::EnvelopeBuild {
            message: format!("rub-indicator table: {message}"),
        })?;
        set.set_indicator(table)?;
    }
    Ok(set)
}

// ---------------------------------------------------------------------------
