"""The SampleSource protocol: what an opened recording and an in-memory stream offer the receivers."""

from __future__ import annotations

import numpy as np

from indoorgnss.io.ifdata import open_if
from indoorgnss.io.sources import SampleSource


class _Samples(SampleSource):
    """An in-memory complex stream."""

    def __init__(self, samples: np.ndarray, fs_hz: float, if_hz: float):
        self.samples, self.fs_hz, self.if_hz, self.sample_count = samples, fs_hz, if_hz, samples.size

    def read_samples(self, start: int, count: int) -> np.ndarray:
        return self.samples[start : start + count]


def test_an_opened_recording_is_a_sample_source(tmp_path):
    path = tmp_path / "iq.bin"
    np.arange(40, dtype=np.int16).tofile(path)
    source = open_if(path, fs_hz=4.0, sample_format="int16-iq")
    assert isinstance(source, SampleSource)
    assert source.duration_s == 5.0
    assert source.read_iq16(1, 2).tolist() == [[2, 3], [4, 5]]


def test_a_subclass_gets_the_defaults_of_the_protocol():
    stream = _Samples(np.arange(8, dtype=np.complex64), fs_hz=2.0, if_hz=0.5)
    assert isinstance(stream, SampleSource)
    assert stream.duration_s == 4.0
    assert stream.read_iq16(0, 4) is None
    assert stream.read_samples(2, 3).tolist() == [2, 3, 4]


def test_an_object_without_the_samples_is_not_a_sample_source():
    assert not isinstance(np.zeros(4, np.complex64), SampleSource)
