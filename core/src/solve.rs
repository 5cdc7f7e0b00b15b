//! The top layer: a caller-owned [`Workspace`] and [`solve`], which prepares
//! the linear part at ω1, starts from the linear solution (or the current
//! iterate), runs Newton on the condensed system, and reports amplitudes.

use crate::aft::Aft;
use crate::amplitude::{radial_peaks, Peak, DEFAULT_GRID};
use crate::dft::{MicroFft, RowTransform, SparseDft};
use crate::error::Error;
use crate::layout::{
    cond_index, cos_coef, sin_coef, Buf, Dims, Nh5, COND_DOFS, CONST_COEF, NCOND, XL, YL,
};
use crate::model::RotorModel;
use crate::newton::{self, NewtonBuffers, NewtonOptions, NewtonReport};
use crate::receptance::Receptance;
use crate::residual::{CondensedSystem, FullSystem};
use crate::root::{illinois, RootTolerance};
use crate::scalar::{Cplx, Scalar};

/// Everything one condensed Newton solve needs, sized at compile time:
/// harmonic order `D`, AFT grid `N × N`, row transform `E` (which fixes the
/// scalar). Build it with the `const fn` [`Workspace::new`] (it can live in
/// a `static`: all-zero, so it goes to `.bss`).
///
/// A wrong configuration is a compile error, e.g. an AFT grid that does not
/// exceed 4 Nh (N = 16 for Nh = 5 would alias the 2 Nh Jacobian kernel):
///
/// ```compile_fail
/// use dualrub_core::{dft::SparseDft, Nh5, Workspace};
/// let ws = Workspace::<SparseDft<f64>, Nh5, 16>::new();
/// ```
///
/// or a grid that is not a power of two:
///
/// ```compile_fail
/// use dualrub_core::{dft::SparseDft, Nh5, Workspace};
/// let ws = Workspace::<SparseDft<f64>, Nh5, 48>::new();
/// ```
///
/// while N = 32 compiles:
///
/// ```
/// use dualrub_core::{dft::SparseDft, Nh5, Workspace};
/// let ws = Box::new(Workspace::<SparseDft<f64>, Nh5, 32>::new());
/// ```
pub struct Workspace<E: RowTransform<N>, D: Dims, const N: usize> {
    rec: Receptance<D>,
    aft: Aft<E, D, N>,
    u: D::Vector<E::Scalar>,
    g: D::Vector<E::Scalar>,
    dx: D::Vector<E::Scalar>,
    trial: D::Vector<E::Scalar>,
    jac: D::Matrix<E::Scalar>,
    piv: D::Vector<usize>,
    prepared: bool,
}

/// The host path: f64, direct sparse DFT, Nh = 5, N = 32.
pub type Workspace64 = Workspace<SparseDft<f64>, Nh5, 32>;
/// The firmware path: f32, microfft, Nh = 5, N = 32.
pub type Workspace32 = Workspace<MicroFft, Nh5, 32>;

/// Where Newton starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Guess {
    /// The exact linear (no-contact) solution at the target speed.
    Linear,
    /// Whatever the workspace holds (e.g. the previous solution).
    Current,
}

/// A converged steady state at one speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// LP speed ω1 [rad/s].
    pub omega1: f64,
    /// HP speed ω2 = λ ω1 [rad/s].
    pub omega2: f64,
    /// LP amplitude r_l = max √(x_l² + y_l²) \[m\].
    pub r_l: f64,
    /// HP amplitude r_h = max √(x_h² + y_h²) \[m\].
    pub r_h: f64,
    /// Newton report (iterations, ‖ΔX‖∞, ‖g‖∞).
    pub newton: NewtonReport,
    /// AFT grid points in contact (of N²) at the solution.
    pub contact_points: u32,
    /// How the solution was reached.
    pub route: Route,
}

/// How [`solve`] reached its solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Route {
    /// Newton from the guess converged directly.
    Newton,
    /// Newton from the linear guess failed; the solution was continued in
    /// ω1 from the grazing speed `from` [rad/s] (where the linear response
    /// just touches the clearance, so it is exact there) to the target, in
    /// `steps` Newton solves, each from the previous solution.
    Continuation {
        /// The grazing speed the continuation started from [rad/s].
        from: f64,
        /// Newton solves of the continuation.
        steps: u16,
    },
}

impl<E: RowTransform<N>, D: Dims, const N: usize> Default for Workspace<E, D, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<E: RowTransform<N>, D: Dims, const N: usize> Workspace<E, D, N> {
    /// Zeroed workspace (no speed prepared).
    pub const fn new() -> Self {
        Workspace {
            rec: Receptance::new(),
            aft: Aft::new(),
            u: <D::Vector<E::Scalar> as Buf<_>>::ZEROED,
            g: <D::Vector<E::Scalar> as Buf<_>>::ZEROED,
            dx: <D::Vector<E::Scalar> as Buf<_>>::ZEROED,
            trial: <D::Vector<E::Scalar> as Buf<_>>::ZEROED,
            jac: <D::Matrix<E::Scalar> as Buf<_>>::ZEROED,
            piv: <D::Vector<usize> as Buf<_>>::ZEROED,
            prepared: false,
        }
    }

    /// Prepares the linear part at `omega1` (with its speed derivatives) and
    /// the contact constants.
    pub fn prepare(&mut self, model: &RotorModel, omega1: f64) -> Result<(), Error> {
        self.prepare_with(model, omega1, true)
    }

    /// As [`Workspace::prepare`]; `derivatives = false` skips the speed
    /// derivatives needed only by `CondensedSystem::omega_derivative`
    /// (which then yields NaN).
    pub fn prepare_with(
        &mut self,
        model: &RotorModel,
        omega1: f64,
        derivatives: bool,
    ) -> Result<(), Error> {
        self.prepared = false;
        self.rec.prepare_with(model, omega1, derivatives)?;
        self.aft.set_contact(model);
        self.prepared = true;
        Ok(())
    }

    /// The prepared linear part.
    pub fn receptance(&self) -> &Receptance<D> {
        &self.rec
    }

    /// AFT grid points in contact at the last AFT evaluation (a residual,
    /// a Newton iteration, `recover_dofs` or `amplitudes`).
    pub fn contact_points(&self) -> u32 {
        self.aft.contact_points()
    }

    /// The condensed coefficients (x_h, y_h) of the current iterate.
    pub fn condensed(&self) -> &[E::Scalar] {
        self.u.as_ref()
    }

    /// Mutable condensed coefficients (to set an initial guess).
    pub fn condensed_mut(&mut self) -> &mut [E::Scalar] {
        self.u.as_mut()
    }

    /// Sets the iterate to the linear (no-contact) solution.
    pub fn set_linear_guess(&mut self) {
        CondensedSystem::<E, D, N>::linear_guess(&self.rec, self.u.as_mut());
    }

    /// Runs Newton on the condensed system from the current iterate at the
    /// prepared speed.
    pub fn newton(&mut self, opts: &NewtonOptions) -> Result<NewtonReport, Error> {
        if !self.prepared {
            return Err(Error::SpeedOutOfRange { omega1: f64::NAN });
        }
        let mut sys = CondensedSystem::new(&self.rec, &mut self.aft);
        let buf = NewtonBuffers {
            g: self.g.as_mut(),
            dx: self.dx.as_mut(),
            trial: self.trial.as_mut(),
            jac: self.jac.as_mut(),
            piv: self.piv.as_mut(),
        };
        newton::solve(&mut sys, self.u.as_mut(), buf, opts)
    }

    /// Condensed residual g(u) and Jacobian at `u` into caller buffers
    /// (lengths NQ and NQ²) — for verification and continuation.
    pub fn condensed_system(&mut self) -> CondensedSystem<'_, E, D, N> {
        CondensedSystem::new(&self.rec, &mut self.aft)
    }

    /// The full 8·NX system at the prepared speed; `u`, `f` are scratch of
    /// length ≥ NQ.
    pub fn full_system<'a>(
        &'a mut self,
        model: &RotorModel,
        u: &'a mut [E::Scalar],
        f: &'a mut [E::Scalar],
    ) -> FullSystem<'a, E, D, N> {
        FullSystem::new(model, &self.rec, &mut self.aft, u, f)
    }

    /// Coefficients (per-DOF layout, length ≥ NX) of the full DOFs `dofs`
    /// recovered from the condensed iterate: U_j = U_j^lin + T_j Q_j with
    /// Q_j = −F̂_j (rub force on the rotor); the HP translations are copied
    /// from the iterate itself. One AFT evaluation serves all DOFs.
    pub fn recover_dofs<const K: usize>(&mut self, dofs: [usize; K], out: [&mut [f64]; K]) {
        // Rub-force coefficients at the iterate (into the residual scratch).
        self.aft.evaluate(self.u.as_ref(), self.g.as_mut(), false);
        let f = self.g.as_ref();
        let u = self.u.as_ref();
        for (&dof, out) in dofs.iter().zip(out) {
            let n = D::NX.min(out.len());
            if let Some(c) = COND_DOFS.iter().position(|&d| d == dof) {
                for coef in 0..n {
                    out[coef] = u[cond_index(coef, c)].to_f64();
                }
                continue;
            }
            if dof >= crate::layout::NDOF {
                continue;
            }
            for (j, hl) in self.rec.harmonics().iter().enumerate() {
                let mut z = hl.forced[dof];
                for c in 0..NCOND {
                    let q = if j == 0 {
                        Cplx::new(-f[cond_index(CONST_COEF, c)].to_f64(), 0.0)
                    } else {
                        let fa = f[cond_index(cos_coef(j), c)].to_f64();
                        let fb = f[cond_index(sin_coef(j), c)].to_f64();
                        -Cplx::new(fa, -fb)
                    };
                    z += hl.transfer[dof][c] * q;
                }
                if j == 0 {
                    if n > CONST_COEF {
                        out[CONST_COEF] = z.re;
                    }
                } else if sin_coef(j) < n {
                    out[cos_coef(j)] = z.re;
                    out[sin_coef(j)] = -z.im;
                }
            }
        }
    }

    /// [`Workspace::recover_dofs`] for one DOF.
    pub fn recover_dof(&mut self, dof: usize, out: &mut [f64]) {
        self.recover_dofs([dof], [out]);
    }

    /// Amplitudes (r_l, r_h) of the current iterate on a `grid × grid` scan
    /// with local refinement (see [`crate::amplitude`]). Kept out of line so
    /// its coefficient buffers do not add to the Newton solve's stack peak.
    #[inline(never)]
    pub fn amplitudes(&mut self, grid: usize) -> (Peak, Peak) {
        let mut xl = <D::Coefs<f64> as Buf<f64>>::ZEROED;
        let mut yl = <D::Coefs<f64> as Buf<f64>>::ZEROED;
        let mut xh = <D::Coefs<f64> as Buf<f64>>::ZEROED;
        let mut yh = <D::Coefs<f64> as Buf<f64>>::ZEROED;
        self.recover_dofs(
            [XL, YL, COND_DOFS[0], COND_DOFS[1]],
            [xl.as_mut(), yl.as_mut(), xh.as_mut(), yh.as_mut()],
        );
        let [pl, ph] = radial_peaks(
            D::SET,
            &[[xl.as_ref(), yl.as_ref()], [xh.as_ref(), yh.as_ref()]],
            grid,
            true,
        );
        (pl, ph)
    }
}

/// Solves the steady state at LP speed `omega1` from the linear guess:
/// prepare → linear guess → Newton → amplitudes (grid [`DEFAULT_GRID`]).
/// The converged condensed coefficients stay in `ws`.
///
/// With [`Guess::Linear`] and an iteration cap of at least
/// [`FALLBACK_MIN_ITERATIONS`], if Newton fails (no convergence, singular
/// Jacobian, non-finite iterate), `solve` falls back to a homotopy: natural
/// continuation in ω1 from the nearest grazing speed below `omega1` (where
/// r_h of the linear response equals δ: the linear solution is exact there),
/// each step a Newton solve from the previous solution with adaptive steps;
/// if that fails (a fold lies between), from the nearest grazing speed
/// above. [`Solution::route`] tells which route was taken. No allocation;
/// the fallback keeps one copy of the iterate on the stack (firmware,
/// its measured stack is in the README, "Resources").
///
/// Which solution: where the linear response stays inside the clearance it
/// is itself the solution (found in one Newton step). Where it rubs, Newton
/// from it converges to one of the rubbing solutions; the fallback returns
/// the solution on the branch continued from the grazing speed below (the
/// rubbing branch entered with rising speed), or else from above.
pub fn solve<E: RowTransform<N>, D: Dims, const N: usize>(
    model: &RotorModel,
    ws: &mut Workspace<E, D, N>,
    omega1: f64,
    guess: Guess,
    opts: &NewtonOptions,
) -> Result<Solution, Error> {
    ws.prepare_with(model, omega1, false)?;
    if guess == Guess::Linear {
        ws.set_linear_guess();
    }
    let (report, route) = match ws.newton(opts) {
        Ok(r) => (r, Route::Newton),
        Err(e)
            if guess == Guess::Linear
                && is_convergence_failure(&e)
                && opts.max_iterations >= FALLBACK_MIN_ITERATIONS =>
        {
            homotopy(model, ws, omega1, opts).map_err(|_| e)?
        }
        Err(e) => return Err(e),
    };
    let contact_points = ws.aft.contact_points();
    let (pl, ph) = ws.amplitudes(DEFAULT_GRID);
    Ok(Solution {
        omega1,
        omega2: model.lambda() * omega1,
        r_l: pl.radius,
        r_h: ph.radius,
        newton: report,
        contact_points,
        route,
    })
}

/// Smallest Newton iteration cap with which [`solve`] tries its fallback: a
/// smaller cap asks for plain Newton only (e.g. a quick probe), and the
/// continuation's solves need room to converge.
pub const FALLBACK_MIN_ITERATIONS: u16 = 20;

/// Failures of Newton that a better start may cure.
fn is_convergence_failure(e: &Error) -> bool {
    matches!(
        e,
        Error::NoConvergence { .. } | Error::SingularJacobian { .. } | Error::NonFinite { .. }
    )
}

/// Amplitude grid of the grazing search: the linear response has only the
/// frequencies 0, ω1, ω2 (the host's linear march uses the same grid).
const GRAZING_GRID: usize = 16;
/// Farthest the grazing search looks from the target [fraction of ω1].
const GRAZING_REACH: f64 = 0.5;
/// Cap on Newton solves of one continuation.
const MAX_STEPS: u16 = 2000;

/// r_h − δ of the linear response at `omega` (the iterate is left there).
fn linear_gap<E: RowTransform<N>, D: Dims, const N: usize>(
    model: &RotorModel,
    ws: &mut Workspace<E, D, N>,
    omega: f64,
) -> Result<f64, Error> {
    ws.prepare_with(model, omega, false)?;
    ws.set_linear_guess();
    let (_, ph) = ws.amplitudes(GRAZING_GRID);
    Ok(ph.radius - model.params().delta)
}

/// The fallback of [`solve`]: continuation in ω1 from the nearest grazing
/// speed below, else above. Leaves the solution at `omega1` in `ws`.
#[inline(never)]
fn homotopy<E: RowTransform<N>, D: Dims, const N: usize>(
    model: &RotorModel,
    ws: &mut Workspace<E, D, N>,
    omega1: f64,
    opts: &NewtonOptions,
) -> Result<(NewtonReport, Route), Error> {
    let mut last = Error::NoConvergence {
        iterations: 0,
        step_norm: f64::NAN,
        residual_norm: f64::NAN,
    };
    for dir in [-1.0, 1.0] {
        let Some(from) = grazing_speed(model, ws, omega1, dir)? else {
            continue;
        };
        match continue_in_speed(model, ws, from, omega1, opts) {
            Ok((report, steps)) => return Ok((report, Route::Continuation { from, steps })),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// The grazing speed nearest to `omega1` in direction `dir` (±1): the speed
/// of the out-of-contact side (r_h,lin ≤ δ) of the bracket where r_h,lin − δ
/// changes sign, by the core's Illinois solver to 1e-10 ω1. `None` if the
/// linear response rubs all the way to `GRAZING_REACH` ω1 (or the speed range).
fn grazing_speed<E: RowTransform<N>, D: Dims, const N: usize>(
    model: &RotorModel,
    ws: &mut Workspace<E, D, N>,
    omega1: f64,
    dir: f64,
) -> Result<Option<f64>, Error> {
    let f0 = linear_gap(model, ws, omega1)?;
    if f0 <= 0.0 {
        return Ok(Some(omega1));
    }
    let step = (0.005 * omega1).max(0.5);
    let (mut w_in, mut f_in) = (omega1, f0);
    let mut k = 1.0;
    loop {
        let w = omega1 + dir * k * step;
        if crate::speed::check_omega(w).is_err() || libm::fabs(w - omega1) > GRAZING_REACH * omega1
        {
            return Ok(None);
        }
        let f = linear_gap(model, ws, w)?;
        if f <= 0.0 {
            // Bracket [w_in, w]; keep the out-of-contact end.
            let mut out = (w, f);
            let tol = RootTolerance {
                x: 1e-10 * omega1.max(1.0),
                f: 0.0,
                max_evaluations: 80,
            };
            illinois(
                |x| {
                    let g = linear_gap(model, ws, x)?;
                    if g <= 0.0 && g > out.1 {
                        out = (x, g);
                    }
                    Ok(g)
                },
                w_in,
                w,
                f_in,
                f,
                tol,
            )?;
            return Ok(Some(out.0));
        }
        (w_in, f_in) = (w, f);
        k += 1.0;
    }
}

/// Natural continuation in ω1 from the linear solution at `from` (inside
/// the clearance) to `to`: Newton from the previous solution, the step
/// growing ×1.5 after an easy solve and halving (from the last converged
/// iterate, kept on the stack: NQ scalars, so the workspace and the static
/// RAM of firmware do not grow) after a failure.
fn continue_in_speed<E: RowTransform<N>, D: Dims, const N: usize>(
    model: &RotorModel,
    ws: &mut Workspace<E, D, N>,
    from: f64,
    to: f64,
    opts: &NewtonOptions,
) -> Result<(NewtonReport, u16), Error> {
    ws.prepare_with(model, from, false)?;
    ws.set_linear_guess();
    let mut backup = <D::Vector<E::Scalar> as Buf<_>>::ZEROED;
    backup.as_mut().copy_from_slice(ws.u.as_ref());
    let span = libm::fabs(to - from);
    let dir = if to >= from { 1.0 } else { -1.0 };
    let min_step = 1e-9 * span.max(1.0);
    let mut h = (0.01 * span).max(min_step);
    let mut w = from;
    let mut steps = 0u16;
    loop {
        let last = libm::fabs(to - w) <= h;
        let next = if last { to } else { w + dir * h };
        ws.prepare_with(model, next, false)?;
        steps += 1;
        match ws.newton(opts) {
            Ok(report) => {
                if last {
                    return Ok((report, steps));
                }
                w = next;
                backup.as_mut().copy_from_slice(ws.u.as_ref());
                if report.iterations <= 4 {
                    h *= 1.5;
                }
            }
            Err(e) => {
                ws.u.as_mut().copy_from_slice(backup.as_ref());
                h *= 0.5;
                if h < min_step || !is_convergence_failure(&e) {
                    return Err(e);
                }
            }
        }
        if steps >= MAX_STEPS {
            return Err(Error::NoConvergence {
                iterations: steps,
                step_norm: f64::NAN,
                residual_norm: f64::NAN,
            });
        }
    }
}

/// Marker so the unused-import lint stays quiet for `Scalar` in docs.
#[allow(dead_code)]
fn _scalar_bound<S: Scalar>() {}
