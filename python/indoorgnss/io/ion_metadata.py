"""ION GNSS SDR metadata files (``.sdrx``, ``.smfx``): what an IF recording's bytes mean.

The ION GNSS SDR Sampled Data Metadata Standard describes a recording as *lanes* (one per data file);
a lane is a sequence of *blocks* (``cycles`` repetitions of its chunks between ``sizeheader`` and
``sizefooter`` bytes); a block holds *chunks* (``countwords`` words of ``sizeword`` bytes, ``endian``);
a chunk holds *lumps* (repeated as often as they fit), and a lump holds the *streams*: each stream
takes ``packedbits`` bits a lump for ``ratefactor`` samples of ``quantization`` bits a component
(``format`` IF = real, IQ = complex), encoded by ``encoding`` (TC, TCA, OB, OBA, SM, SMA, FP). A
stream's sampling rate is its system's ``freqbase`` times ``ratefactor``; its band gives the centre
frequency and the ``translatedfreq`` (the IF) in the units of their ``format`` attribute (Hz, kHz,
MHz, GHz). ``<file>`` elements map data files (``<url>``, relative to the metadata file) to lanes.

``read_ion_metadata`` parses a file with the standard library into the dataclasses below, and
``IonMetadata.resolve(stream_id)`` turns one stream into an ``IonStreamLayout``: the decoder's
layout (``indoorgnss.io.sample_format.SampleFormat``), sampling rate, IF and data file. The bit conventions
follow the standard's reference converter: bits are counted from the most significant bit of the
first word; ``shift="Right"`` puts a stream's first sample in its last (least significant) field;
``alignment="Right"`` right-aligns samples in a field wider than they need; ``padding="Head"`` puts a
chunk's unused bits first; ``wordshift="Right"`` reverses the order of a chunk's words.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from indoorgnss.errors import InputFileError
from indoorgnss.io.sample_format import ENCODINGS, SampleFormat

METADATA_SUFFIXES = (".sdrx", ".smfx", ".xml")

_FREQUENCY_UNITS = {"hz": 1.0, "khz": 1e3, "mhz": 1e6, "ghz": 1e9}
_DURATION_UNITS = {
    "sec": 1.0,
    "s": 1.0,
    "msec": 1e-3,
    "ms": 1e-3,
    "usec": 1e-6,
    "us": 1e-6,
    "nsec": 1e-9,
    "ns": 1e-9,
    "psec": 1e-12,
    "ps": 1e-12,
}
# Sample formats: complex or real; whether Q (or the real value) is negated; whether I is negated.
_FORMATS = {  # name: (is_complex, negate_q, negate_i)
    "IF": (False, False, False),
    "IFN": (False, False, True),
    "IQ": (True, False, False),
    "IQN": (True, True, False),
    "INQ": (True, False, True),
    "INQN": (True, True, True),
}


@dataclass(frozen=True)
class IonSystem:
    id: str
    freqbase_hz: float
    equipment: str = ""


@dataclass(frozen=True)
class IonBand:
    id: str
    center_frequency_hz: float
    translated_frequency_hz: float
    bandwidth_hz: float | None = None
    delay_bias_s: float | None = None


@dataclass(frozen=True)
class IonStream:
    id: str
    rate_factor: int
    quantization: int
    packed_bits: int
    format: str
    encoding: str
    band_id: str
    alignment: str = "Undefined"
    shift: str = "Undefined"


@dataclass(frozen=True)
class IonLump:
    streams: tuple[IonStream, ...]
    shift: str = "Undefined"

    @property
    def bits(self) -> int:
        return sum(s.packed_bits for s in self.streams)


@dataclass(frozen=True)
class IonChunk:
    size_word: int
    count_words: int
    endian: str
    lumps: tuple[IonLump, ...]
    padding: str = "None"
    wordshift: str = "Undefined"

    @property
    def bytes(self) -> int:
        return self.size_word * self.count_words


@dataclass(frozen=True)
class IonBlock:
    cycles: int
    size_header: int
    size_footer: int
    chunks: tuple[IonChunk, ...]


@dataclass(frozen=True)
class IonLane:
    id: str
    system_id: str
    blocks: tuple[IonBlock, ...]

    def streams(self) -> list[IonStream]:
        return [s for b in self.blocks for c in b.chunks for lump in c.lumps for s in lump.streams]


@dataclass(frozen=True)
class IonFile:
    url: str
    lane_id: str
    timestamp: str = ""


@dataclass(frozen=True)
class IonStreamLayout:
    """One stream resolved for reading: the decoder layout, rates, frequencies and data file."""

    stream_id: str
    lane_id: str
    sample_format: SampleFormat
    fs_hz: float
    if_hz: float
    center_frequency_hz: float
    data_file: Path | None  # None where no <file> maps to the lane
    header_bytes: int = 0  # skipped at the start of the file
    footer_bytes: int = 0  # ignored at the end of the file
    conjugate: bool = False  # the format is the conjugate of I + jQ (IQn, and InQ = -(I - jQ))
    negate: bool = False  # the format negates the sample (IFn, InQ, InQn): multiply by -1 after conjugating

    def check_file_size(self, path: Path, size: int) -> int:
        """Whole chunks in a data file of ``size`` bytes; the error says how the file contradicts the
        metadata otherwise."""
        data = size - self.header_bytes - self.footer_bytes
        chunk = self.sample_format.chunk_bytes
        if data < 0:
            raise InputFileError(
                f"{path}: {size} bytes, fewer than the {self.header_bytes}-byte header and "
                f"{self.footer_bytes}-byte footer that the metadata of lane {self.lane_id!r} describes"
            )
        if data % chunk:
            raise InputFileError(
                f"{path}: {data} bytes of samples are not a whole number of the {chunk}-byte chunks that the "
                f"metadata of stream {self.stream_id!r} (lane {self.lane_id!r}) describes: "
                f"{data % chunk} byte(s) left over"
            )
        return data // chunk


@dataclass
class IonMetadata:
    """A parsed metadata file. ``path`` is where it was read from (URLs are relative to its folder)."""

    path: Path
    systems: dict[str, IonSystem] = field(default_factory=dict)
    bands: dict[str, IonBand] = field(default_factory=dict)
    lanes: dict[str, IonLane] = field(default_factory=dict)
    files: list[IonFile] = field(default_factory=list)

    def stream_ids(self) -> list[str]:
        """Every stream id, in the order of the lanes."""
        return [s.id for lane in self.lanes.values() for s in lane.streams()]

    def lane_of_stream(self, stream_id: str) -> IonLane:
        for lane in self.lanes.values():
            if any(s.id == stream_id for s in lane.streams()):
                return lane
        raise InputFileError(
            f"{self.path}: no stream {stream_id!r} in the metadata; its streams are "
            f"{', '.join(repr(s) for s in self.stream_ids()) or '(none)'}"
        )

    def file_of_lane(self, lane_id: str) -> Path | None:
        for f in self.files:
            if f.lane_id == lane_id:
                return (self.path.parent / f.url).resolve() if not Path(f.url).is_absolute() else Path(f.url)
        return None

    def lane_of_file(self, data_path: str | Path) -> IonLane:
        """The lane whose ``<file>`` is ``data_path`` (matched by resolved path, then by file name)."""
        data_path = Path(data_path)
        for f in self.files:
            url = Path(f.url)
            target = url if url.is_absolute() else self.path.parent / url
            same = target.resolve() == data_path.resolve() if target.exists() and data_path.exists() else False
            if same or url.name == data_path.name:
                if f.lane_id not in self.lanes:
                    raise InputFileError(
                        f"{self.path}: <file> {f.url!r} names lane {f.lane_id!r}, which the "
                        f"metadata does not define (lanes: {', '.join(self.lanes) or 'none'})"
                    )
                return self.lanes[f.lane_id]
        raise InputFileError(
            f"{self.path}: no <file> element names {data_path.name!r}; the metadata maps "
            f"{', '.join(repr(f.url) for f in self.files) or 'no files'}"
        )

    def streams_of_file(self, data_path: str | Path) -> list[str]:
        return [s.id for s in self.lane_of_file(data_path).streams()]

    def resolve(self, stream_id: str) -> IonStreamLayout:
        """The decoder layout, rates and file of one stream (see the module documentation)."""
        lane = self.lane_of_stream(stream_id)
        where = f"{self.path}: stream {stream_id!r} (lane {lane.id!r})"
        block, chunk, lump = _single_lump(lane, where)
        stream = next(s for s in lump.streams if s.id == stream_id)
        sample_format, conjugate, negate = _stream_sample_format(stream, lump, chunk, where)
        system = self.systems.get(lane.system_id)
        if system is None:
            raise InputFileError(
                f"{where}: the lane's system {lane.system_id!r} is not defined "
                f"(systems: {', '.join(self.systems) or 'none'})"
            )
        band = self.bands.get(stream.band_id)
        if band is None:
            raise InputFileError(
                f"{where}: the stream's band {stream.band_id!r} is not defined "
                f"(bands: {', '.join(self.bands) or 'none'})"
            )
        return IonStreamLayout(
            stream_id=stream_id,
            lane_id=lane.id,
            sample_format=sample_format,
            fs_hz=system.freqbase_hz * stream.rate_factor,
            if_hz=band.translated_frequency_hz,
            center_frequency_hz=band.center_frequency_hz,
            data_file=self.file_of_lane(lane.id),
            header_bytes=block.size_header if block.cycles == 0 else 0,
            footer_bytes=block.size_footer if block.cycles == 0 else 0,
            conjugate=conjugate,
            negate=negate,
        )


# ---------------------------------------------------------------------------------------------- layout


def _single_lump(lane: IonLane, where: str) -> tuple[IonBlock, IonChunk, IonLump]:
    """The lane's block, chunk and lump: the layouts supported have one of each (a block may repeat when it
    has no header or footer inside the data)."""
    if len(lane.blocks) != 1:
        raise InputFileError(f"{where}: lanes of {len(lane.blocks)} blocks are not supported (one block only)")
    block = lane.blocks[0]
    if len(block.chunks) != 1:
        raise InputFileError(f"{where}: blocks of {len(block.chunks)} chunks are not supported (one chunk only)")
    if block.cycles > 0 and (block.size_header or block.size_footer):
        raise InputFileError(
            f"{where}: blocks that repeat ({block.cycles} cycles) with a header or footer "
            "inside the data are not supported"
        )
    chunk = block.chunks[0]
    if len(chunk.lumps) != 1:
        raise InputFileError(f"{where}: chunks of {len(chunk.lumps)} lumps are not supported (one lump only)")
    return block, chunk, chunk.lumps[0]


def _stream_sample_format(
    stream: IonStream, lump: IonLump, chunk: IonChunk, where: str
) -> tuple[SampleFormat, bool, bool]:
    """The decoder layout of `stream` in its chunk, and whether the samples are conjugated and negated
    (see the module documentation for the bit conventions)."""
    fmt = stream.format.upper()
    if fmt not in _FORMATS:
        raise InputFileError(
            f"{where}: sample format {stream.format!r} is not supported "
            "(supported: IF, IFn, IQ, IQn, InQ, InQn; Q-first formats are not)"
        )
    is_complex, negate_q, negate_i = _FORMATS[fmt]
    q = stream.quantization
    bps = q * (2 if is_complex else 1)
    bit_offset, samples_per_chunk, reversed_ = _stream_position(stream, lump, chunk, bps, where)
    word_bytes, little = _word_order(chunk, where)
    encoding = stream.encoding.upper()
    if encoding not in ENCODINGS:
        raise InputFileError(
            f"{where}: encoding {stream.encoding!r} is not supported (supported: {', '.join(ENCODINGS)})"
        )
    if encoding == "FP" and q != 32:
        raise InputFileError(f"{where}: FP encoding with quantization {q} is not supported (IEEE float32 only)")
    if not 1 <= q <= 32:
        raise InputFileError(f"{where}: quantization {q} is not supported (1 to 32 bits)")
    sample_format = SampleFormat(
        name=f"ion:{stream.id}",
        chunk_bytes=chunk.bytes,
        word_bytes=word_bytes,
        little_endian=little,
        samples_per_chunk=samples_per_chunk,
        bit_offset=bit_offset,
        quantization_bits=q,
        is_complex=is_complex,
        encoding=encoding,
        reversed=reversed_,
    )
    return sample_format, negate_q != negate_i, negate_i


def _stream_position(
    stream: IonStream, lump: IonLump, chunk: IonChunk, bits_per_sample: int, where: str
) -> tuple[int, int, bool]:
    """Where the stream's samples sit in a chunk: the bit offset of its first sample, its samples a chunk
    (the lump repeated as often as it fits) and whether they are counted from the last field."""
    chunk_bits = chunk.bytes * 8
    if chunk.bytes == 0:
        raise InputFileError(f"{where}: a chunk of {chunk.size_word}-byte words x {chunk.count_words} has no bytes")
    sample_bits = stream.rate_factor * bits_per_sample
    if sample_bits > stream.packed_bits:
        raise InputFileError(
            f"{where}: {stream.rate_factor} samples of {bits_per_sample} bits need {sample_bits} bits, more than "
            f"the packedbits {stream.packed_bits}"
        )
    lump_bits = lump.bits
    if lump_bits == 0 or lump_bits > chunk_bits:
        raise InputFileError(f"{where}: the lump's {lump_bits} packed bits do not fit the {chunk_bits}-bit chunk")
    repeats = chunk_bits // lump_bits
    unused = chunk_bits - repeats * lump_bits
    head = unused if chunk.padding.lower() == "head" else 0
    stream_start = sum(s.packed_bits for s in lump.streams[: lump.streams.index(stream)])
    align = stream.packed_bits - sample_bits if stream.alignment.lower() == "right" else 0
    reversed_ = stream.shift.lower() == "right"
    samples_per_chunk = stream.rate_factor
    if repeats > 1:
        lump_reversed = lump.shift.lower() == "right"
        contiguous = len(lump.streams) == 1 and stream.packed_bits == sample_bits
        if not contiguous or (stream.rate_factor > 1 and lump_reversed != reversed_):
            raise InputFileError(
                f"{where}: {repeats} lumps a chunk interleaving streams (or with padding, or with lump and "
                "stream shifts that differ) are not supported"
            )
        samples_per_chunk = stream.rate_factor * repeats
        reversed_ = lump_reversed if stream.rate_factor == 1 else reversed_
    return head + stream_start + align, samples_per_chunk, reversed_


def _word_order(chunk: IonChunk, where: str) -> tuple[int, bool]:
    """The decoder's word size in bytes and byte order: the chunk's, or, where ``wordshift="Right"``
    reverses its little-endian words, the whole chunk as one little-endian word."""
    word_bytes, little = chunk.size_word, chunk.endian.lower() != "big"
    if chunk.wordshift.lower() == "right" and chunk.count_words > 1:
        if chunk.size_word > 1 and not little:
            raise InputFileError(
                f"{where}: wordshift Right with big-endian words of {chunk.size_word} bytes is not supported"
            )
        if chunk.bytes > 8:
            raise InputFileError(
                f"{where}: wordshift Right on chunks of more than 8 bytes ({chunk.bytes}) is not supported"
            )
        word_bytes, little = chunk.bytes, True
    if word_bytes > 8:
        raise InputFileError(f"{where}: words of {word_bytes} bytes are not supported (at most 8)")
    return word_bytes, little


# ---------------------------------------------------------------------------------------------- parsing


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1] if "}" in tag else tag


def _children(el: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in el if _local(c.tag) == name]


def _child(el: ET.Element, name: str) -> ET.Element | None:
    found = _children(el, name)
    return found[0] if found else None


class _Parser:
    def __init__(self, path: Path, root: ET.Element):
        self.path = path
        self.root = root

    def fail(self, what: str) -> InputFileError:
        return InputFileError(f"{self.path}: {what}")

    def text(self, el: ET.Element, name: str, default: str | None = None, where: str = "") -> str:
        c = _child(el, name)
        if c is None or c.text is None or not c.text.strip():
            if default is not None:
                return default
            raise self.fail(f"{where or _local(el.tag)} lacks <{name}>")
        return c.text.strip()

    def integer(self, el: ET.Element, name: str, default: int | None = None, where: str = "") -> int:
        raw = self.text(el, name, None if default is None else str(default), where)
        try:
            value = int(raw)
        except ValueError:
            raise self.fail(f"{where or _local(el.tag)}: <{name}> is {raw!r}, expected a whole number") from None
        if value < 0:
            raise self.fail(f"{where or _local(el.tag)}: <{name}> is {value}, expected zero or more")
        return value

    def quantity(
        self, el: ET.Element, name: str, units: dict[str, float], default_unit: str, where: str, required: bool = True
    ) -> float | None:
        c = _child(el, name)
        if c is None or c.text is None or not c.text.strip():
            if required:
                raise self.fail(f"{where} lacks <{name}>")
            return None
        unit = (c.get("format") or default_unit).strip()
        if unit.lower() not in units:
            raise self.fail(
                f"{where}: <{name} format={unit!r}> has an unknown unit; expected one of {', '.join(sorted(units))}"
            )
        try:
            value = float(c.text.strip())
        except ValueError:
            raise self.fail(f"{where}: <{name}> is {c.text.strip()!r}, expected a number") from None
        return value * units[unit.lower()]

    def definitions(self, name: str) -> dict[str, ET.Element]:
        """Elements named ``name`` with content (not bare references), by id, anywhere in the file."""
        out: dict[str, ET.Element] = {}
        for el in self.root.iter():
            if _local(el.tag) == name and len(el) > 0 and el.get("id") is not None:
                out.setdefault(el.get("id"), el)
        return out

    def system(self, el: ET.Element) -> IonSystem:
        sid = el.get("id", "")
        where = f"<system id={sid!r}>"
        freq = self.quantity(el, "freqbase", _FREQUENCY_UNITS, "Hz", where)
        if freq <= 0:
            raise self.fail(f"{where}: <freqbase> is {freq} Hz, expected a positive frequency")
        return IonSystem(id=sid, freqbase_hz=freq, equipment=self.text(el, "equipment", ""))

    def band(self, el: ET.Element) -> IonBand:
        bid = el.get("id", "")
        where = f"<band id={bid!r}>"
        return IonBand(
            id=bid,
            center_frequency_hz=self.quantity(el, "centerfreq", _FREQUENCY_UNITS, "Hz", where),
            translated_frequency_hz=self.quantity(el, "translatedfreq", _FREQUENCY_UNITS, "Hz", where, False) or 0.0,
            bandwidth_hz=self.quantity(el, "bandwidth", _FREQUENCY_UNITS, "Hz", where, False),
            delay_bias_s=self.quantity(el, "delaybias", _DURATION_UNITS, "sec", where, False),
        )

    def stream(self, el: ET.Element, lane_id: str) -> IonStream:
        sid = el.get("id", "")
        where = f"<stream id={sid!r}> of lane {lane_id!r}"
        band = _child(el, "band")
        if band is None or not band.get("id"):
            raise self.fail(f"{where} lacks <band id=...>")
        stream = IonStream(
            id=sid,
            rate_factor=self.integer(el, "ratefactor", where=where),
            quantization=self.integer(el, "quantization", where=where),
            packed_bits=self.integer(el, "packedbits", where=where),
            format=self.text(el, "format", where=where),
            encoding=self.text(el, "encoding", where=where),
            band_id=band.get("id"),
            alignment=self.text(el, "alignment", "Undefined"),
            shift=self.text(el, "shift", "Undefined"),
        )
        if stream.rate_factor < 1 or stream.quantization < 1:
            raise self.fail(f"{where}: <ratefactor> and <quantization> must be at least 1")
        return stream

    def lane(self, el: ET.Element) -> IonLane:
        lid = el.get("id", "")
        where = f"<lane id={lid!r}>"
        system = _child(el, "system")
        if system is None or not system.get("id"):
            raise self.fail(f"{where} lacks <system id=...>")
        blocks = []
        for b in _children(el, "block"):
            chunks = []
            for c in _children(b, "chunk"):
                lumps = tuple(
                    IonLump(
                        streams=tuple(self.stream(s, lid) for s in _children(lump, "stream")),
                        shift=self.text(lump, "shift", "Undefined"),
                    )
                    for lump in _children(c, "lump")
                )
                chunks.append(
                    IonChunk(
                        size_word=self.integer(c, "sizeword", where=f"{where} <chunk>"),
                        count_words=self.integer(c, "countwords", where=f"{where} <chunk>"),
                        endian=self.text(c, "endian", "Undefined"),
                        lumps=lumps,
                        padding=self.text(c, "padding", "None"),
                        wordshift=self.text(c, "wordshift", "Undefined"),
                    )
                )
            blocks.append(
                IonBlock(
                    cycles=self.integer(b, "cycles", 0),
                    size_header=self.integer(b, "sizeheader", 0),
                    size_footer=self.integer(b, "sizefooter", 0),
                    chunks=tuple(chunks),
                )
            )
        if not blocks:
            raise self.fail(f"{where} has no <block>")
        return IonLane(id=lid, system_id=system.get("id"), blocks=tuple(blocks))

    def parse(self) -> IonMetadata:
        md = IonMetadata(path=self.path)
        for sid, el in self.definitions("system").items():
            if _child(el, "freqbase") is not None:
                md.systems[sid] = self.system(el)
        for bid, el in self.definitions("band").items():
            if _child(el, "centerfreq") is not None:
                md.bands[bid] = self.band(el)
        for lid, el in self.definitions("lane").items():
            if _child(el, "block") is not None:
                md.lanes[lid] = self.lane(el)
        for el in self.root.iter():
            if _local(el.tag) == "file":
                lane = _child(el, "lane")
                url = self.text(el, "url", where="<file>")
                if lane is None or not lane.get("id"):
                    raise self.fail(f"<file> {url!r} lacks <lane id=...>")
                md.files.append(IonFile(url=url, lane_id=lane.get("id"), timestamp=self.text(el, "timestamp", "")))
        seen: set[str] = set()
        for sid in md.stream_ids():
            if sid in seen:
                raise self.fail(f"stream id {sid!r} is defined more than once")
            seen.add(sid)
        if not md.lanes:
            raise self.fail("defines no <lane> with a <block>: no sample layout to read")
        return md


def read_ion_metadata(path: str | Path) -> IonMetadata:
    """Parse an ION GNSS SDR metadata file (``.sdrx``/``.smfx``)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputFileError(f"{path}: metadata file not found") from None
    except OSError as e:
        raise InputFileError(f"{path}: cannot read the metadata file: {e.strerror}") from None
    # Some writers put blank lines before the XML declaration, which XML parsers reject.
    data = data.lstrip(b"\xef\xbb\xbf").lstrip()
    try:
        root = ET.fromstring(data)
    except ET.ParseError as e:
        raise InputFileError(f"{path}: not valid XML ({e})") from None
    if _local(root.tag) != "metadata":
        raise InputFileError(
            f"{path}: the root element is <{_local(root.tag)}>, expected <metadata> (an ION GNSS SDR metadata file)"
        )
    return _Parser(path.resolve(), root).parse()


def is_metadata_path(path: str | Path) -> bool:
    return Path(path).suffix.lower() in METADATA_SUFFIXES


def find_metadata_beside(data_path: str | Path) -> list[Path]:
    """Metadata files in the data file's folder (for hints in error messages)."""
    folder = Path(data_path).parent
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in (".sdrx", ".smfx"))


def describe(md: IonMetadata, stream_ids: Iterable[str] | None = None) -> str:
    """A one-line-per-stream summary (for the CLI)."""
    lines = []
    for sid in stream_ids or md.stream_ids():
        r = md.resolve(sid)
        f = r.sample_format
        lines.append(
            f"{sid}: lane {r.lane_id}, {f.quantization_bits}-bit {'I/Q' if f.is_complex else 'real'} "
            f"{f.encoding}, fs {r.fs_hz:g} Hz, IF {r.if_hz:.6f} Hz, centre {r.center_frequency_hz:g} Hz, "
            f"file {r.data_file.name if r.data_file else '(none)'}"
        )
    return "\n".join(lines)
