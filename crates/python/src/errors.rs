//! The project's own exceptions (`indoorgnss.errors`), raised by every binding instead of PyO3's
//! built-in ones, so that a user sees which input to fix and never a traceback of the extension.
use pyo3::PyErr;

pyo3::import_exception!(indoorgnss.errors, ConfigurationError);
pyo3::import_exception!(indoorgnss.errors, InputFileError);

/// A `ConfigurationError` (a parameter outside what the algorithm accepts) with `message`.
pub fn configuration_error(message: impl std::fmt::Display) -> PyErr {
    ConfigurationError::new_err(message.to_string())
}

/// An `InputFileError` (data that contradicts what was expected) with `message`.
pub fn input_error(message: impl std::fmt::Display) -> PyErr {
    InputFileError::new_err(message.to_string())
}

/// The largest number of samples (or grid cells) a binding allocates: beyond it the request is
/// refused as a configuration error instead of exhausting memory.
pub const MAX_ELEMENTS: usize = 1 << 30;

/// Refuse `count` elements of `what` beyond [`MAX_ELEMENTS`].
pub fn check_size(what: &str, count: usize) -> Result<(), PyErr> {
    if count > MAX_ELEMENTS {
        return Err(configuration_error(format!(
            "{what}: {count} elements is more than the {MAX_ELEMENTS} one call may allocate"
        )));
    }
    Ok(())
}
