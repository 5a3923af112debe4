"""The interface of a stream of IF samples, as the receivers read it.

``SampleSource`` is what tracking and block processing need of a stream: its sampling rate, IF, length
and samples by index. ``io.ifdata.IfSource`` (an opened recording) implements it; in-memory and
synthetic streams (the tests' and benchmarks' fakes) implement it too, by subclassing it, which gives
them its defaults (``read_iq16`` returning None, ``duration_s``).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class SampleSource(Protocol):
    """One stream of IF samples on the receiver's clock, read by sample index."""

    fs_hz: float
    """Sampling rate, Hz."""
    if_hz: float
    """Intermediate frequency: where a signal at zero Doppler sits in the samples, Hz."""
    sample_count: int
    """Samples in the stream."""

    def read_samples(self, start: int, count: int) -> np.ndarray:
        """`count` samples from sample index `start`, complex64."""
        ...

    def read_iq16(self, start: int, count: int) -> np.ndarray | None:
        """`count` samples from sample index `start` as they are stored, an int16 array of shape (count, 2)
        (I, Q), where the stream is stored so (the block-processing bank then reads them without a
        conversion); None otherwise, which is the default."""
        return None

    @property
    def duration_s(self) -> float:
        """Length of the stream, s."""
        return self.sample_count / self.fs_hz
