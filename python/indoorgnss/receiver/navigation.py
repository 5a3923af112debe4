"""Navigation-message synchronization of a tracked channel: from data bits to subframes and ephemeris.

Input: the channel's data bits after bit synchronization, one per 20 ms, as signed values (+ for logic 0,
the BPSK mapping of the C/A chips), hard or soft, with the index of the first bit in the channel's bit
count. A Costas loop leaves the sign ambiguous, so the polarity is found with the frame:

1. **Frame synchronization** (IS-GPS-200 20.3.2, 20.3.5): a candidate subframe starts wherever the
   eight bits 10001011 (upright) or 01110100 (inverted) appear. A candidate is accepted when all ten of
   its words pass the parity check (Table 20-XIV) with D29*/D30* from the two bits before it (0, 0 at a
   stream's start, as word 10 of every subframe ends in 00), and the subframe ID of its HOW is 1 to 5.
   A parity-passing preamble by chance in data happens with probability about 2⁻⁸·2⁻⁶⁰ per position.
2. **Time**: the HOW carries the time of week of the NEXT subframe start, so the subframe's first bit was
   transmitted at TOW − 6 s: this ties every bit index to GPS time (`bit_time`).
3. **Ephemeris**: subframes 1 to 3 go to `gnss.lnav.LnavAssembler`, which emits a `GpsEphemeris` when a
   consistent set (IODE = IODC's 8 LSBs) is complete, and keeps page 18's ionosphere.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from indoorgnss.gnss.constants import (
    LNAV_BIT_PERIOD_S,
    LNAV_BITS_PER_SUBFRAME,
    LNAV_BITS_PER_WORD,
    LNAV_PREAMBLE,
    LNAV_SUBFRAME_S,
)
from indoorgnss.gnss.ephemeris import GpsEphemeris
from indoorgnss.gnss.lnav import LnavAssembler, check_subframe_parity, how_tow_s, subframe_data_words, subframe_id

PREAMBLE_BITS = np.array([(LNAV_PREAMBLE >> (7 - k)) & 1 for k in range(8)], dtype=np.int8)
"""The LNAV preamble as logic bits, first bit first (1, 0, 0, 0, 1, 0, 1, 1)."""


@dataclass(frozen=True)
class Subframe:
    """One decoded subframe: where it starts in the bit count, its polarity, ID and transmit time."""

    first_bit: int
    """Index (in the caller's bit count) of the subframe's first bit."""
    inverted: bool
    """True when the bits arrived complemented (the carrier phase is off by half a cycle)."""
    subframe_id: int
    transmit_tow_s: float
    """GPS time of week at which the subframe's first bit was transmitted (the HOW's TOW − 6 s)."""
    data_words: tuple[int, ...]
    """The ten 24-bit data words (parity removed, complement undone)."""


def logic_bits(signed_bits: np.ndarray) -> np.ndarray:
    """Logic values (0/1) of signed bits: + is logic 0, − is logic 1."""
    return (np.asarray(signed_bits) < 0).astype(np.int8)


def bits_to_words(logic: np.ndarray) -> list[int]:
    """30-bit words (IS-GPS-200 bit 1 as the most significant) of a run of logic bits (a multiple of 30)."""
    weights = 1 << np.arange(LNAV_BITS_PER_WORD - 1, -1, -1, dtype=np.int64)
    return [int(w) for w in logic.reshape(-1, LNAV_BITS_PER_WORD).astype(np.int64) @ weights]


def find_subframes(signed_bits: np.ndarray, first_index: int = 0) -> list[Subframe]:
    """Every subframe in a run of bits that passes frame synchronization (preamble, ten parity checks,
    valid subframe ID), upright or inverted, in order."""
    logic = logic_bits(signed_bits)
    found: list[Subframe] = []
    last = len(logic) - LNAV_BITS_PER_SUBFRAME
    position = 0
    while position <= last:
        head = logic[position : position + 8]
        upright = np.array_equal(head, PREAMBLE_BITS)
        if not (upright or np.array_equal(head, 1 - PREAMBLE_BITS)):
            position += 1
            continue
        bits = logic[position : position + LNAV_BITS_PER_SUBFRAME]
        previous = logic[position - 2 : position] if position >= 2 else np.zeros(2, dtype=np.int8)
        if not upright:
            bits, previous = 1 - bits, 1 - previous
        words = bits_to_words(bits)
        d29, d30 = int(previous[0]), int(previous[1])
        if all(check_subframe_parity(words, d29, d30)):
            data = subframe_data_words(words, d29, d30)
            sid = subframe_id(data)
            if 1 <= sid <= 5:
                found.append(
                    Subframe(first_index + position, not upright, sid, how_tow_s(data) - LNAV_SUBFRAME_S, tuple(data))
                )
                position += LNAV_BITS_PER_SUBFRAME
                continue
        position += 1
    return found


@dataclass
class NavigationDecoder:
    """Streaming navigation decoding of one channel: feed bits as they come, read subframes, the time
    alignment and the ephemeris."""

    prn: int
    receiver_week: int
    assembler: LnavAssembler = field(default_factory=LnavAssembler)
    subframes: list[Subframe] = field(default_factory=list)
    ephemeris: GpsEphemeris | None = None
    _bits: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.float32))
    _first_index: int = 0

    def add_bits(self, signed_bits: np.ndarray, first_index: int | None = None) -> list[Subframe]:
        """Append bits (continuing the previous ones unless `first_index` says otherwise) and return the
        subframes completed by them."""
        signed_bits = np.asarray(signed_bits, dtype=np.float32)
        if first_index is not None and first_index != self._first_index + len(self._bits):
            self._bits, self._first_index = np.zeros(0, dtype=np.float32), first_index
        self._bits = np.concatenate([self._bits, signed_bits])
        new = [
            s
            for s in find_subframes(self._bits, self._first_index)
            if not self.subframes or s.first_bit > self.subframes[-1].first_bit
        ]
        for subframe in new:
            self.subframes.append(subframe)
            ephemeris = self.assembler.add(self.prn, list(subframe.data_words), self.receiver_week)
            self.ephemeris = ephemeris or self.ephemeris
        # Keep the bits that a subframe not yet complete may still need (and two before it for D29*/D30*).
        keep_from = max(0, len(self._bits) - LNAV_BITS_PER_SUBFRAME - 2)
        if self.subframes:
            keep_from = max(keep_from, self.subframes[-1].first_bit - self._first_index + LNAV_BITS_PER_SUBFRAME - 2)
        keep_from = min(keep_from, len(self._bits))
        self._bits, self._first_index = self._bits[keep_from:], self._first_index + keep_from
        return new

    @property
    def inverted(self) -> bool | None:
        """The polarity of the latest subframe (None before frame synchronization)."""
        return self.subframes[-1].inverted if self.subframes else None

    def bit_time(self, bit_index: int) -> float | None:
        """GPS time of week at which bit `bit_index` (the caller's count) was transmitted, from the latest
        subframe (None before frame synchronization)."""
        if not self.subframes:
            return None
        latest = self.subframes[-1]
        return latest.transmit_tow_s + (bit_index - latest.first_bit) * LNAV_BIT_PERIOD_S
