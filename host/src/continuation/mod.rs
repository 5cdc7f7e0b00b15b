//! Pseudo-arc-length continuation of the rubbing response over the LP speed
//! ω1 (paper Eq. 24/25), on the condensed core system.
//!
//! Where the whole torus stays inside the clearance (r_h < δ) the steady
//! state is exactly the linear one, so the sweep *marches* there: one
//! receptance evaluation and one amplitude scan per speed, no Newton. When
//! the linear response reaches the clearance, the grazing speed is located
//! by the Illinois root solver ([`dualrub_core::root::illinois`]) on
//! r_h,lin(ω) − δ and the branch is continued in (u, ω1) by a tangent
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

//!
//! The module follows the seams of the method: `settings` (validated
//! options, [`SweepSettings`]), `engine` (workspace, bordered corrector,
//! tangents), the linear march (this file: [`sweep`] drives the legs),
//! `grazing` (contact entry and band edges, [`rub_bands`]), `arc_length`
//! (one leg of the continuation) and `folds` (fold detection and
//! location).

mod arc_length;
mod engine;
mod folds;
mod grazing;
mod settings;

pub use grazing::rub_bands;
pub use settings::{FoldScan, SettingError, SweepSettings};

use std::time::Instant;

use dualrub_core::layout::Nh5;
use dualrub_core::{Error as CoreError, RotorModel};

use engine::Engine;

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
    /// LP amplitude \[m\].
    pub r_l: f64,
    /// HP amplitude \[m\].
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
    /// The condensed coefficients (x_h, y_h) \[m\], `cond_index` layout.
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
    /// LP amplitude \[m\].
    pub r_l: f64,
    /// HP amplitude \[m\].
    pub r_h: f64,
    /// Arc length of the fold (scaled units).
    pub arc_length: f64,
    /// Which way the path turns.
    pub kind: FoldKind,
    /// |dω1/ds| at the located fold.
    pub residual_slope: f64,
    /// `true` when dω1/ds changes sign by a jump rather than through zero
    /// (a corner of the path). The core's rub force is C¹ at contact onset
    /// ([`dualrub_core::rub`]), so the residual and its path are C¹ and no
    /// fold measured is a corner; the flag stays as a guard: a corner would
    /// be located to the bracket width (≤ 1e-12 in scaled arc length), with
    /// `residual_slope` the smaller one-sided |dω1/ds|.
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
    /// Largest r_h inside the band \[m\].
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
    /// Wall time \[s\].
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

/// a · b of two path vectors (states, tangents) of equal length.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    nalgebra::DVectorView::from_slice(a, a.len())
        .dot(&nalgebra::DVectorView::from_slice(b, b.len()))
}

/// A failed solve that ends the path.
fn fail(omega1: f64, error: CoreError) -> Termination {
    Termination::NewtonFailure { omega1, error }
}

/// The state of a sweep: the engine, the path so far and the counters.
struct Sweep<'m, 'o> {
    model: &'m RotorModel,
    settings: &'m SweepSettings,
    observer: &'o mut dyn Observer,
    eng: Engine<'m>,
    /// Points in path order.
    points: Vec<BranchPoint>,
    /// Located folds in path order.
    folds: Vec<Fold>,
    /// Indices of the points that are located grazing points (band edges).
    edges: Vec<usize>,
    stats: SweepStats,
    /// Arc length of the last point (scaled units).
    arc: f64,
    /// Current arc-length step (carried from one leg to the next).
    ds: f64,
}

impl<'m, 'o> Sweep<'m, 'o> {
    fn new(
        model: &'m RotorModel,
        settings: &'m SweepSettings,
        observer: &'o mut dyn Observer,
    ) -> Self {
        Sweep {
            model,
            settings,
            observer,
            eng: Engine::new(model, settings),
            points: Vec::new(),
            folds: Vec::new(),
            edges: Vec::new(),
            stats: SweepStats::default(),
            arc: 0.0,
            ds: settings.initial_step,
        }
    }

    /// Appends a point and tells the observer.
    fn push(&mut self, p: BranchPoint) {
        self.observer.on_point(&p, self.settings);
        self.points.push(p);
    }

    /// One point of the linear march at `omega` (out of contact, linear
    /// solution `u`, amplitudes r_l, r_h < δ). Adapts the march step `step`
    /// to the change of r_h; `Some` when the sweep ends here.
    fn march_point(
        &mut self,
        omega: f64,
        (u, r_l, r_h): (Vec<f64>, f64, f64),
        step: &mut f64,
    ) -> Option<Termination> {
        let settings = self.settings;
        if let Some(p) = self.points.last() {
            self.arc += ((omega - p.omega1) / settings.omega_scale).abs();
        }
        let p = BranchPoint {
            omega1: omega,
            omega2: omega * self.model.lambda(),
            r_l,
            r_h,
            arc_length: self.arc,
            newton_iterations: 0,
            in_contact: false,
            contact_points: 0,
            d_omega_ds: 1.0,
            u,
        };
        let rel = self
            .points
            .last()
            .map(|q| (p.r_h - q.r_h).abs() / p.r_h.max(q.r_h))
            .unwrap_or(0.0);
        self.push(p);
        self.stats.linear_points += 1;
        if self.points.len() >= settings.max_points {
            return Some(Termination::MaxPoints);
        }
        if omega >= settings.to {
            return Some(Termination::EndReached);
        }
        if rel > 0.05 {
            *step = (*step * 0.5).max(0.05);
        } else if rel < 0.015 {
            *step = (*step * 1.5).min(settings.linear_step);
        }
        None
    }

    /// The branch: counters, timing and rub bands of the finished path.
    fn finish(mut self, start: Instant, termination: Termination) -> Branch {
        self.stats.elapsed_s = start.elapsed().as_secs_f64();
        self.stats.factorisations += self.eng.factorisations;
        let rub_bands = rub_bands(&self.points, &self.edges, &self.folds);
        Branch {
            points: self.points,
            folds: self.folds,
            rub_bands,
            termination,
            stats: self.stats,
        }
    }
}

/// Sweeps the steady-state response of `model` over `settings.from ..= to`.
///
/// Errors in the inputs are caught by [`SweepSettings::new`] and
/// [`RotorModel::new`]; failures along the way end the path with a
/// [`Termination`] other than `EndReached` (the points so far are kept).
///
/// The path alternates between legs: the linear march while r_h < δ
/// (`march_point`), the contact entry (`enter_contact`: the grazing speed,
/// or a Newton solve when the sweep starts in contact) and an arc-length
/// leg (`arc_length_leg`), which hands back to the march just after the
/// speed where the path leaves contact moving forward.
pub fn sweep(model: &RotorModel, settings: &SweepSettings, observer: &mut dyn Observer) -> Branch {
    let start = Instant::now();
    let mut sw = Sweep::new(model, settings, observer);
    let mut omega = settings.from;
    let mut step = settings.linear_step;
    let termination = loop {
        // ---- Linear march -------------------------------------------------
        let (u, r_l, r_h) = match sw.eng.linear(omega, LINEAR_GRID) {
            Ok(v) => v,
            Err(e) => break fail(omega, e),
        };
        if r_h < sw.eng.delta {
            if let Some(t) = sw.march_point(omega, (u, r_l, r_h), &mut step) {
                break t;
            }
            omega = (omega + step).min(settings.to);
            continue;
        }
        // ---- Contact: grazing speed, then arc-length continuation ----------
        let (u0, w0) = match sw.enter_contact(omega, r_h) {
            Ok(v) => v,
            Err(t) => break t,
        };
        match sw.arc_length_leg(&u0, w0) {
            Ok(w_leave) => {
                // Back to the linear march just after this speed.
                step = settings.linear_step.min(1.0);
                omega = (w_leave + step).min(settings.to);
            }
            Err(t) => break t,
        }
    };
    sw.finish(start, termination)
}
