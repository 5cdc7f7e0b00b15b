//! Interval UQ: in process, with the collocation sweeps done elsewhere
//! (`uq_with`, the Dask driver), and the worker side (`sample_payloads`).

use super::*;

/// The UQ specification as the CLI's `UqArgs`.
pub(crate) fn uq_args(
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
        model: dualrub::uq_cli::ModelArgs { params: None },
    })
}

/// A finished UQ run (surrogate bounds).
#[pyclass(module = "dualrub._core", name = "UqRun", frozen)]
pub struct PyUq {
    pub(crate) res: Arc<UqResult>,
    pub(crate) case: Option<u32>,
    pub(crate) seed: u64,
    pub(crate) settings: UqSettings,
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
        dualrub::uq::run::report(&self.res)
    }

    /// Writes `bounds.csv`, `uq.json` and (with `plots`) the plots into
    /// `out`, all-or-nothing; returns the paths written.
    #[pyo3(signature = (out, plots = true))]
    fn save(&self, py: Python<'_>, out: PathBuf, plots: bool) -> PyResult<Vec<String>> {
        let res = Arc::clone(&self.res);
        let (case, seed) = (self.case, self.seed);
        py.detach(move || -> Result<Vec<String>, HostError> {
            let mut files = OutputSet::new(&out)?;
            dualrub::uq::run::stage_uq(&mut files, &res, case, seed, plots)?;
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

pub(crate) fn load_space(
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

/// The adaptive tolerance as the CLI's `--tol`: a percentage in (0, 100);
/// `None` runs one round (the library default).
fn check_tol(tol: Option<f64>) -> PyResult<()> {
    match tol {
        Some(t) if !(t.is_finite() && t > 0.0 && t < 100.0) => Err(invalid(
            "tol",
            format!("tol = {t}: a percentage above 0 and below 100"),
        )),
        _ => Ok(()),
    }
}

/// Interval UQ by the Chebyshev surrogate (the CLI's `uq`), in process.
#[pyfunction]
#[pyo3(signature = (rotor, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None, include_unstable = false, tol = None, budget = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn uq(
    py: Python<'_>,
    rotor: &PyRotor,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
    include_unstable: bool,
    tol: Option<f64>,
    budget: Option<usize>,
) -> PyResult<PyUq> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    check_tol(tol)?;
    let rotor = rotor.clone();
    py.detach(move || {
        let (space, mut settings) = load_space(&rotor, &args, false)?;
        settings.include_unstable = include_unstable;
        settings.tol = tol;
        settings.budget = budget;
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

/// UQ with the collocation sweeps done by `sweeper(auto, key, gammas,
/// nominal)`, a Python callable returning one payload (list of floats,
/// [`ism::encode`]) per γ, in order, computed by [`sample_payloads`]
/// elsewhere. `key` is the nominal's run key that every payload's producer
/// must have used; `nominal` the nominal as bytes ([`ship`]) for
/// [`sample_payloads`], so that no worker sweeps the nominal again.
#[pyfunction]
#[pyo3(signature = (rotor, sweeper, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None, include_unstable = false, tol = None, budget = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn uq_with(
    py: Python<'_>,
    rotor: &PyRotor,
    sweeper: Py<PyAny>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
    include_unstable: bool,
    tol: Option<f64>,
    budget: Option<usize>,
) -> PyResult<PyUq> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    check_tol(tol)?;
    let rotor = rotor.clone();
    let py_error: Mutex<Option<PyErr>> = Mutex::new(None);
    let out = py.detach(|| -> Result<PyUq, HostError> {
        let (space, mut settings) = load_space(&rotor, &args, false)?;
        // The ISM run on this result follows it (`ism::over_stable`).
        settings.include_unstable = include_unstable;
        settings.tol = tol;
        settings.budget = budget;
        let hook = |nom: &Nominal, points: &[Vec<f64>]| -> Result<Vec<SampleResult>, HostError> {
            let auto = settings.pai.origins == OriginChoice::Auto;
            let key = ism::run_key(&space, nom, &settings.sweep, 0);
            let bytes = ship::encode(nom);
            let payloads: PyResult<Vec<Vec<f64>>> = Python::attach(|py| {
                sweeper
                    .bind(py)
                    .call1((auto, key, points.to_vec(), PyBytes::new(py, &bytes)))?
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
pub(crate) type Prepared = Arc<(IntervalModel, UqSettings, Nominal)>;
static NOMINALS: Mutex<Option<HashMap<String, Prepared>>> = Mutex::new(None);

pub(crate) fn prepared(rotor: &PyRotor, args: &UqArgs, auto: bool) -> Result<Prepared, HostError> {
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

/// The prepared run of a worker: from the client's nominal bytes when
/// given ([`ship`]), else by its own nominal sweep.
pub(crate) fn worker_run(
    rotor: &PyRotor,
    args: &UqArgs,
    auto: bool,
    nominal: Option<&[u8]>,
) -> Result<Prepared, HostError> {
    match nominal {
        Some(b) => ship::shipped(rotor, args, auto, b),
        None => prepared(rotor, args, auto),
    }
}

/// Worker side of [`uq_with`]: the sweeps of `gammas` as payloads, with the
/// run key of the nominal used (`nominal`: the client's nominal bytes; none:
/// the worker sweeps the nominal itself, once per process).
#[pyfunction]
#[pyo3(signature = (rotor, auto, gammas, nominal = None, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_payloads(
    py: Python<'_>,
    rotor: &PyRotor,
    auto: bool,
    gammas: Vec<Vec<f64>>,
    nominal: Option<&Bound<'_, PyBytes>>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<(String, Vec<Vec<f64>>)> {
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    let nominal = nominal.map(|b| b.as_bytes().to_vec());
    py.detach(move || {
        let p = worker_run(&rotor, &args, auto, nominal.as_deref())?;
        let (space, settings, nom) = (&p.0, &p.1, &p.2);
        let key = ism::run_key(space, nom, &settings.sweep, 0);
        let shared = nom.shared_linear.is_some();
        let payloads = gammas
            .iter()
            .map(|g| {
                dualrub::uq::sample_sweep_assessed(space, nom, &settings.sweep, g, true)
                    .map(|s| ism::encode(&s, shared))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok((key, payloads))
    })
    .map_err(py_err)
}
