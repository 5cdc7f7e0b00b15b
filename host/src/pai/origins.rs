//! The automatic choice of r0 and of the origin speeds
//! ([`OriginChoice::Auto`]).

use dualrub_core::envelope::{Rotor, SectorParams};

use super::curve::{interior, Curve};
use super::layout::PaiLayout;
use super::parts::{polar, polar_sloped, split_parts, split_parts_by, Boundary, PartGeom, Sub};
use super::{OriginChoice, PaiSettings, PAPER_ORIGINS};
use crate::error::HostError;

/// The automatic r0 of a curve: starting from `r0`, the level halfway
/// between the lowest hump peak and the highest dip floor of the parts
/// between crossings (iterated while the part structure is unchanged): the
/// level with the largest margin, so that parameter samples keep the same
/// crossings.
pub fn auto_r0(curve: &Curve, rotor: Rotor, mut r0: f64) -> f64 {
    for _ in 0..4 {
        let parts = split_parts(curve, rotor, r0);
        let mut peak_min = f64::INFINITY;
        let mut floor_max = f64::NEG_INFINITY;
        for p in &parts {
            if p.at_start || p.at_end {
                continue;
            }
            let rs = part_values(curve, rotor, p);
            if p.above {
                peak_min = peak_min.min(rs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            } else {
                floor_max = floor_max.max(rs.iter().copied().fold(f64::INFINITY, f64::min));
            }
        }
        if !(peak_min.is_finite() && floor_max.is_finite() && peak_min > floor_max) {
            return r0;
        }
        let next = 0.5 * (peak_min + floor_max);
        let same = split_parts(curve, rotor, next).len() == parts.len();
        if !same || (next - r0).abs() <= 1e-6 * r0 {
            return if same { next } else { r0 };
        }
        r0 = next;
    }
    r0
}

/// (ω, r) of a part's contact nodes and linear knots (with the ends).
fn part_nodes(curve: &Curve, rotor: Rotor, p: &PartGeom) -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for s in &p.subs {
        match s {
            Sub::Contact { pts } => v.extend(pts.iter().copied()),
            Sub::Linear { a, b } => {
                v.push(*a);
                for &w in curve.linear.knots() {
                    if interior(w, a.0, b.0) {
                        v.push((w, curve.linear.eval(rotor, w)));
                    }
                }
                v.push(*b);
            }
        }
    }
    v
}

fn part_values(curve: &Curve, rotor: Rotor, p: &PartGeom) -> Vec<f64> {
    part_nodes(curve, rotor, p)
        .into_iter()
        .map(|q| q.1)
        .collect()
}

/// Transversality margin of a part seen from (ω0, r0): the smallest
/// ρ̄ Δα / |ΔP| over consecutive nodes (the sine of the angle between ray
/// and curve; ≤ 0 where the angle turns back).
fn margin(nodes: &[(f64, f64)], w0: f64, r0: f64, a: f64, above: bool, decreasing: bool) -> f64 {
    margin_with(nodes, w0, r0, a, above, decreasing, polar)
}

type PolarFn = fn(&SectorParams, f64, f64, bool) -> (f64, f64);

fn margin_with(
    nodes: &[(f64, f64)],
    w0: f64,
    r0: f64,
    a: f64,
    above: bool,
    decreasing: bool,
    polar: PolarFn,
) -> f64 {
    let mut m = f64::INFINITY;
    for w in nodes.windows(2) {
        let (p, q) = (w[0], w[1]);
        let origin = SectorParams {
            omega0: w0,
            r0,
            a_scale: a,
        };
        let ((ap, rp), (aq, rq)) = (
            polar(&origin, p.0, p.1, above),
            polar(&origin, q.0, q.1, above),
        );
        let d = (q.0 - p.0).hypot(a * (q.1 - p.1));
        if d <= 0.0 {
            continue;
        }
        let da = if decreasing { ap - aq } else { aq - ap };
        m = m.min(0.5 * (rp + rq) * da / d);
    }
    m
}

pub(crate) fn auto_layout(
    curve: &Curve,
    rotor: Rotor,
    r0: f64,
    settings: &PaiSettings,
) -> Result<PaiLayout, HostError> {
    let (from, to) = curve.range();
    let explicit = match rotor {
        Rotor::Hp => settings.r0_h,
        Rotor::Lp => settings.r0_l,
    };
    let r0 = match explicit {
        Some(v) => v,
        None => auto_r0(curve, rotor, r0),
    };
    let parts = split_parts(curve, rotor, r0);
    let mut origins = vec![from];
    for p in parts.iter().skip(1).take(parts.len().saturating_sub(2)) {
        let (a, b) = (p.subs[0].first().0, p.subs[p.subs.len() - 1].last().0);
        let nodes = part_nodes(curve, rotor, p);
        // Humps are traversed clockwise (α from π to 0), dips anticlockwise.
        let decreasing = p.above;
        let mut best = (f64::NEG_INFINITY, 0.5 * (a + b));
        for k in 2..=18 {
            let w0 = a + (b - a) * k as f64 / 20.0;
            let m = margin(&nodes, w0, r0, settings.a_scale, p.above, decreasing);
            if m > best.0 {
                best = (m, w0);
            }
        }
        origins.push(best.1);
    }
    if parts.len() > 1 {
        origins.push(to);
    }
    let l = PaiLayout::with_origins(curve, rotor, r0, &origins, settings)?;
    l.sample(curve)?;
    Ok(l)
}

/// Levels scanned by [`auto_layout_over`] for r0, as fractions of the
/// starting level (the clearance δ unless set).
const LEVELS: usize = 160;

/// The parts of every curve at level `r0`, if all curves have the same
/// number of parts (at least three: two crossings) and the same sides.
fn common_parts(curves: &[&Curve], rotor: Rotor, r0: f64) -> Option<Vec<Vec<PartGeom>>> {
    let parts: Vec<Vec<PartGeom>> = curves.iter().map(|c| split_parts(c, rotor, r0)).collect();
    let n = parts[0].len();
    let same = parts.iter().all(|p| {
        p.len() == n
            && p.iter()
                .zip(&parts[0])
                .all(|(a, b)| a.above == b.above && !a.subs.is_empty())
    });
    (n >= 3 && same).then_some(parts)
}

/// The smallest relative distance of the inner parts' extremes (hump peaks,
/// dip floors) of every curve from the level `r0`: how far a parameter
/// between the curves can move before a crossing appears or vanishes.
fn level_margin(curves: &[&Curve], rotor: Rotor, parts: &[Vec<PartGeom>], r0: f64) -> f64 {
    let mut m = f64::INFINITY;
    for (c, ps) in curves.iter().zip(parts) {
        for p in ps.iter().filter(|p| !p.at_start && !p.at_end) {
            let rs = part_values(c, rotor, p);
            let e = if p.above {
                rs.iter().copied().fold(f64::NEG_INFINITY, f64::max) - r0
            } else {
                r0 - rs.iter().copied().fold(f64::INFINITY, f64::min)
            };
            m = m.min(e / r0);
        }
    }
    m
}

/// The origin speeds at level `r0` for the common parts of every curve: the
/// first and last at the sweep's ends, and per inner part the speed, over
/// 10–90 % of the gap every curve leaves between the part's crossings,
/// with the largest transversality margin over all curves; `None` if the
/// gaps do not overlap.
fn common_origins(
    curves: &[&Curve],
    rotor: Rotor,
    parts: &[Vec<PartGeom>],
    r0: f64,
    a_scale: f64,
) -> Option<Vec<f64>> {
    let (from, to) = curves[0].range();
    let n = parts[0].len();
    let mut origins = vec![from];
    for k in 1..n - 1 {
        let (mut a, mut b) = (f64::NEG_INFINITY, f64::INFINITY);
        for ps in parts {
            let p = &ps[k];
            a = a.max(p.subs[0].first().0);
            b = b.min(p.subs[p.subs.len() - 1].last().0);
        }
        if b <= a || !(a.is_finite() && b.is_finite()) {
            return None;
        }
        let nodes: Vec<Vec<(f64, f64)>> = curves
            .iter()
            .zip(parts)
            .map(|(c, ps)| part_nodes(c, rotor, &ps[k]))
            .collect();
        let above = parts[0][k].above;
        let mut best = (f64::NEG_INFINITY, 0.5 * (a + b));
        for i in 2..=18 {
            let w0 = a + (b - a) * i as f64 / 20.0;
            let m = nodes
                .iter()
                .map(|v| margin(v, w0, r0, a_scale, above, above))
                .fold(f64::INFINITY, f64::min);
            if m > best.0 {
                best = (m, w0);
            }
        }
        origins.push(best.1);
    }
    origins.push(to);
    Some(origins)
}

/// The automatic layout of one rotor from several curves at once (beyond
/// the paper): `curves[0]` is the deterministic curve, the others are
/// parameter samples of the box. Topology changes inside the box (a peak
/// that rubs for some samples and not for others, two rub bands that merge)
/// move the crossings of r = r0 or remove them; this layout is chosen from
/// the union of every curve's topology, so that every one of them has the
/// same parts:
///
/// * r0: unless set explicitly, the level, scanned from 0.1 to 2 times the
///   starting level `r0` (160 levels), at which every curve crosses r0
///   equally often (at least twice) on the same sides, preferring more
///   crossings (shorter sectors) and then the largest margin (the smallest
///   relative distance of any curve's hump peaks and dip floors from r0)
///   (from its best level, the midpoint of the highest dip floor and the
///   lowest hump peak over all curves is tried first). Where the box
///   holds both samples whose two rub bands merge and samples whose second
///   peak does not reach the first one's dip, only fewer crossings are
///   common: the merged humps then share one sector;
/// * the origin speeds: per inner part, over 10–90 % of the gap every curve
///   leaves between the part's crossings, the one with the largest
///   transversality margin over all curves;
/// * the layout must sample every curve (single-valued in every sector);
///   the levels are tried in order until one does. The error of the first
///   candidate is returned when none does.
pub fn auto_layout_over(
    curves: &[&Curve],
    rotor: Rotor,
    r0: f64,
    settings: &PaiSettings,
) -> Result<PaiLayout, HostError> {
    let fail = |message: String| HostError::PaiSectors {
        rotor: super::curve_name(rotor),
        message,
    };
    if curves.is_empty() {
        return Err(fail("no curve to lay out".into()));
    }
    let explicit = match rotor {
        Rotor::Hp => settings.r0_h,
        Rotor::Lp => settings.r0_l,
    };
    // Candidate levels: (crossings, margin, r0).
    let mut cands: Vec<(usize, f64, f64)> = Vec::new();
    let levels: Vec<f64> = match explicit {
        Some(v) => vec![v],
        None => (0..LEVELS)
            .map(|i| r0 * (0.1 + 1.9 * i as f64 / (LEVELS - 1) as f64))
            .collect(),
    };
    for &lv in &levels {
        if let Some(parts) = common_parts(curves, rotor, lv) {
            let m = level_margin(curves, rotor, &parts, lv);
            cands.push((parts[0].len(), m, lv));
            if explicit.is_none() {
                // The midpoint of the extremes at this part structure.
                let mid = midpoint_level(curves, rotor, &parts);
                if let Some(mp) = mid.filter(|v| (v - lv).abs() > 1e-9 * lv) {
                    if let Some(pp) = common_parts(curves, rotor, mp) {
                        if pp[0].len() == parts[0].len() {
                            cands.push((pp[0].len(), level_margin(curves, rotor, &pp, mp), mp));
                        }
                    }
                }
            }
        }
    }
    cands.sort_by(|a, b| b.0.cmp(&a.0).then(b.1.total_cmp(&a.1)));
    cands.dedup_by(|a, b| a.0 == b.0 && (a.2 - b.2).abs() <= 1e-9 * b.2);
    let mut first_err = None;
    for &(_, _, lv) in cands.iter().take(12) {
        let Some(parts) = common_parts(curves, rotor, lv) else {
            continue;
        };
        let Some(origins) = common_origins(curves, rotor, &parts, lv, settings.a_scale) else {
            continue;
        };
        let attempt =
            PaiLayout::with_origins(curves[0], rotor, lv, &origins, settings).and_then(|l| {
                for c in curves {
                    l.sample(c)?;
                }
                Ok(l)
            });
        match attempt {
            Ok(l) => return Ok(l),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    if explicit.is_none() {
        // No common level: origins at different heights.
        match layout_at_heights(curves, rotor, r0, settings) {
            Ok(l) => return Ok(l),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| {
        fail(format!(
            "no level r0 between {:e} and {:e} m is crossed equally often by all {} curves",
            levels[0],
            levels[levels.len() - 1],
            curves.len()
        ))
    }))
}

/// Every node (ω, r) of a curve along its path.
fn all_nodes(curve: &Curve, rotor: Rotor) -> Vec<(f64, f64)> {
    split_parts(curve, rotor, f64::INFINITY)
        .iter()
        .flat_map(|p| part_nodes(curve, rotor, p))
        .collect()
}

/// Relative margins tried by [`layout_at_heights`] (the same for every
/// origin of one attempt).
const HEIGHT_MARGINS: [f64; 6] = [0.5, 0.3, 0.7, 0.15, 0.85, 0.05];

/// The automatic layout with origins at different heights (beyond the
/// paper; [`PaiLayout::with_origin_points`]), for a box whose curves cross
/// no common level equally often: e.g. the highest dip floor between the
/// two rub peaks (samples whose rub bands merge) lies above the lowest
/// second peak (samples that barely rub there). The deterministic curve
/// `curves[0]` at its automatic level ([`auto_r0`]) gives the sectors; per
/// inner sector, over the speed window from the middle of the previous
/// sector to the middle of the next, every curve's hump peak (or dip
/// floor) is found, and the origin's height is set between the lowest
/// peak over all curves and the highest floor of the neighbouring dips (a
/// dip: between the highest floor and the neighbouring humps' lowest
/// peak), or, where those overlap (no common level), below the lowest peak
/// (above the highest floor) by a relative margin; the end origins take
/// their neighbour's height. The origin speeds start at the speed of that
/// limiting peak (floor) and are then chosen, as for a common level, per
/// sector over 10–90 % of the gap every curve leaves between its
/// crossings of the polyline through the origins, with the largest
/// transversality margin over all curves (twice: the crossings move with
/// the origins). The margins of [`HEIGHT_MARGINS`] are tried in order
/// until the layout samples every curve.
fn layout_at_heights(
    curves: &[&Curve],
    rotor: Rotor,
    r0: f64,
    settings: &PaiSettings,
) -> Result<PaiLayout, HostError> {
    let fail = |message: String| HostError::PaiSectors {
        rotor: super::curve_name(rotor),
        message,
    };
    let nom = curves[0];
    let level = auto_r0(nom, rotor, r0);
    let parts = split_parts(nom, rotor, level);
    let n = parts.len();
    if n < 3 {
        return Err(fail(format!(
            "the deterministic curve crosses its level {level:e} m fewer than twice"
        )));
    }
    let (from, to) = nom.range();
    // Crossings of the deterministic curve, with the sweep's ends.
    let mut c = vec![from];
    c.extend(parts.iter().skip(1).map(|p| p.subs[0].first().0));
    c.push(to);
    let nodes: Vec<Vec<(f64, f64)>> = curves.iter().map(|cv| all_nodes(cv, rotor)).collect();
    // Per inner part: (limiting extreme over all curves, its speed).
    let mut ext = vec![(f64::NAN, f64::NAN); n];
    for k in 1..n - 1 {
        let (wa, wb) = (0.5 * (c[k - 1] + c[k]), 0.5 * (c[k + 1] + c[k + 2]));
        let above = parts[k].above;
        let mut lim = if above {
            (f64::INFINITY, 0.0)
        } else {
            (f64::NEG_INFINITY, 0.0)
        };
        for v in &nodes {
            let inside = v.iter().filter(|p| p.0 >= wa && p.0 <= wb);
            let e = if above {
                inside.fold((f64::NEG_INFINITY, 0.0), |m, p| {
                    if p.1 > m.0 {
                        (p.1, p.0)
                    } else {
                        m
                    }
                })
            } else {
                inside.fold(
                    (f64::INFINITY, 0.0),
                    |m, p| if p.1 < m.0 { (p.1, p.0) } else { m },
                )
            };
            if !e.0.is_finite() {
                return Err(fail(format!(
                    "a curve has no point between {wa:.1} and {wb:.1} rad/s"
                )));
            }
            if (above && e.0 < lim.0) || (!above && e.0 > lim.0) {
                lim = e;
            }
        }
        ext[k] = lim;
    }
    let mut first_err = None;
    for &f in &HEIGHT_MARGINS {
        let mut pts: Vec<(f64, f64)> = vec![(from, 0.0); n];
        for k in 1..n - 1 {
            let (e, w) = ext[k];
            let nb: Vec<f64> = [k - 1, k + 1]
                .into_iter()
                .filter(|&i| i >= 1 && i < n - 1)
                .map(|i| ext[i].0)
                .collect();
            let h = if parts[k].above {
                // Below the lowest peak, above the neighbouring floors.
                let lower = nb.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lower.is_finite() && lower < e {
                    lower + (1.0 - f) * (e - lower)
                } else {
                    e * (1.0 - 0.5 * f)
                }
            } else {
                let upper = nb.iter().copied().fold(f64::INFINITY, f64::min);
                if upper.is_finite() && upper > e {
                    e + f * (upper - e)
                } else {
                    e * (1.0 + 0.5 * f)
                }
            };
            pts[k] = (w, h);
        }
        pts[0] = (from, pts[1].1);
        pts[n - 1] = (to, pts[n - 2].1);
        if pts.windows(2).any(|w| w[1].0 <= w[0].0) {
            continue;
        }
        for _ in 0..2 {
            let Some(next) = origins_at_heights(curves, rotor, &pts, settings.a_scale) else {
                break;
            };
            pts = next;
        }
        let attempt = PaiLayout::with_origin_points(nom, rotor, &pts, settings).and_then(|l| {
            for cv in curves {
                l.sample(cv)?;
            }
            Ok(l)
        });
        match attempt {
            Ok(l) => return Ok(l),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| {
        fail("no origins at different heights give every curve the same sectors".into())
    }))
}

/// The origin speeds for origins at heights `pts` (ω, r0_k), as
/// [`common_origins`] over the crossings of the polyline through `pts`;
/// `None` if the curves do not share the sectors or the gaps do not
/// overlap.
fn origins_at_heights(
    curves: &[&Curve],
    rotor: Rotor,
    pts: &[(f64, f64)],
    a_scale: f64,
) -> Option<Vec<(f64, f64)>> {
    let bd = Boundary::through(pts.to_vec());
    let parts: Vec<Vec<PartGeom>> = curves
        .iter()
        .map(|c| split_parts_by(c, rotor, &bd))
        .collect();
    let n = pts.len();
    let same = parts.iter().all(|p| {
        p.len() == n
            && p.iter()
                .zip(&parts[0])
                .all(|(a, b)| a.above == b.above && !a.subs.is_empty())
    });
    if !same {
        return None;
    }
    let mut out = pts.to_vec();
    for k in 1..n - 1 {
        let (mut a, mut b) = (f64::NEG_INFINITY, f64::INFINITY);
        for ps in &parts {
            let p = &ps[k];
            a = a.max(p.subs[0].first().0);
            b = b.min(p.subs[p.subs.len() - 1].last().0);
        }
        // Keep clear of the neighbouring origins.
        a = a.max(out[k - 1].0);
        b = b.min(pts[k + 1].0);
        if b <= a || !(a.is_finite() && b.is_finite()) {
            return None;
        }
        let nodes: Vec<Vec<(f64, f64)>> = curves
            .iter()
            .zip(&parts)
            .map(|(c, ps)| part_nodes(c, rotor, &ps[k]))
            .collect();
        let above = parts[0][k].above;
        let h = pts[k].1;
        let mut best = (f64::NEG_INFINITY, 0.5 * (a + b));
        for i in 2..=18 {
            let w0 = a + (b - a) * i as f64 / 20.0;
            let m = nodes
                .iter()
                .map(|v| margin_with(v, w0, h, a_scale, above, above, polar_sloped))
                .fold(f64::INFINITY, f64::min);
            if m > best.0 {
                best = (m, w0);
            }
        }
        out[k].0 = best.1;
    }
    Some(out)
}

/// The midpoint of the highest dip floor and the lowest hump peak of the
/// inner parts over all curves, if the floor lies below the peak.
fn midpoint_level(curves: &[&Curve], rotor: Rotor, parts: &[Vec<PartGeom>]) -> Option<f64> {
    let mut peak_min = f64::INFINITY;
    let mut floor_max = f64::NEG_INFINITY;
    for (c, ps) in curves.iter().zip(parts) {
        for p in ps.iter().filter(|p| !p.at_start && !p.at_end) {
            let rs = part_values(c, rotor, p);
            if p.above {
                peak_min = peak_min.min(rs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            } else {
                floor_max = floor_max.max(rs.iter().copied().fold(f64::INFINITY, f64::min));
            }
        }
    }
    (peak_min.is_finite() && floor_max.is_finite() && peak_min > floor_max)
        .then_some(0.5 * (peak_min + floor_max))
}

impl PaiLayout {
    /// The layout for `rotor` from the deterministic `curve`: origins from
    /// `settings.origins` (paper, auto or explicit), r0 = δ unless set.
    pub fn new(
        curve: &Curve,
        rotor: Rotor,
        delta: f64,
        settings: &PaiSettings,
    ) -> Result<Self, HostError> {
        settings.validate()?;
        let r0 = match rotor {
            Rotor::Hp => settings.r0_h,
            Rotor::Lp => settings.r0_l,
        }
        .unwrap_or(delta);
        let origins = match &settings.origins {
            OriginChoice::Paper => PAPER_ORIGINS.to_vec(),
            OriginChoice::Speeds(v) => v.clone(),
            OriginChoice::Auto => return auto_layout(curve, rotor, r0, settings),
        };
        let layout = Self::with_origins(curve, rotor, r0, &origins, settings)?;
        // The deterministic curve itself must be single-valued.
        layout.sample(curve)?;
        Ok(layout)
    }
}
