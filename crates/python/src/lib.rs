//! PyO3 bindings of indoorgnss-core: the extension module `indoorgnss._core`.
//!
//! The rules of the boundary, which every binding follows:
//!
//! - **Columns in, dict out.** Arguments are numpy arrays, plain numbers and dicts: a table (search
//!   spaces, satellites, signal paths, replica segments) is a dict of equal-length 1-D arrays, a
//!   configuration a dict of its fields. Results are a dict of arrays (or a list of such dicts, one
//!   documented record each), never a positional tuple.
//! - **Each configuration defined once.** A Rust configuration struct is listed once, in
//!   [`records`], which generates the dict-to-struct and struct-to-dict conversions from that one
//!   field list (the compiler checks it names every field). Python asks for the field names and
//!   defaults with `config_fields(name)` and `default_config(name)`, and its tests check its own
//!   records against them; an unknown key is refused.
//! - **Errors are the project's errors.** Every error raised here is an
//!   `indoorgnss.errors.ConfigurationError` (a parameter outside what the algorithm accepts) or
//!   `InputFileError` (data that contradicts its description), with a message that says what to fix.
//!   Inputs are checked in Rust (NaN, infinities, zero or negative sizes, absurd grid sizes) so that
//!   no panic is reachable from Python.
//! - **The GIL is released in every long call** (`py.detach`: the search, the correlators, the
//!   synthesis, the decoders), so that Python threads run meanwhile.
//! - **One file per core module**: `acquisition`, `block`, `codes`, `replica`, `samples`, `synth`,
//!   `tracking` bind the core module of the same name; `arrays`, `errors` and `records` are the
//!   shared conversions.

use pyo3::prelude::*;

mod acquisition;
mod arrays;
mod block;
mod codes;
mod errors;
mod records;
mod replica;
mod samples;
mod synth;
mod tracking;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    records::register(m)?;
    codes::register(m)?;
    replica::register(m)?;
    samples::register(m)?;
    synth::register(m)?;
    acquisition::register(m)?;
    tracking::register(m)?;
    block::register(m)?;
    Ok(())
}
