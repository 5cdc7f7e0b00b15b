//! `dualrub solve --omega <rad/s> [--params FILE.toml] [--json]`: the steady
//! state at one LP speed, from the linear (no-contact) solution.

use std::io::Write;

use dualrub_core::{solve, Guess, RotorModel, Route, Solution, Workspace64};
use serde::Serialize;

use crate::cmd::{parse_omega, ModelArgs};
use crate::error::HostError;
use crate::solve::{is_solver_failure, newton_options, SolveRecord};

/// Arguments of `dualrub solve`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// LP speed omega1 in rad/s, or with a unit (10000rpm, 175Hz); at most
    /// 1e5 rad/s.
    #[arg(long, value_name = "SPEED", allow_negative_numbers = true, value_parser = parse_omega)]
    pub omega: f64,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (keys: omega1, omega2, r_l, r_h, converged,
    /// iterations, residual_norm; route, route_from when the fallback was
    /// used) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Newton iteration cap (1..=1000).
    #[arg(long, value_name = "N", default_value_t = 50,
          value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub max_iterations: u16,
    /// Also write the harmonic coefficients of the probe DOFs to
    /// DIR/coefficients.csv (columns k1,k2,dof,cos,sin; dof one of
    /// x_l, y_l, x_h, y_h), DIR/orbit.png and DIR/spectrum.png.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Also analyse the stability of the steady state (Hill's method):
    /// a `stability` line in the text output, and the keys `stable`,
    /// `max_exponent`, `stability_kind` in `--json`.
    #[arg(long)]
    pub stability: bool,
}

/// The `--json` object on success: the [`SolveRecord`] keys plus, with
/// `--stability`, the stability of the steady state (`stable`,
/// `max_exponent` [1/s], `stability_kind` "real"/"complex").
#[derive(Debug, Serialize)]
struct SolveOutput<'a> {
    #[serde(flatten)]
    record: &'a SolveRecord,
    #[serde(skip_serializing_if = "Option::is_none")]
    stable: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_exponent: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stability_kind: Option<crate::stability::ExponentKind>,
}

/// Runs `dualrub solve`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let model = args.model.load()?;
    let opts = newton_options(args.max_iterations);
    let omega1 = args.omega;
    let mut set = match &args.out {
        Some(dir) => Some(crate::output::OutputSet::new(dir)?),
        None => None,
    };
    let mut ws = Box::new(Workspace64::new());
    match solve(&model, &mut ws, omega1, Guess::Linear, &opts) {
        Ok(sol) => {
            if let Some(mut set) = set.take() {
                use super::waveform_plot::{orbit_plot, orbit_samples, spectrum_plot};
                let c = crate::measure::recover_probe_coefficients(&mut ws);
                set.stage(
                    "coefficients.csv",
                    crate::measure::coefficients_csv(&c).as_bytes(),
                )?;
                let lam = model.lambda();
                let title = format!("harmonic-balance orbits at omega1 = {omega1} rad/s");
                let orbit = orbit_samples(&c, lam, 5);
                let delta = model.params().delta;
                set.stage("orbit.png", &orbit_plot(&title, &orbit, delta).png_bytes()?)?;
                let title = format!("harmonic-balance HP spectrum at omega1 = {omega1} rad/s");
                set.stage("spectrum.png", &spectrum_plot(&title, &c, lam).png_bytes()?)?;
                set.commit()?;
            }
            let stability = if args.stability {
                Some(crate::stability::analyse(&model, omega1, ws.condensed())?)
            } else {
                None
            };
            if args.json {
                let record = SolveRecord::converged(&sol);
                let text = serde_json::to_string(&SolveOutput {
                    record: &record,
                    stable: stability.as_ref().map(|s| s.stable),
                    max_exponent: stability.as_ref().map(|s| s.max_exponent),
                    stability_kind: stability.as_ref().map(|s| s.kind),
                })
                .map_err(HostError::Json)?;
                writeln!(out, "{text}").map_err(HostError::Output)?;
            } else {
                write_text(&model, &sol, out).map_err(HostError::Output)?;
                if let Some(st) = &stability {
                    writeln!(
                        out,
                        "  stability  = {} (largest exponent real part {:.4} 1/s, {:?})",
                        if st.stable { "stable" } else { "UNSTABLE" },
                        st.max_exponent,
                        st.kind
                    )
                    .map_err(HostError::Output)?;
                }
            }
            Ok(())
        }
        Err(error) => {
            if args.json && is_solver_failure(&error) {
                let record = SolveRecord::failed(&model, omega1, &error);
                let text = serde_json::to_string(&record).map_err(HostError::Json)?;
                writeln!(out, "{text}").map_err(HostError::Output)?;
            }
            Err(HostError::Solve { omega1, error })
        }
    }
}

/// The human-readable report.
fn write_text(model: &RotorModel, sol: &Solution, out: &mut dyn Write) -> std::io::Result<()> {
    let delta = model.params().delta;
    let state = if sol.r_h > delta {
        "rubbing"
    } else {
        "no contact"
    };
    writeln!(
        out,
        "steady state at omega1 = {} rad/s (lam = {}, {} of {} AFT points in contact)",
        sol.omega1,
        model.lambda(),
        sol.contact_points,
        32 * 32
    )?;
    let um = crate::units::micrometres;
    writeln!(out, "  r_l        = {:.6e} m = {}", sol.r_l, um(sol.r_l))?;
    writeln!(
        out,
        "  r_h        = {:.6e} m = {}   (clearance delta = {delta:e} m = {}: {state})",
        sol.r_h,
        um(sol.r_h),
        um(delta)
    )?;
    writeln!(out, "  omega2     = {} rad/s", sol.omega2)?;
    writeln!(out, "  iterations = {}", sol.newton.iterations)?;
    match sol.route {
        Route::Newton => writeln!(out, "  route      = newton from the linear solution")?,
        Route::Continuation { from, steps } => writeln!(
            out,
            "  route      = continuation in omega1 from the grazing speed {from} rad/s ({steps} Newton solves)"
        )?,
    }
    writeln!(
        out,
        "  residual   = {:.3e} (|g|inf), last step {:.3e} m",
        sol.newton.residual_norm, sol.newton.step_norm
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::run_cli;
    use crate::solve::solve_linear;
    use dualrub_core::NewtonOptions;

    #[test]
    fn json_record_matches_library() {
        let (r, out) = run_cli(&["dualrub", "solve", "--omega", "1100", "--json"]);
        r.unwrap();
        assert_eq!(out.lines().count(), 1);
        let rec: SolveRecord = serde_json::from_str(&out).unwrap();
        let model = RotorModel::reference();
        let sol = solve_linear(&model, 1100.0, &NewtonOptions::default_for::<f64>()).unwrap();
        assert_eq!(rec, SolveRecord::converged(&sol));
        assert!(rec.error.is_none() && !out.contains("error"));
    }

    #[test]
    fn text_report() {
        let (r, out) = run_cli(&["dualrub", "solve", "--omega", "1100"]);
        r.unwrap();
        for key in ["r_l", "r_h", "omega2", "iterations", "residual", "rubbing"] {
            assert!(out.contains(key), "{key}: {out}");
        }
    }

    #[test]
    fn newton_failure_gives_a_record_and_an_error() {
        let (r, out) = run_cli(&[
            "dualrub",
            "solve",
            "--omega",
            "1100",
            "--json",
            "--max-iterations",
            "1",
        ]);
        let err = r.unwrap_err();
        assert!(matches!(err, HostError::Solve { .. }), "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["converged"], false);
        assert_eq!(v["iterations"], 1);
        assert!(v["error"].as_str().unwrap().contains("did not converge"));
    }
}
