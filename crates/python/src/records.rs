//! Configuration records across the boundary: each Rust configuration struct is listed once, by
//! [`boundary_record!`], which generates both directions (a Python dict of the fields to the struct,
//! and the struct to a dict). The struct literal and the destructuring pattern that the macro writes
//! name every field, so the compiler refuses a list that misses one. Python reads the field lists and
//! defaults through `config_fields(name)` and `default_config(name)`, and its tests compare its own
//! records with them.
use indoorgnss_core::acquisition::AcquisitionConfig;
use indoorgnss_core::samples::{Encoding, SampleLayout};
use indoorgnss_core::synth::paths::FrontEndConfig;
use indoorgnss_core::synth::ToneSignalConfig;
use indoorgnss_core::tracking::{DllDiscriminator, TrackingConfig};
use pyo3::conversion::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::configuration_error;

/// One field's value across the boundary.
pub trait FieldValue: Sized + Clone {
    fn from_py(value: &Bound<'_, PyAny>) -> PyResult<Self>;
    fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
}

macro_rules! plain_field {
    ($($t:ty),+) => {$(
        impl FieldValue for $t {
            fn from_py(value: &Bound<'_, PyAny>) -> PyResult<Self> {
                value.extract().map_err(|e| configuration_error(e))
            }
            fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                self.clone().into_bound_py_any(py)
            }
        }
    )+};
}
plain_field!(u8, u32, u64, usize, f64, bool, Option<f64>);

impl FieldValue for DllDiscriminator {
    fn from_py(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        match value.extract::<String>().ok().as_deref() {
            Some("envelope") => Ok(DllDiscriminator::Envelope),
            Some("power") => Ok(DllDiscriminator::Power),
            _ => Err(configuration_error(format!(
                "must be 'envelope' or 'power', not {value}"
            ))),
        }
    }
    fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let name = match self {
            DllDiscriminator::Envelope => "envelope",
            DllDiscriminator::Power => "power",
        };
        name.into_bound_py_any(py)
    }
}

impl FieldValue for Encoding {
    fn from_py(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name: String = value.extract().map_err(configuration_error)?;
        Encoding::from_name(&name).map_err(configuration_error)
    }
    fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.name().into_bound_py_any(py)
    }
}

/// A configuration struct that crosses the boundary as a dict of its fields.
pub trait BoundaryRecord: Sized {
    /// The name Python asks for it by (`config_fields(NAME)`).
    const NAME: &'static str;
    /// The fields, in declaration order.
    const FIELDS: &'static [&'static str];
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>>;
    /// The record from a dict: a missing field takes its value from `base` (the defaults), or is an
    /// error without one; an unknown key or a value of the wrong type is a `ConfigurationError`.
    fn from_dict(dict: &Bound<'_, PyDict>, base: Option<&Self>) -> PyResult<Self>;
}

/// Refuse keys that are not fields of `R`.
pub fn refuse_unknown<R: BoundaryRecord>(dict: &Bound<'_, PyDict>) -> PyResult<()> {
    for key in dict.keys() {
        let known = key
            .extract::<String>()
            .is_ok_and(|k| R::FIELDS.contains(&k.as_str()));
        if !known {
            return Err(configuration_error(format!(
                "unknown {} config field {}: the fields are {}",
                R::NAME,
                key.repr()?,
                R::FIELDS.join(", ")
            )));
        }
    }
    Ok(())
}

/// Field `name` of record `record` from `dict`, or `default` where the dict has none.
pub fn field<T: FieldValue>(
    dict: &Bound<'_, PyDict>,
    record: &str,
    name: &str,
    default: Option<&T>,
) -> PyResult<T> {
    match dict.get_item(name)? {
        Some(value) => T::from_py(&value)
            .map_err(|e| configuration_error(format!("{record} config {name}: {e}"))),
        None => default.cloned().ok_or_else(|| {
            configuration_error(format!("{record} config: the field {name} is missing"))
        }),
    }
}

/// Implement [`BoundaryRecord`] for a struct from its name and its complete field list.
macro_rules! boundary_record {
    ($name:literal, $ty:ty { $($field:ident),+ $(,)? }) => {
        impl $crate::records::BoundaryRecord for $ty {
            const NAME: &'static str = $name;
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),+];
            fn to_dict<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyDict>> {
                use pyo3::types::PyDictMethods;
                let Self { $($field),+ } = self;
                let dict = pyo3::types::PyDict::new(py);
                $(dict.set_item(stringify!($field), $crate::records::FieldValue::to_py($field, py)?)?;)+
                Ok(dict)
            }
            fn from_dict(
                dict: &pyo3::Bound<'_, pyo3::types::PyDict>,
                base: Option<&Self>,
            ) -> pyo3::PyResult<Self> {
                $crate::records::refuse_unknown::<Self>(dict)?;
                Ok(Self {
                    $($field: $crate::records::field(
                        dict,
                        $name,
                        stringify!($field),
                        base.map(|b| &b.$field),
                    )?,)+
                })
            }
        }
    };
}

boundary_record!(
    "tracking",
    TrackingConfig {
        fll_order,
        fll_bandwidth_hz,
        pll_order,
        pll_bandwidth_hz,
        dll_order,
        dll_bandwidth_hz,
        fll_assist_bandwidth_hz,
        pullin_fll_bandwidth_hz,
        pullin_dll_bandwidth_hz,
        pullin_ms,
        fll_min_ms,
        fll_lock_hold_ms,
        fll_timeout_ms,
        fli_lock_threshold,
        fli_loss_threshold,
        pli_lock_threshold,
        pli_loss_threshold,
        pll_lock_hold_ms,
        loss_hold_ms,
        cn0_lost_dbhz,
        lost_hold_ms,
        correlator_offset_chips,
        coherent_ms,
        bit_sync_bits,
        costas,
        dll_discriminator,
        indicator_time_ms,
        cn0_window_ms,
    }
);

boundary_record!(
    "acquisition",
    AcquisitionConfig {
        coherent_ms,
        noncoherent,
        doppler_step_hz,
        false_alarm_probability,
        keep_surface,
        threads,
    }
);

boundary_record!(
    "sample_layout",
    SampleLayout {
        chunk_bytes,
        word_bytes,
        little_endian,
        samples_per_chunk,
        bit_offset,
        quantization_bits,
        is_complex,
        encoding,
        reversed,
    }
);

boundary_record!(
    "tone_signal",
    ToneSignalConfig {
        fs_hz,
        if_hz,
        noise_sigma,
        seed,
    }
);

boundary_record!(
    "front_end",
    FrontEndConfig {
        fs_hz,
        if_hz,
        noise_sigma,
        seed,
        stream_id,
    }
);

/// A record from an optional dict: the defaults updated by the dict's fields.
pub fn with_defaults<R: BoundaryRecord + Default>(dict: Option<&Bound<'_, PyDict>>) -> PyResult<R> {
    let defaults = R::default();
    match dict {
        Some(d) => R::from_dict(d, Some(&defaults)),
        None => Ok(defaults),
    }
}

/// A record whose every field the dict must give.
pub fn complete<R: BoundaryRecord>(dict: &Bound<'_, PyDict>) -> PyResult<R> {
    R::from_dict(dict, None)
}

fn unknown_record(name: &str) -> PyErr {
    configuration_error(format!(
        "no configuration record {name:?}: the records are tracking, acquisition, sample_layout, \
         tone_signal, front_end"
    ))
}

/// config_fields(name) -> list of the field names of the Rust configuration record `name`
/// (tracking, acquisition, sample_layout, tone_signal, front_end), in declaration order.
#[pyfunction]
fn config_fields(name: &str) -> PyResult<Vec<&'static str>> {
    let fields = match name {
        TrackingConfig::NAME => TrackingConfig::FIELDS,
        AcquisitionConfig::NAME => AcquisitionConfig::FIELDS,
        SampleLayout::NAME => SampleLayout::FIELDS,
        ToneSignalConfig::NAME => ToneSignalConfig::FIELDS,
        FrontEndConfig::NAME => FrontEndConfig::FIELDS,
        _ => return Err(unknown_record(name)),
    };
    Ok(fields.to_vec())
}

/// default_config(name) -> dict of the Rust defaults of configuration record `name` (tracking or
/// acquisition: the records that have defaults).
#[pyfunction]
fn default_config<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    match name {
        TrackingConfig::NAME => TrackingConfig::default().to_dict(py),
        AcquisitionConfig::NAME => AcquisitionConfig::default().to_dict(py),
        _ => Err(unknown_record(name)),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(config_fields, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    Ok(())
}
