"""ION GNSS SDR metadata: parsing into dataclasses, resolving streams into decoder layouts, and the
metadata files of the real recordings (CODC .sdrx, IFEN .smfx)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.errors import InputFileError
from indoorgnss.io.ifdata import SampleFormat, open_if
from indoorgnss.io.ion_metadata import IonMetadata, describe, read_ion_metadata

NS = 'xmlns="http://www.ion.org/standards/sdrwg/schema/metadata.xsd"'


def metadata_xml(
    lanes: str,
    *,
    freqbase='<freqbase format="MHz">4</freqbase>',
    band='<centerfreq format="MHz">1575.42</centerfreq><translatedfreq format="Hz">4092000</translatedfreq>',
    files="",
    prefix='<?xml version="1.0" encoding="UTF-8"?>\n',
) -> str:
    return (
        f'{prefix}<metadata {NS}>\n<system id="Sys">{freqbase}</system>\n<band id="B">{band}</band>\n'
        f"{lanes}\n{files}</metadata>\n"
    )


def lane(lid: str, chunk: str, block_extra: str = "") -> str:
    return (
        f'<lane id="{lid}"><system id="Sys"/><block><cycles>0</cycles>{block_extra}'
        f"<chunk>{chunk}</chunk></block></lane>"
    )


def stream(sid: str, rate: int, q: int, packed: int, fmt="IF", enc="TC", extra="") -> str:
    return (
        f'<stream id="{sid}"><ratefactor>{rate}</ratefactor><quantization>{q}</quantization>'
        f"<packedbits>{packed}</packedbits>{extra}<format>{fmt}</format><encoding>{enc}</encoding>"
        f'<band id="B"/></stream>'
    )


def chunk(size_word: int, count: int, lump: str, endian="Little", extra="") -> str:
    return (
        f"<sizeword>{size_word}</sizeword><countwords>{count}</countwords><endian>{endian}</endian>"
        f"{extra}<lump>{lump}</lump>"
    )


def parse(tmp_path, xml: str, name="m.sdrx") -> IonMetadata:
    path = tmp_path / name
    path.write_text(xml)
    return read_ion_metadata(path)


# --------------------------------------------------------------------------------- units and fields
@pytest.mark.parametrize(
    "unit, value, hz",
    [
        ("Hz", "16368000", 16.368e6),
        ("kHz", "16368", 16.368e6),
        ("MHz", "16.368", 16.368e6),
        ("GHz", "0.016368", 16.368e6),
        (None, "2000000", 2e6),
    ],
)
def test_frequency_units(tmp_path, unit, value, hz):
    fmt = f' format="{unit}"' if unit else ""
    md = parse(
        tmp_path,
        metadata_xml(lane("L", chunk(1, 1, stream("S", 1, 8, 8))), freqbase=f"<freqbase{fmt}>{value}</freqbase>"),
    )
    assert md.systems["Sys"].freqbase_hz == pytest.approx(hz, rel=1e-12)
    r = md.resolve("S")
    assert r.fs_hz == pytest.approx(hz, rel=1e-12)
    assert (r.if_hz, r.center_frequency_hz) == (4092000.0, pytest.approx(1575.42e6))


def test_rate_factor_multiplies_the_base_frequency(tmp_path):
    md = parse(tmp_path, metadata_xml(lane("L", chunk(1, 1, stream("S", 4, 2, 8)))))
    r = md.resolve("S")
    assert r.fs_hz == 16e6
    assert r.sample_format == SampleFormat("ion:S", 1, 1, True, 4, 0, 2, False, "TC", reversed=False)


def test_unknown_unit_names_the_element(tmp_path):
    with pytest.raises(InputFileError, match="freqbase format='THz'.*unknown unit"):
        parse(
            tmp_path,
            metadata_xml(lane("L", chunk(1, 1, stream("S", 1, 8, 8))), freqbase='<freqbase format="THz">1</freqbase>'),
        )


def test_bad_numbers_and_missing_fields(tmp_path):
    with pytest.raises(InputFileError, match="<ratefactor> is 'four', expected a whole number"):
        parse(tmp_path, metadata_xml(lane("L", chunk(1, 1, stream("S", "four", 8, 8)))))
    with pytest.raises(InputFileError, match="lacks <quantization>"):
        parse(
            tmp_path,
            metadata_xml(lane("L", chunk(1, 1, stream("S", 1, 8, 8).replace("<quantization>8</quantization>", "")))),
        )
    with pytest.raises(InputFileError, match="not valid XML"):
        parse(tmp_path, "<metadata><lane></metadata>")
    with pytest.raises(InputFileError, match="root element is <html>"):
        parse(tmp_path, "<html/>")
    with pytest.raises(InputFileError, match="metadata file not found"):
        read_ion_metadata(tmp_path / "absent.sdrx")


def test_blank_lines_before_the_xml_declaration_are_accepted(tmp_path):
    md = parse(tmp_path, metadata_xml(lane("L", chunk(1, 1, stream("S", 1, 8, 8))), prefix='\n\t<?xml version="1.0"?>'))
    assert md.stream_ids() == ["S"]


# ------------------------------------------------------------------------- layouts of lumps and chunks
def test_two_streams_in_one_lump(tmp_path):
    lump = stream("A", 2, 2, 4, enc="SMA") + stream("B", 1, 2, 4, fmt="IQ", enc="OB")
    md = parse(tmp_path, metadata_xml(lane("L", chunk(1, 1, lump))))
    assert md.stream_ids() == ["A", "B"]
    a, b = md.resolve("A").sample_format, md.resolve("B").sample_format
    assert (a.bit_offset, a.samples_per_chunk, a.is_complex, a.encoding) == (0, 2, False, "SMA")
    assert (b.bit_offset, b.samples_per_chunk, b.is_complex, b.quantization_bits) == (4, 1, True, 2)
    byte = np.array([0b01_11_00_11], np.uint8)  # A: 01 -> +3, 11 -> -3 ; B: I = 00 -> -2, Q = 11 -> +1
    np.testing.assert_array_equal(a.decode(byte), [3, -3])
    np.testing.assert_array_equal(b.decode(byte), [-2 + 1j])


def test_padding_alignment_and_shift(tmp_path):
    # 16-bit big-endian word; 6 bits of samples (3 x 2-bit) right-aligned in a 12-bit field, after 4 head bits
    s = stream("S", 3, 2, 12, enc="TCA", extra="<alignment>Right</alignment><shift>Left</shift>")
    md = parse(tmp_path, metadata_xml(lane("L", chunk(2, 1, s, endian="Big", extra="<padding>Head</padding>"))))
    f = md.resolve("S").sample_format
    assert (f.bit_offset, f.samples_per_chunk, f.reversed, f.little_endian) == (4 + 6, 3, False, False)
    np.testing.assert_array_equal(f.decode(np.array([0xFF, 0b11_00_01_10], np.uint8)).real, [1, 3, -3])
    s = s.replace("<shift>Left</shift>", "<shift>Right</shift>")
    md = parse(tmp_path, metadata_xml(lane("L", chunk(2, 1, s, endian="Big", extra="<padding>Tail</padding>"))))
    f = md.resolve("S").sample_format
    assert (f.bit_offset, f.reversed) == (6, True)
    # samples in bits 6..11, the last one first: 0b111111_00_01_10_1111 -> fields 00 01 10 reversed
    np.testing.assert_array_equal(f.decode(np.array([0b1111_1100, 0b0110_1111], np.uint8)).real, [-3, 3, 1])


def test_wordshift_right_reads_the_chunk_as_one_little_endian_integer(tmp_path):
    """The IFEN E5 layout: 5 one-byte words, wordshift Right, 20 samples, shift Right: sample 0 is in
    the least significant bits of the first byte and the samples run up through the bytes."""
    s = stream("E5", 20, 2, 40, enc="TCA", extra="<alignment>Left</alignment><shift>Right</shift>")
    md = parse(tmp_path, metadata_xml(lane("L", chunk(1, 5, s, extra="<wordshift>Right</wordshift>"))))
    f = md.resolve("E5").sample_format
    assert (f.chunk_bytes, f.word_bytes, f.little_endian, f.reversed) == (5, 5, True, True)
    x = np.random.default_rng(1).integers(0, 4, 40).astype(np.uint8)  # 2-bit fields, LSB-first
    raw = np.array([sum(int(x[4 * b + k]) << (2 * k) for k in range(4)) for b in range(10)], np.uint8)
    levels = 2 * np.where(x >= 2, x.astype(int) - 4, x) + 1
    np.testing.assert_array_equal(f.decode(raw).real, levels)


def test_lumps_repeated_in_a_chunk(tmp_path):
    # a 32-bit word of eight 4-bit samples, given as one-sample lumps repeated
    md = parse(tmp_path, metadata_xml(lane("L", chunk(4, 1, stream("S", 1, 4, 4, enc="OB"), endian="Big"))))
    f = md.resolve("S").sample_format
    assert (f.samples_per_chunk, f.bit_offset, f.reversed) == (8, 0, False)
    np.testing.assert_array_equal(f.decode(np.array([0x01, 0x23, 0x45, 0x67], np.uint8)).real, np.arange(8) - 8)


@pytest.mark.parametrize(
    "what, lanes, match",
    [
        ("Q first", lane("L", chunk(2, 1, stream("S", 1, 8, 16, fmt="QI"))), "format 'QI' is not supported"),
        (
            "two lumps",
            lane("L", chunk(2, 1, stream("S", 1, 8, 8)) + "<lump>" + stream("T", 1, 8, 8) + "</lump>"),
            "2 lumps are not supported",
        ),
        ("too many bits", lane("L", chunk(1, 1, stream("S", 2, 8, 8))), "need 16 bits, more than the packedbits 8"),
        ("lump too big", lane("L", chunk(1, 1, stream("S", 1, 16, 16))), "do not fit the 8-bit chunk"),
        ("fp16", lane("L", chunk(2, 1, stream("S", 1, 16, 16, enc="FP"))), "IEEE float32 only"),
        ("encoding", lane("L", chunk(1, 1, stream("S", 1, 8, 8, enc="GRAY"))), "encoding 'GRAY' is not supported"),
        (
            "interleaved repeats",
            lane("L", chunk(1, 1, stream("S", 1, 2, 2) + stream("T", 1, 2, 2))),
            "interleaving streams",
        ),
    ],
)
def test_unsupported_layouts_say_what(tmp_path, what, lanes, match):
    md = parse(tmp_path, metadata_xml(lanes))
    with pytest.raises(InputFileError, match=match):
        md.resolve("S")


def test_missing_stream_lists_the_ones_that_exist(tmp_path):
    md = parse(
        tmp_path,
        metadata_xml(lane("L1", chunk(1, 1, stream("A", 1, 8, 8))) + lane("L2", chunk(1, 1, stream("B", 1, 8, 8)))),
    )
    with pytest.raises(InputFileError, match="no stream 'C' in the metadata; its streams are 'A', 'B'"):
        md.resolve("C")


def test_files_map_to_lanes(tmp_path):
    files = '<file><url>a.bin</url><lane id="L1"/></file><file><lane id="L2"/><url>sub/b.bin</url></file>'
    md = parse(
        tmp_path,
        metadata_xml(
            lane("L1", chunk(1, 1, stream("A", 1, 8, 8))) + lane("L2", chunk(1, 1, stream("B", 1, 8, 8))), files=files
        ),
    )
    assert md.lane_of_file(tmp_path / "a.bin").id == "L1"
    assert md.lane_of_file("/elsewhere/b.bin").id == "L2"  # by name where the paths differ
    assert md.resolve("B").data_file == (tmp_path / "sub" / "b.bin").resolve()
    assert md.streams_of_file(tmp_path / "sub" / "b.bin") == ["B"]
    with pytest.raises(InputFileError, match="no <file> element names 'c.bin'"):
        md.lane_of_file(tmp_path / "c.bin")
    (tmp_path / "a.bin").write_bytes(bytes(range(10)))
    src = open_if(tmp_path / "a.bin", metadata=tmp_path / "m.sdrx")
    assert (src.stream_id, src.fs_hz, src.sample_count) == ("A", 4e6, 10)
    np.testing.assert_array_equal(src.read().real, np.arange(10))
    assert "A: lane L1" in describe(md)


def test_header_of_a_single_block_is_skipped(tmp_path):
    xml = metadata_xml(
        lane("L", chunk(1, 1, stream("S", 1, 8, 8)), "<sizeheader>3</sizeheader><sizefooter>2</sizefooter>"),
        files='<file><url>d.bin</url><lane id="L"/></file>',
    )
    (tmp_path / "m.sdrx").write_text(xml)
    (tmp_path / "d.bin").write_bytes(bytes([9, 9, 9, 1, 2, 3, 9, 9]))
    src = open_if(tmp_path / "m.sdrx")
    np.testing.assert_array_equal(src.read().real, [1, 2, 3])


def test_undefined_references_are_reported(tmp_path):
    xml = metadata_xml(
        lane("L", chunk(1, 1, stream("S", 1, 8, 8))).replace('<system id="Sys"/>', '<system id="Nope"/>')
    )
    with pytest.raises(InputFileError, match="system 'Nope' is not defined"):
        parse(tmp_path, xml).resolve("S")
    xml = metadata_xml(lane("L", chunk(1, 1, stream("S", 1, 8, 8))).replace('<band id="B"/>', '<band id="X"/>'))
    with pytest.raises(InputFileError, match="band 'X' is not defined"):
        parse(tmp_path, xml).resolve("S")


# ----------------------------------------------------------------------------------- the real files
@pytest.mark.real
def test_real_codc_sdrx(shared_data):
    path = shared_file(shared_data, "if/ion-codc/20170911_1118Z.sdrx")
    md = read_ion_metadata(path)
    assert md.stream_ids() == ["L1"]
    r = md.resolve("L1")
    assert (r.fs_hz, r.if_hz, r.center_frequency_hz) == (5e6, 0.0, pytest.approx(1575.42e6))
    assert r.sample_format == SampleFormat("ion:L1", 4, 2, True, 1, 0, 16, True, "TC")
    assert r.data_file == path.parent.resolve() / "20170911_1118Z.dat"
    assert md.lane_of_file(path.parent / "20170911_1118Z.dat").id == "SingleFreqL1"
    assert md.systems["BladeRF"].equipment == "Nuand BladeRF"
    assert md.bands["L1"].bandwidth_hz == pytest.approx(3.84e6)


@pytest.mark.real
def test_real_ifen_smfx(shared_data):
    path = shared_file(shared_data, "if/ion-ifen-dual/SX3_AltBOC_DualRF.smfx")
    md = read_ion_metadata(path)  # the file has blank lines before its XML declaration
    assert md.stream_ids() == ["ANT0-E5L5", "ANT0-E1L1", "ANT1-E5L5", "ANT1-E1L1"]
    for sid, lane_id, band in (("ANT0-E1L1", "ANT0_E1L1", 1), ("ANT1-E1L1", "ANT1_E1L1", 3)):
        r = md.resolve(sid)
        assert (r.lane_id, r.fs_hz, r.if_hz) == (lane_id, 20e6, 5000445.88565834)
        assert r.center_frequency_hz == 1575.42e6
        f = r.sample_format
        assert (f.chunk_bytes, f.samples_per_chunk, f.quantization_bits, f.is_complex, f.encoding) == (
            1,
            4,
            2,
            False,
            "TCA",
        )
        assert f.reversed  # shift="Right": first sample in the least significant bits
        assert r.data_file.name == f"SX3_AltBOC_DualRF_Band{band}_FE0_ANT{sid[3]}_f1575420000.stream"
        assert md.streams_of_file(r.data_file) == [sid]
    e5 = md.resolve("ANT0-E5L5")
    assert (e5.fs_hz, e5.if_hz, e5.center_frequency_hz) == (100e6, 74999467.5946236, 1191.795e6)
    assert (e5.sample_format.chunk_bytes, e5.sample_format.samples_per_chunk) == (5, 20)
