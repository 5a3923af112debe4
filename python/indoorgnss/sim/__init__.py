"""The simulator: scenarios (``scenario``) and named presets (``presets``), the constellation
(``constellation``), the rover antenna's motion and truth trajectory (``motion``), the indoor channel
(``channel``), the shared receiver oscillator (``oscillator``), the IF engine (``paths``) and the
orchestration that writes the reference and rover IF streams, their ION metadata and the truth
(``simulate``); and a minimal constant-Doppler signal generator for tests and benchmarks (``tone_signal``)."""
