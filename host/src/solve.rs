//! One steady state on the host: a solve at one LP speed from the linear
//! guess ([`solve_linear`], with [`newton_options`]) and its JSON record
//! ([`SolveRecord`]), as `dualrub solve --json` prints it and the Python
//! package returns it.

use dualrub_core::{solve, Error, Guess, NewtonOptions, RotorModel, Route, Solution, Workspace64};
use serde::{Deserialize, Serialize};

/// The JSON record of one solve (`--json`). The field names are a public
/// interface: `omega1, omega2, r_l, r_h, converged, iterations,
/// residual_norm`, plus `route`, `route_from` only when the solve took the
/// continuation fallback and `error` only when it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    /// LP speed ω1 [rad/s].
    pub omega1: f64,
    /// HP speed ω2 = λ ω1 [rad/s].
    pub omega2: f64,
    /// LP amplitude r_l \[m\] (`null` on failure).
    pub r_l: Option<f64>,
    /// HP amplitude r_h \[m\] (`null` on failure).
    pub r_h: Option<f64>,
    /// Whether Newton converged.
    pub converged: bool,
    /// Newton iterations (`null` when unknown).
    pub iterations: Option<u16>,
    /// ‖g‖∞ of the condensed residual at the returned point \[N\]
    /// (`null` when unknown).
    pub residual_norm: Option<f64>,
    /// How the solution was reached when Newton from the linear solution
    /// failed: `"continuation"` (continued in ω1 from the grazing speed
    /// `route_from`). Absent when plain Newton converged (and on failure),
    /// like `error`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<String>,
    /// The grazing speed the continuation started from [rad/s]; present
    /// only with `route`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route_from: Option<f64>,
    /// The failure message; absent on success.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl SolveRecord {
    /// The record of a converged solution.
    pub fn converged(sol: &Solution) -> Self {
        SolveRecord {
            omega1: sol.omega1,
            omega2: sol.omega2,
            r_l: Some(sol.r_l),
            r_h: Some(sol.r_h),
            converged: true,
            iterations: Some(sol.newton.iterations),
            residual_norm: Some(sol.newton.residual_norm),
            route: match sol.route {
                Route::Newton => None,
                Route::Continuation { .. } => Some(route_name(&sol.route).to_string()),
            },
            route_from: match sol.route {
                Route::Newton => None,
                Route::Continuation { from, .. } => Some(from),
            },
            error: None,
        }
    }

    /// The record of a failed solve at `omega1`.
    pub fn failed(model: &RotorModel, omega1: f64, error: &Error) -> Self {
        let (iterations, residual_norm) = match *error {
            Error::NoConvergence {
                iterations,
                residual_norm,
                ..
            } => (
                Some(iterations),
                Some(residual_norm).filter(|r| r.is_finite()),
            ),
            _ => (None, None),
        };
        SolveRecord {
            omega1,
            omega2: model.lambda() * omega1,
            r_l: None,
            r_h: None,
            converged: false,
            iterations,
            residual_norm,
            route: None,
            route_from: None,
            error: Some(error.to_string()),
        }
    }
}

/// The `route` value of a solution.
pub fn route_name(route: &Route) -> &'static str {
    match route {
        Route::Newton => "newton",
        Route::Continuation { .. } => "continuation",
    }
}

/// `true` for failures of the solver at a valid speed (as opposed to
/// invalid input): these get a `converged: false` JSON record.
pub fn is_solver_failure(error: &Error) -> bool {
    matches!(
        error,
        Error::NoConvergence { .. }
            | Error::SingularJacobian { .. }
            | Error::NonFinite { .. }
            | Error::SingularReceptance { .. }
    )
}

/// Newton options of `dualrub solve`: the f64 defaults with the given cap.
pub fn newton_options(max_iterations: u16) -> NewtonOptions {
    NewtonOptions {
        max_iterations,
        ..NewtonOptions::default_for::<f64>()
    }
}

/// Solves at `omega1` from the linear guess in a fresh (boxed, ~150 KB)
/// workspace — exactly `dualrub_core::solve(model, &mut Workspace64::new(),
/// omega1, Guess::Linear, opts)`.
pub fn solve_linear(
    model: &RotorModel,
    omega1: f64,
    opts: &NewtonOptions,
) -> Result<Solution, Error> {
    let mut ws = Box::new(Workspace64::new());
    solve(model, &mut ws, omega1, Guess::Linear, opts)
}
