//! Bindings of indoorgnss_core::samples: `decode_samples`, the layout-driven IF sample decoder.
use indoorgnss_core::samples::{decode, Encoding, SampleLayout};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Decode raw IF sample bytes (a 1-D uint8 array, a whole number of chunks) into complex64.
///
/// The layout is the ION chunk model: `chunk_bytes` bytes a chunk in words of `word_bytes`
/// (assembled little- or big-endian), read most significant bit first; `samples_per_chunk`
/// samples of `quantization_bits` bits a component (I then Q when `is_complex`) from
/// `bit_offset`; `encoding` one of TC, TCA, OB, OBA, SM, SMA, FP; `reversed` puts the first
/// sample in the last field. `conjugate` returns I - jQ. Raises ValueError on a bad layout or a
/// byte count that is not a whole number of chunks. The GIL is released while decoding.
#[pyfunction]
#[pyo3(signature = (raw, chunk_bytes, word_bytes, little_endian, samples_per_chunk, bit_offset,
                    quantization_bits, is_complex, encoding, conjugate, reversed = false))]
#[allow(clippy::too_many_arguments)]
fn decode_samples<'py>(
    py: Python<'py>,
    raw: PyReadonlyArray1<'py, u8>,
    chunk_bytes: usize,
    word_bytes: usize,
    little_endian: bool,
    samples_per_chunk: usize,
    bit_offset: usize,
    quantization_bits: u32,
    is_complex: bool,
    encoding: &str,
    conjugate: bool,
    reversed: bool,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    let encoding =
        Encoding::from_name(encoding).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let layout = SampleLayout {
        chunk_bytes,
        word_bytes,
        little_endian,
        samples_per_chunk,
        bit_offset,
        quantization_bits,
        is_complex,
        encoding,
        reversed,
    };
    let bytes = raw.as_slice().map_err(|_| {
        PyValueError::new_err("decode_samples needs a contiguous 1-D uint8 array of raw bytes")
    })?;
    let out = py.detach(|| {
        let mut out = Vec::new();
        decode(bytes, &layout, conjugate, &mut out).map(|_| out)
    });
    match out {
        Ok(v) => Ok(v.into_pyarray(py)),
        Err(e) => Err(PyValueError::new_err(e.to_string())),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(decode_samples, m)?)?;
    Ok(())
}
