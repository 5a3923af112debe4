//! Numpy arrays into Rust slices without copying when they are already contiguous, and columns
//! read from a dict of arrays.
use std::borrow::Cow;

use numpy::ndarray::Dimension;
use numpy::{PyReadonlyArray, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::configuration_error;

/// The elements of an array in row-major order as a slice: borrowed when the array is C-contiguous,
/// copied otherwise.
pub fn contiguous<'a, T: numpy::Element + Clone, D: Dimension>(
    array: &'a PyReadonlyArray<'_, T, D>,
) -> Cow<'a, [T]> {
    if array.is_c_contiguous() {
        if let Ok(slice) = array.as_slice() {
            return Cow::Borrowed(slice);
        }
    }
    Cow::Owned(array.as_array().iter().cloned().collect())
}

/// Column `name` of the table `table` (a dict of 1-D arrays) as a vector; a missing column or one
/// of another element type is a `ConfigurationError`.
pub fn column<T: numpy::Element + Clone>(
    columns: &Bound<'_, PyDict>,
    table: &str,
    name: &str,
) -> PyResult<Vec<T>> {
    let value = columns
        .get_item(name)?
        .ok_or_else(|| configuration_error(format!("{table} columns: {name} is missing")))?;
    let array: PyReadonlyArray1<'_, T> = value.extract().map_err(|_| {
        configuration_error(format!(
            "{table} column {name} must be a 1-D array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    Ok(contiguous(&array).into_owned())
}

/// Refuse a table (a dict of columns) whose keys are not exactly `names`.
pub fn check_columns(columns: &Bound<'_, PyDict>, table: &str, names: &[&str]) -> PyResult<()> {
    let mut given: Vec<String> = Vec::with_capacity(columns.len());
    for key in columns.keys() {
        given.push(key.extract().map_err(|_| {
            configuration_error(format!("{table} columns: the keys must be strings"))
        })?);
    }
    let unknown: Vec<&String> = given
        .iter()
        .filter(|k| !names.contains(&k.as_str()))
        .collect();
    let missing: Vec<&&str> = names
        .iter()
        .filter(|n| !given.iter().any(|k| k == *n))
        .collect();
    if !unknown.is_empty() || !missing.is_empty() {
        return Err(configuration_error(format!(
            "{table} columns must be {}: unknown {unknown:?}, missing {missing:?}",
            names.join(", ")
        )));
    }
    Ok(())
}

/// Refuse columns of different lengths (`lengths`: name and length of each).
pub fn check_equal_lengths(table: &str, lengths: &[(&str, usize)]) -> PyResult<usize> {
    let n = lengths.first().map_or(0, |l| l.1);
    if lengths.iter().any(|l| l.1 != n) {
        return Err(configuration_error(format!(
            "{table} columns differ in length: {lengths:?}"
        )));
    }
    Ok(n)
}
