//! Decoding of raw IF sample bytes into complex baseband-or-IF samples.
//!
//! One general, layout-driven decoder serves every format: a recording is a sequence of equal
//! *chunks* (ION GNSS SDR metadata standard terms); a chunk is `chunk_bytes / word_bytes` words;
//! each word is assembled from its bytes by the endianness; the chunk's *bit string* is its words in
//! file order, each read from its most significant bit. Sample `i` of the stream occupies
//! `bits_per_sample = quantization_bits * (2 if complex)` bits at position
//! `bit_offset + i * bits_per_sample` of that bit string (or, when `reversed`, at
//! `bit_offset + (samples_per_chunk - 1 - i) * bits_per_sample`: the first sample sits in the least
//! significant bits, as in the ION `shift="Right"` packing). A complex sample is I then Q.
//!
//! Each component (quantization_bits wide) is turned into a number by its [`Encoding`]. Real
//! samples get an imaginary part of 0; `conjugate` gives I − jQ (the PocketSDR convention).
//!
//! Named formats: [`SampleLayout::from_name`] (`int8`, `int8-iq`, `int16-iq`, `float32-iq`,
//! `2bit`, `1bit`).

use num_complex::Complex32;
use std::fmt;

/// How a component's bits become a number (ION GNSS SDR metadata standard, `<encoding>`).
///
/// With `q` bits and the unsigned value `u` of those bits:
/// - `TC` two's complement: `x = u` sign-extended from `q` bits;
/// - `TCA` two's complement adjusted: `2x + 1` (2 bits: −3, −1, +1, +3; 1 bit: 0 → +1, 1 → −1);
/// - `OB` offset binary: `u − 2^(q−1)`;
/// - `OBA` offset binary adjusted: `2u − (2^q − 1)` (1 bit: 0 → −1, 1 → +1);
/// - `SM` sign magnitude: sign bit (most significant) then magnitude `m`: `±m`;
/// - `SMA` sign magnitude adjusted: `±(2m + 1)` (the MAX2769 sign/magnitude levels ±1, ±3);
/// - `FP` IEEE 754 binary32 float (`q` must be 32).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Encoding {
    TC,
    TCA,
    OB,
    OBA,
    SM,
    SMA,
    FP,
}

impl Encoding {
    /// All encodings, in the order of the standard.
    pub const ALL: [Encoding; 7] = [
        Encoding::TC,
        Encoding::TCA,
        Encoding::OB,
        Encoding::OBA,
        Encoding::SM,
        Encoding::SMA,
        Encoding::FP,
    ];

    /// The encoding named as in ION metadata (`TC`, `TCA`, `OB`, `OBA`, `SM`, `SMA`, `FP`; any case).
    pub fn from_name(name: &str) -> Result<Encoding, SampleError> {
        let upper = name.trim().to_ascii_uppercase();
        Encoding::ALL
            .iter()
            .copied()
            .find(|e| e.name() == upper)
            .ok_or_else(|| SampleError::UnknownEncoding(name.to_string()))
    }

    /// The ION metadata name of the encoding.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::TC => "TC",
            Encoding::TCA => "TCA",
            Encoding::OB => "OB",
            Encoding::OBA => "OBA",
            Encoding::SM => "SM",
            Encoding::SMA => "SMA",
            Encoding::FP => "FP",
        }
    }

    /// The number that the `q` low bits of `u` stand for.
    #[inline]
    pub fn value(self, u: u64, q: u32) -> f32 {
        match self {
            Encoding::TC => sign_extend(u, q) as f32,
            Encoding::TCA => (2 * sign_extend(u, q) + 1) as f32,
            Encoding::OB => (u as i64 - (1i64 << (q - 1))) as f32,
            Encoding::OBA => (2 * u as i64 - ((1i64 << q) - 1)) as f32,
            Encoding::SM => {
                let m = (u & mask(q - 1)) as i64;
                (if (u >> (q - 1)) & 1 == 1 { -m } else { m }) as f32
            }
            Encoding::SMA => {
                let m = 2 * (u & mask(q - 1)) as i64 + 1;
                (if (u >> (q - 1)) & 1 == 1 { -m } else { m }) as f32
            }
            Encoding::FP => f32::from_bits(u as u32),
        }
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What went wrong decoding samples; the message says what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SampleError {
    /// The layout contradicts itself (e.g. samples that do not fit in the chunk).
    InvalidLayout(String),
    /// The layout is valid but this decoder does not handle it.
    Unsupported(String),
    /// The bytes are not a whole number of chunks.
    PartialChunk {
        len: usize,
        chunk_bytes: usize,
        leftover: usize,
    },
    /// A format name that [`SampleLayout::from_name`] does not know.
    UnknownFormat(String),
    /// An encoding name that [`Encoding::from_name`] does not know.
    UnknownEncoding(String),
}

impl fmt::Display for SampleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SampleError::InvalidLayout(m) => write!(f, "invalid sample layout: {m}"),
            SampleError::Unsupported(m) => write!(f, "unsupported sample layout: {m}"),
            SampleError::PartialChunk {
                len,
                chunk_bytes,
                leftover,
            } => write!(
                f,
                "{len} bytes are not a whole number of {chunk_bytes}-byte sample chunks: \
                 {leftover} byte(s) left over"
            ),
            SampleError::UnknownFormat(name) => write!(
                f,
                "unknown sample format {name:?}: expected one of {}",
                SampleLayout::NAMES.join(", ")
            ),
            SampleError::UnknownEncoding(name) => write!(
                f,
                "unknown sample encoding {name:?}: expected one of TC, TCA, OB, OBA, SM, SMA, FP"
            ),
        }
    }
}

impl std::error::Error for SampleError {}

/// Where one stream's samples sit in a recording's chunks (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SampleLayout {
    /// Bytes per chunk (the unit that repeats through the file).
    pub chunk_bytes: usize,
    /// Bytes per word (1 to 8); `chunk_bytes` is a multiple of it.
    pub word_bytes: usize,
    /// Byte order inside a word (irrelevant when `word_bytes == 1`).
    pub little_endian: bool,
    /// Samples of this stream in one chunk.
    pub samples_per_chunk: usize,
    /// Position of the stream's first sample field in the chunk's bit string (0 = most significant
    /// bit of the first word).
    pub bit_offset: usize,
    /// Bits per component (1 to 32; 32 for `FP`).
    pub quantization_bits: u32,
    /// Samples are I then Q (otherwise real).
    pub is_complex: bool,
    pub encoding: Encoding,
    /// The stream's samples run backwards through its fields: the first sample in the last
    /// (least significant) field. ION `shift="Right"`; false for every named format.
    pub reversed: bool,
}

impl SampleLayout {
    /// The named formats that [`SampleLayout::from_name`] knows.
    pub const NAMES: [&'static str; 6] =
        ["int8", "int8-iq", "int16-iq", "float32-iq", "2bit", "1bit"];

    /// A layout of one stream that fills its chunk from bit 0, samples in order.
    pub fn packed(
        chunk_bytes: usize,
        word_bytes: usize,
        little_endian: bool,
        samples_per_chunk: usize,
        quantization_bits: u32,
        is_complex: bool,
        encoding: Encoding,
    ) -> SampleLayout {
        SampleLayout {
            chunk_bytes,
            word_bytes,
            little_endian,
            samples_per_chunk,
            bit_offset: 0,
            quantization_bits,
            is_complex,
            encoding,
            reversed: false,
        }
    }

    /// Real signed bytes, one sample a byte.
    pub fn int8() -> SampleLayout {
        SampleLayout::packed(1, 1, true, 1, 8, false, Encoding::TC)
    }

    /// Complex signed bytes: I, Q.
    pub fn int8_iq() -> SampleLayout {
        SampleLayout::packed(2, 1, true, 1, 8, true, Encoding::TC)
    }

    /// Complex little-endian signed 16-bit integers: I, Q.
    pub fn int16_iq() -> SampleLayout {
        SampleLayout::packed(4, 2, true, 1, 16, true, Encoding::TC)
    }

    /// Complex little-endian IEEE float32: I, Q.
    pub fn float32_iq() -> SampleLayout {
        SampleLayout::packed(8, 4, true, 1, 32, true, Encoding::FP)
    }

    /// Real 2-bit two's complement adjusted (levels ±1, ±3), 4 samples a byte, the first in the
    /// most significant bits.
    pub fn two_bit() -> SampleLayout {
        SampleLayout::packed(1, 1, true, 4, 2, false, Encoding::TCA)
    }

    /// Real 1-bit, 8 samples a byte, most significant bit first; bit 0 → +1, bit 1 → −1 (TCA).
    pub fn one_bit() -> SampleLayout {
        SampleLayout::packed(1, 1, true, 8, 1, false, Encoding::TCA)
    }

    /// The layout of a named format (see [`SampleLayout::NAMES`]; case and `_`/`-` are ignored).
    pub fn from_name(name: &str) -> Result<SampleLayout, SampleError> {
        let key = name.trim().to_ascii_lowercase().replace('_', "-");
        match key.as_str() {
            "int8" => Ok(SampleLayout::int8()),
            "int8-iq" => Ok(SampleLayout::int8_iq()),
            "int16-iq" => Ok(SampleLayout::int16_iq()),
            "float32-iq" => Ok(SampleLayout::float32_iq()),
            "2bit" => Ok(SampleLayout::two_bit()),
            "1bit" => Ok(SampleLayout::one_bit()),
            _ => Err(SampleError::UnknownFormat(name.to_string())),
        }
    }

    /// Bits of one sample: the quantization, twice for complex samples.
    pub fn bits_per_sample(&self) -> usize {
        self.quantization_bits as usize * if self.is_complex { 2 } else { 1 }
    }

    /// Checks that the layout is consistent and that this decoder handles it.
    pub fn validate(&self) -> Result<(), SampleError> {
        let bad = |m: String| Err(SampleError::InvalidLayout(m));
        if self.chunk_bytes == 0 {
            return bad("chunk_bytes must be at least 1".into());
        }
        if self.word_bytes == 0 {
            return bad("word_bytes must be at least 1".into());
        }
        if !self.chunk_bytes.is_multiple_of(self.word_bytes) {
            return bad(format!(
                "chunk_bytes {} is not a multiple of word_bytes {}",
                self.chunk_bytes, self.word_bytes
            ));
        }
        if self.word_bytes > 8 {
            return Err(SampleError::Unsupported(format!(
                "words of {} bytes (at most 8 bytes a word are supported)",
                self.word_bytes
            )));
        }
        if self.samples_per_chunk == 0 {
            return bad("samples_per_chunk must be at least 1".into());
        }
        let q = self.quantization_bits;
        if q == 0 {
            return bad("quantization_bits must be at least 1".into());
        }
        if q > 32 {
            return Err(SampleError::Unsupported(format!(
                "{q}-bit components (at most 32 bits a component are supported)"
            )));
        }
        if self.encoding == Encoding::FP && q != 32 {
            return Err(SampleError::Unsupported(format!(
                "FP encoding with {q}-bit components (only IEEE float32, 32 bits, is supported)"
            )));
        }
        let end = self.bit_offset + self.samples_per_chunk * self.bits_per_sample();
        if end > self.chunk_bytes * 8 {
            return bad(format!(
                "{} samples of {} bits from bit {} need {} bits, but a chunk of {} bytes has {}",
                self.samples_per_chunk,
                self.bits_per_sample(),
                self.bit_offset,
                end,
                self.chunk_bytes,
                self.chunk_bytes * 8
            ));
        }
        Ok(())
    }

    /// Number of whole chunks in `n_bytes`, or the error naming the leftover bytes.
    pub fn chunks_in(&self, n_bytes: usize) -> Result<usize, SampleError> {
        let leftover = n_bytes % self.chunk_bytes.max(1);
        if leftover != 0 {
            return Err(SampleError::PartialChunk {
                len: n_bytes,
                chunk_bytes: self.chunk_bytes,
                leftover,
            });
        }
        Ok(n_bytes / self.chunk_bytes.max(1))
    }

    /// Bit position of component `c` (0 = I or real, 1 = Q) of sample `i` in the chunk.
    #[inline]
    fn field_position(&self, i: usize, c: usize) -> usize {
        let slot = if self.reversed {
            self.samples_per_chunk - 1 - i
        } else {
            i
        };
        self.bit_offset + slot * self.bits_per_sample() + c * self.quantization_bits as usize
    }
}

#[inline]
fn mask(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

#[inline]
fn sign_extend(u: u64, q: u32) -> i64 {
    let s = 64 - q;
    ((u << s) as i64) >> s
}

/// The words of one chunk, each assembled by the endianness (right-aligned in a u64).
#[inline]
fn load_words(chunk: &[u8], word_bytes: usize, little_endian: bool, words: &mut [u64]) {
    for (w, bytes) in words.iter_mut().zip(chunk.chunks_exact(word_bytes)) {
        let mut v = 0u64;
        if little_endian {
            for &b in bytes.iter().rev() {
                v = (v << 8) | b as u64;
            }
        } else {
            for &b in bytes {
                v = (v << 8) | b as u64;
            }
        }
        *w = v;
    }
}

/// `q` bits from position `p` (counted from the most significant bit of word 0) of a chunk whose
/// words of `wbits` bits each are `words`.
#[inline]
fn field(words: &[u64], wbits: usize, p: usize, q: u32) -> u64 {
    let mut v = 0u64;
    let mut p = p;
    let mut rem = q as usize;
    while rem > 0 {
        let wi = p / wbits;
        let off = p % wbits;
        let avail = wbits - off;
        let take = avail.min(rem);
        let seg = (words[wi] >> (avail - take)) & mask(take as u32);
        v = (v << take) | seg;
        rem -= take;
        p += take;
    }
    v
}

/// Decodes `raw` (a whole number of chunks) by `layout`, appending the samples to `out`
/// (`out` is not cleared). Real samples get imaginary part 0; `conjugate` negates Q.
pub fn decode(
    raw: &[u8],
    layout: &SampleLayout,
    conjugate: bool,
    out: &mut Vec<Complex32>,
) -> Result<(), SampleError> {
    layout.validate()?;
    let n_chunks = layout.chunks_in(raw.len())?;
    out.reserve(n_chunks * layout.samples_per_chunk);
    if !decode_fast(raw, layout, out) {
        decode_generic(raw, layout, out);
    }
    if conjugate && layout.is_complex {
        let start = out.len() - n_chunks * layout.samples_per_chunk;
        for z in &mut out[start..] {
            z.im = -z.im;
        }
    }
    Ok(())
}

/// The general decoder: any valid layout (already validated), bit by field, appended to `out`. `decode`
/// uses it where no fast path applies; public so that the benchmarks can compare the two.
pub fn decode_generic(raw: &[u8], layout: &SampleLayout, out: &mut Vec<Complex32>) {
    let q = layout.quantization_bits;
    let enc = layout.encoding;
    let n_words = layout.chunk_bytes / layout.word_bytes;
    let wbits = layout.word_bytes * 8;
    let mut words = vec![0u64; n_words];
    for chunk in raw.chunks_exact(layout.chunk_bytes) {
        load_words(chunk, layout.word_bytes, layout.little_endian, &mut words);
        for i in 0..layout.samples_per_chunk {
            let re = enc.value(field(&words, wbits, layout.field_position(i, 0), q), q);
            let im = if layout.is_complex {
                enc.value(field(&words, wbits, layout.field_position(i, 1), q), q)
            } else {
                0.0
            };
            out.push(Complex32::new(re, im));
        }
    }
}

/// Fast paths for the common layouts; returns false where none applies.
fn decode_fast(raw: &[u8], layout: &SampleLayout, out: &mut Vec<Complex32>) -> bool {
    let q = layout.quantization_bits;
    let spc = layout.samples_per_chunk;
    let cb = layout.chunk_bytes;
    let enc = layout.encoding;

    // One-byte chunks of sub-byte (or byte) fields: a table of the decoded samples of each byte.
    if cb == 1 {
        let mut table = vec![Complex32::new(0.0, 0.0); 256 * spc];
        let mut words = [0u64; 1];
        for b in 0..256usize {
            words[0] = b as u64;
            for i in 0..spc {
                let re = enc.value(field(&words, 8, layout.field_position(i, 0), q), q);
                let im = if layout.is_complex {
                    enc.value(field(&words, 8, layout.field_position(i, 1), q), q)
                } else {
                    0.0
                };
                table[b * spc + i] = Complex32::new(re, im);
            }
        }
        if spc == 1 {
            out.extend(raw.iter().map(|&b| table[b as usize]));
        } else {
            for &b in raw {
                out.extend_from_slice(&table[b as usize * spc..(b as usize + 1) * spc]);
            }
        }
        return true;
    }

    // Interleaved I/Q of one sample a chunk, I first, as little-endian 16-bit or 8-bit two's complement
    // (int16-iq, int8-iq): a flat conversion of the components, which the compiler vectorizes.
    if spc == 1
        && layout.is_complex
        && enc == Encoding::TC
        && layout.bit_offset == 0
        && !layout.reversed
        && (layout.field_position(0, 1) == q as usize)
        && ((q == 16 && layout.word_bytes == 2 && layout.little_endian && cb == 4)
            || (q == 8 && cb == 2))
    {
        let start = out.len();
        let count = raw.len() / cb;
        out.resize(start + count, Complex32::new(0.0, 0.0));
        // SAFETY: Complex32 is two f32 (repr(C)), so the new samples are 2·count contiguous f32.
        let components = unsafe {
            std::slice::from_raw_parts_mut(out[start..].as_mut_ptr() as *mut f32, 2 * count)
        };
        if q == 16 {
            for (value, bytes) in components.iter_mut().zip(raw.chunks_exact(2)) {
                *value = i16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            }
        } else {
            for (value, &byte) in components.iter_mut().zip(raw) {
                *value = byte as i8 as f32;
            }
        }
        return true;
    }

    // Byte-wide components on byte boundaries (int8-iq and the like): a table per byte value.
    if q == 8 && layout.word_bytes == 1 && layout.bit_offset.is_multiple_of(8) {
        let lut: Vec<f32> = (0..256u64).map(|u| enc.value(u, 8)).collect();
        let pos: Vec<(usize, usize)> = (0..spc)
            .map(|i| {
                (
                    layout.field_position(i, 0) / 8,
                    layout.field_position(i, 1) / 8,
                )
            })
            .collect();
        for chunk in raw.chunks_exact(cb) {
            for &(pi, pq) in &pos {
                let im = if layout.is_complex {
                    lut[chunk[pq] as usize]
                } else {
                    0.0
                };
                out.push(Complex32::new(lut[chunk[pi] as usize], im));
            }
        }
        return true;
    }

    // Little-endian 16-bit two's complement words (int16-iq and the like).
    if q == 16
        && layout.word_bytes == 2
        && layout.little_endian
        && layout.bit_offset.is_multiple_of(16)
        && enc == Encoding::TC
    {
        let pos: Vec<(usize, usize)> = (0..spc)
            .map(|i| {
                (
                    layout.field_position(i, 0) / 8,
                    layout.field_position(i, 1) / 8,
                )
            })
            .collect();
        for chunk in raw.chunks_exact(cb) {
            for &(pi, pq) in &pos {
                let re = i16::from_le_bytes([chunk[pi], chunk[pi + 1]]) as f32;
                let im = if layout.is_complex {
                    i16::from_le_bytes([chunk[pq], chunk[pq + 1]]) as f32
                } else {
                    0.0
                };
                out.push(Complex32::new(re, im));
            }
        }
        return true;
    }

    // Little-endian IEEE float32 words (float32-iq and the like).
    if enc == Encoding::FP
        && layout.word_bytes == 4
        && layout.little_endian
        && layout.bit_offset.is_multiple_of(32)
    {
        let pos: Vec<(usize, usize)> = (0..spc)
            .map(|i| {
                (
                    layout.field_position(i, 0) / 8,
                    layout.field_position(i, 1) / 8,
                )
            })
            .collect();
        let f = |c: &[u8], p: usize| f32::from_le_bytes([c[p], c[p + 1], c[p + 2], c[p + 3]]);
        for chunk in raw.chunks_exact(cb) {
            for &(pi, pq) in &pos {
                let im = if layout.is_complex { f(chunk, pq) } else { 0.0 };
                out.push(Complex32::new(f(chunk, pi), im));
            }
        }
        return true;
    }

    // Chunks of up to 64 bits: the whole chunk as one integer.
    if cb <= 8 {
        let n_words = cb / layout.word_bytes;
        let wbits = layout.word_bytes * 8;
        let total = cb * 8;
        let pos: Vec<(usize, usize)> = (0..spc)
            .map(|i| (layout.field_position(i, 0), layout.field_position(i, 1)))
            .collect();
        let mut words = [0u64; 8];
        for chunk in raw.chunks_exact(cb) {
            load_words(
                chunk,
                layout.word_bytes,
                layout.little_endian,
                &mut words[..n_words],
            );
            let mut v = 0u64;
            for &w in &words[..n_words] {
                v = if wbits >= 64 { w } else { (v << wbits) | w };
            }
            for &(pi, pq) in &pos {
                let re = enc.value((v >> (total - pi - q as usize)) & mask(q), q);
                let im = if layout.is_complex {
                    enc.value((v >> (total - pq - q as usize)) & mask(q), q)
                } else {
                    0.0
                };
                out.push(Complex32::new(re, im));
            }
        }
        return true;
    }
    false
}

/// Convenience: decodes into a new vector.
pub fn decode_to_vec(
    raw: &[u8],
    layout: &SampleLayout,
    conjugate: bool,
) -> Result<Vec<Complex32>, SampleError> {
    let mut out = Vec::new();
    decode(raw, layout, conjugate, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f32, im: f32) -> Complex32 {
        Complex32::new(re, im)
    }

    fn reals(v: &[Complex32]) -> Vec<f32> {
        assert!(v.iter().all(|z| z.im == 0.0));
        v.iter().map(|z| z.re).collect()
    }

    fn generic(raw: &[u8], layout: &SampleLayout) -> Vec<Complex32> {
        layout.validate().unwrap();
        let mut out = Vec::new();
        decode_generic(raw, layout, &mut out);
        out
    }

    #[test]
    fn int8_real() {
        let out = decode_to_vec(
            &[0x00, 0x01, 0x7f, 0x80, 0xff, 0xfd],
            &SampleLayout::int8(),
            false,
        )
        .unwrap();
        assert_eq!(reals(&out), vec![0.0, 1.0, 127.0, -128.0, -1.0, -3.0]);
        // conjugating a real stream changes nothing
        assert_eq!(
            decode_to_vec(&[0xfd], &SampleLayout::int8(), true).unwrap(),
            vec![c(-3.0, 0.0)]
        );
    }

    #[test]
    fn int8_iq_and_conjugate() {
        let raw = [0x01, 0xff, 0x80, 0x7f];
        let l = SampleLayout::int8_iq();
        assert_eq!(
            decode_to_vec(&raw, &l, false).unwrap(),
            vec![c(1.0, -1.0), c(-128.0, 127.0)]
        );
        assert_eq!(
            decode_to_vec(&raw, &l, true).unwrap(),
            vec![c(1.0, 1.0), c(-128.0, -127.0)]
        );
    }

    #[test]
    fn int16_iq_little_endian() {
        // I = 0x0102 = 258, Q = 0xfffe = -2; I = -32768, Q = 32767
        let raw = [0x02, 0x01, 0xfe, 0xff, 0x00, 0x80, 0xff, 0x7f];
        let out = decode_to_vec(&raw, &SampleLayout::int16_iq(), false).unwrap();
        assert_eq!(out, vec![c(258.0, -2.0), c(-32768.0, 32767.0)]);
        assert_eq!(generic(&raw, &SampleLayout::int16_iq()), out);
        let big = SampleLayout {
            little_endian: false,
            ..SampleLayout::int16_iq()
        };
        assert_eq!(
            decode_to_vec(&raw, &big, false).unwrap(),
            vec![c(513.0, -257.0), c(128.0, -129.0)]
        );
    }

    #[test]
    fn float32_iq() {
        let mut raw = Vec::new();
        for v in [1.5f32, -2.25, 0.0, 1e-3] {
            raw.extend_from_slice(&v.to_le_bytes());
        }
        let out = decode_to_vec(&raw, &SampleLayout::float32_iq(), false).unwrap();
        assert_eq!(out, vec![c(1.5, -2.25), c(0.0, 1e-3)]);
        assert_eq!(generic(&raw, &SampleLayout::float32_iq()), out);
        assert_eq!(
            decode_to_vec(&raw, &SampleLayout::float32_iq(), true).unwrap()[0],
            c(1.5, 2.25)
        );
    }

    #[test]
    fn two_bit_msb_first_tca() {
        // 0b00_01_10_11: x = 0, 1, -2, -1 -> 2x+1 = 1, 3, -3, -1
        let out =
            decode_to_vec(&[0b0001_1011, 0b1110_0100], &SampleLayout::two_bit(), false).unwrap();
        assert_eq!(
            reals(&out),
            vec![1.0, 3.0, -3.0, -1.0, -1.0, -3.0, 3.0, 1.0]
        );
    }

    #[test]
    fn two_bit_reversed_is_lsb_first() {
        let l = SampleLayout {
            reversed: true,
            ..SampleLayout::two_bit()
        };
        let out = decode_to_vec(&[0b0001_1011], &l, false).unwrap();
        assert_eq!(reals(&out), vec![-1.0, -3.0, 3.0, 1.0]);
        assert_eq!(generic(&[0b0001_1011], &l), out);
    }

    #[test]
    fn one_bit_msb_first() {
        let out =
            decode_to_vec(&[0b1000_0001, 0b0101_0101], &SampleLayout::one_bit(), false).unwrap();
        assert_eq!(
            reals(&out),
            vec![
                -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0,
                -1.0
            ]
        );
    }

    #[test]
    fn each_encoding_on_three_bits() {
        // u = 0..7 for 3-bit fields
        let expect: [(Encoding, [f32; 8]); 6] = [
            (Encoding::TC, [0., 1., 2., 3., -4., -3., -2., -1.]),
            (Encoding::TCA, [1., 3., 5., 7., -7., -5., -3., -1.]),
            (Encoding::OB, [-4., -3., -2., -1., 0., 1., 2., 3.]),
            (Encoding::OBA, [-7., -5., -3., -1., 1., 3., 5., 7.]),
            (Encoding::SM, [0., 1., 2., 3., -0., -1., -2., -3.]),
            (Encoding::SMA, [1., 3., 5., 7., -1., -3., -5., -7.]),
        ];
        // eight 3-bit fields 0,1,...,7 packed MSB first into 3 bytes: 000 001 010 011 100 101 110 111
        let raw = [0b0000_0101, 0b0011_1001, 0b0111_0111];
        for (enc, want) in expect {
            let l = SampleLayout::packed(3, 1, true, 8, 3, false, enc);
            let fast = decode_to_vec(&raw, &l, false).unwrap();
            assert_eq!(reals(&fast), want.to_vec(), "{enc}");
            assert_eq!(generic(&raw, &l), fast, "{enc}");
        }
    }

    #[test]
    fn each_encoding_on_one_and_two_bits() {
        let two: [(Encoding, [f32; 4]); 6] = [
            (Encoding::TC, [0., 1., -2., -1.]),
            (Encoding::TCA, [1., 3., -3., -1.]),
            (Encoding::OB, [-2., -1., 0., 1.]),
            (Encoding::OBA, [-3., -1., 1., 3.]),
            (Encoding::SM, [0., 1., -0., -1.]),
            (Encoding::SMA, [1., 3., -1., -3.]),
        ];
        for (enc, want) in two {
            let l = SampleLayout::packed(1, 1, true, 4, 2, false, enc);
            assert_eq!(
                reals(&decode_to_vec(&[0b0001_1011], &l, false).unwrap()),
                want.to_vec(),
                "{enc}"
            );
        }
        let one: [(Encoding, [f32; 2]); 4] = [
            (Encoding::TCA, [1., -1.]),
            (Encoding::OBA, [-1., 1.]),
            (Encoding::SMA, [1., -1.]),
            (Encoding::TC, [0., -1.]),
        ];
        for (enc, want) in one {
            let l = SampleLayout::packed(1, 1, true, 8, 1, false, enc);
            let out = reals(&decode_to_vec(&[0b0100_0000], &l, false).unwrap());
            assert_eq!(&out[..2], &want, "{enc}");
        }
    }

    #[test]
    fn word_endianness_and_bit_offset() {
        // 2-byte little-endian word 0x1234 stored as 34 12: bit string 0001 0010 0011 0100
        let l = SampleLayout {
            bit_offset: 4,
            ..SampleLayout::packed(2, 2, true, 3, 4, false, Encoding::OB)
        };
        let out = decode_to_vec(&[0x34, 0x12], &l, false).unwrap();
        assert_eq!(reals(&out), vec![2.0 - 8.0, 3.0 - 8.0, 4.0 - 8.0]);
        let be = SampleLayout {
            little_endian: false,
            ..l.clone()
        };
        // bit string 0011 0100 0001 0010
        assert_eq!(
            reals(&decode_to_vec(&[0x34, 0x12], &be, false).unwrap()),
            vec![-4.0, -7.0, -6.0]
        );
    }

    #[test]
    fn second_stream_of_a_shared_chunk() {
        // a chunk of one byte holding stream A (4 bits, 2 samples of 2-bit) then stream B (two 2-bit)
        let b = SampleLayout {
            bit_offset: 4,
            samples_per_chunk: 2,
            ..SampleLayout::two_bit()
        };
        assert_eq!(
            reals(&decode_to_vec(&[0b1111_0001], &b, false).unwrap()),
            vec![1.0, 3.0]
        );
    }

    #[test]
    fn complex_sub_byte_and_fields_across_words() {
        // 4-bit I/Q two's complement in one byte: I = 0b0111 = 7, Q = 0b1000 = -8
        let l = SampleLayout::packed(1, 1, true, 1, 4, true, Encoding::TC);
        assert_eq!(decode_to_vec(&[0x78], &l, true).unwrap(), vec![c(7.0, 8.0)]);
        // 12-bit fields straddling byte words: 0xabc, 0xdef in 3 bytes
        let l = SampleLayout::packed(3, 1, true, 2, 12, false, Encoding::OB);
        let out = decode_to_vec(&[0xab, 0xcd, 0xef], &l, false).unwrap();
        assert_eq!(
            reals(&out),
            vec![(0xabc - 2048) as f32, (0xdef - 2048) as f32]
        );
    }

    #[test]
    fn chunks_longer_than_64_bits_use_the_generic_path() {
        // 12-byte chunk of three 32-bit big-endian TC words, one real sample each
        let mut raw = Vec::new();
        for v in [-5i32, 7, i32::MIN] {
            raw.extend_from_slice(&v.to_be_bytes());
        }
        let l = SampleLayout::packed(12, 4, false, 3, 32, false, Encoding::TC);
        assert_eq!(
            reals(&decode_to_vec(&raw, &l, false).unwrap()),
            vec![-5.0, 7.0, i32::MIN as f32]
        );
        // a 40-bit chunk (IFEN E5 layout, 20 two-bit samples) through the u64 path equals the generic
        let raw: Vec<u8> = (0..50u8).map(|i| i.wrapping_mul(37)).collect();
        let l = SampleLayout {
            reversed: true,
            ..SampleLayout::packed(5, 5, true, 20, 2, false, Encoding::TCA)
        };
        assert_eq!(decode_to_vec(&raw, &l, false).unwrap(), generic(&raw, &l));
    }

    #[test]
    fn fast_paths_equal_generic_on_random_bytes() {
        let mut x = 0x12345678u32;
        let raw: Vec<u8> = (0..4096)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x >> 24) as u8
            })
            .collect();
        let mut layouts: Vec<SampleLayout> = SampleLayout::NAMES
            .iter()
            .map(|n| SampleLayout::from_name(n).unwrap())
            .collect();
        layouts.push(SampleLayout::packed(2, 1, true, 2, 4, true, Encoding::SMA));
        layouts.push(SampleLayout::packed(
            4,
            2,
            false,
            2,
            16,
            false,
            Encoding::TC,
        ));
        for l in layouts {
            let fast = decode_to_vec(&raw, &l, false).unwrap();
            let slow = generic(&raw, &l);
            assert_eq!(fast.len(), slow.len());
            for (a, b) in fast.iter().zip(&slow) {
                assert!(
                    a == b || (a.re.is_nan() && b.re.is_nan()) || (a.im.is_nan() && b.im.is_nan()),
                    "{l:?}"
                );
            }
        }
    }

    #[test]
    fn appends_to_out() {
        let mut out = vec![c(9.0, 9.0)];
        decode(&[0x01], &SampleLayout::int8(), false, &mut out).unwrap();
        assert_eq!(out, vec![c(9.0, 9.0), c(1.0, 0.0)]);
    }

    #[test]
    fn errors_are_specific() {
        let e = decode_to_vec(&[0; 7], &SampleLayout::int16_iq(), false).unwrap_err();
        assert_eq!(
            e,
            SampleError::PartialChunk {
                len: 7,
                chunk_bytes: 4,
                leftover: 3
            }
        );
        assert!(e.to_string().contains("3 byte(s) left over"), "{e}");
        let e = SampleLayout::from_name("int12").unwrap_err();
        assert!(
            e.to_string().contains("int12") && e.to_string().contains("2bit"),
            "{e}"
        );
        assert!(matches!(
            Encoding::from_name("XYZ"),
            Err(SampleError::UnknownEncoding(_))
        ));
        assert_eq!(Encoding::from_name("tca").unwrap(), Encoding::TCA);
        let too_many = SampleLayout {
            samples_per_chunk: 5,
            ..SampleLayout::two_bit()
        };
        assert!(matches!(
            too_many.validate(),
            Err(SampleError::InvalidLayout(_))
        ));
        let fp16 = SampleLayout {
            quantization_bits: 16,
            ..SampleLayout::float32_iq()
        };
        assert!(
            matches!(fp16.validate(), Err(SampleError::Unsupported(m)) if m.contains("float32"))
        );
        let wide = SampleLayout::packed(16, 16, true, 1, 8, false, Encoding::TC);
        assert!(matches!(wide.validate(), Err(SampleError::Unsupported(_))));
        let odd = SampleLayout::packed(3, 2, true, 1, 8, false, Encoding::TC);
        assert!(matches!(odd.validate(), Err(SampleError::InvalidLayout(_))));
    }

    #[test]
    fn from_name_knows_every_named_format() {
        assert_eq!(
            SampleLayout::from_name("INT16_IQ").unwrap(),
            SampleLayout::int16_iq()
        );
        for n in SampleLayout::NAMES {
            SampleLayout::from_name(n).unwrap().validate().unwrap();
        }
    }
}
