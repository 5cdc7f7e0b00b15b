//! ISM: the run key, the worker side (`ism_records`), the client-only
//! checkpoint, and the in-process run / final assembly (`ism_run`).

use super::*;
use crate::surrogate::{uq_args, worker_run};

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
pub(crate) fn ism_key(uq: &PyUq, samples: i64) -> PyResult<(String, usize)> {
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
/// `indices` (index, payload), with the run key of the nominal used
/// (`nominal`: the client's nominal bytes, [`crate::ship`]; none: the
/// worker sweeps the nominal itself, once per process). The records are
/// over stable solutions when the client's nominal was assessed
/// (`ism::over_stable`, carried by the bytes; a worker's own nominal is
/// not: records of an ISM over all solutions).
#[pyfunction]
#[pyo3(signature = (rotor, auto, samples, indices, nominal = None, case = None, uncertain = Vec::new(), order = None, seed = 0, origins = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn ism_records(
    py: Python<'_>,
    rotor: &PyRotor,
    auto: bool,
    samples: i64,
    indices: Vec<usize>,
    nominal: Option<&Bound<'_, PyBytes>>,
    case: Option<i64>,
    uncertain: Vec<String>,
    order: Option<i64>,
    seed: u64,
    origins: Option<String>,
) -> PyResult<(String, Records)> {
    let m = check_samples(samples)?;
    let args = uq_args(case, uncertain, order, seed, origins)?;
    let rotor = rotor.clone();
    let nominal = nominal.map(|b| b.as_bytes().to_vec());
    py.detach(move || {
        let p = worker_run(&rotor, &args, auto, nominal.as_deref())?;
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
pub(crate) fn ism_run(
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
        // Over what the surrogate run's bounds were asked over
        // (`ism::over_stable` of its nominal).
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
            Some(f) => dualrub::uq::run::stage_ism(f, &res, &ir, case, ckpt.clone(), plots)?,
            None => dualrub::uq::run::eta_reports(&res, &ir),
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
