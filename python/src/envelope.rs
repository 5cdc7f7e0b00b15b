//! `Envelope`: envelope files for condition monitoring.

use super::*;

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
    #[pyo3(signature = (rotor, omega, amp, delta = None))]
    fn check(&self, rotor: &str, omega: f64, amp: f64, delta: Option<f64>) -> PyResult<String> {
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
        dualrub::units::parse_finite(&omega.to_string()).map_err(|m| invalid("--omega", m))?;
        dualrub::units::parse_amplitude(&amp.to_string()).map_err(|m| invalid("--amp", m))?;
        // Like `envelope check`: the HP healthy band is clipped at the
        // clearance, by default the reference rotor's.
        let delta = match delta {
            Some(d) if d.is_finite() && d > 0.0 => d,
            Some(d) => return Err(invalid("--delta", format!("must be > 0, got `{d}`"))),
            None => dualrub::core::RotorModel::reference().params().delta,
        };
        serde_json::to_string(&self.set.check_with_clearance(r, omega, amp, delta))
            .map_err(|e| py_err(HostError::Json(e)))
    }
}
