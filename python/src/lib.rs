//! `dualrub._core`: the PyO3 extension module behind the Python package
//! `dualrub` (python/dualrub). Thin wrappers of the host library
//! (`dualrub`): every computation is the library's own, run with the GIL
//! released (`Python::detach`); results go back as plain Python values
//! (floats, lists, JSON text) that `dualrub/__init__.py` turns into numpy
//! arrays and dataclasses. Errors are the library's [`HostError`] messages
//! (the CLI's), raised as `dualrub.errors.InvalidInput` (bad input) or
//! `dualrub.errors.RunError` (a run that failed).

use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use dualrub::cmd::uq::UqArgs;
use dualrub::continuation::{sweep as run_sweep, Silent, SweepSettings};
use dualrub::core::envelope::Rotor as EnvRotor;
use dualrub::core::{Dims, Field, Guess, Nh5, RotorModel, Workspace64};
use dualrub::envelope::{EnvelopeSet, UqEnvelopeOptions};
use dualrub::output::OutputSet;
use dualrub::pai::OriginChoice;
use dualrub::uq::checkpoint::{Checkpoint, Record};
use dualrub::uq::ism::{self, IsmSettings};
use dualrub::uq::{IntervalModel, Nominal, SampleResult, UqResult, UqSettings};
use dualrub::HostError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString, PyTuple};

/// Whether a host error is the caller's bad input (the CLI's usage and
/// validation errors) rather than a run that failed.
fn is_input_error(e: &HostError) -> bool {
    matches!(
        e,
        HostError::Read { .. }
            | HostError::InFile { .. }
            | HostError::Syntax { .. }
            | HostError::MissingTable
            | HostError::NotATable { .. }
            | HostError::StrayKey { .. }
            | HostError::UnknownKey { .. }
            | HostError::MissingKeys { .. }
            | HostError::WrongType { .. }
            | HostError::InvalidParams(_)
            | HostError::InvalidOption { .. }
            | HostError::Uncertain { .. }
    )
}

/// The Python exception of a host error, with the error's message.
fn py_err(e: HostError) -> PyErr {
    let class = if is_input_error(&e) {
        "InvalidInput"
    } else {
        "RunError"
    };
    raise(class, e.to_string())
}

/// An exception of `dualrub.errors` (RuntimeError if that cannot be had).
fn raise(class: &str, message: String) -> PyErr {
    Python::attach(|py| {
        let made = py
            .import("dualrub.errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((message.clone(),)));
        match made {
            Ok(v) => PyErr::from_value(v),
            Err(_) => PyRuntimeError::new_err(message),
        }
    })
}

fn invalid(option: &'static str, message: String) -> PyErr {
    py_err(HostError::InvalidOption { option, message })
}

// ---------------------------------------------------------------- Rotor

/// A validated rotor model (the parameters of a `[rotor]` table).
#[pyclass(module = "dualrub._core", name = "Rotor", frozen)]
#[derive(Clone)]
pub struct PyRotor {
    model: RotorModel,
}

/// The TOML value of a Python parameter value, so that the parameter-file
/// parser judges it (numbers pass; strings, booleans, lists, dicts keep
/// their TOML type and get the parser's error). `None` for values with no
/// TOML equivalent (None, arbitrary objects, integers beyond i64).
fn toml_value(v: &Bound<'_, PyAny>) -> Option<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return v.extract::<bool>().ok().map(toml::Value::Boolean);
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().ok().map(toml::Value::Integer);
    }
    if v.is_instance_of::<PyFloat>() {
        return v.extract::<f64>().ok().map(toml::Value::Float);
    }
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>().ok().map(toml::Value::String);
    }
    if v.is_instance_of::<pyo3::types::PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter().ok()?.filter_map(Result::ok).collect();
        return items
            .iter()
            .map(toml_value)
            .collect::<Option<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if v.is_instance_of::<PyDict>() {
        return Some(toml::Value::Table(toml::Table::new()));
    }
    if v.is_none() {
        return None;
    }
    // numpy scalars and other numbers: via __float__ (not complex).
    v.call_method0("__float__")
        .and_then(|f| f.extract::<f64>())
        .ok()
        .map(toml::Value::Float)
}

impl PyRotor {
    fn toml_text(&self) -> String {
        let mut table = toml::Table::new();
        for &f in Field::ALL.iter() {
            table.insert(
                f.name().to_string(),
                toml::Value::Float(self.model.params().get(f)),
            );
        }
        let mut doc = toml::Table::new();
        doc.insert("rotor".into(), toml::Value::Table(table));
        toml::to_string(&doc).unwrap_or_default()
    }
}

#[pymethods]
impl PyRotor {
    /// `Rotor(**params)`: the reference rotor with the given parameters
    /// replaced (names as in the `[rotor]` table); validated like a
    /// parameter file.
    #[new]
    #[pyo3(signature = (**params))]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut table = toml::Table::new();
        let reference = RotorModel::reference();
        for &f in Field::ALL.iter() {
            table.insert(
                f.name().to_string(),
                toml::Value::Float(reference.params().get(f)),
            );
        }
        // Values with no TOML form are judged after the rest (the parser's
        // errors come first, in its key order, as for a file).
        let mut unrepresentable: Option<&'static str> = None;
        if let Some(d) = params {
            for (k, v) in d.iter() {
                let key: String = k.extract()?;
                match toml_value(&v) {
                    Some(value) => {
                        table.insert(key, value);
                    }
                    None => match Field::ALL.iter().find(|f| f.name() == key) {
                        Some(f) => {
                            unrepresentable.get_or_insert(f.name());
                        }
                        // The parser names the unknown key (with a hint).
                        None => {
                            table.insert(key, toml::Value::Float(0.0));
                        }
                    },
                }
            }
        }
        let mut doc = toml::Table::new();
        doc.insert("rotor".into(), toml::Value::Table(table));
        let text = toml::to_string(&doc)
            .map_err(|e| invalid("params", format!("cannot encode the parameters: {e}")))?;
        let model = dualrub::params_file::parse_model(&text).map_err(py_err)?;
        if let Some(key) = unrepresentable {
            return Err(py_err(HostError::WrongType {
                key,
                found: "a value that is not a number",
            }));
        }
        Ok(PyRotor { model })
    }

    /// The built-in reference rotor (`host/data/rotor.toml`).
    #[staticmethod]
    fn reference() -> Self {
        PyRotor {
            model: RotorModel::reference(),
        }
    }

    /// Reads a parameter file (a `[rotor]` table with every key).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        dualrub::params_file::load_model(&path)
            .map(|model| PyRotor { model })
            .map_err(py_err)
    }

    /// Parses parameter-file text.
    #[staticmethod]
    fn from_toml_str(text: &str) -> PyResult<Self> {
        dualrub::params_file::parse_model(text)
            .map(|model| PyRotor { model })
            .map_err(py_err)
    }

    /// The parameters, keyed as in the `[rotor]` table.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for &f in Field::ALL.iter() {
            d.set_item(f.name(), self.model.params().get(f))?;
        }
        Ok(d)
    }

    /// The parameters as parameter-file text (exact round trip).
    fn to_toml(&self) -> String {
        self.toml_text()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = py.get_type::<PyRotor>().getattr("from_toml_str")?;
        Ok((f, (self.toml_text(),)))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, PyRotor>>()
            .map(|o| o.model.params() == self.model.params())
            .unwrap_or(false)
    }

    fn __repr__(&self) -> String {
        let p = self.model.params();
        if *p == *RotorModel::reference().params() {
            "Rotor.reference()".into()
        } else {
            format!(
                "Rotor({})",
                Field::ALL
                    .iter()
                    .map(|&f| format!("{}={:?}", f.name(), p.get(f)))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }
}

// ---------------------------------------------------------------- solve, sweep, campbell

/// `solve`'s result: the JSON record, the harmonic set (k1, k2), the
/// coefficients per DOF.
type SolveOut = (String, Vec<(i32, i32)>, Vec<Vec<f64>>);

/// One steady state from the linear guess: the CLI's `solve --json` record
/// plus the harmonic set and the coefficients of all 8 DOFs.
#[pyfunction]
#[pyo3(signature = (rotor, omega1, max_iterations = 50))]
fn solve(py: Python<'_>, rotor: &PyRotor, omega1: f64, max_iterations: i64) -> PyResult<SolveOut> {
    // The CLI's value parser, on the shortest round-trip text of the value.
    let omega1 =
        dualrub::cli::parse_omega(&omega1.to_string()).map_err(|m| invalid("--omega", m))?;
    if !(1..=1000).contains(&max_iterations) {
        return Err(invalid(
            "--max-iterations",
            format!("must be in 1..=1000, got {max_iterations}"),
        ));
    }
    let model = rotor.model.clone();
    let opts = dualrub::cmd::solve::newton_options(max_iterations as u16);
    let (record, coefs) = py
        .detach(move || {
            let mut ws = Box::new(Workspace64::new());
            match dualrub::core::solve(&model, &mut ws, omega1, Guess::Linear, &opts) {
                Ok(sol) => {
                    let mut coefs = vec![vec![0.0; <Nh5 as Dims>::NX]; 8];
                    for (dof, c) in coefs.iter_mut().enumerate() {
                        ws.recover_dof(dof, c);
                    }
                    Ok((dualrub::cmd::solve::SolveRecord::converged(&sol), coefs))
                }
                Err(e) if dualrub::cmd::solve::is_solver_failure(&e) => Ok((
                    dualrub::cmd::solve::SolveRecord::failed(&model, omega1, &e),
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

type Columns = (Vec<[f64; 5]>, Vec<u32>, Vec<bool>, Vec<u32>, Vec<f64>);

/// A continuation sweep: (sweep.json text, columns of sweep.csv); with
/// `out`, the CLI's files are written there (all-or-nothing).
#[pyfunction]
#[pyo3(signature = (rotor, start = 0.0, stop = 1500.0, out = None, plots = true))]
fn sweep(
    py: Python<'_>,
    rotor: &PyRotor,
    start: f64,
    stop: f64,
    out: Option<PathBuf>,
    plots: bool,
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
        if let Some(mut files) = files {
            dualrub::cmd::sweep::write_outputs(&mut files, &model, &settings, &branch, plots)?;
            files.commit()?;
        }
        let json =
            serde_json::to_string_pretty(&dualrub::cmd::sweep::summary(&model, &settings, &branch))
                .map_err(HostError::Json)?;
        let p = &branch.points;
        let cols = (
            p.iter()
                .map(|q| [q.omega1, q.omega2, q.r_l, q.r_h, q.arc_length])
                .collect(),
            p.iter().map(|q| q.newton_iterations).collect(),
            p.iter().map(|q| q.in_contact).collect(),
            p.iter().map(|q| q.contact_points).collect(),
            p.iter().map(|q| q.d_omega_ds).collect(),
        );
        Ok((json, cols))
    })
    .map_err(py_err)
}

/// The damped Campbell diagram up to `to` [rad/s]: the CLI's
/// `campbell.json` text (critical speeds, details, tracks).
#[pyfunction]
#[pyo3(signature = (rotor, to = 3500.0))]
fn campbell(py: Python<'_>, rotor: &PyRotor, to: f64) -> PyResult<String> {
    dualrub::cmd::campbell::check_to(to).map_err(|m| invalid("--to", m))?;
    let model = rotor.model.clone();
    py.detach(move || -> Result<String, HostError> {
        let d =
            dualrub::campbell::campbell(&model, &dualrub::campbell::CampbellOptions::up_to(to))?;
        serde_json::to_string(&dualrub::cmd::campbell::full_json(&d)?).map_err(HostError::Json)
    })
    .map_err(py_err)
}

// ---------------------------------------------------------------- UQ

/// The UQ specification as the CLI's `UqArgs`.
fn uq_args(
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<UqArgs> {
    let case =
        match case {
            None => None,
            Some(n) => Some(u32::try_from(n).map_err(|_| {
                invalid("--case", format!("the cases are numbered 1 to 9, got {n}"))
            })?),
        };
    if case.is_some() && !uncertain.is_empty() {
        return Err(invalid(
            "--case",
            "give either case or uncertain, not both".into(),
        ));
    }
    if case.is_none() && uncertain.is_empty() {
        return Err(invalid(
            "--case",
            "give a case (1..=9) or at least one uncertain parameter".into(),
        ));
    }
    let order = match order {
        None => None,
        Some(q) => Some(usize::try_from(q).map_err(|_| {
            invalid(
                "--order",
                format!("the surrogate order must be in 1..=8, got {q}"),
            )
        })?),
    };
    Ok(UqArgs {
        case,
        uncertain,
        order,
        seed,
        origins,
        model: dualrub::cli::ModelArgs { params: None },
    })
}

/// A finished UQ run (surrogate bounds).
#[pyclass(module = "dualrub._core", name = "UqRun", frozen)]
pub struct PyUq {
    res: Arc<UqResult>,
    case: Option<u32>,
    seed: u64,
    settings: UqSettings,
}

#[pymethods]
impl PyUq {
    /// The `bounds.csv` text.
    fn bounds_csv(&self) -> String {
        dualrub::uq::output::bounds_csv(&self.res)
    }

    /// The `uq.json` text (as the CLI writes it).
    fn uq_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&dualrub::uq::output::uq_doc(
            &self.res, self.case, self.seed,
        ))
        .map_err(|e| py_err(HostError::Json(e)))
    }

    /// The CLI's text summary.
    fn report(&self) -> String {
        dualrub::cmd::uq::report(&self.res)
    }

    /// Writes `bounds.csv`, `uq.json` and (with `plots`) the plots into
    /// `out`, all-or-nothing; returns the paths written.
    #[pyo3(signature = (out, plots = true))]
    fn save(&self, py: Python<'_>, out: PathBuf, plots: bool) -> PyResult<Vec<String>> {
        let res = Arc::clone(&self.res);
        let (case, seed) = (self.case, self.seed);
        py.detach(move || -> Result<Vec<String>, HostError> {
            let mut files = OutputSet::new(&out)?;
            dualrub::cmd::uq::stage_uq(&mut files, &res, case, seed, plots)?;
            Ok(files
                .commit()?
                .iter()
                .map(|p| p.display().to_string())
                .collect())
        })
        .map_err(py_err)
    }

    /// Nominal ρ per angle sample, r_h then r_l.
    fn nominal_rho(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.res.nominal.rho[0].clone(),
            self.res.nominal.rho[1].clone(),
        )
    }

    /// The collocation points γ.
    fn points(&self) -> Vec<Vec<f64>> {
        self.res.points.clone()
    }

    /// Whether the layouts use automatic origins (a fallback happened).
    fn auto_origins(&self) -> bool {
        self.settings.pai.origins == OriginChoice::Auto || !self.res.nominal.origins_note.is_empty()
    }
}

fn load_space(
    rotor: &PyRotor,
    args: &UqArgs,
    auto: bool,
) -> Result<(IntervalModel, UqSettings), HostError> {
    let (space, mut settings) = args.load_for(&rotor.model)?;
    if auto {
        settings.pai.origins = OriginChoice::Auto;
    }
    Ok((space, settings))
}

/// Interval UQ by the Chebyshev surrogate (the CLI's `uq`), in process.
#[pyfunction]
#[pyo3(signature = (rotor, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
fn uq(
    py: Python<'_>,
    rotor: &PyRotor,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<PyUq> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    py.detach(move || {
        let (space, settings) = load_space(&rotor, &args, false)?;
        let res = dualrub::uq::run_uq(&space, &settings, &|_, _| {})?;
        Ok(PyUq {
            res: Arc::new(res),
            case: args.case,
            seed: args.seed,
            settings,
        })
    })
    .map_err(py_err)
}

/// UQ with the collocation sweeps done by `sweeper(auto, key, gammas)`, a
/// Python callable returning one payload (list of floats,
/// [`ism::encode`]) per γ, in order, computed by [`sample_payloads`]
/// elsewhere. `key` is the nominal's run key that every payload's producer
/// must have used.
#[pyfunction]
#[pyo3(signature = (rotor, sweeper, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
#[allow(clippy::too_many_arguments)]
fn uq_with(
    py: Python<'_>,
    rotor: &PyRotor,
    sweeper: Py<PyAny>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<PyUq> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    let py_error: Mutex<Option<PyErr>> = Mutex::new(None);
    let out = py.detach(|| -> Result<PyUq, HostError> {
        let (space, settings) = load_space(&rotor, &args, false)?;
        let hook = |nom: &Nominal, points: &[Vec<f64>]| -> Result<Vec<SampleResult>, HostError> {
            let auto = settings.pai.origins == OriginChoice::Auto;
            let key = ism::run_key(&space, nom, &settings.sweep, 0);
            let payloads: PyResult<Vec<Vec<f64>>> = Python::attach(|py| {
                sweeper
                    .bind(py)
                    .call1((auto, key, points.to_vec()))?
                    .extract()
            });
            let payloads = match payloads {
                Ok(p) => p,
                Err(e) => {
                    if let Ok(mut slot) = py_error.lock() {
                        *slot = Some(e);
                    }
                    return Err(HostError::Pai {
                        message: "the collocation sweeper failed".into(),
                    });
                }
            };
            payloads
                .iter()
                .map(|p| ism::decode_sample(nom, p))
                .collect()
        };
        let res = dualrub::uq::run_uq_with(&space, &settings, &hook)?;
        Ok(PyUq {
            res: Arc::new(res),
            case: args.case,
            seed: args.seed,
            settings,
        })
    });
    if let Some(e) = py_error.lock().ok().and_then(|mut s| s.take()) {
        return Err(e);
    }
    out.map_err(py_err)
}

/// Per-process cache of nominal responses of the worker functions (a Dask
/// worker computes its nominal once per run, not once per task).
type Prepared = Arc<(IntervalModel, UqSettings, Nominal)>;
static NOMINALS: Mutex<Option<HashMap<String, Prepared>>> = Mutex::new(None);

fn prepared(rotor: &PyRotor, args: &UqArgs, auto: bool) -> Result<Prepared, HostError> {
    let cache_key = format!("{}|{:?}|{auto}", rotor.toml_text(), args);
    if let Ok(guard) = NOMINALS.lock() {
        if let Some(p) = guard.as_ref().and_then(|m| m.get(&cache_key)) {
            return Ok(Arc::clone(p));
        }
    }
    let (space, settings) = load_space(rotor, args, auto)?;
    let nom = dualrub::uq::nominal(&space, &settings)?;
    let p = Arc::new((space, settings, nom));
    if let Ok(mut guard) = NOMINALS.lock() {
        let m = guard.get_or_insert_with(HashMap::new);
        if m.len() >= 8 {
            m.clear();
        }
        m.insert(cache_key, Arc::clone(&p));
    }
    Ok(p)
}

/// Worker side of [`uq_with`]: the sweeps of `gammas` as payloads, with the
/// run key of the nominal used.
#[pyfunction]
#[pyo3(signature = (rotor, auto, gammas, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
#[allow(clippy::too_many_arguments)]
fn sample_payloads(
    py: Python<'_>,
    rotor: &PyRotor,
    auto: bool,
    gammas: Vec<Vec<f64>>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<(String, Vec<Vec<f64>>)> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    py.detach(move || {
        let p = prepared(&rotor, &args, auto)?;
        let (space, settings, nom) = (&p.0, &p.1, &p.2);
        let key = ism::run_key(space, nom, &settings.sweep, 0);
        let shared = nom.shared_linear.is_some();
        let payloads = gammas
            .iter()
            .map(|g| {
                dualrub::uq::sample_sweep(space, nom, &settings.sweep, g)
                    .map(|s| ism::encode(&s, shared))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok((key, payloads))
    })
    .map_err(py_err)
}

// ---------------------------------------------------------------- ISM

fn check_samples(m: i64) -> PyResult<usize> {
    if !(2..=1001).contains(&m) {
        return Err(invalid(
            "--samples",
            format!("samples per variable must be in 2..=1001, got {m}"),
        ));
    }
    Ok(m as usize)
}

/// The ISM run key and grid size of a UQ run at `samples` per variable.
#[pyfunction]
fn ism_key(uq: &PyUq, samples: i64) -> PyResult<(String, usize)> {
    let m = check_samples(samples)?;
    let n = uq.res.space.dim();
    let total = m
        .checked_pow(n as u32)
        .filter(|t| *t <= 10_000_000)
        .ok_or_else(|| invalid("--samples", format!("{m}^{n} samples is too many")))?;
    Ok((
        ism::run_key(&uq.res.space, &uq.res.nominal, &uq.settings.sweep, m),
        total,
    ))
}

/// Checkpoint records (sample index, payload).
type Records = Vec<(u64, Vec<f64>)>;

/// Worker side of the distributed ISM: the records of grid samples
/// `indices` (index, payload), with the run key of the nominal used.
#[pyfunction]
#[pyo3(signature = (rotor, auto, samples, indices, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
#[allow(clippy::too_many_arguments)]
fn ism_records(
    py: Python<'_>,
    rotor: &PyRotor,
    auto: bool,
    samples: i64,
    indices: Vec<usize>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<(String, Records)> {
    let m = check_samples(samples)?;
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    py.detach(move || {
        let p = prepared(&rotor, &args, auto)?;
        let (space, settings, nom) = (&p.0, &p.1, &p.2);
        let key = ism::run_key(space, nom, &settings.sweep, m);
        let recs = indices
            .iter()
            .map(|&i| {
                ism::sample_record(space, nom, &settings.sweep, m, i).map(|r| (r.index, r.payload))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok((key, recs))
    })
    .map_err(py_err)
}

/// The checkpoint of a distributed ISM run, written only by the client:
/// appends are deduplicated by sample index (a sample computed twice, e.g.
/// rerun after a worker died, is recorded once).
#[pyclass(module = "dualrub._core", name = "IsmCheckpoint")]
pub struct PyCheckpoint {
    inner: Mutex<Option<Checkpoint>>,
    done: Mutex<HashSet<u64>>,
    path: PathBuf,
}

#[pymethods]
impl PyCheckpoint {
    /// Opens (or creates) the checkpoint `path` of the run `key`.
    #[new]
    fn new(path: PathBuf, key: &str) -> PyResult<Self> {
        let (c, records) = Checkpoint::open(&path, key).map_err(py_err)?;
        Ok(PyCheckpoint {
            inner: Mutex::new(Some(c)),
            done: Mutex::new(records.iter().map(|r| r.index).collect()),
            path,
        })
    }

    /// Indices already recorded.
    fn done(&self) -> Vec<u64> {
        let mut v: Vec<u64> = self
            .done
            .lock()
            .map(|d| d.iter().copied().collect())
            .unwrap_or_default();
        v.sort_unstable();
        v
    }

    /// Appends a record unless its index is recorded already; returns
    /// whether it was appended (durable when this returns).
    fn append(&self, py: Python<'_>, index: u64, payload: Vec<f64>) -> PyResult<bool> {
        let mut done = self
            .done
            .lock()
            .map_err(|_| PyRuntimeError::new_err("checkpoint lock poisoned"))?;
        if done.contains(&index) {
            return Ok(false);
        }
        let inner = self
            .inner
            .lock()
            .map_err(|_| PyRuntimeError::new_err("checkpoint lock poisoned"))?;
        let c = inner
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("checkpoint is closed"))?;
        py.detach(|| c.append(&Record { index, payload }))
            .map_err(py_err)?;
        done.insert(index);
        Ok(true)
    }

    /// Closes the file.
    fn close(&self) {
        if let Ok(mut c) = self.inner.lock() {
            *c = None;
        }
    }

    /// The file.
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }
}

/// Runs the ISM in process (the CLI's `ism`), resuming from `checkpoint`
/// (none: in memory). With `out`, writes `ism.json` and (with `plots`) the
/// plots there. `counts` = (computed, resumed, elapsed_s) overrides the run's
/// own counts (for a grid computed elsewhere). Returns the `ism.json` text
/// (empty when the grid is incomplete after `max_new`).
#[pyfunction]
#[pyo3(signature = (uq, samples = 21, checkpoint = None, out = None, plots = true, max_new = None, counts = None))]
#[allow(clippy::too_many_arguments)]
fn ism_run(
    py: Python<'_>,
    uq: &PyUq,
    samples: i64,
    checkpoint: Option<PathBuf>,
    out: Option<PathBuf>,
    plots: bool,
    max_new: Option<usize>,
    counts: Option<(usize, usize, f64)>,
) -> PyResult<String> {
    let m = check_samples(samples)?;
    let res = Arc::clone(&uq.res);
    let sweep_settings = uq.settings.sweep.clone();
    let case = uq.case;
    py.detach(move || -> Result<String, HostError> {
        let t0 = Instant::now();
        let mut files = out.as_deref().map(OutputSet::new).transpose()?;
        let settings = IsmSettings {
            samples: m,
            checkpoint: checkpoint.clone(),
            max_new,
        };
        let mut ir = ism::run_ism(
            &res.space,
            &res.nominal,
            &sweep_settings,
            &settings,
            &|_, _| {},
        )?;
        if !ir.complete {
            return Ok(String::new());
        }
        if let Some((computed, resumed, elapsed)) = counts {
            ir.computed = computed;
            ir.resumed = resumed;
            ir.elapsed_s = elapsed + t0.elapsed().as_secs_f64();
        }
        let ckpt = checkpoint.map(|p| p.display().to_string());
        let eta = match files.as_mut() {
            Some(f) => dualrub::cmd::ism::stage_ism(f, &res, &ir, case, ckpt.clone(), plots)?,
            None => dualrub::cmd::ism::eta_reports(&res, &ir),
        };
        let text = serde_json::to_string_pretty(&dualrub::uq::output::ism_doc(
            &res, &ir, &eta, case, ckpt,
        ))
        .map_err(HostError::Json)?;
        if let Some(f) = files {
            f.commit()?;
        }
        Ok(text)
    })
    .map_err(py_err)
}

// ---------------------------------------------------------------- Envelope

/// An interval envelope file (condition monitoring; see `firmware/`).
#[pyclass(module = "dualrub._core", name = "Envelope", frozen)]
pub struct PyEnvelope {
    set: EnvelopeSet,
}

fn rotor_list(rotors: &str) -> PyResult<Vec<EnvRotor>> {
    match rotors {
        "both" => Ok(vec![EnvRotor::Hp, EnvRotor::Lp]),
        "hp" | "r_h" => Ok(vec![EnvRotor::Hp]),
        "lp" | "r_l" => Ok(vec![EnvRotor::Lp]),
        other => Err(invalid(
            "--rotor",
            format!("expected both, hp or lp, got `{other}`"),
        )),
    }
}

#[pymethods]
impl PyEnvelope {
    /// The envelopes of a UQ run (the CLI's `envelope export --case`):
    /// rub envelope from the surrogate bounds, healthy band from the no-rub
    /// responses at the box's vertices and centre.
    #[staticmethod]
    #[pyo3(signature = (uq, rotors = "both", samples = 256, precision = "f64"))]
    fn from_uq(
        py: Python<'_>,
        uq: &PyUq,
        rotors: &str,
        samples: i64,
        precision: &str,
    ) -> PyResult<Self> {
        if !(4..=65536).contains(&samples) {
            return Err(invalid(
                "--samples",
                format!("angle samples per sector must be in 4..=65536, got {samples}"),
            ));
        }
        let precision = match precision {
            "f64" => dualrub::core::envelope::Precision::F64,
            "f32" => dualrub::core::envelope::Precision::F32,
            other => {
                return Err(invalid(
                    "--precision",
                    format!("expected f64 or f32, got `{other}`"),
                ))
            }
        };
        let opts = UqEnvelopeOptions {
            precision,
            rotors: rotor_list(rotors)?,
            samples: samples as usize,
        };
        let res = Arc::clone(&uq.res);
        py.detach(move || dualrub::envelope::from_uq_result(&res, &opts))
            .map(|set| PyEnvelope { set })
            .map_err(py_err)
    }

    /// Reads an envelope file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        EnvelopeSet::read(&path)
            .map(|set| PyEnvelope { set })
            .map_err(py_err)
    }

    /// Writes the file (atomically); returns its size in bytes.
    fn save(&self, path: PathBuf) -> PyResult<usize> {
        self.set.write(&path).map(|b| b.len()).map_err(py_err)
    }

    /// The file's bytes.
    fn to_bytes(&self) -> PyResult<Vec<u8>> {
        self.set.to_bytes().map_err(py_err)
    }

    /// The verdict of a measured (ω1, amplitude) of `rotor` (`hp`/`lp`):
    /// the CLI's `envelope check --json` object, as JSON text.
    fn check(&self, rotor: &str, omega: f64, amp: f64) -> PyResult<String> {
        let r = match rotor {
            "hp" | "r_h" => EnvRotor::Hp,
            "lp" | "r_l" => EnvRotor::Lp,
            other => {
                return Err(invalid(
                    "--rotor",
                    format!("expected hp or lp, got `{other}`"),
                ))
            }
        };
        for (name, v) in [("--omega", omega), ("--amp", amp)] {
            dualrub::cmd::envelope::parse_finite(&v.to_string()).map_err(|m| invalid(name, m))?;
        }
        serde_json::to_string(&self.set.check(r, omega, amp))
            .map_err(|e| py_err(HostError::Json(e)))
    }
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRotor>()?;
    m.add_class::<PyUq>()?;
    m.add_class::<PyCheckpoint>()?;
    m.add_class::<PyEnvelope>()?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(campbell, m)?)?;
    m.add_function(wrap_pyfunction!(uq, m)?)?;
    m.add_function(wrap_pyfunction!(uq_with, m)?)?;
    m.add_function(wrap_pyfunction!(sample_payloads, m)?)?;
    m.add_function(wrap_pyfunction!(ism_key, m)?)?;
    m.add_function(wrap_pyfunction!(ism_records, m)?)?;
    m.add_function(wrap_pyfunction!(ism_run, m)?)?;
    Ok(())
}
