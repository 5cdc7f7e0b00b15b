//! The layout of one rotor's curve: polar origins and the angle samples
//! shared by every parameter sample (Eq. 29), the forward and back
//! transforms (Eq. 28, 31) and the sampling of ρ(α(j)) (Eq. 30).

use std::f64::consts::PI;

use dualrub_core::envelope::{Rotor, SectorParams};

use super::curve::{interior, Curve};
use super::parts::{crossing_list, polar, polar_sloped, split_parts_by, Boundary, PartGeom, Sub};
use super::spline::CubicSpline;
use super::{curve_name, curve_name_serde, root_in, PaiSettings};
use crate::error::HostError;

/// One part of a [`PaiLayout`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PartLayout {
    /// Origin speed ω0 [rad/s].
    pub omega0: f64,
    /// First angle α_start \[rad\].
    pub alpha_start: f64,
    /// Angle α_end \[rad\] (not itself a sample).
    pub alpha_end: f64,
    /// Number of angle samples N_k.
    pub samples: usize,
    /// Index of the part's first sample in the concatenated sample vector.
    pub offset: usize,
    /// The part lies above r0.
    pub above: bool,
    /// Origin ordinate r0 \[m\] of this part (the layout's
    /// [`PaiLayout::r0`] unless the origins lie at different heights,
    /// [`PaiLayout::with_origin_points`]).
    pub r0: f64,
}

/// The polar origins and angle samples of one rotor's curve, fixed by the
/// deterministic curve and shared by every parameter sample.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PaiLayout {
    /// Which curve (serialised as its [`curve_name`]).
    #[serde(with = "curve_name_serde")]
    pub rotor: Rotor,
    /// Amplification [rad/s per metre].
    pub a_scale: f64,
    /// Origin ordinate r0 \[m\]: of all origins of this curve, or, when
    /// they lie at different heights ([`PaiLayout::with_origin_points`],
    /// each part's [`PartLayout::r0`]), of the first.
    pub r0: f64,
    /// The parts, in path order.
    pub parts: Vec<PartLayout>,
}

impl PaiLayout {
    /// The layout with explicit origin speeds (not checked against the
    /// curve's single-valuedness: [`PaiLayout::sample`] does that).
    pub fn with_origins(
        curve: &Curve,
        rotor: Rotor,
        r0: f64,
        origins: &[f64],
        settings: &PaiSettings,
    ) -> Result<Self, HostError> {
        let pts: Vec<(f64, f64)> = origins.iter().map(|&w| (w, r0)).collect();
        Self::with_origin_points(curve, rotor, &pts, settings)
    }

    /// The layout with explicit origins (ω0_k, r0_k), possibly at different
    /// heights (beyond the paper, whose origins share r0 = δ): the sectors
    /// are then delimited by the crossings of the polyline through the
    /// origins (a crossing between two origins lies on the straight line
    /// through both and has the direction of the other one as its angle
    /// from either), so that a box whose samples cross no common level
    /// equally often still has common sectors (e.g. one whose rub bands
    /// merge for some samples while others barely reach the second peak).
    /// Not checked against the curve's single-valuedness, as
    /// [`PaiLayout::with_origins`].
    pub fn with_origin_points(
        curve: &Curve,
        rotor: Rotor,
        origins_at: &[(f64, f64)],
        settings: &PaiSettings,
    ) -> Result<Self, HostError> {
        settings.validate()?;
        let origins: Vec<f64> = origins_at.iter().map(|p| p.0).collect();
        let origins = origins.as_slice();
        let r0 = origins_at.first().map_or(f64::NAN, |p| p.1);
        let sectors = |message: String| HostError::PaiSectors {
            rotor: curve_name(rotor),
            message,
        };
        if origins.len() < 2
            || origins.windows(2).any(|w| w[1] <= w[0])
            || origins.iter().any(|w| !w.is_finite())
            || origins_at.iter().any(|p| !(p.1.is_finite() && p.1 > 0.0))
        {
            return Err(sectors(format!(
                "origin speeds must be at least two finite, increasing values, got {origins:?}"
            )));
        }
        let (from, to) = curve.range();
        let tol = 1e-9 * to.abs().max(1.0);
        if (origins[0] - from).abs() > tol || (origins[origins.len() - 1] - to).abs() > tol {
            return Err(sectors(format!(
                "the first origin must be at the sweep start ({from} rad/s) and the last at its end ({to} rad/s), got {origins:?}"
            )));
        }
        let parts = split_parts_by(curve, rotor, &Boundary::through(origins_at.to_vec()));
        if parts.len() != origins.len() {
            return Err(sectors(format!(
                "the curve crosses r0 = {r0:e} m {} times ({} parts) but {} origins were given (one per part){}",
                parts.len() - 1,
                parts.len(),
                origins.len(),
                crossing_list(&parts)
            )));
        }
        let mut out = Vec::with_capacity(parts.len());
        let mut offset = 0;
        let flat = origins_at.iter().all(|p| p.1 == r0);
        for (k, (p, &w0)) in parts.iter().zip(origins).enumerate() {
            let rk = origins_at[k].1;
            let origin = SectorParams {
                omega0: w0,
                r0: rk,
                a_scale: settings.a_scale,
            };
            // A crossing seen from this origin: on the boundary piece to
            // the neighbouring origin `nb`, at that origin's direction.
            let end_angle = |pt: (f64, f64), crossing: bool, nb: Option<&(f64, f64)>| {
                if crossing && !flat {
                    match nb {
                        Some(&(wn, rn)) if (pt.0 - w0) * (wn - w0) > 0.0 => {
                            polar_sloped(&origin, wn, rn, p.above).0
                        }
                        _ => f64::NAN,
                    }
                } else if crossing {
                    if pt.0 > w0 {
                        0.0
                    } else if p.above {
                        PI
                    } else {
                        -PI
                    }
                } else if flat {
                    polar(&origin, pt.0, pt.1, p.above).0
                } else {
                    polar_sloped(&origin, pt.0, pt.1, p.above).0
                }
            };
            let first = p.subs.first().map(Sub::first);
            let last = p.subs.last().map(Sub::last);
            let (Some(first), Some(last)) = (first, last) else {
                return Err(sectors(format!("sector {k} is empty")));
            };
            let a_s = end_angle(first, !p.at_start, k.checked_sub(1).map(|i| &origins_at[i]));
            let a_e = end_angle(last, !p.at_end, origins_at.get(k + 1));
            let span = (a_e - a_s).abs();
            if span.is_nan() || span <= 1e-9 {
                return Err(sectors(format!(
                    "sector {k} (origin omega0 = {w0} rad/s) spans no angle: place the origin between the sector's ends ({:.3} and {:.3} rad/s)",
                    first.0, last.0
                )));
            }
            let n = ((span / settings.step) - 1e-9).ceil().max(1.0) as usize;
            out.push(PartLayout {
                omega0: w0,
                alpha_start: a_s,
                alpha_end: a_e,
                samples: n,
                offset,
                above: p.above,
                r0: rk,
            });
            offset += n;
        }
        Ok(PaiLayout {
            rotor,
            a_scale: settings.a_scale,
            r0,
            parts: out,
        })
    }

    /// Total number of angle samples.
    pub fn len(&self) -> usize {
        self.parts.last().map(|p| p.offset + p.samples).unwrap_or(0)
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (part index, α) of sample `j`.
    pub fn angle(&self, j: usize) -> (usize, f64) {
        let k = self
            .parts
            .partition_point(|p| p.offset + p.samples <= j)
            .min(self.parts.len() - 1);
        let p = &self.parts[k];
        let i = (j - p.offset) as f64;
        (
            k,
            p.alpha_start + i * (p.alpha_end - p.alpha_start) / p.samples as f64,
        )
    }

    /// Every sample's (part, α).
    pub fn angles(&self) -> Vec<(usize, f64)> {
        (0..self.len()).map(|j| self.angle(j)).collect()
    }

    /// Back-transform (Eq. 31 with the origin shift): (ω, r) of radius `rho`
    /// at sample `j`.
    pub fn to_cartesian(&self, j: usize, rho: f64) -> (f64, f64) {
        let (k, a) = self.angle(j);
        self.origin(k).to_plane(a, rho)
    }

    /// The polar origin (ω0, r0, A) of part `k`.
    pub fn origin(&self, k: usize) -> SectorParams {
        SectorParams {
            omega0: self.parts[k].omega0,
            r0: self.parts[k].r0,
            a_scale: self.a_scale,
        }
    }

    /// All origins share one ordinate (the paper's layouts).
    pub fn is_level(&self) -> bool {
        self.parts.iter().all(|p| p.r0 == self.r0)
    }

    /// The ordinate r = b(ω) of the line that delimits the sectors at
    /// speed ω: r0 for a level layout, else the polyline through the
    /// origins (constant beyond the first and last).
    pub fn boundary_at(&self, omega: f64) -> f64 {
        self.boundary().at(omega)
    }

    pub(crate) fn boundary(&self) -> Boundary {
        Boundary::through(self.parts.iter().map(|p| (p.omega0, p.r0)).collect())
    }

    /// Forward transform of a point (ω, r) seen from part `k`'s origin:
    /// (α, ρ) (Eq. 28; four-quadrant angle on the part's side of r0).
    pub fn to_polar(&self, k: usize, omega: f64, r: f64) -> (f64, f64) {
        if self.is_level() {
            polar(&self.origin(k), omega, r, self.parts[k].above)
        } else {
            polar_sloped(&self.origin(k), omega, r, self.parts[k].above)
        }
    }

    /// The polar radii ρ(α(j)) of `curve` at every angle sample.
    ///
    /// Errors: a different number of crossings of r0 than the layout, a
    /// sector on the other side of r0, a sector whose angle does not advance
    /// strictly along the path (not single-valued), or one that does not
    /// reach its end angles.
    pub fn sample(&self, curve: &Curve) -> Result<Vec<f64>, HostError> {
        let mut out = vec![0.0; self.len()];
        self.sample_into(curve, &mut out)?;
        Ok(out)
    }

    /// [`PaiLayout::sample`] into a buffer of length [`PaiLayout::len`].
    pub fn sample_into(&self, curve: &Curve, out: &mut [f64]) -> Result<(), HostError> {
        let rotor = self.rotor;
        let sectors = |message: String| HostError::PaiSectors {
            rotor: curve_name(rotor),
            message,
        };
        let parts = split_parts_by(curve, rotor, &self.boundary());
        if parts.len() != self.parts.len() {
            return Err(sectors(format!(
                "the curve crosses r0 = {:e} m {} times ({} sectors), the origins expect {} crossings ({} sectors){}",
                self.r0,
                parts.len() - 1,
                parts.len(),
                self.parts.len() - 1,
                self.parts.len(),
                crossing_list(&parts)
            )));
        }
        for (k, (geom, lay)) in parts.iter().zip(&self.parts).enumerate() {
            if geom.above != lay.above {
                return Err(sectors(format!(
                    "sector {k} (origin omega0 = {} rad/s) lies {} r0 = {:e} m, the deterministic one {}",
                    lay.omega0,
                    if geom.above { "above" } else { "below" },
                    self.r0,
                    if lay.above { "above" } else { "below" }
                )));
            }
            self.sample_part(
                k,
                geom,
                curve,
                &mut out[lay.offset..lay.offset + lay.samples],
            )?;
        }
        Ok(())
    }

    fn sample_part(
        &self,
        k: usize,
        geom: &PartGeom,
        curve: &Curve,
        out: &mut [f64],
    ) -> Result<(), HostError> {
        let lay = &self.parts[k];
        let (w0, r0) = (lay.omega0, lay.r0);
        let (a_s, a_e) = (lay.alpha_start, lay.alpha_end);
        let t_of = |w: f64, r: f64| (self.to_polar(k, w, r).0 - a_s) / (a_e - a_s);
        let origin = self.origin(k);
        let rho_of = |w: f64, r: f64| origin.to_polar(w, r).1;
        let turn_back = |w: f64, r: f64| HostError::NotSingleValued {
            rotor: curve_name(self.rotor),
            sector: k,
            omega0: w0,
            r0,
            omega1: w,
            r,
        };
        let lin = &curve.linear;
        // Per sub: node t's (strictly increasing), and what evaluates it.
        enum Eval {
            Spline(CubicSpline),
            Linear(Vec<(f64, f64)>), // (ω, t) knots incl. ends
        }
        let mut subs: Vec<(f64, f64, Eval)> = Vec::with_capacity(geom.subs.len());
        let mut prev_t = f64::NEG_INFINITY;
        let mut first = true;
        for s in &geom.subs {
            match s {
                Sub::Contact { pts } => {
                    let mut ts = Vec::with_capacity(pts.len());
                    let mut rs = Vec::with_capacity(pts.len());
                    for (i, &(w, r)) in pts.iter().enumerate() {
                        let t = t_of(w, r);
                        if i == 0 && !first && (t - prev_t).abs() <= 1e-12 {
                            // shared end point with the previous sub
                        } else if t.is_nan() || t <= prev_t {
                            return Err(turn_back(w, r));
                        }
                        prev_t = t;
                        ts.push(t);
                        rs.push(rho_of(w, r));
                    }
                    let t0 = ts[0];
                    let t1 = ts[ts.len() - 1];
                    let sp = CubicSpline::new(ts, rs).map_err(|_| turn_back(pts[0].0, pts[0].1))?;
                    subs.push((t0, t1, Eval::Spline(sp)));
                }
                Sub::Linear { a: pa, b: pb } => {
                    let mut knots = vec![(pa.0, t_of(pa.0, pa.1))];
                    for &w in lin.knots() {
                        if interior(w, pa.0, pb.0) {
                            knots.push((w, t_of(w, lin.eval(self.rotor, w))));
                        }
                    }
                    knots.push((pb.0, t_of(pb.0, pb.1)));
                    for (i, &(w, t)) in knots.iter().enumerate() {
                        if i == 0 && (first || (t - prev_t).abs() <= 1e-12) {
                            // part start or shared end point
                        } else if t.is_nan() || t <= prev_t {
                            return Err(turn_back(w, lin.eval(self.rotor, w)));
                        }
                        prev_t = t;
                    }
                    subs.push((knots[0].1, knots[knots.len() - 1].1, Eval::Linear(knots)));
                }
            }
            first = false;
        }
        let (t_first, t_last) = match (subs.first(), subs.last()) {
            (Some(f), Some(l)) => (f.0, l.1),
            _ => return Err(turn_back(w0, r0)),
        };
        if t_first.abs() > 1e-9 || (t_last - 1.0).abs() > 1e-9 {
            let (w, r) = if t_first.abs() > 1e-9 {
                geom.subs[0].first()
            } else {
                geom.subs[geom.subs.len() - 1].last()
            };
            return Err(HostError::PaiSectors {
                rotor: curve_name(self.rotor),
                message: format!(
                    "sector {k} (origin omega0 = {w0} rad/s, r0 = {r0:e} m) does not span its angles [{a_s:.4}, {a_e:.4}] rad: it ends at omega1 = {w:.3} rad/s, r = {r:e} m (is the origin between the sector's ends?)"
                ),
            });
        }
        let n = out.len();
        let mut s = 0;
        for (j, o) in out.iter_mut().enumerate() {
            let t = j as f64 / n as f64;
            while s + 1 < subs.len() && t > subs[s].1 {
                s += 1;
            }
            *o = match &subs[s].2 {
                Eval::Spline(sp) => sp.eval(t),
                Eval::Linear(knots) => {
                    let i = knots
                        .partition_point(|kn| kn.1 <= t)
                        .clamp(1, knots.len() - 1)
                        - 1;
                    let (p, q) = (knots[i], knots[i + 1]);
                    let g = |w: f64| t_of(w, lin.eval(self.rotor, w)) - t;
                    let w = root_in(g, p.0, q.0, p.1 - t, q.1 - t, 1e-13 * q.0.abs().max(1.0));
                    rho_of(w, lin.eval(self.rotor, w))
                }
            };
        }
        Ok(())
    }

    /// The Cartesian curve of radii `rho` (one per sample).
    pub fn curve_points(&self, rho: &[f64]) -> Vec<(f64, f64)> {
        rho.iter()
            .enumerate()
            .map(|(j, &p)| self.to_cartesian(j, p))
            .collect()
    }
}
