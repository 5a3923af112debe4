//! Bindings of indoorgnss_core::samples: `decode_samples`, the layout-driven IF sample decoder.
use indoorgnss_core::samples::{decode, SampleError, SampleLayout};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{configuration_error, input_error};
use crate::records::complete;

/// decode_samples(raw, layout, conjugate=False) -> complex64 array of the samples in the raw IF
/// bytes `raw` (a contiguous 1-D uint8 array, a whole number of chunks).
///
/// `layout` is a dict of every SampleLayout field (`config_fields("sample_layout")`): the ION chunk
/// model, `chunk_bytes` bytes a chunk in words of `word_bytes` (assembled little- or big-endian),
/// read most significant bit first; `samples_per_chunk` samples of `quantization_bits` bits a
/// component (I then Q when `is_complex`) from `bit_offset`; `encoding` one of TC, TCA, OB, OBA, SM,
/// SMA, FP; `reversed` puts the first sample in the last field. `conjugate` returns I − jQ. A bad
/// layout raises `ConfigurationError`, bytes that are not a whole number of chunks `InputFileError`.
/// The GIL is released while decoding.
#[pyfunction]
#[pyo3(signature = (raw, layout, conjugate = false))]
fn decode_samples<'py>(
    py: Python<'py>,
    raw: PyReadonlyArray1<'py, u8>,
    layout: &Bound<'py, PyDict>,
    conjugate: bool,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    let layout: SampleLayout = complete(layout)?;
    let bytes = raw.as_slice().map_err(|_| {
        configuration_error("decode_samples needs a contiguous 1-D uint8 array of raw bytes")
    })?;
    let out = py.detach(|| {
        let mut out = Vec::new();
        decode(bytes, &layout, conjugate, &mut out).map(|_| out)
    });
    match out {
        Ok(v) => Ok(v.into_pyarray(py)),
        Err(e @ SampleError::PartialChunk { .. }) => Err(input_error(e)),
        Err(e) => Err(configuration_error(e)),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(decode_samples, m)?)?;
    Ok(())
}
