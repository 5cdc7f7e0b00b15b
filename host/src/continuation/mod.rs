//! Pseudo-arc-length continuation of the rubbing response over the LP speed
//! ω1 (paper Eq. 24/25), on the condensed core system.
//!
//! Where the whole torus stays inside the clearance (r_h < δ) the steady
//! state is exactly the linear one, so the sweep *marches* there: one
//! receptance evaluation and one amplitude scan per speed, no Newton. When
//! the linear response reaches the clearance, the grazing speed is located
//! by bisection and the branch is continued in (u, ω1) by a tangent
//! predictor and a corrector on the bordered system
//!
//! ```text
//! [ J_u δ     g_ω ω_s ] [Δũ]     [ g(u, ω)          ]
//! [ τ_uᵀ      τ_ω     ] [Δω̃] = − [ τᵀ (ỹ − ỹ_pred)   ]
//! ```
//!
//! in scaled variables ũ = u/δ, ω̃ = ω/ω_s (so steps are balanced between
//! amplitude and speed); the bordered matrix stays regular at folds. The
//! tangent at each accepted point comes from the last corrector
//! factorisation for free. Folds are sign changes of dω1/ds, located by a
//! secant iteration on τ_ω; rub bands are the path intervals with r_h > δ.
//! The march resumes when the path leaves contact with dω1/ds > 0.

mod settings;

pub use settings::{SettingError, SweepSettings};

use std::time::Instant;

use dualrub_core::layout::Nh5;
use dualrub_core::lu;
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{Error as CoreError, RotorModel, Workspace64};

/// Condensed unknowns for Nh = 5.
const NQ: usize = <Nh5 as dualrub_core::Dims>::NQ;
/// Bordered system size.
const NB: usize = NQ + 1;
/// Amplitude grid of the linear march: a linear response has only the
/// frequencies 0, ω1, ω2, so a 16² scan finds the right basin and the
/// Newton refinement the maximum (tested against a zoomed scan).
const LINEAR_GRID: usize = 16;

/// One point of the response path.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// LP speed ω1 [rad/s].
    pub omega1: f64,
    /// HP speed ω2 = λ ω1 [rad/s].
    pub omega2: f64,
    /// LP amplitude [m].
    pub r_l: f64,
    /// HP amplitude [m].
    pub r_h: f64,
    /// Arc length from the start of the path (scaled units).
    pub arc_length: f64,
    /// Newton (corrector) iterations spent on this point (0 for a point of
    /// the linear march).
    pub newton_iterations: u32,
    /// r_h > δ: the rotor rubs somewhere on the torus.
    pub in_contact: bool,
    /// AFT grid points in contact at the solution.
    pub contact_points: u32,
    /// dω1/ds of the unit tangent (scaled), sign tells the path direction.
    pub d_omega_ds: f64,
    /// The condensed coefficients (x_h, y_h) [m], `cond_index` layout.
    pub u: Vec<f64>,
}

/// Direction of a fold (turning point in ω1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoldKind {
    /// The path turns back towards lower speeds (a local maximum of ω1).
    TurnsBack,
    /// The path turns forward again (a local minimum of ω1).
    TurnsForward,
}

/// A located fold.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fold {
    /// LP speed at the fold [rad/s].
    pub omega1: f64,
    /// LP amplitude [m].
    pub r_l: f64,
    /// HP amplitude [m].
    pub r_h: f64,
    /// Arc length of the fold (scaled units).
    pub arc_length: f64,
    /// Which way the path turns.
    pub kind: FoldKind,
    /// |dω1/ds| left after the secant iteration.
    pub residual_slope: f64,
}

/// A rub band: consecutive path points with r_h > δ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RubBand {
    /// ω1 where the path enters contact [rad/s].
    pub omega_enter: f64,
    /// ω1 where the path leaves contact [rad/s].
    pub omega_exit: f64,
    /// Smallest ω1 inside the band [rad/s].
    pub omega_min: f64,
    /// Largest ω1 inside the band [rad/s].
    pub omega_max: f64,
    /// Largest r_h inside the band [m].
    pub r_h_max: f64,
    /// Index of the first point in contact.
    pub first_point: usize,
    /// Index of the last point in contact.
    pub last_point: usize,
}

/// Why the sweep stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// The end speed was reached.
    EndReached,
    /// The arc-length step fell below the minimum.
    StepTooSmall {
        /// Speed of the last accepted point [rad/s].
        omega1: f64,
        /// The step that failed.
        step: f64,
    },
    /// The point cap was reached.
    MaxPoints,
    /// A solve that cannot be retried with a smaller step failed.
    NewtonFailure {
        /// Speed of the failure [rad/s].
        omega1: f64,
        /// The core error.
        error: CoreError,
    },
}

impl Termination {
    /// `true` for [`Termination::EndReached`].
    pub fn is_success(&self) -> bool {
        matches!(self, Termination::EndReached)
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Termination::EndReached => write!(f, "end speed reached"),
            Termination::StepTooSmall { omega1, step } => write!(
                f,
                "arc-length step {step:e} below the minimum at omega1 = {omega1} rad/s"
            ),
            Termination::MaxPoints => write!(f, "point cap reached"),
            Termination::NewtonFailure { omega1, error } => {
                write!(f, "solve failed at omega1 = {omega1} rad/s: {error}")
            }
        }
    }
}

/// Counters of a sweep.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SweepStats {
    /// Points of the linear march.
    pub linear_points: usize,
    /// Points of the arc-length continuation.
    pub continuation_points: usize,
    /// Corrector/Newton iterations (residual evaluations) in total.
    pub newton_iterations: u64,
    /// Jacobian factorisations in total.
    pub factorisations: u64,
    /// Rejected arc-length steps.
    pub rejected_steps: u64,
    /// Wall time [s].
    pub elapsed_s: f64,
}

/// The result of a sweep: the path in order, folds, rub bands, why it stopped.
#[derive(Debug, Clone)]
pub struct Branch {
    /// Points in path order (multi-valued parts stay in order).
    pub points: Vec<BranchPoint>,
    /// Folds in path order.
    pub folds: Vec<Fold>,
    /// Rub bands in path order.
    pub rub_bands: Vec<RubBand>,
    /// Why the sweep stopped.
    pub termination: Termination,
    /// Counters and timing.
    pub stats: SweepStats,
}

/// Receives progress of a sweep (progress bars, CSV writers, plots…).
/// Algorithms never print; they call an observer.
pub trait Observer {
    /// A point was accepted.
    fn on_point(&mut self, _point: &BranchPoint, _settings: &SweepSettings) {}
    /// A fold was located.
    fn on_fold(&mut self, _fold: &Fold) {}
}

/// The observer that does nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;
impl Observer for Silent {}

/// Continuation engine: the workspace and the bordered-system buffers.
struct Engine<'m> {
    model: &'m RotorModel,
    ws: Box<Workspace64>,
    prepared: f64,
    delta: f64,
    omega_scale: f64,
    g: Vec<f64>,
    gw: Vec<f64>,
    jac: Vec<f64>,
    bordered: Vec<f64>,
    piv: Vec<usize>,
    rhs: Vec<f64>,
    iterations: u64,
    factorisations: u64,
}

/// A converged corrector: the scaled state and the tangent there.
struct Corrected {
    y: Vec<f64>,
    tangent: Vec<f64>,
    iterations: u32,
    factorisations: u32,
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
    fn new(model: &'m RotorModel, settings: &SweepSettings) -> Self {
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
        }
    }

    /// Prepares the receptance at `omega` (with speed derivatives if
    /// `derivatives`), reusing the current one when possible.
    fn prepare(&mut self, omega: f64, derivatives: bool) -> Result<(), CoreError> {
        let have = self.ws.receptance().has_derivatives();
        if omega != self.prepared || (derivatives && !have) {
            self.prepared = f64::NAN;
            self.ws.prepare_with(self.model, omega, derivatives)?;
            self.prepared = omega;
        }
        Ok(())
    }

    /// Scaled state ỹ = (u/δ, ω/ω_s).
    fn scale(&self, u: &[f64], omega: f64) -> Vec<f64> {
        let mut y: Vec<f64> = u.iter().map(|v| v / self.delta).collect();
        y.push(omega / self.omega_scale);
        y
    }

    fn unscale(&self, y: &[f64]) -> (Vec<f64>, f64) {
        (
            y[..NQ].iter().map(|v| v * self.delta).collect(),
            y[NQ] * self.omega_scale,
        )
    }

    /// The exact linear (no-contact) solution at `omega` and its amplitudes.
    fn linear(&mut self, omega: f64, grid: usize) -> Result<(Vec<f64>, f64, f64), CoreError> {
        self.prepare(omega, false)?;
        self.ws.set_linear_guess();
        let (pl, ph) = self.ws.amplitudes(grid);
        Ok((self.ws.condensed().to_vec(), pl.radius, ph.radius))
    }

    /// Amplitudes and contact count at (u, ω).
    fn amplitudes(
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
    fn bordered_at(&mut self, y: &[f64], row: &[f64]) -> Result<(), CoreError> {
        let (u, omega) = self.unscale(y);
        if !(omega.is_finite() && (0.0..=dualrub_core::OMEGA_MAX).contains(&omega)) {
            return Err(CoreError::SpeedOutOfRange { omega1: omega });
        }
        self.prepare(omega, true)?;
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

    /// Unit tangent at ỹ (oriented along `prev`).
    fn tangent(&mut self, y: &[f64], prev: &[f64]) -> Result<Vec<f64>, CoreError> {
        self.bordered_at(y, prev)?;
        lu::factor(&mut self.bordered, NB, &mut self.piv)
            .map_err(|_| CoreError::SingularJacobian { iteration: 0 })?;
        self.factorisations += 1;
        let mut t = vec![0.0; NB];
        t[NQ] = 1.0;
        lu::solve(&self.bordered, NB, &self.piv, &mut t);
        normalise(&mut t);
        Ok(t)
    }

    /// Residual g(u, ω) at scaled ỹ into `self.g`.
    fn residual_at(&mut self, y: &[f64]) -> Result<(), CoreError> {
        let (u, omega) = self.unscale(y);
        if !(omega.is_finite() && (0.0..=dualrub_core::OMEGA_MAX).contains(&omega)) {
            return Err(CoreError::SpeedOutOfRange { omega1: omega });
        }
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
    fn correct(
        &mut self,
        yp: &[f64],
        tau: &[f64],
        settings: &SweepSettings,
        exact_tangent: bool,
    ) -> Option<Corrected> {
        let mut y = yp.to_vec();
        let mut last = f64::INFINITY;
        let mut refactor = true;
        let mut factorisations = 0u32;
        for it in 1..=settings.corrector_iterations {
            if refactor {
                self.bordered_at(&y, tau).ok()?;
                lu::factor(&mut self.bordered, NB, &mut self.piv).ok()?;
                self.factorisations += 1;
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
                if exact_tangent {
                    self.bordered_at(&y, tau).ok()?;
                    lu::factor(&mut self.bordered, NB, &mut self.piv).ok()?;
                    self.factorisations += 1;
                }
                let mut t = vec![0.0; NB];
                t[NQ] = 1.0;
                lu::solve(&self.bordered, NB, &self.piv, &mut t);
                normalise(&mut t);
                if !t.iter().all(|v| v.is_finite()) {
                    return None;
                }
                return Some(Corrected {
                    y,
                    tangent: t,
                    iterations: it as u32,
                    factorisations,
                });
            }
        }
        None
    }

    fn point(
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

/// Sweeps the steady-state response of `model` over `settings.from ..= to`.
///
/// Errors in the inputs are caught by [`SweepSettings::new`] and
/// [`RotorModel::new`]; failures along the way end the path with a
/// [`Termination`] other than `EndReached` (the points so far are kept).
pub fn sweep(model: &RotorModel, settings: &SweepSettings, observer: &mut dyn Observer) -> Branch {
    let start = Instant::now();
    let mut eng = Engine::new(model, settings);
    let delta = eng.delta;
    let grid = settings.amplitude_grid;
    let mut points: Vec<BranchPoint> = Vec::new();
    let mut folds = Vec::new();
    let mut stats = SweepStats::default();
    let mut arc = 0.0;
    let mut omega = settings.from;
    let mut step = settings.linear_step;
    let mut ds = settings.initial_step;
    let fail = |omega1: f64, error: CoreError| Termination::NewtonFailure { omega1, error };

    let termination = 'outer: loop {
        // ---- Linear march -------------------------------------------------
        let (u, r_l, r_h) = match eng.linear(omega, LINEAR_GRID) {
            Ok(v) => v,
            Err(e) => break fail(omega, e),
        };
        let arc_start: Option<(Vec<f64>, f64)>;
        if r_h < delta {
            if let Some(p) = points.last() {
                arc += ((omega - p.omega1) / settings.omega_scale).abs();
            }
            let p = BranchPoint {
                omega1: omega,
                omega2: omega * model.lambda(),
                r_l,
                r_h,
                arc_length: arc,
                newton_iterations: 0,
                in_contact: false,
                contact_points: 0,
                d_omega_ds: 1.0,
                u,
            };
            let rel = points
                .last()
                .map(|q| (p.r_h - q.r_h).abs() / p.r_h.max(q.r_h))
                .unwrap_or(0.0);
            observer.on_point(&p, settings);
            points.push(p);
            stats.linear_points += 1;
            if points.len() >= settings.max_points {
                break Termination::MaxPoints;
            }
            if omega >= settings.to {
                break Termination::EndReached;
            }
            if rel > 0.05 {
                step = (step * 0.5).max(0.05);
            } else if rel < 0.015 {
                step = (step * 1.5).min(settings.linear_step);
            }
            omega = (omega + step).min(settings.to);
            continue;
        }
        // Contact at `omega`: locate the grazing speed after the last linear
        // point, or (first point already rubbing) solve there directly.
        match points.last() {
            Some(p) if !p.in_contact => {
                // Grazing speed: root of r_h,lin(ω) − δ by Illinois regula
                // falsi (superlinear), keeping the last point strictly inside
                // the clearance; stops at |r_h − δ| ≤ 1e-13 δ.
                let (mut lo, mut hi) = (p.omega1, omega);
                let (mut flo, mut fhi) = (p.r_h - delta, r_h - delta);
                let mut best = (p.u.clone(), p.omega1, p.r_l, p.r_h);
                let mut side = 0i8;
                for _ in 0..60 {
                    if hi - lo <= 1e-13 * hi.max(1.0) || -flo <= 1e-13 * delta {
                        break;
                    }
                    let mut mid = lo - flo * (hi - lo) / (fhi - flo);
                    if !(mid > lo && mid < hi) {
                        mid = 0.5 * (lo + hi);
                    }
                    match eng.linear(mid, LINEAR_GRID) {
                        Ok((u, rl, rh)) if rh < delta => {
                            lo = mid;
                            flo = rh - delta;
                            best = (u, mid, rl, rh);
                            if side == -1 {
                                fhi *= 0.5;
                            }
                            side = -1;
                        }
                        Ok((_, _, rh)) => {
                            hi = mid;
                            fhi = rh - delta;
                            if side == 1 {
                                flo *= 0.5;
                            }
                            side = 1;
                        }
                        Err(e) => break 'outer fail(mid, e),
                    }
                }
                let (u, w, rl, rh) = best;
                if w > p.omega1 {
                    arc += (w - p.omega1) / settings.omega_scale;
                    let q = BranchPoint {
                        omega1: w,
                        omega2: w * model.lambda(),
                        r_l: rl,
                        r_h: rh,
                        arc_length: arc,
                        newton_iterations: 0,
                        in_contact: false,
                        contact_points: 0,
                        d_omega_ds: 1.0,
                        u: u.clone(),
                    };
                    observer.on_point(&q, settings);
                    points.push(q);
                    stats.linear_points += 1;
                }
                arc_start = Some((u, w));
            }
            _ => {
                // Rubbing at the very first speed: Newton from the linear guess.
                let opts = dualrub_core::NewtonOptions::default_for::<f64>();
                match dualrub_core::solve(
                    model,
                    &mut eng.ws,
                    omega,
                    dualrub_core::Guess::Linear,
                    &opts,
                ) {
                    Ok(sol) => {
                        eng.prepared = omega;
                        stats.newton_iterations += sol.newton.iterations as u64;
                        let p = BranchPoint {
                            omega1: omega,
                            omega2: sol.omega2,
                            r_l: sol.r_l,
                            r_h: sol.r_h,
                            arc_length: arc,
                            newton_iterations: sol.newton.iterations as u32,
                            in_contact: sol.r_h > delta,
                            contact_points: sol.contact_points,
                            d_omega_ds: 1.0,
                            u: eng.ws.condensed().to_vec(),
                        };
                        arc_start = Some((p.u.clone(), omega));
                        observer.on_point(&p, settings);
                        points.push(p);
                    }
                    Err(e) => break fail(omega, e),
                }
            }
        }
        // ---- Arc-length continuation ----------------------------------------
        let Some((u0, w0)) = arc_start else {
            break Termination::EndReached;
        };
        let mut y = eng.scale(&u0, w0);
        let mut e_omega = vec![0.0; NB];
        e_omega[NQ] = 1.0;
        let mut tau = match eng.tangent(&y, &e_omega) {
            Ok(t) => t,
            Err(e) => break fail(w0, e),
        };
        if tau[NQ] < 0.0 {
            tau.iter_mut().for_each(|v| *v = -*v);
        }
        loop {
            // Predictor, clipped so that a forward path lands on `to`.
            let mut h = ds;
            let w_now = y[NQ] * settings.omega_scale;
            let reach_end =
                tau[NQ] > 0.0 && w_now + h * tau[NQ] * settings.omega_scale >= settings.to;
            if reach_end {
                h = ((settings.to - w_now) / (tau[NQ] * settings.omega_scale)).max(0.0);
            }
            let yp: Vec<f64> = y.iter().zip(&tau).map(|(a, t)| a + h * t).collect();
            let corrected = if reach_end {
                // Fix ω = to exactly: the constraint row is e_ω.
                let mut yp2 = yp.clone();
                yp2[NQ] = settings.to / settings.omega_scale;
                eng.correct(&yp2, &e_omega, settings, false)
            } else {
                eng.correct(&yp, &tau, settings, false)
            };
            let Some(c) = corrected else {
                stats.rejected_steps += 1;
                ds *= 0.5;
                if ds < settings.min_step {
                    break 'outer Termination::StepTooSmall {
                        omega1: w_now,
                        step: ds,
                    };
                }
                continue;
            };
            // Reject large turns of the tangent (would skip structure).
            let mut t_new = c.tangent.clone();
            let dot: f64 = t_new.iter().zip(&tau).map(|(a, b)| a * b).sum();
            if dot < 0.0 {
                t_new.iter_mut().for_each(|v| *v = -*v);
            }
            // Near a fold (small or sign-changing dω/ds) use the exact
            // tangent at the new point, so fold detection is reliable.
            if t_new[NQ] * tau[NQ] < 0.0 || t_new[NQ].abs() < 0.1 {
                match eng.tangent(&c.y, &tau) {
                    Ok(mut t) => {
                        if t.iter().zip(&tau).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
                            t.iter_mut().for_each(|v| *v = -*v);
                        }
                        t_new = t;
                    }
                    Err(e) => break 'outer fail(c.y[NQ] * settings.omega_scale, e),
                }
            }
            let dot: f64 = t_new.iter().zip(&tau).map(|(a, b)| a * b).sum();
            let turn = dot.abs().min(1.0).acos();
            if turn > settings.max_turn && !reach_end && ds > settings.min_step * 4.0 {
                stats.rejected_steps += 1;
                ds *= 0.5;
                continue;
            }
            // The tangent sign follows the path (last row of the bordered
            // system is τ, so τᵀ t_new > 0 orients it).
            arc += h;
            stats.newton_iterations += c.iterations as u64;
            let p = match eng.point(&c.y, &t_new, arc, c.iterations, grid) {
                Ok(p) => p,
                Err(e) => break 'outer fail(c.y[NQ] * settings.omega_scale, e),
            };
            // Fold between the previous point and this one?
            if tau[NQ] * t_new[NQ] < 0.0 {
                if let Some(f) = locate_fold(&mut eng, &y, &tau, h, &t_new, arc - h, settings, grid)
                {
                    observer.on_fold(&f);
                    folds.push(f);
                }
            }
            observer.on_point(&p, settings);
            let leaves = !p.in_contact && p.contact_points == 0 && t_new[NQ] > 0.0;
            let w_new = p.omega1;
            points.push(p);
            stats.continuation_points += 1;
            if points.len() >= settings.max_points {
                break 'outer Termination::MaxPoints;
            }
            if reach_end || w_new >= settings.to {
                break 'outer Termination::EndReached;
            }
            y = c.y;
            tau = t_new;
            // Easy corrections (one factorisation, few chord steps) grow the
            // step; hard ones shrink it.
            ds = if c.factorisations == 1 && c.iterations <= 5 {
                (ds * 1.5).min(settings.max_step)
            } else if c.factorisations >= 3 || c.iterations >= 9 {
                (ds * 0.6).max(settings.min_step)
            } else {
                ds
            };
            if leaves {
                // Back to the linear march just after this speed.
                step = settings.linear_step.min(1.0);
                omega = (w_new + step).min(settings.to);
                break;
            }
        }
    };
    stats.elapsed_s = start.elapsed().as_secs_f64();
    stats.factorisations += eng.factorisations;
    let rub_bands = rub_bands(&points);
    Branch {
        points,
        folds,
        rub_bands,
        termination,
        stats,
    }
}

/// Secant iteration on τ_ω between the point `y0` (tangent `t0`) and the
/// next one at arc distance `h` (tangent `t1`).
#[allow(clippy::too_many_arguments)]
fn locate_fold(
    eng: &mut Engine<'_>,
    y0: &[f64],
    t0: &[f64],
    h: f64,
    t1: &[f64],
    arc0: f64,
    settings: &SweepSettings,
    grid: usize,
) -> Option<Fold> {
    let kind = if t0[NQ] > 0.0 {
        FoldKind::TurnsBack
    } else {
        FoldKind::TurnsForward
    };
    // Exact tangents at both ends (the path tangents may come from chord
    // factors), then regula falsi with the Illinois modification.
    let mut ta = eng.tangent(y0, t0).ok()?;
    if ta.iter().zip(t0).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        ta.iter_mut().for_each(|v| *v = -*v);
    }
    let y1: Vec<f64> = {
        let yp: Vec<f64> = y0.iter().zip(t0).map(|(a, t)| a + h * t).collect();
        eng.correct(&yp, t0, settings, true)?.y
    };
    let mut tb = eng.tangent(&y1, t1).ok()?;
    if tb.iter().zip(t1).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        tb.iter_mut().for_each(|v| *v = -*v);
    }
    let (mut sa, mut fa) = (0.0, ta[NQ]);
    let (mut sb, mut fb) = (h, tb[NQ]);
    if fa * fb > 0.0 {
        return None; // no sign change once the tangents are exact
    }
    let mut best: Option<(Vec<f64>, Vec<f64>, f64)> = None;
    let mut side = 0i8;
    // The discrete AFT system is only piecewise smooth (grid points enter
    // contact), so |dω/ds| may not vanish exactly at a kink: stop after 10
    // iterations or when the bracket is 1e-6 of the step.
    for _ in 0..10 {
        let s = if (fb - fa).abs() > 0.0 {
            sa - fa * (sb - sa) / (fb - fa)
        } else {
            0.5 * (sa + sb)
        };
        let yp: Vec<f64> = y0.iter().zip(t0).map(|(a, t)| a + s * t).collect();
        let c = eng.correct(&yp, t0, settings, true)?;
        let mut t = c.tangent;
        if t.iter().zip(t0).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            t.iter_mut().for_each(|v| *v = -*v);
        }
        let f = t[NQ];
        let done = f.abs() < 1e-9 || (sb - sa).abs() < 1e-6 * h;
        best = Some((c.y, t, s));
        if done {
            break;
        }
        if (f > 0.0) == (fa > 0.0) {
            sa = s;
            fa = f;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            sb = s;
            fb = f;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    let (y, t, s) = best?;
    let p = eng.point(&y, &t, arc0 + s, 0, grid).ok()?;
    Some(Fold {
        omega1: p.omega1,
        r_l: p.r_l,
        r_h: p.r_h,
        arc_length: arc0 + s,
        kind,
        residual_slope: t[NQ].abs(),
    })
}

/// Rub bands of a path: maximal runs of points with r_h > δ.
pub fn rub_bands(points: &[BranchPoint]) -> Vec<RubBand> {
    let mut bands = Vec::new();
    let mut i = 0;
    while i < points.len() {
        if !points[i].in_contact {
            i += 1;
            continue;
        }
        let first = i;
        while i + 1 < points.len() && points[i + 1].in_contact {
            i += 1;
        }
        let run = &points[first..=i];
        bands.push(RubBand {
            omega_enter: run[0].omega1,
            omega_exit: run[run.len() - 1].omega1,
            omega_min: run.iter().map(|p| p.omega1).fold(f64::INFINITY, f64::min),
            omega_max: run
                .iter()
                .map(|p| p.omega1)
                .fold(f64::NEG_INFINITY, f64::max),
            r_h_max: run.iter().map(|p| p.r_h).fold(0.0, f64::max),
            first_point: first,
            last_point: i,
        });
        i += 1;
    }
    bands
}
