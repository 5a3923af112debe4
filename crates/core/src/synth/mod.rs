//! Signal synthesis: a test-signal generator ([`tone`]) and the simulator's path synthesizer.

pub mod paths;
pub mod tone;

pub use tone::*;
