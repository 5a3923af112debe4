//! Bindings of indoorgnss_core::synth: the test-signal generator (`synth::tone`), the simulator's IF
//! engine (`synth::paths`) and its quantizer.
use indoorgnss_core::synth::paths::{
    quantize_i16, quantize_i8, synthesize_paths as synthesize_path_tracks, FrontEndConfig,
    PathTrack,
};
use indoorgnss_core::synth::{synthesize, ToneSatellite, ToneSignalConfig};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{check_columns, check_equal_lengths, column, contiguous};
use crate::errors::{check_size, configuration_error};
use crate::records::complete;

/// synthesize_tone(satellites, config, first_sample, count) -> complex64 array of C/A signals in
/// white noise.
///
/// `satellites` is a dict of equal-length columns prn (uint8), doppler_hz, code_phase_chips,
/// cn0_dbhz, carrier_phase_rad (float64) and with_data (bool); `config` a dict of every
/// ToneSignalConfig field (fs_hz, if_hz, noise_sigma, seed). The GIL is released meanwhile.
#[pyfunction]
fn synthesize_tone<'py>(
    py: Python<'py>,
    satellites: &Bound<'py, PyDict>,
    config: &Bound<'py, PyDict>,
    first_sample: u64,
    count: usize,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    const TABLE: &str = "tone satellite";
    check_columns(
        satellites,
        TABLE,
        &[
            "prn",
            "doppler_hz",
            "code_phase_chips",
            "cn0_dbhz",
            "carrier_phase_rad",
            "with_data",
        ],
    )?;
    let prn = column::<u8>(satellites, TABLE, "prn")?;
    let doppler_hz = column::<f64>(satellites, TABLE, "doppler_hz")?;
    let code_phase_chips = column::<f64>(satellites, TABLE, "code_phase_chips")?;
    let cn0_dbhz = column::<f64>(satellites, TABLE, "cn0_dbhz")?;
    let carrier_phase_rad = column::<f64>(satellites, TABLE, "carrier_phase_rad")?;
    let with_data = column::<bool>(satellites, TABLE, "with_data")?;
    let n = check_equal_lengths(
        TABLE,
        &[
            ("prn", prn.len()),
            ("doppler_hz", doppler_hz.len()),
            ("code_phase_chips", code_phase_chips.len()),
            ("cn0_dbhz", cn0_dbhz.len()),
            ("carrier_phase_rad", carrier_phase_rad.len()),
            ("with_data", with_data.len()),
        ],
    )?;
    let satellites: Vec<ToneSatellite> = (0..n)
        .map(|i| ToneSatellite {
            prn: prn[i],
            doppler_hz: doppler_hz[i],
            code_phase_chips: code_phase_chips[i],
            cn0_dbhz: cn0_dbhz[i],
            carrier_phase_rad: carrier_phase_rad[i],
            with_data: with_data[i],
        })
        .collect();
    let config: ToneSignalConfig = complete(config)?;
    check_size("synthesize_tone", count)?;
    let samples = py
        .detach(|| synthesize(&satellites, &config, first_sample, count))
        .map_err(configuration_error)?;
    Ok(samples.into_pyarray(py))
}

/// Cut a concatenated column into the paths' pieces.
fn split<T: Copy>(values: &[T], lengths: &[i64], name: &str) -> PyResult<Vec<Vec<T>>> {
    let total: i64 = lengths.iter().sum();
    if lengths.iter().any(|&l| l < 0) || total != values.len() as i64 {
        return Err(configuration_error(format!(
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

/// The signal paths from their flattened columns (see `synthesize_paths`).
fn paths_from_columns(paths: &Bound<'_, PyDict>) -> PyResult<Vec<PathTrack>> {
    const TABLE: &str = "path";
    check_columns(
        paths,
        TABLE,
        &[
            "prn",
            "t0_s",
            "dt_s",
            "track_lengths",
            "code_chips",
            "carrier_cycles",
            "amplitude",
            "bits_lengths",
            "bits",
            "bits_first_index",
            "bit_origin_chips",
        ],
    )?;
    let prn = column::<u8>(paths, TABLE, "prn")?;
    let t0_s = column::<f64>(paths, TABLE, "t0_s")?;
    let dt_s = column::<f64>(paths, TABLE, "dt_s")?;
    let track_lengths = column::<i64>(paths, TABLE, "track_lengths")?;
    let bits_lengths = column::<i64>(paths, TABLE, "bits_lengths")?;
    let bits_first_index = column::<i64>(paths, TABLE, "bits_first_index")?;
    let bit_origin_chips = column::<f64>(paths, TABLE, "bit_origin_chips")?;
    check_equal_lengths(
        TABLE,
        &[
            ("prn", prn.len()),
            ("t0_s", t0_s.len()),
            ("dt_s", dt_s.len()),
            ("track_lengths", track_lengths.len()),
            ("bits_lengths", bits_lengths.len()),
            ("bits_first_index", bits_first_index.len()),
            ("bit_origin_chips", bit_origin_chips.len()),
        ],
    )?;
    let code = split(
        &column::<f64>(paths, TABLE, "code_chips")?,
        &track_lengths,
        "code_chips",
    )?;
    let carrier = split(
        &column::<f64>(paths, TABLE, "carrier_cycles")?,
        &track_lengths,
        "carrier_cycles",
    )?;
    let amplitude = split(
        &column::<f32>(paths, TABLE, "amplitude")?,
        &track_lengths,
        "amplitude",
    )?;
    let bits = split(&column::<i8>(paths, TABLE, "bits")?, &bits_lengths, "bits")?;
    Ok(code
        .into_iter()
        .zip(carrier)
        .zip(amplitude)
        .zip(bits)
        .enumerate()
        .map(
            |(i, (((code_chips, carrier_cycles), amplitude), bits))| PathTrack {
                prn: prn[i],
                t0_s: t0_s[i],
                dt_s: dt_s[i],
                code_chips,
                carrier_cycles,
                amplitude,
                bits,
                bits_first_index: bits_first_index[i],
                bit_origin_chips: bit_origin_chips[i],
            },
        )
        .collect())
}

/// synthesize_paths(paths, front_end, first_sample, count) -> complex64 array of `count` IF samples
/// from `first_sample` on.
///
/// `paths` is a dict of the P paths' flattened columns: prn (uint8), t0_s, dt_s, bits_first_index
/// (int64), bit_origin_chips hold one value per path; code_chips, carrier_cycles (float64) and
/// amplitude (float32) are the paths' tracks concatenated, path i holding track_lengths[i] (int64)
/// epochs; bits (int8, ±1) are the paths' data bits concatenated, bits_lengths[i] of them for path i
/// (0: no data). `front_end` is a dict of every FrontEndConfig field (fs_hz, if_hz, noise_sigma,
/// seed, stream_id). Signal model and conventions: indoorgnss_core::synth::paths
/// (docs/simulator-synthesis.md). The GIL is released meanwhile.
#[pyfunction]
fn synthesize_paths<'py>(
    py: Python<'py>,
    paths: &Bound<'py, PyDict>,
    front_end: &Bound<'py, PyDict>,
    first_sample: u64,
    count: usize,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    let paths = paths_from_columns(paths)?;
    let config: FrontEndConfig = complete(front_end)?;
    check_size("synthesize_paths", count)?;
    let samples = py
        .detach(|| synthesize_path_tracks(&paths, &config, first_sample, count))
        .map_err(configuration_error)?;
    Ok(samples.into_pyarray(py))
}

/// quantize(samples, gain, bits) -> dict of samples (interleaved I, Q array of int16 for bits 16 or
/// int8 for bits 8) and clipped_fraction (over all 2·len components): round(x·gain) half away from
/// zero, saturated to the type's range. The GIL is released meanwhile.
#[pyfunction]
fn quantize<'py>(
    py: Python<'py>,
    samples: PyReadonlyArray1<'py, Complex32>,
    gain: f32,
    bits: u32,
) -> PyResult<Bound<'py, PyDict>> {
    if !gain.is_finite() {
        return Err(configuration_error(format!(
            "the quantization gain must be finite, not {gain}"
        )));
    }
    let samples = contiguous(&samples);
    let slice = &samples[..];
    let components = (2 * slice.len()).max(1) as f64;
    let (values, clipped) = match bits {
        16 => {
            let mut out = Vec::new();
            let clipped = py.detach(|| quantize_i16(slice, gain, &mut out));
            (out.into_pyarray(py).into_any(), clipped)
        }
        8 => {
            let mut out = Vec::new();
            let clipped = py.detach(|| quantize_i8(slice, gain, &mut out));
            (out.into_pyarray(py).into_any(), clipped)
        }
        other => {
            return Err(configuration_error(format!(
                "quantization to {other} bits: only 8 and 16 are supported"
            )))
        }
    };
    let result = PyDict::new(py);
    result.set_item("samples", values)?;
    result.set_item("clipped_fraction", clipped as f64 / components)?;
    Ok(result)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(synthesize_tone, m)?)?;
    m.add_function(wrap_pyfunction!(synthesize_paths, m)?)?;
    m.add_function(wrap_pyfunction!(quantize, m)?)?;
    Ok(())
}
