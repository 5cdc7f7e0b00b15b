//! `Rotor`: a validated rotor model from the reference, a parameter file or
//! keyword parameters (judged by the parameter-file parser).

use super::*;

/// A validated rotor model (the parameters of a `[rotor]` table).
#[pyclass(module = "dualrub._core", name = "Rotor", frozen)]
#[derive(Clone)]
pub struct PyRotor {
    pub(crate) model: RotorModel,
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
    pub(crate) fn toml_text(&self) -> String {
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
