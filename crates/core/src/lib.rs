//! indoorgnss-core: the per-sample and per-millisecond work of indoorgnss.
//!
//! Modules follow the data flow: [`codes`] (GPS C/A codes), [`replica`] (sampled code replicas),
//! [`samples`] (decoding raw IF sample bytes), [`synth`] (a test-signal generator), [`acquisition`]
//! (parallel code-phase search and detection), [`tracking`] (FLL/PLL/DLL channels), [`block`]
//! (reference-assisted block processing of a rover stream). The crate is usable and tested without Python; the
//! PyO3 bindings live in the `indoorgnss-python` crate.

pub mod acquisition;
pub mod block;
pub mod codes;
pub mod constants;
pub mod replica;
pub mod rng;
pub mod samples;
pub mod synth;
pub mod tracking;
