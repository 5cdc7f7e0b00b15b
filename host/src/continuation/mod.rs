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
//! factorisation for free. Folds are sign changes of dω1/ds (of the exact
//! tangent at every accepted point), located by the Illinois root solver
//! ([`dualrub_core::root::illinois`]) on τ_ω along the segment; rub bands are
//! the path intervals with r_h > δ, and their edges are grazing points
//! located by the same root solver on r_h − δ (on the linear response when
//! entering from the march, along the path otherwise) and inserted into the
//! path. The march resumes when the path leaves contact with dω1/ds > 0.

mod settings;

pub use settings::{SettingError, SweepSettings};

use std::time::Instant;

use dualrub_core::layout::Nh5;
use dualrub_core::lu;
use dualrub_core::newton::NewtonSystem;
use dualrub_core::root::{illinois, RootTolerance};
use dualrub_core::{Error as CoreError, RotorModel, Workspace64};

/// Condensed unknowns for Nh = 5.
const NQ: usize = <Nh5 as dualrub_core::Dims>::NQ;
/// Bordered system size.
const NB: usize = NQ + 1;
/// Amplitude grid of the linear march: a linear response has only the
/// frequencies 0, ω1, ω2, so a 16² scan finds the right basin and the
/// Newton refinement the maximum (tested against a zoomed scan).
const LINEAR_GRID: usize = 16;
/// A segment with |dω1/ds| below this at an end is searched for folds
/// piece by piece between contact events (see `segment_samples`).
const NEAR_FOLD: f64 = 0.1;
/// AFT grid of `Workspace64` (N × N points).
const AFT_N: usize = 32;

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
    /// |dω1/ds| at the located fold.
    pub residual_slope: f64,
    /// `true` when dω1/ds changes sign by a jump rather than through zero:
    /// the discrete AFT system is piecewise smooth (its Jacobian jumps where
    /// a grid point enters contact) and the fold sits on such a corner. The
    /// fold is then located to the bracket width (≤ 1e-12 in scaled arc
    /// length) and `residual_slope` is the smaller one-sided |dω1/ds|.
    pub corner: bool,
    /// dω1/ds just before the fold (path order).
    pub slope_before: f64,
    /// dω1/ds just after the fold (path order).
    pub slope_after: f64,
}

/// A rub band: consecutive path points with r_h > δ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RubBand {
    /// ω1 where the path enters contact [rad/s]: the grazing speed (torus
    /// maximum of r_h = δ) when `enter_grazing`, else the first path point
    /// (the sweep started in contact).
    pub omega_enter: f64,
    /// ω1 where the path leaves contact [rad/s]: the grazing speed when
    /// `exit_grazing`, else the last path point (the sweep ended in contact).
    pub omega_exit: f64,
    /// Smallest ω1 of the band [rad/s]: over its points, its edges and its
    /// located folds (a fold where the band ends in one).
    pub omega_min: f64,
    /// Largest ω1 of the band [rad/s] (as `omega_min`).
    pub omega_max: f64,
    /// `omega_enter` is a located grazing speed.
    pub enter_grazing: bool,
    /// `omega_exit` is a located grazing speed.
    pub exit_grazing: bool,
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
    /// (cos θ, sin θ), θ = k1 τ1 + k2 τ2, per AFT grid point and harmonic
    /// (built on first use by `grid_gaps`).
    trig: Vec<(f64, f64)>,
    /// Largest jump of dω/ds seen across one contact event (starts at
    /// 0.01, only grows): bounds how far dω/ds can move over m events.
    event_jump: f64,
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
            trig: Vec::new(),
            event_jump: 0.01,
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

    /// Gaps r − δ of the HP rotor at the AFT grid points (τ1, τ2) =
    /// 2π (n1, n2)/N of the scaled state `y` (positive: in contact).
    fn grid_gaps(&mut self, y: &[f64]) -> Vec<f64> {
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

    /// The path point at arc distance `s` from `y0` along the segment with
    /// tangent `t0`: predictor y0 + s t0, corrected on the hyperplane ⟂ t0,
    /// with the exact tangent there oriented along `t0`.
    fn on_segment(
        &mut self,
        y0: &[f64],
        t0: &[f64],
        s: f64,
        settings: &SweepSettings,
    ) -> Option<Corrected> {
        let yp: Vec<f64> = y0.iter().zip(t0).map(|(a, t)| a + s * t).collect();
        let mut c = self.correct(&yp, t0, settings, true)?;
        if c.tangent.iter().zip(t0).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            c.tangent.iter_mut().for_each(|v| *v = -*v);
        }
        Some(c)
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
    // Indices of the points that are located grazing points (band edges).
    let mut edges: Vec<usize> = Vec::new();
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
                // Grazing speed: root of r_h,lin(ω) − δ (Illinois), keeping
                // the last point strictly inside the clearance; the bracket
                // closes to 1e-13 ω.
                let mut best = (p.u.clone(), p.omega1, p.r_l, p.r_h);
                let tol = RootTolerance {
                    x: 1e-13 * omega.max(1.0),
                    f: 1e-15 * delta,
                    max_evaluations: 100,
                };
                let root = illinois(
                    |w| {
                        let (u, rl, rh) = eng.linear(w, LINEAR_GRID).map_err(|e| (w, e))?;
                        if rh < delta && w > best.1 {
                            best = (u, w, rl, rh);
                        }
                        Ok(rh - delta)
                    },
                    p.omega1,
                    omega,
                    p.r_h - delta,
                    r_h - delta,
                    tol,
                );
                if let Err((w, e)) = root {
                    break 'outer fail(w, e);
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
                edges.push(points.len() - 1);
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
            // The exact tangent at the new point (the corrector's may come
            // from chord factors), so that every sign change of dω/ds
            // between two points is seen.
            {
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
            let samples = segment_samples(&mut eng, (&y, &tau), (&c.y, &t_new), h, settings);
            for w in samples.windows(2) {
                if w[0].t[NQ] * w[1].t[NQ] < 0.0 {
                    let f =
                        locate_fold(&mut eng, (&y, &tau), &w[0], &w[1], arc - h, settings, grid);
                    if let Some(f) = f {
                        observer.on_fold(&f);
                        folds.push(f);
                    }
                }
            }
            // Contact changes between the previous point and this one: the
            // grazing point on the segment is a band edge (unless the
            // previous point already is one).
            let prev = points.last().map(|q| q.in_contact);
            let prev_is_edge = edges.last() == Some(&(points.len().wrapping_sub(1)));
            if prev.is_some_and(|q| q != p.in_contact) && !prev_is_edge {
                let r0 = points.last().map_or(f64::NAN, |q| q.r_h);
                if let Some(q) =
                    locate_edge(&mut eng, &y, &tau, [r0, p.r_h], h, arc - h, settings, grid)
                {
                    observer.on_point(&q, settings);
                    points.push(q);
                    edges.push(points.len() - 1);
                    stats.continuation_points += 1;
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
    let rub_bands = rub_bands(&points, &edges, &folds);
    Branch {
        points,
        folds,
        rub_bands,
        termination,
        stats,
    }
}

/// A path point on a segment: arc distance `s` from the segment start,
/// scaled state `y`, exact unit tangent `t`.
struct Sample {
    s: f64,
    y: Vec<f64>,
    t: Vec<f64>,
}

/// Exact tangents at sample points of the segment from `y0` (tangent `t0`,
/// arc length `h`, ending at `y1`, `t1`): the ends, plus — when the segment
/// is near a fold (|dω/ds| < [`NEAR_FOLD`] at an end) — points that
/// separate every contact event. The discrete AFT system is smooth between
/// events (an AFT grid point crossing r = δ), and dω/ds can change sign at
/// an event by a jump, so the segment is split recursively (at the middle
/// of the events predicted from the grid gaps r − δ of the two ends,
/// interpolated linearly) until no interval holds events at more than one
/// place: this finds fold pairs narrower than a step.
fn segment_samples(
    eng: &mut Engine<'_>,
    (y0, t0): (&[f64], &[f64]),
    (y1, t1): (&[f64], &[f64]),
    h: f64,
    settings: &SweepSettings,
) -> Vec<Sample> {
    let mut out = vec![Sample {
        s: 0.0,
        y: y0.to_vec(),
        t: t0.to_vec(),
    }];
    let end = Sample {
        s: h,
        y: y1.to_vec(),
        t: t1.to_vec(),
    };
    if t0[NQ].abs().min(t1[NQ].abs()) >= NEAR_FOLD {
        out.push(end);
        return out;
    }
    // Depth-first over intervals; `out` stays sorted by s.
    let mut stack = vec![(end, eng.grid_gaps(y1))];
    let mut g_lo = eng.grid_gaps(y0);
    let mut budget = 4 * AFT_N * AFT_N;
    while let Some((hi, g_hi)) = stack.pop() {
        let lo_s = out.last().map_or(0.0, |p| p.s);
        let mut cuts: Vec<f64> = g_lo
            .iter()
            .zip(&g_hi)
            .filter(|(a, b)| (**a > 0.0) != (**b > 0.0))
            .map(|(a, b)| lo_s + (hi.s - lo_s) * a / (a - b))
            .collect();
        cuts.sort_by(f64::total_cmp);
        let spread = cuts.last().map_or(0.0, |l| l - cuts[0]);
        // Distinct event places m: dω/ds can move by at most ~m jumps, so an
        // interval whose ends are farther from zero cannot hide a fold.
        let m = cuts.windows(2).filter(|w| w[1] - w[0] > 1e-9 * h).count() + 1;
        let t_lo = out.last().map_or(t0[NQ], |p| p.t[NQ]);
        let near = t_lo.abs().min(hi.t[NQ].abs()) <= 2.0 * m as f64 * eng.event_jump + 1e-3;
        if !cuts.is_empty() && spread <= 1e-9 * h {
            eng.event_jump = eng.event_jump.max((hi.t[NQ] - t_lo).abs());
        }
        let split = near && budget > 0 && spread > 1e-9 * h && hi.s - lo_s > 1e-9 * h;
        if split {
            let k = cuts.len() / 2;
            let mut m = 0.5 * (cuts[k - 1] + cuts[k]);
            if !(m > lo_s && m < hi.s) {
                m = 0.5 * (lo_s + hi.s);
            }
            budget -= 1;
            if let Some(c) = eng.on_segment(y0, t0, m, settings) {
                let g_m = eng.grid_gaps(&c.y);
                stack.push((hi, g_hi));
                stack.push((
                    Sample {
                        s: m,
                        y: c.y,
                        t: c.tangent,
                    },
                    g_m,
                ));
                continue;
            }
        }
        g_lo = g_hi;
        out.push(hi);
    }
    out
}

/// Locates the fold between the samples `a` and `b` of the segment from
/// `y0` (tangent `t0`), where τ_ω changes sign: Illinois on τ_ω(s) of the
/// path point at y0 + s t0 (corrected ⟂ t0), to |τ_ω| ≤ 1e-11 or a bracket
/// of 1e-12 (a corner, see [`Fold::corner`]). Never drops a fold: if a
/// corrector fails, the best point so far is reported.
fn locate_fold(
    eng: &mut Engine<'_>,
    (y0, t0): (&[f64], &[f64]),
    a: &Sample,
    b: &Sample,
    arc0: f64,
    settings: &SweepSettings,
    grid: usize,
) -> Option<Fold> {
    let kind = if a.t[NQ] > 0.0 {
        FoldKind::TurnsBack
    } else {
        FoldKind::TurnsForward
    };
    // Best point so far (smallest |τ_ω|): (s, y, tangent).
    let mut best: (f64, Vec<f64>, Vec<f64>) = if a.t[NQ].abs() <= b.t[NQ].abs() {
        (a.s, a.y.clone(), a.t.clone())
    } else {
        (b.s, b.y.clone(), b.t.clone())
    };
    let tol = RootTolerance {
        x: 1e-12,
        f: 1e-11,
        max_evaluations: 200,
    };
    let root = illinois(
        |s| {
            let c = eng.on_segment(y0, t0, s, settings).ok_or(())?;
            let f = c.tangent[NQ];
            if f.abs() < best.2[NQ].abs() {
                best = (s, c.y, c.tangent);
            }
            Ok(f)
        },
        a.s,
        b.s,
        a.t[NQ],
        b.t[NQ],
        tol,
    );
    let (slope_before, slope_after, width, at) = match root {
        Ok(br) => {
            let (fa, fb) = if br.a <= br.b {
                (br.fa, br.fb)
            } else {
                (br.fb, br.fa)
            };
            // The fold is the end of the final bracket with the smaller
            // |τ_ω| (τ_ω need not be monotone: |τ_ω| may be smaller away
            // from a corner).
            let at = if br.fa.abs() <= br.fb.abs() {
                br.a
            } else {
                br.b
            };
            (fa, fb, (br.b - br.a).abs(), Some(at))
        }
        Err(()) => (a.t[NQ], b.t[NQ], (b.s - a.s).abs(), None),
    };
    let (mut s, mut y, mut t) = best;
    if let Some(at) = at {
        if at != s {
            if let Some(c) = eng.on_segment(y0, t0, at, settings) {
                (s, y, t) = (at, c.y, c.tangent);
            }
        }
    }
    let slope = t[NQ].abs();
    let p = eng.point(&y, &t, arc0 + s, 0, grid).ok()?;
    Some(Fold {
        omega1: p.omega1,
        r_l: p.r_l,
        r_h: p.r_h,
        arc_length: arc0 + s,
        kind,
        residual_slope: slope,
        corner: slope > 1e-8 && width <= 10.0 * tol.x,
        slope_before,
        slope_after,
    })
}

/// Locates the grazing point (r_h = δ) on the segment from `y0` (tangent
/// `t0`) of arc length `h`, where r_h − δ changes sign (`r` = r_h at both
/// ends): Illinois on r_h(s) − δ, bracket to 1e-12. Returns the path point on
/// the out-of-contact side (r_h ≤ δ), which is the exact linear response
/// there (no AFT point in contact).
fn locate_edge(
    eng: &mut Engine<'_>,
    y0: &[f64],
    t0: &[f64],
    r: [f64; 2],
    h: f64,
    arc0: f64,
    settings: &SweepSettings,
    grid: usize,
) -> Option<BranchPoint> {
    let delta = eng.delta;
    let mut outside: Option<(f64, f64, Corrected)> = None;
    let tol = RootTolerance {
        x: 1e-12,
        f: 1e-15 * delta,
        max_evaluations: 100,
    };
    let _ = illinois::<()>(
        |s| {
            let c = eng.on_segment(y0, t0, s, settings).ok_or(())?;
            let (u, omega) = eng.unscale(&c.y);
            let (_, rh, _) = eng.amplitudes(&u, omega, grid).map_err(|_| ())?;
            let f = rh - delta;
            if f <= 0.0 && outside.as_ref().is_none_or(|o| f > o.1) {
                outside = Some((s, f, c));
            }
            Ok(f)
        },
        0.0,
        h,
        r[0] - delta,
        r[1] - delta,
        tol,
    );
    let (s, _, c) = outside?;
    eng.point(&c.y, &c.tangent, arc0 + s, c.iterations, grid)
        .ok()
}

/// Rub bands of a path: maximal runs of points with r_h > δ. `edges` are
/// the indices of located grazing points (the point just before/after a run
/// that is one gives the exact entry/exit speed); `folds` inside a band count
/// for its extreme speeds.
pub fn rub_bands(points: &[BranchPoint], edges: &[usize], folds: &[Fold]) -> Vec<RubBand> {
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
        let enter = first.checked_sub(1).filter(|k| edges.contains(k));
        let exit = Some(i + 1).filter(|k| edges.contains(k));
        let (a0, a1) = (
            points[enter.unwrap_or(first)].arc_length,
            points[exit.unwrap_or(i)].arc_length,
        );
        let speeds = run
            .iter()
            .map(|p| p.omega1)
            .chain(enter.map(|k| points[k].omega1))
            .chain(exit.map(|k| points[k].omega1))
            .chain(
                folds
                    .iter()
                    .filter(|f| f.arc_length >= a0 && f.arc_length <= a1)
                    .map(|f| f.omega1),
            );
        let (lo, hi) = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), w| {
            (lo.min(w), hi.max(w))
        });
        bands.push(RubBand {
            omega_enter: points[enter.unwrap_or(first)].omega1,
            omega_exit: points[exit.unwrap_or(i)].omega1,
            omega_min: lo,
            omega_max: hi,
            enter_grazing: enter.is_some(),
            exit_grazing: exit.is_some(),
            r_h_max: run.iter().map(|p| p.r_h).fold(0.0, f64::max),
            first_point: first,
            last_point: i,
        });
        i += 1;
    }
    bands
}
