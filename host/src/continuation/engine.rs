//! The continuation engine: the core workspace and the bordered system of
//! the pseudo-arc-length corrector (scaled state ỹ = (u/δ, ω/ω_s), tangent
//! from the corrector's factors, path points from a state).

use dualrub_core::layout::Nh5;
use dualrub_core::lu;
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{Error as CoreError, RotorModel, Workspace64};

use super::{dot, BranchPoint, SweepSettings, AFT_N, NB, NQ};

/// Continuation engine: the workspace and the bordered-system buffers.
pub(super) struct Engine<'m> {
    pub(super) model: &'m RotorModel,
    pub(super) ws: Box<Workspace64>,
    pub(super) prepared: f64,
    pub(super) delta: f64,
    pub(super) omega_scale: f64,
    pub(super) g: Vec<f64>,
    pub(super) gw: Vec<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) bordered: Vec<f64>,
    pub(super) piv: Vec<usize>,
    pub(super) rhs: Vec<f64>,
    pub(super) iterations: u64,
    pub(super) factorisations: u64,
    /// (cos θ, sin θ), θ = k1 τ1 + k2 τ2, per AFT grid point and harmonic
    /// (built on first use by `grid_gaps`).
    pub(super) trig: Vec<(f64, f64)>,
    /// Largest jump of dω/ds seen across one contact event (starts at
    /// 0.01, only grows): bounds how far dω/ds can move over m events.
    pub(super) event_jump: f64,
    /// The last row of the bordered matrix whose LU factors `bordered` and
    /// `piv` hold (`None` while `bordered` holds an unfactored matrix):
    /// the chord start of [`Engine::on_segment_near`].
    factored_row: Option<Vec<f64>>,
}

/// Chord iterations on held factors before [`Engine::correct_from`]
/// factorises afresh.
const CHORD_MAX: u32 = 4;

/// A converged corrector: the scaled state and the tangent there.
pub(super) struct Corrected {
    pub(super) y: Vec<f64>,
    pub(super) tangent: Vec<f64>,
    pub(super) iterations: u32,
    pub(super) factorisations: u32,
}

/// The speed check of the corrector: a predictor may leave the valid range.
pub(super) fn check_speed(omega: f64) -> Result<(), CoreError> {
    if crate::speed::in_range(omega) {
        Ok(())
    } else {
        Err(CoreError::SpeedOutOfRange { omega1: omega })
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| {
        if x.abs() > m || x.is_nan() {
            x.abs()
        } else {
            m
        }
    })
}

fn normalise(v: &mut [f64]) {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
}

impl<'m> Engine<'m> {
    pub(super) fn new(model: &'m RotorModel, settings: &SweepSettings) -> Self {
        Engine {
            model,
            ws: Box::new(Workspace64::new()),
            prepared: f64::NAN,
            delta: model.params().delta,
            omega_scale: settings.omega_scale,
            g: vec![0.0; NQ],
            gw: vec![0.0; NQ],
            jac: vec![0.0; NQ * NQ],
            bordered: vec![0.0; NB * NB],
            piv: vec![0; NB],
            rhs: vec![0.0; NB],
            iterations: 0,
            factorisations: 0,
            trig: Vec::new(),
            event_jump: 0.01,
            factored_row: None,
        }
    }

    /// Prepares the receptance at `omega` (with speed derivatives if
    /// `derivatives`), reusing the current one when possible.
    pub(super) fn prepare(&mut self, omega: f64, derivatives: bool) -> Result<(), CoreError> {
        let have = self.ws.receptance().has_derivatives();
        if omega != self.prepared || (derivatives && !have) {
            self.prepared = f64::NAN;
            self.ws.prepare_with(self.model, omega, derivatives)?;
            self.prepared = omega;
        }
        Ok(())
    }

    /// Gaps r − δ of the HP rotor at the AFT grid points (τ1, τ2) =
    /// 2π (n1, n2)/N of the scaled state `y` (positive: in contact).
    pub(super) fn grid_gaps(&mut self, y: &[f64]) -> Vec<f64> {
        use dualrub_core::layout::{cond_index, cos_coef, sin_coef, CONST_COEF};
        let set = <Nh5 as dualrub_core::Dims>::SET;
        let nh = set.len();
        if self.trig.is_empty() {
            let step = 2.0 * std::f64::consts::PI / AFT_N as f64;
            for n1 in 0..AFT_N {
                for n2 in 0..AFT_N {
                    for hm in set {
                        let th = hm.k1 as f64 * step * n1 as f64 + hm.k2 as f64 * step * n2 as f64;
                        let (sn, cs) = th.sin_cos();
                        self.trig.push((cs, sn));
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(AFT_N * AFT_N);
        for row in self.trig.chunks_exact(nh) {
            let mut v = [y[cond_index(CONST_COEF, 0)], y[cond_index(CONST_COEF, 1)]];
            for (j, &(cs, sn)) in row.iter().enumerate().skip(1) {
                for (q, vq) in v.iter_mut().enumerate() {
                    *vq += y[cond_index(cos_coef(j), q)] * cs + y[cond_index(sin_coef(j), q)] * sn;
                }
            }
            out.push((v[0] * v[0] + v[1] * v[1]).sqrt() * self.delta - self.delta);
        }
        out
    }

    /// Scaled state ỹ = (u/δ, ω/ω_s).
    pub(super) fn scale(&self, u: &[f64], omega: f64) -> Vec<f64> {
        let mut y: Vec<f64> = u.iter().map(|v| v / self.delta).collect();
        y.push(omega / self.omega_scale);
        y
    }

    pub(super) fn unscale(&self, y: &[f64]) -> (Vec<f64>, f64) {
        (
            y[..NQ].iter().map(|v| v * self.delta).collect(),
            y[NQ] * self.omega_scale,
        )
    }

    /// The exact linear (no-contact) solution at `omega` and its amplitudes.
    pub(super) fn linear(
        &mut self,
        omega: f64,
        grid: usize,
    ) -> Result<(Vec<f64>, f64, f64), CoreError> {
        self.prepare(omega, false)?;
        self.ws.set_linear_guess();
        let (pl, ph) = self.ws.amplitudes(grid);
        Ok((self.ws.condensed().to_vec(), pl.radius, ph.radius))
    }

    /// Amplitudes and contact count at (u, ω).
    pub(super) fn amplitudes(
        &mut self,
        u: &[f64],
        omega: f64,
        grid: usize,
    ) -> Result<(f64, f64, u32), CoreError> {
        self.prepare(omega, false)?;
        self.ws.condensed_mut().copy_from_slice(u);
        // `amplitudes` evaluates the AFT at u (LP recovery): contact count.
        let (pl, ph) = self.ws.amplitudes(grid);
        let contact = self.ws.contact_points();
        Ok((pl.radius, ph.radius, contact))
    }

    /// Builds the bordered matrix at scaled ỹ with last row `row`, and the
    /// residual into `rhs` (first NQ entries, sign: +g). Returns the
    /// contact-point count.
    pub(super) fn bordered_at(&mut self, y: &[f64], row: &[f64]) -> Result<(), CoreError> {
        let (u, omega) = self.unscale(y);
        check_speed(omega)?;
        self.prepare(omega, true)?;
        self.factored_row = None;
        let mut sys = self.ws.condensed_system();
        sys.residual_jacobian(&u, &mut self.g, &mut self.jac);
        sys.omega_derivative(&u, &mut self.gw);
        let (d, ws_) = (self.delta, self.omega_scale);
        for i in 0..NQ {
            let src = &self.jac[i * NQ..(i + 1) * NQ];
            let dst = &mut self.bordered[i * NB..(i + 1) * NB];
            for (o, &v) in dst[..NQ].iter_mut().zip(src) {
                *o = v * d;
            }
            dst[NQ] = self.gw[i] * ws_;
        }
        self.bordered[NQ * NB..].copy_from_slice(row);
        Ok(())
    }

    /// LU-factorises the bordered matrix built by [`Engine::bordered_at`]
    /// (last row `row`) in place; `None` if singular.
    fn factor(&mut self, row: &[f64]) -> Option<()> {
        lu::factor(&mut self.bordered, NB, &mut self.piv).ok()?;
        self.factorisations += 1;
        self.factored_row = Some(row.to_vec());
        Some(())
    }

    /// Unit tangent at ỹ (oriented along `prev`).
    pub(super) fn tangent(&mut self, y: &[f64], prev: &[f64]) -> Result<Vec<f64>, CoreError> {
        self.bordered_at(y, prev)?;
        self.factor(prev)
            .ok_or(CoreError::SingularJacobian { iteration: 0 })?;
        let mut t = vec![0.0; NB];
        t[NQ] = 1.0;
        lu::solve(&self.bordered, NB, &self.piv, &mut t);
        normalise(&mut t);
        Ok(t)
    }

    /// Residual g(u, ω) at scaled ỹ into `self.g`.
    pub(super) fn residual_at(&mut self, y: &[f64]) -> Result<(), CoreError> {
        let (u, omega) = self.unscale(y);
        check_speed(omega)?;
        self.prepare(omega, false)?;
        self.ws.condensed_system().residual(&u, &mut self.g);
        Ok(())
    }

    /// Corrector from the predictor `yp` on the hyperplane ⟂ `tau`: Newton
    /// on the bordered system with chord iterations (the factors are reused
    /// while successive corrections shrink at least 2×). With
    /// `exact_tangent`, the tangent is computed from a fresh factorisation at
    /// the converged point (used when locating folds), otherwise from the
    /// last factorisation.
    pub(super) fn correct(
        &mut self,
        yp: &[f64],
        tau: &[f64],
        settings: &SweepSettings,
        exact_tangent: bool,
    ) -> Option<Corrected> {
        self.correct_from(yp, yp, tau, settings, exact_tangent, 0)
    }

    /// The corrector of [`Engine::correct`] on the hyperplane ⟂ `tau`
    /// through `yp`, started at `y` (on or near the path), after `done`
    /// chord iterations spent before it; the iteration cap counts from
    /// there.
    fn correct_from(
        &mut self,
        y: &[f64],
        yp: &[f64],
        tau: &[f64],
        settings: &SweepSettings,
        exact_tangent: bool,
        done: u32,
    ) -> Option<Corrected> {
        let mut y = y.to_vec();
        let mut last = f64::INFINITY;
        let mut refactor = true;
        let mut factorisations = 0u32;
        for it in 1..=settings.corrector_iterations {
            if refactor {
                self.bordered_at(&y, tau).ok()?;
                self.factor(tau)?;
                factorisations += 1;
            } else {
                self.residual_at(&y).ok()?;
            }
            self.iterations += 1;
            let mut c = 0.0;
            for i in 0..NB {
                c += tau[i] * (y[i] - yp[i]);
            }
            for i in 0..NQ {
                self.rhs[i] = -self.g[i];
            }
            self.rhs[NQ] = -c;
            lu::solve(&self.bordered, NB, &self.piv, &mut self.rhs);
            let step = inf_norm(&self.rhs);
            if !step.is_finite() || (it > 2 && step > last) {
                return None;
            }
            // Chord while the corrections contract well; refactor otherwise.
            refactor = step > 0.3 * last;
            for (yi, d) in y.iter_mut().zip(&self.rhs) {
                *yi += d;
            }
            last = step;
            if step <= settings.tolerance * (1.0 + inf_norm(&y)) {
                return self.converged(y, tau, exact_tangent, done + it as u32, factorisations);
            }
        }
        None
    }

    /// The corrector's result at the converged `y`: the tangent from a
    /// fresh factorisation there (`exact_tangent`) or from the held factors.
    fn converged(
        &mut self,
        y: Vec<f64>,
        tau: &[f64],
        exact_tangent: bool,
        iterations: u32,
        factorisations: u32,
    ) -> Option<Corrected> {
        if exact_tangent {
            self.bordered_at(&y, tau).ok()?;
            self.factor(tau)?;
        }
        let mut t = vec![0.0; NB];
        t[NQ] = 1.0;
        lu::solve(&self.bordered, NB, &self.piv, &mut t);
        normalise(&mut t);
        if !t.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(Corrected {
            y,
            tangent: t,
            iterations,
            factorisations,
        })
    }

    /// [`Engine::on_segment`] started at `start` (a point near the path
    /// point sought, e.g. interpolated between two path points of the
    /// segment that bracket it) instead of the predictor y0 + s t0, and
    /// first iterated on the factors the engine holds when they are of a
    /// bordered matrix with last row `t0` (the exact tangent's at a nearby
    /// point of this segment): chord iterations while they contract as the
    /// corrector's own do (each correction ≤ 0.3 × the previous one), up
    /// to [`CHORD_MAX`]; then fresh factorisations as in
    /// [`Engine::correct`]. The point meets the same convergence test, on
    /// the same hyperplane, and its tangent is exact (a fresh factorisation
    /// there), so it is the path point of [`Engine::on_segment`] to the
    /// corrector's tolerance.
    pub(super) fn on_segment_near(
        &mut self,
        y0: &[f64],
        t0: &[f64],
        s: f64,
        start: &[f64],
        settings: &SweepSettings,
    ) -> Option<Corrected> {
        let yp: Vec<f64> = y0.iter().zip(t0).map(|(a, t)| a + s * t).collect();
        let mut y = start.to_vec();
        let mut done = 0u32;
        let mut chord = None;
        if self.factored_row.as_deref() == Some(t0) {
            let mut last = f64::INFINITY;
            while done < CHORD_MAX {
                if self.residual_at(&y).is_err() {
                    break;
                }
                self.iterations += 1;
                done += 1;
                let c: f64 = (0..NB).map(|i| t0[i] * (y[i] - yp[i])).sum();
                for i in 0..NQ {
                    self.rhs[i] = -self.g[i];
                }
                self.rhs[NQ] = -c;
                lu::solve(&self.bordered, NB, &self.piv, &mut self.rhs);
                let step = inf_norm(&self.rhs);
                if !step.is_finite() || step > last {
                    break;
                }
                for (yi, d) in y.iter_mut().zip(&self.rhs) {
                    *yi += d;
                }
                if step <= settings.tolerance * (1.0 + inf_norm(&y)) {
                    chord = Some(y.clone());
                    break;
                }
                if step > 0.3 * last {
                    break;
                }
                last = step;
            }
        }
        let mut c = match chord {
            Some(y) => self.converged(y, t0, true, done, 0)?,
            None => self.correct_from(&y, &yp, t0, settings, true, done)?,
        };
        if dot(&c.tangent, t0) < 0.0 {
            c.tangent.iter_mut().for_each(|v| *v = -*v);
        }
        Some(c)
    }

    /// The path point at arc distance `s` from `y0` along the segment with
    /// tangent `t0`: predictor y0 + s t0, corrected on the hyperplane ⟂ t0,
    /// with the exact tangent there oriented along `t0`.
    pub(super) fn on_segment(
        &mut self,
        y0: &[f64],
        t0: &[f64],
        s: f64,
        settings: &SweepSettings,
    ) -> Option<Corrected> {
        let yp: Vec<f64> = y0.iter().zip(t0).map(|(a, t)| a + s * t).collect();
        let mut c = self.correct(&yp, t0, settings, true)?;
        if dot(&c.tangent, t0) < 0.0 {
            c.tangent.iter_mut().for_each(|v| *v = -*v);
        }
        Some(c)
    }

    pub(super) fn point(
        &mut self,
        y: &[f64],
        tangent: &[f64],
        arc: f64,
        iterations: u32,
        grid: usize,
    ) -> Result<BranchPoint, CoreError> {
        let (u, omega) = self.unscale(y);
        let (r_l, r_h, contact_points) = self.amplitudes(&u, omega, grid)?;
        Ok(BranchPoint {
            omega1: omega,
            omega2: omega * self.model.lambda(),
            r_l,
            r_h,
            arc_length: arc,
            newton_iterations: iterations,
            in_contact: r_h > self.delta,
            contact_points,
            d_omega_ds: tangent[NQ],
            u,
        })
    }
}
