//! Bindings of indoorgnss_core::block (reference-assisted block processing).
use indoorgnss_core::block::bank::{correlate_jobs, quiet_shifts, Job, PeriodCorrelations};
use indoorgnss_core::block::search::{find_peak, search_blocks, BlockSpan};
use indoorgnss_core::block::{CodeComb, ReplicaSegment};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::contiguous;

/// The dict of one stream's per-period correlations (see `block_correlate_jobs`).
fn period_dict<'py>(
    py: Python<'py>,
    out: PeriodCorrelations,
    comb: &CodeComb,
) -> PyResult<Bound<'py, PyDict>> {
    let periods = out.samples.len();
    let dict = PyDict::new(py);
    dict.set_item("epoch_sample", out.epoch_sample.into_pyarray(py))?;
    dict.set_item("samples", out.samples.into_pyarray(py))?;
    let values = numpy::ndarray::Array2::from_shape_vec((periods, comb.len()), out.values)
        .expect("rows of the comb");
    let noise = numpy::ndarray::Array2::from_shape_vec((periods, 2), out.noise)
        .expect("two noise correlators");
    dict.set_item("values", PyArray2::from_owned_array(py, values))?;
    dict.set_item("noise", PyArray2::from_owned_array(py, noise))?;
    dict.set_item("offsets_chips", comb.offsets_chips().into_pyarray(py))?;
    Ok(dict)
}

/// One job of `block_correlate_jobs`: (prn, segment_start_sample, segment_code_phase_chips, segment_code_rate_cps,
/// segment_carrier_cycles, segment_carrier_freq_hz, end_sample, stream indices, if_hz).
type JobArgs<'py> = (
    u8,
    PyReadonlyArray1<'py, u64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    u64,
    Vec<usize>,
    f64,
);

/// block_correlate_jobs(streams, first_sample, fs_hz, jobs, code_span_chips, code_step_chips) -> list (one per job) of
/// lists (one per stream of the job) of dicts of epoch_sample (float64, per period), samples (uint32), values
/// (complex64, periods × offsets), noise (complex64, periods × 2), offsets_chips (float64).
///
/// Per-code-period correlations of streams on one clock (complex64 arrays, or int16 arrays of shape
/// (samples, 2): interleaved I/Q as recorded; equal lengths, stream indices first_sample..) with the
/// replicas of several satellites, at a comb of code-delay offsets ±code_span_chips in steps of
/// code_step_chips and at two noise delays. Each job is a tuple (prn, segment_start_sample,
/// segment_code_phase_chips, segment_code_rate_cps, segment_carrier_cycles, segment_carrier_freq_hz,
/// end_sample, streams, if_hz): a replica that follows piecewise-linear NCO segments (one per array element;
/// the last ends at end_sample), correlated with the streams of the indices `streams`, whose IF is if_hz.
/// The streams are mixed down by their IF once for all the jobs, and each replica's residual carrier is
/// applied per chip (`indoorgnss_core::block::bank::correlate_periods`); the satellites take turns over
/// short stretches of the samples, which stay in the processor's cache.
#[pyfunction]
fn block_correlate_jobs<'py>(
    py: Python<'py>,
    streams: Vec<Bound<'py, PyAny>>,
    first_sample: u64,
    fs_hz: f64,
    jobs: Vec<JobArgs<'py>>,
    code_span_chips: f64,
    code_step_chips: f64,
) -> PyResult<Vec<Vec<Bound<'py, PyDict>>>> {
    let mut segments = Vec::with_capacity(jobs.len());
    let mut combs = Vec::with_capacity(jobs.len());
    for (prn, start, code, rate, cycles, freq, _, _, _) in &jobs {
        segments.push(segments_from_columns(start, code, rate, cycles, freq)?);
        combs.push(
            CodeComb::new(*prn, code_span_chips, code_step_chips).map_err(PyValueError::new_err)?,
        );
    }
    let core_jobs: Vec<Job> = jobs
        .iter()
        .zip(&segments)
        .map(|(job, segments)| Job {
            prn: job.0,
            segments,
            end_sample: job.6,
            streams: job.7.clone(),
            if_hz: job.8,
        })
        .collect();
    let shifts: Vec<[usize; 2]> = combs.iter().map(|c| c.noise_shifts).collect();
    let (step, sides) = combs
        .first()
        .map_or((code_step_chips, 0), |c| (c.step_chips, c.steps_per_side));
    let outs = if let Ok(arrays) = streams
        .iter()
        .map(|a| a.extract::<PyReadonlyArray1<'py, Complex32>>())
        .collect::<Result<Vec<_>, _>>()
    {
        let data: Vec<_> = arrays.iter().map(contiguous).collect();
        let slices: Vec<&[Complex32]> = data.iter().map(|d| d.as_ref()).collect();
        py.detach(|| {
            correlate_jobs(
                &slices,
                first_sample,
                fs_hz,
                &core_jobs,
                step,
                sides,
                &shifts,
            )
        })
    } else if let Ok(arrays) = streams
        .iter()
        .map(|a| a.extract::<PyReadonlyArray2<'py, i16>>())
        .collect::<Result<Vec<_>, _>>()
    {
        if arrays.iter().any(|a| a.as_array().shape()[1] != 2) {
            return Err(PyValueError::new_err(
                "int16 streams must be arrays of shape (samples, 2): I and Q",
            ));
        }
        let data: Vec<_> = arrays.iter().map(contiguous).collect();
        let slices: Vec<&[[i16; 2]]> = data.iter().map(|d| d.as_chunks::<2>().0).collect();
        py.detach(|| {
            correlate_jobs(
                &slices,
                first_sample,
                fs_hz,
                &core_jobs,
                step,
                sides,
                &shifts,
            )
        })
    } else {
        return Err(PyValueError::new_err(
            "streams must all be complex64 arrays, or all int16 arrays of shape (samples, 2)",
        ));
    }
    .map_err(PyValueError::new_err)?;
    outs.into_iter()
        .zip(&combs)
        .map(|(job, comb)| {
            job.into_iter()
                .map(|out| period_dict(py, out, comb))
                .collect()
        })
        .collect()
}

/// Replica segments from their columns (arrays of equal length).
fn segments_from_columns(
    start: &PyReadonlyArray1<'_, u64>,
    code: &PyReadonlyArray1<'_, f64>,
    rate: &PyReadonlyArray1<'_, f64>,
    cycles: &PyReadonlyArray1<'_, f64>,
    freq: &PyReadonlyArray1<'_, f64>,
) -> PyResult<Vec<ReplicaSegment>> {
    let n = start.len()?;
    let lengths = [code.len()?, rate.len()?, cycles.len()?, freq.len()?];
    if lengths.iter().any(|&m| m != n) {
        return Err(PyValueError::new_err(format!(
            "segment columns differ in length: {n} and {lengths:?}"
        )));
    }
    let (start, code, rate, cycles, freq) = (
        start.as_array(),
        code.as_array(),
        rate.as_array(),
        cycles.as_array(),
        freq.as_array(),
    );
    Ok((0..n)
        .map(|i| ReplicaSegment {
            start_sample: start[i],
            code_phase_chips: code[i],
            code_rate_cps: rate[i],
            carrier_cycles: cycles[i],
            carrier_freq_hz: freq[i],
        })
        .collect())
}

/// block_search(values, wipe, times_s, block_first_period, block_periods, doppler_offsets_hz,
/// subblock_periods) -> float32 array (blocks × dopplers × offsets) of coherent energies.
///
/// For each block (periods first..first+count of `values`, periods × offsets): the correlations times
/// the wipe phasors, summed over sub-blocks and transformed onto the Doppler offsets relative to the
/// block's mid time.
#[pyfunction]
fn block_search<'py>(
    py: Python<'py>,
    values: PyReadonlyArray2<'py, Complex32>,
    wipe: PyReadonlyArray1<'py, Complex32>,
    times_s: PyReadonlyArray1<'py, f64>,
    block_first_period: PyReadonlyArray1<'py, u64>,
    block_periods: PyReadonlyArray1<'py, u64>,
    doppler_offsets_hz: PyReadonlyArray1<'py, f64>,
    subblock_periods: usize,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let codes = values.as_array().shape()[1];
    let values = contiguous(&values);
    let (first, count) = (block_first_period.as_array(), block_periods.as_array());
    if first.len() != count.len() {
        return Err(PyValueError::new_err(
            "block_first_period and block_periods differ in length",
        ));
    }
    let blocks: Vec<BlockSpan> = first
        .iter()
        .zip(count.iter())
        .map(|(&f, &c)| BlockSpan {
            first_period: f as usize,
            periods: c as usize,
        })
        .collect();
    let (wipe, times, dopplers) = (
        contiguous(&wipe),
        contiguous(&times_s),
        contiguous(&doppler_offsets_hz),
    );
    let energies = py
        .detach(|| {
            search_blocks(
                &values,
                codes,
                &wipe,
                &times,
                &blocks,
                &dopplers,
                subblock_periods,
            )
        })
        .map_err(PyValueError::new_err)?;
    let grid =
        numpy::ndarray::Array3::from_shape_vec((blocks.len(), dopplers.len(), codes), energies)
            .expect("grid shape");
    Ok(PyArray3::from_owned_array(py, grid))
}

/// block_find_peak(grid) -> (doppler_index, code_index, energy, doppler_fraction, code_fraction, on_edge)
/// of a dopplers × offsets energy grid; the fractions are the parabolic refinement in grid steps.
#[pyfunction]
fn block_find_peak(
    grid: PyReadonlyArray2<'_, f32>,
) -> PyResult<(usize, usize, f64, f64, f64, bool)> {
    let shape = grid.as_array().shape().to_vec();
    let data = contiguous(&grid);
    let peak = find_peak(&data, shape[0], shape[1]).map_err(PyValueError::new_err)?;
    Ok((
        peak.doppler_index,
        peak.code_index,
        peak.energy,
        peak.doppler_fraction,
        peak.code_fraction,
        peak.on_edge,
    ))
}

/// block_find_peaks(grids) -> (doppler_index, code_index, energy, doppler_fraction, code_fraction, on_edge), each
/// an array with one element per grid of a blocks × dopplers × offsets array (`block_find_peak` on each).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn block_find_peaks<'py>(
    py: Python<'py>,
    grids: numpy::PyReadonlyArray3<'py, f32>,
) -> PyResult<(
    Bound<'py, numpy::PyArray1<u64>>,
    Bound<'py, numpy::PyArray1<u64>>,
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray1<bool>>,
)> {
    let shape = grids.as_array().shape().to_vec();
    let data = contiguous(&grids);
    let cells = shape[1] * shape[2];
    let peaks = data
        .chunks_exact(cells.max(1))
        .take(shape[0])
        .map(|grid| find_peak(grid, shape[1], shape[2]))
        .collect::<Result<Vec<_>, _>>()
        .map_err(PyValueError::new_err)?;
    Ok((
        peaks
            .iter()
            .map(|p| p.doppler_index as u64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        peaks
            .iter()
            .map(|p| p.code_index as u64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        peaks
            .iter()
            .map(|p| p.energy)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        peaks
            .iter()
            .map(|p| p.doppler_fraction)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        peaks
            .iter()
            .map(|p| p.code_fraction)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        peaks
            .iter()
            .map(|p| p.on_edge)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    ))
}

/// block_quiet_shifts(prn) -> the two code delays (chips) of the noise correlators of `prn`.
#[pyfunction]
fn block_quiet_shifts(prn: u8) -> PyResult<(usize, usize)> {
    let [a, b] = quiet_shifts(prn).map_err(PyValueError::new_err)?;
    Ok((a, b))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(block_correlate_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(block_search, m)?)?;
    m.add_function(wrap_pyfunction!(block_find_peak, m)?)?;
    m.add_function(wrap_pyfunction!(block_find_peaks, m)?)?;
    m.add_function(wrap_pyfunction!(block_quiet_shifts, m)?)?;
    Ok(())
}
