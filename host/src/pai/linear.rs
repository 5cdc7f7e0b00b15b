//! The linear (contact-free) response r_lin(ω) of both rotors, and the
//! exit grazing points of a contact segment on it.

use dualrub_core::envelope::Rotor;
use dualrub_core::{RotorModel, Workspace64};

use super::spline::CubicSpline;
use super::{curve_index, root_in};
use crate::error::HostError;

/// The linear response r_lin(ω) of both rotors: not-a-knot splines in ω
/// through contact-free solutions.
#[derive(Debug, Clone)]
pub struct LinearResponse {
    /// r_h spline, then r_l spline.
    pub(crate) splines: [CubicSpline; 2],
}

impl LinearResponse {
    /// From contact-free points `(ω, r_h, r_l)` (any order; duplicates in ω
    /// are dropped).
    pub fn from_points(mut pts: Vec<(f64, f64, f64)>) -> Result<Self, HostError> {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|b, a| (b.0 - a.0).abs() <= 1e-12 * (1.0 + a.0.abs()));
        let w: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let h: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let l: Vec<f64> = pts.iter().map(|p| p.2).collect();
        let mk = |y: Vec<f64>| {
            CubicSpline::new(w.clone(), y).map_err(|e| HostError::Pai {
                message: format!("linear response: {e}"),
            })
        };
        Ok(LinearResponse {
            splines: [mk(h)?, mk(l)?],
        })
    }

    /// Evaluates the exact linear response of `model` at every speed of
    /// `omegas` (the grid shared by samples whose uncertain parameters leave
    /// the linear system unchanged). The clearance is lifted to 1 m for
    /// this (the linear solution's r_l recovery would otherwise include the
    /// rub force of the linear iterate wherever its r_h exceeds δ).
    pub fn compute(model: &RotorModel, omegas: &[f64]) -> Result<Self, HostError> {
        let mut free = *model.params();
        free.delta = 1.0;
        let model = &RotorModel::new(free).map_err(HostError::InvalidParams)?;
        let mut ws = Box::new(Workspace64::new());
        let mut pts = Vec::with_capacity(omegas.len());
        for &w in omegas {
            let (rh, rl) = linear_point(model, &mut ws, w)?;
            pts.push((w, rh, rl));
        }
        Self::from_points(pts)
    }

    /// r_lin(ω) of one rotor.
    pub fn eval(&self, rotor: Rotor, omega: f64) -> f64 {
        self.splines[curve_index(rotor)].eval(omega)
    }

    /// The knots (ω, r_h, r_l) the response was built from (sorted,
    /// without duplicates): [`LinearResponse::from_points`] of them gives
    /// this response again, exactly.
    pub fn points(&self) -> Vec<(f64, f64, f64)> {
        let w = self.knots();
        let (h, l) = (self.splines[0].values(), self.splines[1].values());
        (0..w.len()).map(|i| (w[i], h[i], l[i])).collect()
    }

    /// The spline knots (speeds) [rad/s].
    pub fn knots(&self) -> &[f64] {
        self.splines[0].knots()
    }
}

/// The linear solution's amplitudes (r_h, r_l) at `omega`.
pub(crate) fn linear_point(
    model: &RotorModel,
    ws: &mut Workspace64,
    omega: f64,
) -> Result<(f64, f64), HostError> {
    ws.prepare_with(model, omega, false)
        .map_err(|error| HostError::Solve {
            omega1: omega,
            error,
        })?;
    ws.set_linear_guess();
    let (pl, ph) = ws.amplitudes(dualrub_core::amplitude::DEFAULT_GRID);
    Ok((ph.radius, pl.radius))
}

/// Exit grazing point on the model: root of r_h,lin(ω) − δ between the
/// speeds of the last contact point and the first free one.
pub(crate) fn exit_on_model(
    model: &RotorModel,
    ws: &mut Workspace64,
    delta: f64,
    wa: f64,
    wb: f64,
) -> Result<Option<(f64, f64, f64)>, HostError> {
    let (lo, hi) = (wa.min(wb), wa.max(wb));
    if hi - lo <= 1e-12 * hi.max(1.0) {
        return Ok(None);
    }
    let (h_lo, _) = linear_point(model, ws, lo)?;
    let (h_hi, _) = linear_point(model, ws, hi)?;
    let (f_lo, f_hi) = (h_lo - delta, h_hi - delta);
    if f_lo * f_hi > 0.0 {
        return Ok(None);
    }
    let mut err = None;
    let w = root_in(
        |w| match linear_point(model, ws, w) {
            Ok((h, _)) => h - delta,
            Err(e) => {
                err.get_or_insert(e);
                0.0
            }
        },
        lo,
        hi,
        f_lo,
        f_hi,
        1e-10 * hi,
    );
    if let Some(e) = err {
        return Err(e);
    }
    let (h, l) = linear_point(model, ws, w)?;
    Ok(Some((w, h, l)))
}

/// Exit grazing point on a shared linear response.
pub(crate) fn exit_on_spline(
    lin: &LinearResponse,
    delta: f64,
    wa: f64,
    wb: f64,
) -> Option<(f64, f64, f64)> {
    let (lo, hi) = (wa.min(wb), wa.max(wb));
    let f = |w: f64| lin.eval(Rotor::Hp, w) - delta;
    let (f_lo, f_hi) = (f(lo), f(hi));
    if hi - lo <= 1e-12 * hi.max(1.0) || f_lo * f_hi > 0.0 {
        return None;
    }
    let w = root_in(f, lo, hi, f_lo, f_hi, 1e-12 * hi);
    Some((w, lin.eval(Rotor::Hp, w), lin.eval(Rotor::Lp, w)))
}
