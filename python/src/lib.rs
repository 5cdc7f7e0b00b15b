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

use dualrub::continuation::{sweep as run_sweep, Silent, SweepSettings};
use dualrub::core::envelope::Rotor as EnvRotor;
use dualrub::core::{Dims, Field, Guess, Nh5, RotorModel, Workspace64};
use dualrub::envelope::{EnvelopeSet, UqEnvelopeOptions};
use dualrub::output::OutputSet;
use dualrub::pai::OriginChoice;
use dualrub::uq::checkpoint::{Checkpoint, Record};
use dualrub::uq::ism::{self, IsmSettings};
use dualrub::uq::{IntervalModel, Nominal, SampleResult, UqResult, UqSettings};
use dualrub::uq_cli::UqArgs;
use dualrub::HostError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyString, PyTuple};

mod analysis;
mod envelope;
mod rotor;
mod scan;
mod ship;
mod surrogate;

use analysis::{campbell, solve, sweep};
use envelope::PyEnvelope;
use rotor::PyRotor;
use scan::{ism_key, ism_records, ism_run, PyCheckpoint};
use ship::nominal_bytes;
use surrogate::{sample_payloads, uq, uq_with, PyUq};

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
    m.add_function(wrap_pyfunction!(nominal_bytes, m)?)?;
    Ok(())
}
