//! Bindings of indoorgnss_core::synth::paths (the simulator's IF engine).
use indoorgnss_core::synth::paths::{
    quantize_i16, quantize_i8, synthesize_paths as synthesize, FrontEndConfig, PathTrack,
};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

fn to_vec<T: numpy::Element + Copy>(a: &PyReadonlyArray1<'_, T>) -> Vec<T> {
    crate::arrays::contiguous(a).into_owned()
}

/// Cut a concatenated column into the paths' pieces.
fn split<T: Copy>(values: &[T], lengths: &[i64], name: &str) -> PyResult<Vec<Vec<T>>> {
    let total: i64 = lengths.iter().sum();
    if lengths.iter().any(|&l| l < 0) || total != values.len() as i64 {
        return Err(PyValueError::new_err(format!(
            "{name}: the per-path lengths sum to {total}, but the concatenated array holds {} values",
            values.len()
        )));
    }
    let mut start = 0usize;
    Ok(lengths
        .iter()
        .map(|&l| {
            let piece = values[start..start + l as usize].to_vec();
            start += l as usize;
            piece
        })
        .collect())
}

/// synthesize_paths(prn, t0_s, dt_s, track_lengths, code_chips, carrier_cycles, amplitude,
/// bits_lengths, bits, bits_first_index, bit_origin_chips, fs_hz, if_hz, noise_sigma, seed,
/// stream_id, first_sample, count) -> complex64 array of `count` IF samples from `first_sample` on.
///
/// The P paths are flattened: prn (uint8), t0_s, dt_s, bits_first_index (int64), bit_origin_chips
/// hold one value per path; code_chips, carrier_cycles (float64) and amplitude (float32) are the
/// paths' tracks concatenated, path i holding track_lengths[i] (int64) epochs; bits (int8, ±1) are
/// the paths' data bits concatenated, bits_lengths[i] of them for path i (0: no data).
/// Signal model and conventions: indoorgnss_core::synth::paths (docs/simulator-synthesis.md).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn synthesize_paths<'py>(
    py: Python<'py>,
    prn: PyReadonlyArray1<'py, u8>,
    t0_s: PyReadonlyArray1<'py, f64>,
    dt_s: PyReadonlyArray1<'py, f64>,
    track_lengths: PyReadonlyArray1<'py, i64>,
    code_chips: PyReadonlyArray1<'py, f64>,
    carrier_cycles: PyReadonlyArray1<'py, f64>,
    amplitude: PyReadonlyArray1<'py, f32>,
    bits_lengths: PyReadonlyArray1<'py, i64>,
    bits: PyReadonlyArray1<'py, i8>,
    bits_first_index: PyReadonlyArray1<'py, i64>,
    bit_origin_chips: PyReadonlyArray1<'py, f64>,
    fs_hz: f64,
    if_hz: f64,
    noise_sigma: f64,
    seed: u64,
    stream_id: u64,
    first_sample: u64,
    count: usize,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    let n = prn.len()?;
    let columns = [
        t0_s.len()?,
        dt_s.len()?,
        track_lengths.len()?,
        bits_lengths.len()?,
        bits_first_index.len()?,
        bit_origin_chips.len()?,
    ];
    if columns.iter().any(|&c| c != n) {
        return Err(PyValueError::new_err(format!(
            "per-path columns differ in length: {n} PRNs, {columns:?}"
        )));
    }
    let lengths = to_vec(&track_lengths);
    let code = split(&to_vec(&code_chips), &lengths, "code_chips")?;
    let carrier = split(&to_vec(&carrier_cycles), &lengths, "carrier_cycles")?;
    let amp = split(&to_vec(&amplitude), &lengths, "amplitude")?;
    let bit_pieces = split(&to_vec(&bits), &to_vec(&bits_lengths), "bits")?;
    let (prn, t0, dt, first, origin) = (
        prn.as_array(),
        t0_s.as_array(),
        dt_s.as_array(),
        bits_first_index.as_array(),
        bit_origin_chips.as_array(),
    );
    let paths: Vec<PathTrack> = code
        .into_iter()
        .zip(carrier)
        .zip(amp)
        .zip(bit_pieces)
        .enumerate()
        .map(
            |(i, (((code_chips, carrier_cycles), amplitude), bits))| PathTrack {
                prn: prn[i],
                t0_s: t0[i],
                dt_s: dt[i],
                code_chips,
                carrier_cycles,
                amplitude,
                bits,
                bits_first_index: first[i],
                bit_origin_chips: origin[i],
            },
        )
        .collect();
    let config = FrontEndConfig {
        fs_hz,
        if_hz,
        noise_sigma,
        seed,
        stream_id,
    };
    let samples = py
        .detach(|| synthesize(&paths, &config, first_sample, count))
        .map_err(PyValueError::new_err)?;
    Ok(samples.into_pyarray(py))
}

/// quantize(samples, gain, bits) -> (interleaved I, Q array of int16 (bits 16) or int8 (bits 8),
/// clipped_fraction): round(x·gain) half away from zero, saturated to the type's range; the clipped
/// fraction is over all 2·len components.
#[pyfunction]
fn quantize<'py>(
    py: Python<'py>,
    samples: PyReadonlyArray1<'py, Complex32>,
    gain: f32,
    bits: u32,
) -> PyResult<(Bound<'py, PyAny>, f64)> {
    let samples = crate::arrays::contiguous(&samples);
    let slice = &samples[..];
    let components = (2 * slice.len()).max(1) as f64;
    match bits {
        16 => {
            let mut out = Vec::new();
            let clipped = py.detach(|| quantize_i16(slice, gain, &mut out));
            Ok((out.into_pyarray(py).into_any(), clipped as f64 / components))
        }
        8 => {
            let mut out = Vec::new();
            let clipped = py.detach(|| quantize_i8(slice, gain, &mut out));
            Ok((out.into_pyarray(py).into_any(), clipped as f64 / components))
        }
        other => Err(PyValueError::new_err(format!(
            "quantization to {other} bits: only 8 and 16 are supported"
        ))),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(synthesize_paths, m)?)?;
    m.add_function(wrap_pyfunction!(quantize, m)?)?;
    Ok(())
}
