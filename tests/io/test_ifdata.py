"""IF sample input: every named format against hand-made bytes, reading by time and in chunks, the
errors a user can cause, and the real recordings of ../shared/data/if (marked ``real``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss import _core
from indoorgnss.errors import ConfigurationError, IndoorGnssError, InputFileError
from indoorgnss.io.ifdata import SAMPLE_FORMATS, IfSource, SampleFormat, open_if

RNG = np.random.default_rng(20260213)


# ------------------------------------------------------------------ hand-made bytes, encoded independently
def make_int8(n):
    v = RNG.integers(-128, 128, n).astype(np.int8)
    return v.tobytes(), v.astype(np.complex64)


def make_int8_iq(n):
    v = RNG.integers(-128, 128, (n, 2)).astype(np.int8)
    return v.tobytes(), (v[:, 0] + 1j * v[:, 1].astype(np.float32)).astype(np.complex64)


def make_int16_iq(n):
    v = RNG.integers(-32768, 32768, (n, 2)).astype("<i2")
    return v.tobytes(), (v[:, 0] + 1j * v[:, 1].astype(np.float32)).astype(np.complex64)


def make_float32_iq(n):
    v = RNG.normal(0, 100, (n, 2)).astype("<f4")
    return v.tobytes(), (v[:, 0] + 1j * v[:, 1]).astype(np.complex64)


def make_2bit(n):
    levels = RNG.choice(np.array([-3, -1, 1, 3]), n)
    x = (levels - 1) // 2  # level 2x+1 -> x in {-2,-1,0,1}
    u = (x & 3).astype(np.uint8).reshape(-1, 4)  # two's complement bits
    packed = (u[:, 0] << 6) | (u[:, 1] << 4) | (u[:, 2] << 2) | u[:, 3]  # first sample in the MSBs
    return packed.astype(np.uint8).tobytes(), levels.astype(np.complex64)


def make_1bit(n):
    bits = RNG.integers(0, 2, n).astype(np.uint8)
    return np.packbits(bits).tobytes(), (1 - 2 * bits.astype(np.float32)).astype(np.complex64)  # bit 0 -> +1


MAKERS = {
    "int8": make_int8,
    "int8-iq": make_int8_iq,
    "int16-iq": make_int16_iq,
    "float32-iq": make_float32_iq,
    "2bit": make_2bit,
    "1bit": make_1bit,
}
FS = 1.0e6
N = 4096  # samples: a multiple of 8 so that every format has whole bytes


def write(tmp_path, name, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def open_named(path, name, **kw):
    kw.setdefault("if_hz", 0.0)
    return open_if(path, fs_hz=FS, sample_format=name, **kw)


def test_every_named_format_has_a_maker():
    assert set(MAKERS) == set(SAMPLE_FORMATS)


@pytest.mark.parametrize("name", list(MAKERS))
def test_format_round_trip(tmp_path, name):
    raw, expected = MAKERS[name](N)
    src = open_named(write(tmp_path, f"x.{name}", raw), name)
    assert src.sample_count == N
    assert src.duration_s == pytest.approx(N / FS)
    assert src.is_complex == name.endswith("-iq")
    got = src.read()
    assert got.dtype == np.complex64 and got.shape == (N,)
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("name", list(MAKERS))
def test_conjugate(tmp_path, name):
    raw, expected = MAKERS[name](N)
    got = open_named(write(tmp_path, "x.bin", raw), name, conjugate=True).read()
    np.testing.assert_array_equal(got, np.conj(expected))
    if not name.endswith("-iq"):
        np.testing.assert_array_equal(got.imag, 0.0)


@pytest.mark.parametrize("name", list(MAKERS))
def test_int16_views_are_the_samples_as_recorded_and_only_for_int16_iq(tmp_path, name):
    """read_iq16 views int16-iq files without a copy (I, Q columns equal to read_samples); every other
    format, and a conjugated stream, gives None (the caller decodes)."""
    raw, expected = MAKERS[name](N)
    src = open_named(write(tmp_path, "x.bin", raw), name)
    view = src.read_iq16(5, 1000)
    if name != "int16-iq":
        assert view is None
        return
    assert view.dtype == np.int16 and view.shape == (1000, 2)
    np.testing.assert_array_equal(view[:, 0] + 1j * view[:, 1], src.read_samples(5, 1000))
    assert open_named(write(tmp_path, "y.bin", raw), name, conjugate=True).read_iq16(0, 10) is None
    with pytest.raises(ConfigurationError):
        src.read_iq16(N - 3, 4)


@pytest.mark.parametrize("name", list(MAKERS))
def test_start_offsets_and_durations(tmp_path, name):
    raw, expected = MAKERS[name](N)
    src = open_named(write(tmp_path, "x.bin", raw), name)
    for start, count in [(0, 1), (1, 7), (3, 5), (5, 1000), (N - 3, 3), (N, 0), (1234, N - 1234)]:
        got = src.read(start / FS, count / FS)
        np.testing.assert_array_equal(got, expected[start : start + count], err_msg=f"{start}+{count}")
        np.testing.assert_array_equal(src.read_samples(start, count), expected[start : start + count])
    np.testing.assert_array_equal(src.read(17 / FS), expected[17:])


@pytest.mark.parametrize("name", ["int8", "int16-iq", "2bit", "1bit"])
@pytest.mark.parametrize(
    "chunk, start, duration",
    [(1000, 0, None), (1024, 0, None), (333, 5, None), (100, 3, 1001), (N, 0, None), (5000, 1, None), (7, 4090, None)],
)
def test_chunks_cover_the_range_exactly_once(tmp_path, name, chunk, start, duration):
    raw, expected = MAKERS[name](N)
    src = open_named(write(tmp_path, "x.bin", raw), name)
    blocks = list(src.chunks(chunk / FS, start_s=start / FS, duration_s=None if duration is None else duration / FS))
    stop = N if duration is None else start + duration
    assert [len(b) for b in blocks[:-1]] == [chunk] * (len(blocks) - 1)
    assert 0 < len(blocks[-1]) <= chunk
    np.testing.assert_array_equal(np.concatenate(blocks), expected[start:stop])


def test_chunks_of_an_empty_range(tmp_path):
    raw, _ = make_int8(100)
    src = open_named(write(tmp_path, "x.bin", raw), "int8")
    assert list(src.chunks(10 / FS, start_s=100 / FS)) == []
    assert list(src.chunks(10 / FS, duration_s=0.0)) == []


def test_real_formats_need_an_if_and_complex_ones_default_to_zero(tmp_path):
    raw, _ = make_int16_iq(8)
    path = write(tmp_path, "x.bin", raw)
    assert open_if(path, fs_hz=FS, sample_format="int16-iq").if_hz == 0.0
    with pytest.raises(ConfigurationError, match="if_hz"):
        open_if(path, fs_hz=FS, sample_format="int8")
    src = open_if(path, fs_hz=4e6, if_hz=1.25e6, sample_format="int8")
    assert (src.fs_hz, src.if_hz, src.center_frequency_hz) == (4e6, 1.25e6, None)


def test_larger_than_memory_files_are_mapped_not_loaded(tmp_path):
    """A sparse 5 GiB file: opening it and reading its last millisecond touches only those bytes."""
    path = tmp_path / "big.bin"
    size = 5 << 30
    with open(path, "wb") as f:
        f.truncate(size)
        f.seek(size - 4)
        f.write(np.array([1, -1, 3, -3], dtype=np.int8).tobytes())
    src = open_if(path, fs_hz=16e6, if_hz=4e6, sample_format="int8")
    assert src.sample_count == size
    tail = src.read(src.duration_s - 1e-3, 1e-3)
    assert tail.shape == (16000,)
    np.testing.assert_array_equal(tail[-4:].real, [1, -1, 3, -3])
    assert np.count_nonzero(tail[:-4]) == 0
    first = next(src.chunks(1e-3, start_s=src.duration_s - 2e-3))
    assert first.shape == (16000,)


def test_sample_format_decode_and_the_reversed_order():
    two = SampleFormat.from_name("2bit")
    np.testing.assert_array_equal(two.decode(np.array([0b00011011], np.uint8)).real, [1, 3, -3, -1])
    rev = SampleFormat("rev", 1, 1, True, 4, 0, 2, False, "TCA", reversed=True)
    np.testing.assert_array_equal(rev.decode(np.array([0b00011011], np.uint8)).real, [-1, -3, 3, 1])
    assert SampleFormat.from_name("INT16_IQ") is SAMPLE_FORMATS["int16-iq"]


def _layout(*fields, reversed=False):
    """A layout dict for `_core.decode_samples` from the SampleLayout fields in declaration order."""
    names = _core.config_fields("sample_layout")
    return dict(zip(names, (*fields, reversed), strict=True))


def test_decode_samples_binding_directly():
    raw = np.array([0x02, 0x01, 0xFE, 0xFF], dtype=np.uint8)
    out = _core.decode_samples(raw, _layout(4, 2, True, 1, 0, 16, True, "TC"), False)
    assert out.dtype == np.complex64
    np.testing.assert_array_equal(out, [258 - 2j])
    np.testing.assert_array_equal(
        _core.decode_samples(raw, _layout(4, 2, True, 1, 0, 16, True, "TC"), True), [258 + 2j]
    )
    # big-endian words
    np.testing.assert_array_equal(
        _core.decode_samples(raw, _layout(4, 2, False, 1, 0, 16, True, "TC"), False), [513 - 257j]
    )
    # each encoding of 2-bit fields 00 01 10 11
    byte = np.array([0b00011011], np.uint8)
    for enc, want in {
        "TC": [0, 1, -2, -1],
        "TCA": [1, 3, -3, -1],
        "OB": [-2, -1, 0, 1],
        "OBA": [-3, -1, 1, 3],
        "SM": [0, 1, 0, -1],
        "SMA": [1, 3, -1, -3],
    }.items():
        np.testing.assert_array_equal(
            _core.decode_samples(byte, _layout(1, 1, True, 4, 0, 2, False, enc), False).real, want, err_msg=enc
        )
    with pytest.raises(InputFileError, match="3 byte\\(s\\) left over"):
        _core.decode_samples(np.zeros(7, np.uint8), _layout(4, 2, True, 1, 0, 16, True, "TC"), False)
    with pytest.raises(ConfigurationError, match="unknown sample encoding"):
        _core.decode_samples(raw, _layout(4, 2, True, 1, 0, 16, True, "XX"), False)
    with pytest.raises(ConfigurationError, match="need 40 bits"):
        _core.decode_samples(raw, _layout(4, 2, True, 1, 8, 16, True, "TC"), False)
    with pytest.raises(ConfigurationError, match="float32"):
        _core.decode_samples(raw, _layout(4, 2, True, 1, 0, 16, True, "FP"), False)
    with pytest.raises(ConfigurationError, match="contiguous"):
        _core.decode_samples(np.zeros(16, np.uint8)[::2], _layout(1, 1, True, 1, 0, 8, False, "TC"), False)
    with pytest.raises(ConfigurationError, match="missing"):
        _core.decode_samples(raw, {"chunk_bytes": 4}, False)
    with pytest.raises(ConfigurationError, match="unknown sample_layout config field"):
        _core.decode_samples(raw, {**_layout(4, 2, True, 1, 0, 16, True, "TC"), "gain": 2}, False)


def test_sample_format_fields_are_the_rust_layout_fields():
    fields = {f.name for f in dataclasses.fields(SampleFormat)} - {"name"}
    assert fields == set(_core.config_fields("sample_layout"))


# ------------------------------------------------------------------------------------------- errors
def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="not found") as e:
        open_named(tmp_path / "absent.bin", "int8")
    assert "absent.bin" in str(e.value)


def test_size_not_a_whole_number_of_samples(tmp_path):
    path = write(tmp_path, "x.bin", bytes(4 * 10 + 3))
    with pytest.raises(InputFileError, match="3 byte\\(s\\) left over") as e:
        open_named(path, "int16-iq")
    assert "x.bin" in str(e.value) and "int16-iq" in str(e.value)
    with pytest.raises(InputFileError, match="1 byte\\(s\\) left over"):
        open_named(write(tmp_path, "y.bin", bytes(17)), "float32-iq")


def test_unknown_format(tmp_path):
    path = write(tmp_path, "x.bin", bytes(8))
    with pytest.raises(ConfigurationError, match="unknown sample format 'int12'.*int8, int8-iq"):
        open_named(path, "int12")
    with pytest.raises(ConfigurationError, match="give the sample format"):
        open_if(path, fs_hz=FS)


def test_bad_parameters(tmp_path):
    raw, _ = make_int8(1000)
    path = write(tmp_path, "x.bin", raw)
    with pytest.raises(ConfigurationError, match="fs_hz"):
        open_if(path, if_hz=0.0, sample_format="int8")
    with pytest.raises(ConfigurationError, match="fs_hz"):
        open_if(path, fs_hz=-1.0, if_hz=0.0, sample_format="int8")
    with pytest.raises(ConfigurationError, match="without ION metadata"):
        open_named(path, "int8", stream="L1")
    src = open_named(path, "int8")
    with pytest.raises(ConfigurationError, match="past the end"):
        src.read(2e-3)
    with pytest.raises(ConfigurationError, match="goes past the end"):
        src.read(0.5e-3, 1e-3)
    with pytest.raises(ConfigurationError, match="start_s"):
        src.read(-1.0)
    with pytest.raises(ConfigurationError, match="chunk_s"):
        list(src.chunks(0.0))
    with pytest.raises(ConfigurationError, match="shorter than one sample"):
        src.chunks(1e-9)
    with pytest.raises(ConfigurationError, match="outside"):
        src.read_samples(990, 11)
    assert issubclass(ConfigurationError, IndoorGnssError) and issubclass(InputFileError, IndoorGnssError)


# -------------------------------------------------------------------------------- ION metadata files
SDRX = """<?xml version="1.0" encoding="UTF-8"?>
<metadata xmlns="http://www.ion.org/standards/sdrwg/schema/metadata.xsd">
  <lane id="LaneA"><system id="Sys"/>
    <block><cycles>0</cycles><sizeheader>{header}</sizeheader><sizefooter>0</sizefooter>
      <chunk><sizeword>2</sizeword><countwords>2</countwords><endian>Little</endian>
        <lump><stream id="S1"><ratefactor>1</ratefactor><quantization>16</quantization>
          <packedbits>32</packedbits><format>{fmt}</format><encoding>TC</encoding><band id="L1"/></stream></lump>
      </chunk></block></lane>
  <system id="Sys"><freqbase format="kHz">2500</freqbase></system>
  <band id="L1"><centerfreq format="GHz">1.57542</centerfreq><translatedfreq format="kHz">-12.5</translatedfreq></band>
  <file><url>{url}</url><lane id="LaneA"/></file>
</metadata>
"""


def write_codc_like(tmp_path, n, header=0, fmt="IQ", extra=0):
    raw, expected = make_int16_iq(n)
    data = write(tmp_path, "rec.dat", bytes(header) + raw + bytes(extra))
    meta = write(tmp_path, "rec.sdrx", SDRX.format(header=header, fmt=fmt, url="rec.dat").encode())
    return data, meta, expected


def test_ion_metadata_gives_layout_rate_and_frequencies(tmp_path):
    data, meta, expected = write_codc_like(tmp_path, 500, header=12)
    src = open_if(data, metadata=meta)
    assert (src.fs_hz, src.if_hz, src.center_frequency_hz) == (2.5e6, -12.5e3, 1.57542e9)
    assert src.stream_id == "S1" and src.is_complex and src.sample_count == 500
    np.testing.assert_array_equal(src.read(), expected)
    # the metadata file alone finds its data file
    np.testing.assert_array_equal(open_if(meta).read(10 / 2.5e6, 4 / 2.5e6), expected[10:14])
    # command-line values override the metadata's
    assert open_if(data, metadata=meta, fs_hz=5e6, if_hz=1.0).fs_hz == 5e6


@pytest.mark.parametrize(
    "fmt, conj, neg", [("IQ", False, False), ("IQn", True, False), ("InQ", True, True), ("InQn", False, True)]
)
def test_ion_negated_formats(tmp_path, fmt, conj, neg):
    data, meta, expected = write_codc_like(tmp_path, 64, fmt=fmt)
    want = np.conj(expected) if conj else expected
    want = -want if neg else want
    np.testing.assert_array_equal(open_if(data, metadata=meta).read(), want)
    np.testing.assert_array_equal(open_if(data, metadata=meta, conjugate=True).read(), np.conj(want))


def test_metadata_that_contradicts_the_file(tmp_path):
    data, meta, _ = write_codc_like(tmp_path, 100, extra=2)
    with pytest.raises(InputFileError, match="2 byte\\(s\\) left over") as e:
        open_if(data, metadata=meta)
    assert "rec.dat" in str(e.value) and "S1" in str(e.value) and "4-byte chunks" in str(e.value)


def test_stream_id_the_metadata_does_not_have(tmp_path):
    data, meta, _ = write_codc_like(tmp_path, 100)
    with pytest.raises(InputFileError, match="no stream 'S9'.*'S1'"):
        open_if(data, metadata=meta, stream="S9")
    with pytest.raises(InputFileError, match="no stream 'S9'.*'S1'"):
        open_if(meta, stream="S9")


def test_data_file_not_in_the_metadata(tmp_path):
    _, meta, _ = write_codc_like(tmp_path, 100)
    other = write(tmp_path, "other.dat", bytes(400))
    with pytest.raises(InputFileError, match="no <file> element names 'other.dat'"):
        open_if(other, metadata=meta)
    with pytest.raises(ConfigurationError, match="not both"):
        open_if(other, metadata=meta, sample_format="int8")


def test_data_file_of_the_metadata_missing(tmp_path):
    data, meta, _ = write_codc_like(tmp_path, 100)
    data.unlink()
    with pytest.raises(InputFileError, match="rec.dat: IF sample file not found"):
        open_if(meta)


# ---------------------------------------------------------------------------------- real recordings
IFEN = "if/ion-ifen-dual/"
IFEN_FILES = {
    "ANT0-E1L1": IFEN + "SX3_AltBOC_DualRF_Band1_FE0_ANT0_f1575420000.stream",
    "ANT1-E1L1": IFEN + "SX3_AltBOC_DualRF_Band3_FE0_ANT1_f1575420000.stream",
}


def check_levels_and_mean(x: np.ndarray, levels=None):
    rms = float(np.sqrt(np.mean(np.abs(x) ** 2)))
    assert rms > 0
    assert abs(x.real.mean()) < 0.1 * rms and abs(x.imag.mean()) < 0.1 * rms
    if levels is not None:
        assert set(np.unique(x.real).tolist()) == set(levels)
        assert np.all(x.imag == 0)


@pytest.mark.real
@pytest.mark.parametrize(
    "name, fs, if_hz, seconds",
    [("L1_20211125_004000_12MHz_I.bin", 12e6, 3e6, 0.1), ("L1_20211201_054600_24MHz_I.bin", 24e6, 6e6, 0.1)],
)
def test_real_pocketsdr(shared_data, name, fs, if_hz, seconds):
    path = shared_file(shared_data, "if/pocketsdr/" + name)
    src = open_if(path, fs_hz=fs, if_hz=if_hz, sample_format="int8")
    assert src.sample_count == round(fs * seconds) == path.stat().st_size
    assert src.duration_s == pytest.approx(seconds)
    check_levels_and_mean(src.read(), {-3, -1, 1, 3})


@pytest.mark.real
def test_real_codc_int16_iq(shared_data):
    data = shared_file(shared_data, "if/ion-codc/20170911_1118Z.dat")
    meta = shared_file(shared_data, "if/ion-codc/20170911_1118Z.sdrx")
    src = open_if(data, metadata=meta)
    assert (src.fs_hz, src.if_hz, src.is_complex) == (5e6, 0.0, True)
    assert src.sample_count == 1_000_000 == data.stat().st_size // 4
    assert src.duration_s == pytest.approx(0.2)
    x = src.read()
    check_levels_and_mean(x)
    assert np.all(x.real == np.round(x.real)) and np.abs(x.real).max() < 32768
    # the same samples through the named format
    np.testing.assert_array_equal(
        open_if(data, fs_hz=5e6, sample_format="int16-iq").read(0.1, 1e-3), src.read(0.1, 1e-3)
    )


@pytest.mark.real
def test_real_ifen_pair(shared_data):
    meta = shared_file(shared_data, IFEN + "SX3_AltBOC_DualRF.smfx")
    sources = {}
    for stream, rel in IFEN_FILES.items():
        data = shared_file(shared_data, rel)
        by_file = open_if(data, metadata=meta)
        by_id = open_if(meta, stream=stream)
        assert by_file.stream_id == by_id.stream_id == stream and by_id.path == data.resolve()
        assert (by_file.fs_hz, by_file.if_hz) == (20e6, 5000445.88565834)
        assert by_file.sample_count == 4 * data.stat().st_size == 838_864
        assert by_file.duration_s == pytest.approx(41.9e-3, abs=0.1e-3)
        check_levels_and_mean(by_file.read(), {-3, -1, 1, 3})
        sources[stream] = by_file
    assert sources["ANT0-E1L1"].sample_count == sources["ANT1-E1L1"].sample_count
    # a stream of the other file is refused, naming the file's own stream
    with pytest.raises(InputFileError, match="not in this file.*'ANT1-E1L1'"):
        open_if(shared_file(shared_data, IFEN_FILES["ANT1-E1L1"]), metadata=meta, stream="ANT0-E1L1")
    with pytest.raises(InputFileError, match="no stream 'ANT2-E1L1'.*'ANT0-E1L1'.*'ANT1-E1L1'"):
        open_if(meta, stream="ANT2-E1L1")
    # the E5 files of the metadata are not in the data set: a missing-file error
    with pytest.raises(InputFileError, match="not found"):
        open_if(meta, stream="ANT0-E5L5")


@pytest.mark.real
def test_real_ifen_sample_order_is_stationary(shared_data):
    """shift="Right" in the metadata puts the first sample of each byte in its least significant bits.

    A stationary signal has the same correlation between neighbours wherever they sit in a byte; read
    in that order it does, read first-sample-in-the-MSBs the pair that straddles two bytes is off."""
    for rel in IFEN_FILES.values():
        raw = shared_file(shared_data, rel)
        src = open_if(raw, metadata=shared_file(shared_data, IFEN + "SX3_AltBOC_DualRF.smfx"))
        assert src.sample_format.reversed
        x = src.read().real.astype(np.float64)
        msb = open_if(raw, fs_hz=20e6, if_hz=5e6, sample_format="2bit").read().real.astype(np.float64)
        for y, stationary in ((x, True), (msb, False)):
            y = y - y.mean()
            r = [np.mean(y[p:-8:4] * y[p + 1 : -7 : 4]) / y.var() for p in range(4)]
            spread = max(r) - min(r)
            assert (spread < 0.02) == stationary, r


@pytest.mark.real
def test_real_cttc_float32_iq(shared_data):
    path = shared_file(shared_data, "if/gnss-sdr-cttc/GSoC_CTTC_capture_2012_07_26_4Msps_4ms.dat")
    src = open_if(path, fs_hz=4e6, sample_format="float32-iq")
    assert src.sample_count == 16_000 == path.stat().st_size // 8
    assert src.duration_s == pytest.approx(4e-3)
    x = src.read()
    assert np.all(np.isfinite(x))
    check_levels_and_mean(x)
    assert isinstance(src, IfSource)
