"""Sample formats: where one stream's samples sit in a recording's bytes, and their decoding.

A ``SampleFormat`` is the layout the Rust decoder ``indoorgnss._core.decode_samples`` reads (its
``SampleLayout``); ``SAMPLE_FORMATS`` names the common ones. ION metadata (``io.ion_metadata``) derives a
``SampleFormat`` for each of its streams; ``io.ifdata`` reads recordings in either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from indoorgnss.errors import ConfigurationError

ENCODINGS = ("TC", "TCA", "OB", "OBA", "SM", "SMA", "FP")


@dataclass(frozen=True)
class SampleFormat:
    """Where one stream's samples sit in a recording's repeating chunks (the Rust ``SampleLayout``).

    A chunk is ``chunk_bytes`` bytes in words of ``word_bytes`` (assembled little- or big-endian); its
    bit string is the words in order, most significant bit first. Sample ``i`` takes
    ``quantization_bits`` (twice for I then Q when ``is_complex``) at ``bit_offset + i * bits_per_sample``,
    or counted from the last field when ``reversed``. ``encoding`` turns each component into a number.
    """

    name: str
    chunk_bytes: int
    word_bytes: int
    little_endian: bool
    samples_per_chunk: int
    bit_offset: int
    quantization_bits: int
    is_complex: bool
    encoding: str
    reversed: bool = False

    @property
    def bits_per_sample(self) -> int:
        return self.quantization_bits * (2 if self.is_complex else 1)

    @classmethod
    def from_name(cls, name: str) -> SampleFormat:
        key = str(name).strip().lower().replace("_", "-")
        if key not in SAMPLE_FORMATS:
            raise ConfigurationError(f"unknown sample format {name!r}: expected one of {', '.join(SAMPLE_FORMATS)}")
        return SAMPLE_FORMATS[key]

    def decode(self, raw: np.ndarray, conjugate: bool = False) -> np.ndarray:
        """Decode raw bytes (a whole number of chunks) into complex64 samples."""
        from indoorgnss import _core

        raw = np.ascontiguousarray(raw, dtype=np.uint8).reshape(-1)
        layout = {name: getattr(self, name) for name in _core.config_fields("sample_layout")}
        return _core.decode_samples(raw, layout, bool(conjugate))


SAMPLE_FORMATS: dict[str, SampleFormat] = {
    "int8": SampleFormat("int8", 1, 1, True, 1, 0, 8, False, "TC"),
    "int8-iq": SampleFormat("int8-iq", 2, 1, True, 1, 0, 8, True, "TC"),
    "int16-iq": SampleFormat("int16-iq", 4, 2, True, 1, 0, 16, True, "TC"),
    "float32-iq": SampleFormat("float32-iq", 8, 4, True, 1, 0, 32, True, "FP"),
    "2bit": SampleFormat("2bit", 1, 1, True, 4, 0, 2, False, "TCA"),
    "1bit": SampleFormat("1bit", 1, 1, True, 8, 0, 1, False, "TCA"),
}
