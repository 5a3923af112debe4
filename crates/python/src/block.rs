//! Bindings of indoorgnss_core::block (reference-assisted block processing).
use indoorgnss_core::block::bank::{correlate_jobs, quiet_shifts, Job, PeriodCorrelations};
use indoorgnss_core::block::search::{find_peak, search_blocks, BlockSpan};
use indoorgnss_core::block::{CodeComb, ReplicaSegment};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{check_columns, check_equal_lengths, column, contiguous};
use crate::errors::{check_size, configuration_error};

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

/// One job of `block_correlate_jobs`, read from its dict: the replica segments, the PRN's code comb
/// and the rest of the job's fields.
struct JobArgs {
    prn: u8,
    segments: Vec<ReplicaSegment>,
    end_sample: u64,
    streams: Vec<usize>,
    if_hz: f64,
}

/// The keys of a job dict.
const JOB_KEYS: [&str; 9] = [
    "prn",
    "start_sample",
    "code_phase_chips",
    "code_rate_cps",
    "carrier_cycles",
    "carrier_freq_hz",
    "end_sample",
    "streams",
    "if_hz",
];

fn job_from_dict(job: &Bound<'_, PyDict>) -> PyResult<JobArgs> {
    const TABLE: &str = "block job";
    check_columns(job, TABLE, &JOB_KEYS)?;
    let scalar = |name: &str| -> PyResult<Bound<'_, PyAny>> {
        job.get_item(name)?
            .ok_or_else(|| configuration_error(format!("{TABLE}: {name} is missing")))
    };
    let wrong = |name: &str| configuration_error(format!("{TABLE}: {name} has the wrong type"));
    let prn: u8 = scalar("prn")?.extract().map_err(|_| wrong("prn"))?;
    let end_sample: u64 = scalar("end_sample")?
        .extract()
        .map_err(|_| wrong("end_sample"))?;
    let streams: Vec<usize> = scalar("streams")?.extract().map_err(|_| wrong("streams"))?;
    let if_hz: f64 = scalar("if_hz")?.extract().map_err(|_| wrong("if_hz"))?;
    let start = column::<u64>(job, TABLE, "start_sample")?;
    let code = column::<f64>(job, TABLE, "code_phase_chips")?;
    let rate = column::<f64>(job, TABLE, "code_rate_cps")?;
    let cycles = column::<f64>(job, TABLE, "carrier_cycles")?;
    let freq = column::<f64>(job, TABLE, "carrier_freq_hz")?;
    let n = check_equal_lengths(
        TABLE,
        &[
            ("start_sample", start.len()),
            ("code_phase_chips", code.len()),
            ("code_rate_cps", rate.len()),
            ("carrier_cycles", cycles.len()),
            ("carrier_freq_hz", freq.len()),
        ],
    )?;
    let segments = (0..n)
        .map(|i| ReplicaSegment {
            start_sample: start[i],
            code_phase_chips: code[i],
            code_rate_cps: rate[i],
            carrier_cycles: cycles[i],
            carrier_freq_hz: freq[i],
        })
        .collect();
    Ok(JobArgs {
        prn,
        segments,
        end_sample,
        streams,
        if_hz,
    })
}

/// block_correlate_jobs(streams, first_sample, fs_hz, jobs, code_span_chips, code_step_chips) -> list (one per job) of
/// lists (one per stream of the job) of dicts of epoch_sample (float64, per period), samples (uint32), values
/// (complex64, periods × offsets), noise (complex64, periods × 2), offsets_chips (float64).
///
/// Per-code-period correlations of streams on one clock (complex64 arrays, or int16 arrays of shape
/// (samples, 2): interleaved I/Q as recorded; equal lengths, stream indices first_sample..) with the
/// replicas of several satellites, at a comb of code-delay offsets ±code_span_chips in steps of
/// code_step_chips and at two noise delays. Each job is a dict of prn, the replica's piecewise-linear
/// NCO segments as columns start_sample (uint64), code_phase_chips, code_rate_cps, carrier_cycles,
/// carrier_freq_hz (float64; one element per segment, the last ending at end_sample), end_sample,
/// streams (the indices of the streams it is correlated with) and if_hz (those streams' IF).
/// The streams are mixed down by their IF once for all the jobs, and each replica's residual carrier is
/// applied per chip (`indoorgnss_core::block::bank::correlate_periods`); the satellites take turns over
/// short stretches of the samples, which stay in the processor's cache. The GIL is released meanwhile.
#[pyfunction]
fn block_correlate_jobs<'py>(
    py: Python<'py>,
    streams: Vec<Bound<'py, PyAny>>,
    first_sample: u64,
    fs_hz: f64,
    jobs: Vec<Bound<'py, PyDict>>,
    code_span_chips: f64,
    code_step_chips: f64,
) -> PyResult<Vec<Vec<Bound<'py, PyDict>>>> {
    let jobs: Vec<JobArgs> = jobs.iter().map(job_from_dict).collect::<PyResult<_>>()?;
    let combs: Vec<CodeComb> = jobs
        .iter()
        .map(|job| {
            CodeComb::new(job.prn, code_span_chips, code_step_chips).map_err(configuration_error)
        })
        .collect::<PyResult<_>>()?;
    let core_jobs: Vec<Job> = jobs
        .iter()
        .map(|job| Job {
            prn: job.prn,
            segments: &job.segments,
            end_sample: job.end_sample,
            streams: job.streams.clone(),
            if_hz: job.if_hz,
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
            return Err(configuration_error(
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
        return Err(configuration_error(
            "streams must all be complex64 arrays, or all int16 arrays of shape (samples, 2)",
        ));
    }
    .map_err(configuration_error)?;
    outs.into_iter()
        .zip(&combs)
        .map(|(job, comb)| {
            job.into_iter()
                .map(|out| period_dict(py, out, comb))
                .collect()
        })
        .collect()
}

/// block_search(values, wipe, times_s, blocks, doppler_offsets_hz, subblock_periods) -> float32 array
/// (blocks × dopplers × offsets) of coherent energies.
///
/// `blocks` is a dict of the columns first_period and periods (uint64): block b is periods
/// first_period[b]..first_period[b] + periods[b] of `values` (periods × offsets). For each block: the
/// correlations times the wipe phasors, summed over sub-blocks of `subblock_periods` and transformed
/// onto the Doppler offsets relative to the block's mid time. The GIL is released meanwhile.
#[pyfunction]
fn block_search<'py>(
    py: Python<'py>,
    values: PyReadonlyArray2<'py, Complex32>,
    wipe: PyReadonlyArray1<'py, Complex32>,
    times_s: PyReadonlyArray1<'py, f64>,
    blocks: &Bound<'py, PyDict>,
    doppler_offsets_hz: PyReadonlyArray1<'py, f64>,
    subblock_periods: usize,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    const TABLE: &str = "block";
    let codes = values.as_array().shape()[1];
    let values = contiguous(&values);
    check_columns(blocks, TABLE, &["first_period", "periods"])?;
    let first = column::<u64>(blocks, TABLE, "first_period")?;
    let count = column::<u64>(blocks, TABLE, "periods")?;
    check_equal_lengths(
        TABLE,
        &[("first_period", first.len()), ("periods", count.len())],
    )?;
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
    check_size(
        "block_search grid",
        blocks
            .len()
            .saturating_mul(dopplers.len())
            .saturating_mul(codes),
    )?;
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
        .map_err(configuration_error)?;
    let grid =
        numpy::ndarray::Array3::from_shape_vec((blocks.len(), dopplers.len(), codes), energies)
            .expect("grid shape");
    Ok(PyArray3::from_owned_array(py, grid))
}

/// block_find_peaks(grids) -> dict of doppler_index, code_index (uint64), energy, doppler_fraction,
/// code_fraction (float64) and on_edge (bool), each an array with one element per grid of a blocks ×
/// dopplers × offsets float32 array: the maximum of each grid and its parabolic refinement in grid
/// steps (`indoorgnss_core::block::search::find_peak`). The GIL is released meanwhile.
#[pyfunction]
fn block_find_peaks<'py>(
    py: Python<'py>,
    grids: numpy::PyReadonlyArray3<'py, f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = grids.as_array().shape().to_vec();
    let data = contiguous(&grids);
    let cells = shape[1] * shape[2];
    if shape[0] > 0 && cells == 0 {
        return Err(configuration_error(format!(
            "block_find_peaks: grids of {} × {} cells have no maximum",
            shape[1], shape[2]
        )));
    }
    let peaks = py
        .detach(|| {
            data.chunks_exact(cells.max(1))
                .take(shape[0])
                .map(|grid| find_peak(grid, shape[1], shape[2]))
                .collect::<Result<Vec<_>, _>>()
        })
        .map_err(configuration_error)?;
    let result = PyDict::new(py);
    macro_rules! column {
        ($name:literal, $f:expr) => {
            result.set_item(
                $name,
                peaks.iter().map($f).collect::<Vec<_>>().into_pyarray(py),
            )?
        };
    }
    column!("doppler_index", |p| p.doppler_index as u64);
    column!("code_index", |p| p.code_index as u64);
    column!("energy", |p| p.energy);
    column!("doppler_fraction", |p| p.doppler_fraction);
    column!("code_fraction", |p| p.code_fraction);
    column!("on_edge", |p| p.on_edge);
    Ok(result)
}

/// block_quiet_shifts(prn) -> int64 array of the two code delays (whole chips) of the noise
/// correlators of `prn`.
#[pyfunction]
fn block_quiet_shifts(py: Python<'_>, prn: u8) -> PyResult<Bound<'_, PyArray1<i64>>> {
    let shifts = quiet_shifts(prn).map_err(configuration_error)?;
    Ok(shifts.map(|s| s as i64).to_vec().into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(block_correlate_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(block_search, m)?)?;
    m.add_function(wrap_pyfunction!(block_find_peaks, m)?)?;
    m.add_function(wrap_pyfunction!(block_quiet_shifts, m)?)?;
    Ok(())
}
