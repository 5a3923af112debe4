"""Acquisition of GPS L1 C/A signals: the Python front of the Rust parallel code-phase search.

`acquire` searches Doppler and code delay for each PRN in a block of complex samples and decides
detection against a threshold set from a false-alarm probability (docs/acquisition.md). A cold search
covers ±`doppler_halfwidth_hz` and all 1023 chips; an assisted search (reacquisition, the rover of the
reference-rover receiver) covers only a window around a predicted Doppler and code delay.

Code phase convention: `code_phase_chips` is the code delay, the number of chips after the first
sample at which a C/A code epoch begins.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIP_RATE_CPS

GPS_PRNS = tuple(range(1, 33))


@dataclass(frozen=True)
class AcquisitionSettings:
    """Parameters of a search, shared by all PRNs."""

    coherent_ms: int = 1
    """Coherent integration time, ms (1 to 10)."""
    noncoherent: int = 10
    """Number of coherent sums added in power (at least 1)."""
    doppler_halfwidth_hz: float = 10_000.0
    """Half-width of the cold Doppler search, Hz."""
    doppler_step_hz: float | None = None
    """Doppler bin spacing, Hz; None matches it to the coherent time, 1/(2·T_coh)."""
    false_alarm_probability: float = 1e-3
    """Probability that the search of one PRN without signal declares a detection (an upper bound)."""
    cross_correlation_gap_db: float | None = 10.0
    """Check a detection for being the C/A cross-correlation of a stronger detected satellite when its
    C/N0 is at least this much lower (`flag_cross_correlations`). None disables the check."""

    def __post_init__(self) -> None:
        if not 1 <= self.coherent_ms <= 10:
            raise ConfigurationError(f"coherent integration must be 1 to 10 ms, not {self.coherent_ms}")
        if self.noncoherent < 1:
            raise ConfigurationError(f"non-coherent sums must be at least 1, not {self.noncoherent}")
        if not self.doppler_halfwidth_hz >= 0:
            raise ConfigurationError(f"the Doppler half-width must not be negative ({self.doppler_halfwidth_hz} Hz)")
        if self.doppler_step_hz is not None and not self.doppler_step_hz > 0:
            raise ConfigurationError(f"the Doppler step must be positive, not {self.doppler_step_hz} Hz")
        if not 0 < self.false_alarm_probability < 1:
            raise ConfigurationError(
                f"the false-alarm probability must be between 0 and 1, not {self.false_alarm_probability}"
            )

    @property
    def duration_s(self) -> float:
        """Length of signal the search reads, s."""
        return self.coherent_ms * self.noncoherent * 1e-3

    @property
    def step_hz(self) -> float:
        """The Doppler bin spacing in use, Hz."""
        return self.doppler_step_hz or 1.0 / (2.0 * self.coherent_ms * 1e-3)


@dataclass(frozen=True)
class AssistWindow:
    """A predicted Doppler and code delay, and the window around them that an assisted search covers."""

    prn: int
    doppler_hz: float
    doppler_halfwidth_hz: float
    code_phase_chips: float | None = None
    """Predicted code delay, chips; None searches every delay."""
    code_halfwidth_chips: float = 0.0


@dataclass
class AcquisitionResult:
    """The outcome of searching one PRN."""

    prn: int
    detected: bool
    doppler_hz: float
    code_phase_chips: float
    code_phase_samples: float
    cn0_dbhz: float
    metric: float
    """Peak over the noise floor: the test statistic."""
    threshold: float
    """Threshold on `metric` for the search's false-alarm probability."""
    cells: int
    effective_noncoherent: float
    """Degrees of freedom of the noise law behind the threshold (K for white noise; less with spurs)."""
    doppler_bins_hz: np.ndarray = field(repr=False)
    surface: np.ndarray | None = field(default=None, repr=False)
    """Doppler bins × code delays (samples of one code period), when kept."""
    cross_correlation_of: int | None = None
    """The stronger PRN whose cross-correlation this peak is, when the detection was rejected as one."""

    def to_record(self) -> dict:
        """The result as a JSON-ready dict (without the surface)."""
        record = asdict(self)
        record.pop("surface")
        record.pop("doppler_bins_hz")
        for key, value in record.items():
            if isinstance(value, float) and not math.isfinite(value):
                record[key] = None
        return record


def predicted_cross_correlation(
    strong: AcquisitionResult, weak: AcquisitionResult, fs_hz: float, coherent_ms: int
) -> float:
    """Normalized correlation |ρ| of the strong satellite's signal (its code at its delay and Doppler)
    with the weak PRN's replica at the weak peak's delay and Doppler, over one coherent window."""
    from indoorgnss import _core

    count = int(round(coherent_ms * 1e-3 * fs_hz))
    t = np.arange(count) / fs_hz
    strong_code = _core.sample_code(strong.prn, fs_hz, -strong.code_phase_chips, CA_CHIP_RATE_CPS, count)
    weak_code = _core.sample_code(weak.prn, fs_hz, -weak.code_phase_chips, CA_CHIP_RATE_CPS, count)
    rotation = np.exp(2j * np.pi * (strong.doppler_hz - weak.doppler_hz) * t)
    return float(np.abs(np.mean(strong_code * weak_code * rotation)))


CROSS_CORRELATION_MARGIN_DB = 10.0
"""How far above the predicted cross-correlation power a weak peak may read and still be taken for one:
a cross-correlation peak is also the maximum over many noisy cells, which biases its C/N0 up (measured
2 to 9 dB above the prediction in tests/receiver/test_acquisition.py and on the CODC and IFEN
recordings), while the genuine satellites there read 20 dB and more above it."""


def flag_cross_correlations(results: list[AcquisitionResult], settings: AcquisitionSettings, fs_hz: float) -> None:
    """Mark detections that stronger detected satellites' cross-correlations explain as not detected.

    C/A codes cross-correlate at up to −21 dB (most strongly when Dopplers differ by a whole kHz), so
    strong satellites raise false peaks for other PRNs that can pass the thermal-noise threshold. For a
    detection, every detected satellite at least `cross_correlation_gap_db` stronger contributes the
    predicted power ρ²·C/N0_strong at the weak peak's delay and Doppler. When the weak peak's C/N0 is
    within `CROSS_CORRELATION_MARGIN_DB` of the sum, the peak is rejected and `cross_correlation_of`
    names the largest contributor. A genuine satellite sits at a delay unrelated to the strong ones,
    where ρ² is far smaller.
    """
    gap = settings.cross_correlation_gap_db
    if gap is None:
        return
    detected = [r for r in results if r.detected and math.isfinite(r.cn0_dbhz)]
    margin = 10.0 ** (CROSS_CORRELATION_MARGIN_DB / 10.0)
    for weak in detected:
        contributions = {
            strong.prn: predicted_cross_correlation(strong, weak, fs_hz, settings.coherent_ms) ** 2
            * 10.0 ** (strong.cn0_dbhz / 10.0)
            for strong in detected
            if strong.cn0_dbhz - weak.cn0_dbhz >= gap
        }
        if contributions and 10.0 ** (weak.cn0_dbhz / 10.0) <= margin * sum(contributions.values()):
            weak.detected = False
            weak.cross_correlation_of = max(contributions, key=contributions.get)


def _search_columns(windows: Sequence[AssistWindow]) -> dict[str, np.ndarray]:
    return {
        "prn": np.array([w.prn for w in windows], dtype=np.uint8),
        "doppler_center_hz": np.array([w.doppler_hz for w in windows], dtype=np.float64),
        "doppler_halfwidth_hz": np.array([w.doppler_halfwidth_hz for w in windows], dtype=np.float64),
        "code_center_chips": np.array(
            [np.nan if w.code_phase_chips is None else w.code_phase_chips for w in windows], dtype=np.float64
        ),
        "code_halfwidth_chips": np.array([w.code_halfwidth_chips for w in windows], dtype=np.float64),
    }


def cold_windows(prns: Iterable[int], settings: AcquisitionSettings) -> list[AssistWindow]:
    """Search windows of a cold start: Doppler 0 ± the settings' half-width, every code delay."""
    return [AssistWindow(int(prn), 0.0, settings.doppler_halfwidth_hz) for prn in prns]


def acquire(
    samples: np.ndarray,
    fs_hz: float,
    if_hz: float,
    prns: Iterable[int] = GPS_PRNS,
    settings: AcquisitionSettings = AcquisitionSettings(),
    *,
    windows: Sequence[AssistWindow] | None = None,
    keep_surface: bool = False,
    threads: int = 0,
) -> list[AcquisitionResult]:
    """Search each PRN (or each assisted window) over the first `settings.duration_s` of `samples`.

    Returns one result per PRN with the refined Doppler and code delay of the correlation peak, the
    C/N0 estimated from the peak against the noise floor, and the detection decision. `threads` worker
    threads search PRNs in parallel (0: every core).
    """
    from indoorgnss import _core

    windows = list(windows) if windows is not None else cold_windows(prns, settings)
    for window in windows:
        if not 1 <= window.prn <= 37:
            raise ConfigurationError(f"PRN {window.prn} has no C/A code (1 to 37)")
    needed = int(round(settings.duration_s * fs_hz))
    samples = np.ascontiguousarray(samples, dtype=np.complex64)
    if samples.size < needed:
        raise ConfigurationError(
            f"acquisition of {settings.coherent_ms} ms x {settings.noncoherent} needs "
            f"{settings.duration_s * 1e3:.0f} ms of samples ({needed}), only {samples.size} given"
        )
    try:
        raw = _core.acquire(
            samples,
            float(fs_hz),
            float(if_hz),
            _search_columns(windows),
            {
                "coherent_ms": settings.coherent_ms,
                "noncoherent": settings.noncoherent,
                "doppler_step_hz": settings.doppler_step_hz,
                "false_alarm_probability": settings.false_alarm_probability,
                "keep_surface": keep_surface,
                "threads": int(threads),
            },
        )
    except ValueError as error:
        raise ConfigurationError(str(error)) from None
    results = [
        AcquisitionResult(
            prn=int(r["prn"]),
            detected=bool(r["detected"]),
            doppler_hz=float(r["doppler_hz"]),
            code_phase_chips=float(r["code_phase_chips"]),
            code_phase_samples=float(r["code_phase_samples"]),
            cn0_dbhz=float(r["cn0_dbhz"]),
            metric=float(r["metric"]),
            threshold=float(r["threshold"]),
            cells=int(r["cells"]),
            effective_noncoherent=float(r["effective_noncoherent"]),
            doppler_bins_hz=np.asarray(r["doppler_bins_hz"]),
            surface=r.get("surface"),
        )
        for r in raw
    ]
    flag_cross_correlations(results, settings, fs_hz)
    return results


def acquire_source(
    source,
    prns: Iterable[int] = GPS_PRNS,
    settings: AcquisitionSettings = AcquisitionSettings(),
    *,
    start_s: float = 0.0,
    windows: Sequence[AssistWindow] | None = None,
    keep_surface: bool = False,
) -> list[AcquisitionResult]:
    """Search an opened IF recording (`indoorgnss.io.ifdata.open_if`) from `start_s` seconds on."""
    available = source.duration_s - start_s
    if available + 0.5 / source.fs_hz < settings.duration_s:
        raise ConfigurationError(
            f"{source.path}: acquisition needs {settings.duration_s * 1e3:.0f} ms from {start_s} s, "
            f"but the recording has {max(available, 0) * 1e3:.1f} ms left"
        )
    samples = source.read(start_s, min(available, settings.duration_s + 2.0 / source.fs_hz))
    return acquire(samples, source.fs_hz, source.if_hz, prns, settings, windows=windows, keep_surface=keep_surface)
