//! `itpms._itpms`: the Rust side of the `itpms` Python package (PyO3, the stable ABI).
//!
//! The Python package (`python/itpms/`) wraps these functions: it resolves configurations
//! and vehicles, turns tables into columns and columns into pyarrow tables. Every error is
//! an `itpms.ItpmsError` (a `ValueError`) carrying the Rust message; every long call
//! releases the GIL.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod campaign;
mod columns;
mod logs;
mod setup;
mod supervisor;

create_exception!(
    _itpms,
    ItpmsError,
    PyValueError,
    "An error of itpms: bad input (a column, a log, a map field, a configuration) named in the message."
);

/// An `ItpmsError` with this message.
pub(crate) fn error(message: impl std::fmt::Display) -> PyErr {
    ItpmsError::new_err(message.to_string())
}

/// The module.
#[pymodule]
fn _itpms(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ItpmsError", m.py().get_type::<ItpmsError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<supervisor::Supervisor>()?;
    m.add_function(wrap_pyfunction!(columns::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(columns::column_names, m)?)?;
    m.add_function(wrap_pyfunction!(columns::simulate_to_file, m)?)?;
    m.add_function(wrap_pyfunction!(logs::decode, m)?)?;
    m.add_function(wrap_pyfunction!(logs::replay, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(setup::fleet_vehicle, m)?)?;
    Ok(())
}
