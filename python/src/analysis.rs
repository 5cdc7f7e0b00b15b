//! `solve`, `sweep`, `campbell`: one speed, a continuation sweep, the
//! Campbell diagram.

use super::*;

/// `solve`'s result: the JSON record, the harmonic set (k1, k2), the
/// coefficients per DOF.
type SolveOut = (String, Vec<(i32, i32)>, Vec<Vec<f64>>);

/// One steady state from the linear guess: the CLI's `solve --json` record
/// plus the harmonic set and the coefficients of all 8 DOFs.
#[pyfunction]
#[pyo3(signature = (rotor, omega1, max_iterations = 50))]
pub(crate) fn solve(
    py: Python<'_>,
    rotor: &PyRotor,
    omega1: f64,
    max_iterations: i64,
) -> PyResult<SolveOut> {
    // The CLI's value parser, on the shortest round-trip text of the value.
    let omega1 =
        dualrub::units::parse_omega(&omega1.to_string()).map_err(|m| invalid("--omega", m))?;
    if !(1..=1000).contains(&max_iterations) {
        return Err(invalid(
            "--max-iterations",
            format!("must be in 1..=1000, got {max_iterations}"),
        ));
    }
    let model = rotor.model.clone();
    let opts = dualrub::solve::newton_options(max_iterations as u16);
    let (record, coefs) = py
        .detach(move || {
            let mut ws = Box::new(Workspace64::new());
            match dualrub::core::solve(&model, &mut ws, omega1, Guess::Linear, &opts) {
                Ok(sol) => {
                    let mut coefs = vec![vec![0.0; <Nh5 as Dims>::NX]; 8];
                    for (dof, c) in coefs.iter_mut().enumerate() {
                        ws.recover_dof(dof, c);
                    }
                    Ok((dualrub::solve::SolveRecord::converged(&sol), coefs))
                }
                Err(e) if dualrub::solve::is_solver_failure(&e) => Ok((
                    dualrub::solve::SolveRecord::failed(&model, omega1, &e),
                    Vec::new(),
                )),
                Err(error) => Err(HostError::Solve { omega1, error }),
            }
        })
        .map_err(py_err)?;
    let json = serde_json::to_string(&record).map_err(|e| py_err(HostError::Json(e)))?;
    let set = <Nh5 as Dims>::SET
        .iter()
        .map(|h| (h.k1 as i32, h.k2 as i32))
        .collect();
    Ok((json, set, coefs))
}

type Columns = (
    Vec<[f64; 5]>,
    Vec<u32>,
    Vec<bool>,
    Vec<u32>,
    Vec<f64>,
    Option<(Vec<bool>, Vec<f64>)>,
);

/// A continuation sweep: (sweep.json text, columns of sweep.csv); with
/// `out`, the CLI's files are written there (all-or-nothing).
#[pyfunction]
#[pyo3(signature = (rotor, start = 0.0, stop = 1500.0, out = None, plots = true, stability = true))]
pub(crate) fn sweep(
    py: Python<'_>,
    rotor: &PyRotor,
    start: f64,
    stop: f64,
    out: Option<PathBuf>,
    plots: bool,
    stability: bool,
) -> PyResult<(String, Columns)> {
    let settings = SweepSettings::new(start, stop).map_err(|e| {
        invalid(
            if e.name == "from" { "--from" } else { "--to" },
            e.to_string(),
        )
    })?;
    let model = rotor.model.clone();
    py.detach(move || -> Result<(String, Columns), HostError> {
        let files = out.as_deref().map(OutputSet::new).transpose()?;
        let branch = run_sweep(&model, &settings, &mut Silent);
        let complete = branch.termination.is_success();
        let st = if stability && complete {
            Some(dualrub::sweep::stability_pass(&model, &branch)?)
        } else {
            None
        };
        // Like the CLI, an incomplete sweep writes nothing.
        if let (Some(mut files), true) = (files, complete) {
            dualrub::sweep::write_outputs(
                &mut files,
                &model,
                &settings,
                &branch,
                plots,
                st.as_ref(),
            )?;
            files.commit()?;
        }
        let doc = dualrub::sweep::summary(&model, &settings, &branch, st.as_ref());
        let json = serde_json::to_string_pretty(&doc).map_err(HostError::Json)?;
        let p = &branch.points;
        let cols = (
            p.iter()
                .map(|q| [q.omega1, q.omega2, q.r_l, q.r_h, q.arc_length])
                .collect(),
            p.iter().map(|q| q.newton_iterations).collect(),
            p.iter().map(|q| q.in_contact).collect(),
            p.iter().map(|q| q.contact_points).collect(),
            p.iter().map(|q| q.d_omega_ds).collect(),
            st.as_ref().map(|s| {
                (
                    s.points.iter().map(|x| x.stable).collect(),
                    s.points.iter().map(|x| x.max_exponent).collect(),
                )
            }),
        );
        Ok((json, cols))
    })
    .map_err(py_err)
}

/// The damped Campbell diagram up to `to` [rad/s]: the CLI's
/// `campbell.json` text (critical speeds, details, tracks).
#[pyfunction]
#[pyo3(signature = (rotor, to = 3500.0))]
pub(crate) fn campbell(py: Python<'_>, rotor: &PyRotor, to: f64) -> PyResult<String> {
    dualrub::campbell_doc::check_to(to).map_err(|m| invalid("--to", m))?;
    let model = rotor.model.clone();
    py.detach(move || -> Result<String, HostError> {
        let d =
            dualrub::campbell::campbell(&model, &dualrub::campbell::CampbellOptions::up_to(to))?;
        serde_json::to_string(&dualrub::campbell_doc::full_json(&d)?).map_err(HostError::Json)
    })
    .map_err(py_err)
}
