"""IF sample recordings: named sample formats, ION metadata, and streamed reading by time.

``open_if`` opens a recording and returns an ``IfSource``: its sampling rate, IF, sample count and
duration, and ``read(start_s, duration_s)`` / ``chunks(chunk_s, ...)`` that return complex64 numpy
arrays. The file is mapped with ``numpy.memmap`` and only the bytes asked for are decoded (by the Rust
decoder ``indoorgnss._core.decode_samples``), so recordings larger than memory work.

A recording's layout is either a named format with the sampling rate and IF given by the caller::

    src = open_if("L1_20211125_004000_12MHz_I.bin", fs_hz=12e6, if_hz=3e6, sample_format="int8")

or an ION GNSS SDR metadata file (``.sdrx``/``.smfx``), which gives the layout, rate and frequencies::

    src = open_if("20170911_1118Z.dat", metadata="20170911_1118Z.sdrx")
    src = open_if("SX3_AltBOC_DualRF.smfx", stream="ANT1-E1L1")   # the metadata maps streams to files

Named formats (``SAMPLE_FORMATS``): ``int8`` (real), ``int8-iq``, ``int16-iq`` (little-endian),
``float32-iq``, ``2bit`` (real, 4 samples a byte, first in the most significant bits, two's complement
adjusted: value x is level 2x+1, i.e. ±1, ±3), ``1bit`` (8 samples a byte, most significant bit first,
bit 0 → +1, bit 1 → −1). ``conjugate=True`` returns I − jQ (the PocketSDR convention). See
docs/if-input.md for the layout model.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.io import ion_metadata as ion
from indoorgnss.io.sample_format import SAMPLE_FORMATS, SampleFormat
from indoorgnss.io.sources import SampleSource


class IfSource(SampleSource):
    """One stream of an IF recording, read by time through a memory map. Use ``open_if`` to make one.

    Attributes: ``path``, ``fs_hz``, ``if_hz``, ``center_frequency_hz`` (None where unknown),
    ``is_complex``, ``sample_format``, ``conjugate``, ``stream_id`` (ION streams), ``sample_count``,
    ``duration_s``.
    """

    def __init__(
        self,
        path: Path,
        sample_format: SampleFormat,
        fs_hz: float,
        if_hz: float,
        center_frequency_hz: float | None = None,
        conjugate: bool = False,
        negate: bool = False,
        header_bytes: int = 0,
        footer_bytes: int = 0,
        stream_id: str | None = None,
        metadata_path: Path | None = None,
        chunk_count: int | None = None,
    ):
        self.path = path
        self.sample_format = sample_format
        self.fs_hz = float(fs_hz)
        self.if_hz = float(if_hz)
        self.center_frequency_hz = center_frequency_hz
        self.conjugate = bool(conjugate)
        self.negate = bool(negate)
        self.stream_id = stream_id
        self.metadata_path = metadata_path
        self.header_bytes = header_bytes
        size = path.stat().st_size
        data = size - header_bytes - footer_bytes
        if chunk_count is None:
            chunk = sample_format.chunk_bytes
            if data % chunk:
                raise InputFileError(
                    f"{path}: {data} bytes are not a whole number of samples of format {sample_format.name!r} "
                    f"({chunk} bytes a chunk of {sample_format.samples_per_chunk} sample(s)): "
                    f"{data % chunk} byte(s) left over"
                )
            chunk_count = data // chunk
        self.chunk_count = chunk_count
        self.sample_count = chunk_count * sample_format.samples_per_chunk
        self._map: np.memmap | None = None

    # -- properties ------------------------------------------------------------------------------
    @property
    def is_complex(self) -> bool:
        return self.sample_format.is_complex

    def __repr__(self) -> str:
        stream = f" stream {self.stream_id!r}" if self.stream_id else ""
        return (
            f"IfSource({str(self.path)!r}{stream}: {self.sample_format.name}, fs {self.fs_hz:g} Hz, "
            f"IF {self.if_hz:g} Hz, {self.sample_count} samples, {self.duration_s:.6g} s)"
        )

    # -- reading ---------------------------------------------------------------------------------
    def _bytes(self) -> np.memmap:
        if self._map is None:
            n = self.chunk_count * self.sample_format.chunk_bytes
            self._map = np.memmap(self.path, dtype=np.uint8, mode="r", offset=self.header_bytes, shape=(n,))
        return self._map

    def close(self) -> None:
        """Release the memory map (reading again reopens it)."""
        self._map = None

    def __enter__(self) -> IfSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def sample_index(self, time_s: float, what: str = "start_s") -> int:
        """The sample at ``time_s`` from the start of the recording (rounded to the nearest sample)."""
        if not math.isfinite(time_s) or time_s < 0:
            raise ConfigurationError(f"{what} is {time_s} s, expected a time of zero or more seconds")
        index = int(round(time_s * self.fs_hz))
        if index > self.sample_count:
            raise ConfigurationError(
                f"{what} {time_s} s is past the end of {self.path.name} ({self.duration_s:.6g} s, "
                f"{self.sample_count} samples)"
            )
        return index

    def read_samples(self, start: int, count: int) -> np.ndarray:
        """``count`` samples from sample ``start``, as complex64."""
        if start < 0 or count < 0 or start + count > self.sample_count:
            raise ConfigurationError(
                f"samples {start} to {start + count} are outside {self.path.name}, which holds "
                f"{self.sample_count} samples ({self.duration_s:.6g} s)"
            )
        if count == 0:
            return np.zeros(0, dtype=np.complex64)
        spc = self.sample_format.samples_per_chunk
        cb = self.sample_format.chunk_bytes
        first = start // spc
        last = -(-(start + count) // spc)
        raw = np.asarray(self._bytes()[first * cb : last * cb])
        try:
            out = self.sample_format.decode(raw, self.conjugate)
        except ValueError as e:
            raise InputFileError(f"{self.path}: {e}") from None
        skip = start - first * spc
        out = out[skip : skip + count]
        if self.negate:
            out = -out
        return out

    def read_iq16(self, start: int, count: int) -> np.ndarray | None:
        """``count`` samples from sample ``start`` as they are recorded, an int16 array of shape (count, 2)
        (I, Q) viewing the file without a copy, when the stream is int16-iq and needs no sign change; None
        otherwise (use ``read_samples``)."""
        int16_iq = SAMPLE_FORMATS["int16-iq"]
        if replace(self.sample_format, name=int16_iq.name) != int16_iq or self.conjugate or self.negate:
            return None
        if start < 0 or count < 0 or start + count > self.sample_count:
            raise ConfigurationError(
                f"samples {start} to {start + count} are outside {self.path.name}, which holds "
                f"{self.sample_count} samples ({self.duration_s:.6g} s)"
            )
        return self._bytes()[4 * start : 4 * (start + count)].view(np.int16).reshape(count, 2)

    def read(self, start_s: float = 0.0, duration_s: float | None = None) -> np.ndarray:
        """The samples from ``start_s`` for ``duration_s`` seconds (to the end if None), as complex64."""
        start = self.sample_index(start_s)
        if duration_s is None:
            count = self.sample_count - start
        else:
            if not math.isfinite(duration_s) or duration_s < 0:
                raise ConfigurationError(f"duration_s is {duration_s} s, expected zero or more seconds")
            count = int(round(duration_s * self.fs_hz))
            if start + count > self.sample_count:
                raise ConfigurationError(
                    f"{duration_s} s from {start_s} s goes past the end of {self.path.name} "
                    f"({self.duration_s:.6g} s, {self.sample_count} samples)"
                )
        return self.read_samples(start, count)

    def chunks(self, chunk_s: float, start_s: float = 0.0, duration_s: float | None = None) -> Iterator[np.ndarray]:
        """Consecutive blocks of ``chunk_s`` seconds (the last one may be shorter) covering
        [``start_s``, ``start_s + duration_s``) (or to the end) exactly once."""
        if not math.isfinite(chunk_s) or chunk_s <= 0:
            raise ConfigurationError(f"chunk_s is {chunk_s} s, expected a positive duration")
        step = int(round(chunk_s * self.fs_hz))
        if step < 1:
            raise ConfigurationError(f"chunk_s {chunk_s} s is shorter than one sample at {self.fs_hz:g} Hz")
        start = self.sample_index(start_s)
        if duration_s is None:
            stop = self.sample_count
        else:
            if not math.isfinite(duration_s) or duration_s < 0:
                raise ConfigurationError(f"duration_s is {duration_s} s, expected zero or more seconds")
            stop = start + int(round(duration_s * self.fs_hz))
            if stop > self.sample_count:
                raise ConfigurationError(
                    f"{duration_s} s from {start_s} s goes past the end of {self.path.name} "
                    f"({self.duration_s:.6g} s, {self.sample_count} samples)"
                )
        return self._chunks(start, stop, step)

    def _chunks(self, start: int, stop: int, step: int) -> Iterator[np.ndarray]:
        for first in range(start, stop, step):
            yield self.read_samples(first, min(step, stop - first))


def _check_data_file(path: Path) -> None:
    if not path.exists():
        raise InputFileError(f"{path}: IF sample file not found")
    if path.is_dir():
        raise InputFileError(f"{path}: is a folder, expected an IF sample file")
    if not os.access(path, os.R_OK):
        raise InputFileError(f"{path}: IF sample file is not readable")


def _check_rate(name: str, value: float | None, positive: bool) -> None:
    if value is None:
        return
    try:
        ok = math.isfinite(float(value)) and (float(value) > 0 if positive else True)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigurationError(f"{name} is {value!r}, expected a {'positive ' if positive else ''}frequency in Hz")


def open_if(
    path: str | os.PathLike,
    *,
    fs_hz: float | None = None,
    if_hz: float | None = None,
    sample_format: str | SampleFormat | None = None,
    conjugate: bool = False,
    metadata: str | os.PathLike | None = None,
    stream: str | None = None,
    center_frequency_hz: float | None = None,
) -> IfSource:
    """Open one stream of an IF recording.

    Either ``sample_format`` (a name of ``SAMPLE_FORMATS`` or a ``SampleFormat``) with ``fs_hz``
    (and ``if_hz``; 0 by default for complex formats), or ION metadata: ``metadata`` names the
    ``.sdrx``/``.smfx`` file, or ``path`` is the metadata file itself. With metadata, ``stream``
    picks a stream by id (needed where the file or metadata has several); ``fs_hz``/``if_hz`` given
    as well override the metadata's. ``conjugate`` returns I − jQ.
    """
    _check_rate("fs_hz", fs_hz, True)
    _check_rate("if_hz", if_hz, False)
    path = Path(path)
    if metadata is None and ion.is_metadata_path(path):
        metadata, data_path = path, None
    else:
        data_path = path
    if metadata is None:
        return _open_named_format(data_path, fs_hz, if_hz, sample_format, conjugate, stream, center_frequency_hz)
    if sample_format is not None:
        raise ConfigurationError(
            "give either sample_format or ION metadata, not both: the metadata defines the sample layout"
        )
    return _open_ion_stream(metadata, data_path, fs_hz, if_hz, conjugate, stream, center_frequency_hz)


def _open_named_format(
    data_path: Path,
    fs_hz: float | None,
    if_hz: float | None,
    sample_format: str | SampleFormat | None,
    conjugate: bool,
    stream: str | None,
    center_frequency_hz: float | None,
) -> IfSource:
    """`open_if` without metadata: the caller gives the format, the sampling rate and (for real samples)
    the IF."""
    if stream is not None:
        raise ConfigurationError(
            f"stream {stream!r} was given without ION metadata: streams are named by a .sdrx/.smfx file (metadata=...)"
        )
    if data_path is not None:
        _check_data_file(data_path)
    if sample_format is None:
        beside = ion.find_metadata_beside(data_path)
        hint = f"; metadata beside it: {', '.join(p.name for p in beside)} (metadata=...)" if beside else ""
        raise ConfigurationError(
            f"{data_path}: give the sample format (one of {', '.join(SAMPLE_FORMATS)}) and fs_hz, or an "
            f"ION metadata file{hint}"
        )
    fmt = sample_format if isinstance(sample_format, SampleFormat) else SampleFormat.from_name(sample_format)
    if fs_hz is None:
        raise ConfigurationError(f"{data_path}: give the sampling rate fs_hz (or an ION metadata file)")
    if if_hz is None:
        if not fmt.is_complex:
            raise ConfigurationError(f"{data_path}: real samples ({fmt.name}) need the intermediate frequency if_hz")
        if_hz = 0.0
    return IfSource(data_path, fmt, fs_hz, if_hz, center_frequency_hz, conjugate)


def _open_ion_stream(
    metadata: str | os.PathLike,
    data_path: Path | None,
    fs_hz: float | None,
    if_hz: float | None,
    conjugate: bool,
    stream: str | None,
    center_frequency_hz: float | None,
) -> IfSource:
    """`open_if` with ION metadata: the stream chosen (`_choose_stream`), its layout resolved, its data
    file found and checked against the layout; rates and centre frequency given override the metadata's."""
    md = ion.read_ion_metadata(metadata)
    if data_path is not None:
        _check_data_file(data_path)
    stream = _choose_stream(md, data_path, stream)
    resolved = md.resolve(stream)
    if data_path is None:
        if resolved.data_file is None:
            raise InputFileError(
                f"{md.path}: no <file> maps a data file to lane {resolved.lane_id!r} of stream {stream!r}"
            )
        data_path = resolved.data_file
        _check_data_file(data_path)
    chunk_count = resolved.check_file_size(data_path, data_path.stat().st_size)
    return IfSource(
        data_path,
        resolved.sample_format,
        fs_hz if fs_hz is not None else resolved.fs_hz,
        if_hz if if_hz is not None else resolved.if_hz,
        center_frequency_hz if center_frequency_hz is not None else resolved.center_frequency_hz,
        conjugate=bool(conjugate) != resolved.conjugate,
        negate=resolved.negate,
        header_bytes=resolved.header_bytes,
        footer_bytes=resolved.footer_bytes,
        stream_id=stream,
        metadata_path=md.path,
        chunk_count=chunk_count,
    )


def _choose_stream(md: ion.IonMetadata, data_path: Path | None, stream: str | None) -> str:
    """The stream to open: `stream`, checked to be in the data file where one is given; else the data
    file's only stream; else the metadata's only stream, or its only stream whose data file exists."""
    if data_path is not None:
        in_file = md.streams_of_file(data_path)
        if stream is None:
            if len(in_file) != 1:
                raise ConfigurationError(
                    f"{data_path}: the metadata {md.path.name} has {len(in_file)} streams in this file; choose one "
                    f"with stream= ({', '.join(repr(s) for s in in_file)})"
                )
            return in_file[0]
        if stream not in in_file:
            md.lane_of_stream(stream)  # the error listing the ids, where the stream does not exist at all
            raise InputFileError(
                f"{data_path}: stream {stream!r} of {md.path.name} is not in this file, whose lane holds "
                f"{', '.join(repr(s) for s in in_file)}"
            )
        return stream
    if stream is not None:
        return stream
    ids = md.stream_ids()
    with_file = [s for s in ids if (f := md.file_of_lane(md.lane_of_stream(s).id)) is not None and f.exists()]
    if len(ids) == 1:
        return ids[0]
    if len(with_file) == 1:
        return with_file[0]
    raise ConfigurationError(f"{md.path}: choose a stream with stream= (streams: {', '.join(repr(s) for s in ids)})")
