//! Speed of the Rust core's hot loops, one figure per line.
//!
//!     cargo bench -p indoorgnss-core                 # every benchmark
//!     cargo bench -p indoorgnss-core -- tracking     # those whose name contains "tracking"
//!
//! - `decode`: the IF sample decoder's fast paths against the generic decoder, per named format;
//! - `tracking`: one tracking channel on 1 s of a 45 dB-Hz signal at 5 MHz, and the real-time factor
//!   of ten such channels on one core;
//! - `block_bank`: the carrier wipe-off and the block-processing correlator bank (one and two streams);
//! - `block_jobs`: nine satellites on two streams, one by one and as one `correlate_jobs` call;
//! - `synthesis`: the simulator's noise generators, int16 quantization and path synthesis.
//!
//! Each figure is the best of a few repetitions (the machine may be shared).

use std::hint::black_box;
use std::time::Instant;

use indoorgnss_core::block::bank::{correlate_jobs, correlate_periods, Job};
use indoorgnss_core::block::{CodeComb, ReplicaSegment};
use indoorgnss_core::constants::CA_CODE_LENGTH;
use indoorgnss_core::replica::{code_rate_for_doppler, wipe_carrier};
use indoorgnss_core::rng::Rng;
use indoorgnss_core::samples::{decode, decode_generic, SampleLayout};
use indoorgnss_core::synth::paths::{quantize_i16, synthesize_paths, FrontEndConfig, PathTrack};
use indoorgnss_core::synth::{synthesize, ToneSatellite, ToneSignalConfig};
use indoorgnss_core::tracking::{TrackingChannel, TrackingConfig};
use num_complex::Complex32;

/// The least wall time, s, of `repeats` runs of `work`.
fn best_of(repeats: usize, mut work: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let start = Instant::now();
            work();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn decode_speed() {
    let raw: Vec<u8> = (0..16_000_000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 24) as u8)
        .collect();
    for name in SampleLayout::NAMES {
        let layout = SampleLayout::from_name(name).unwrap();
        let mut out = Vec::with_capacity(raw.len() * 8);
        decode(&raw, &layout, false, &mut out).unwrap(); // touch the output memory once
        let samples = out.len() as f64;
        let fast = best_of(3, || {
            out.clear();
            decode(&raw, &layout, false, &mut out).unwrap();
        });
        let generic = best_of(3, || {
            out.clear();
            decode_generic(&raw, &layout, &mut out);
        });
        println!(
            "decode {name:>10}: fast {:7.1} Msample/s, generic {:7.1} Msample/s, ratio {:.1}",
            samples / fast / 1e6,
            samples / generic / 1e6,
            generic / fast
        );
    }
}

fn tone(prn: u8, doppler_hz: f64, delay_chips: f64, cn0_dbhz: f64) -> ToneSatellite {
    ToneSatellite {
        prn,
        doppler_hz,
        code_phase_chips: delay_chips,
        cn0_dbhz,
        carrier_phase_rad: 0.3,
        with_data: true,
    }
}

fn tone_config(fs_hz: f64, if_hz: f64, seed: u64) -> ToneSignalConfig {
    ToneSignalConfig {
        fs_hz,
        if_hz,
        noise_sigma: 1.0,
        seed,
    }
}

fn tracking_speed() {
    let (fs, if_hz) = (5e6, 0.42e6);
    let x = synthesize(
        &[tone(3, 1500.0, 100.0, 45.0)],
        &tone_config(fs, if_hz, 1),
        0,
        5_000_000,
    )
    .unwrap();
    let seconds = best_of(5, || {
        let mut channel =
            TrackingChannel::new(3, fs, if_hz, 1510.0, 100.1, TrackingConfig::default()).unwrap();
        for (i, block) in x.chunks(500_000).enumerate() {
            black_box(channel.process(block, (i * 500_000) as u64).unwrap());
        }
    });
    println!(
        "tracking: one channel, 1 s at 5 MHz: {:.1} ms ({:.2} ns/sample); 10 channels: {:.1}x real time",
        seconds * 1e3,
        seconds / 5e6 * 1e9,
        1.0 / (10.0 * seconds)
    );
}

const BLOCK_FS_HZ: f64 = 5.0e6;
const BLOCK_IF_HZ: f64 = 0.42e6;

/// The replica of a signal with Doppler `doppler_hz` and code delay `delay_chips` at sample 0.
fn replica(doppler_hz: f64, delay_chips: f64) -> ReplicaSegment {
    ReplicaSegment {
        start_sample: 0,
        code_phase_chips: (-delay_chips).rem_euclid(CA_CODE_LENGTH as f64),
        code_rate_cps: code_rate_for_doppler(doppler_hz),
        carrier_cycles: 0.0,
        carrier_freq_hz: BLOCK_IF_HZ + doppler_hz,
    }
}

fn block_bank_speed() {
    let n = 5_000_000usize;
    let x = synthesize(
        &[tone(7, 1234.5, 321.37, 45.0)],
        &tone_config(BLOCK_FS_HZ, BLOCK_IF_HZ, 9),
        0,
        n,
    )
    .unwrap();
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let segments = [replica(1234.5, 321.37)];
    let mut scratch = Vec::new();
    let wipe = best_of(3, || {
        for chunk in x.chunks(5000) {
            wipe_carrier(chunk, 0.1, 0.0843, &mut scratch);
        }
    });
    let correlate = |streams: &[&[Complex32]]| {
        correlate_periods(
            streams,
            0,
            BLOCK_FS_HZ,
            BLOCK_IF_HZ,
            7,
            &segments,
            n as u64,
            &comb,
        )
        .unwrap()
    };
    let one = best_of(3, || {
        black_box(correlate(&[&x]));
    });
    let two = best_of(3, || {
        black_box(correlate(&[&x, &x]));
    });
    let per_sample = |s: f64| s / n as f64 * 1e9;
    println!(
        "block bank: wipe {:.2} ns/sample, bank {:.2} ns/sample, two streams {:.2} ns/sample of each",
        per_sample(wipe),
        per_sample(one),
        per_sample(two)
    );
}

fn block_jobs_speed() {
    let n = 1_250_000usize;
    let a = synthesize(
        &[tone(7, 1234.5, 321.37, 45.0)],
        &tone_config(BLOCK_FS_HZ, BLOCK_IF_HZ, 1),
        0,
        n,
    )
    .unwrap();
    let b = synthesize(
        &[tone(7, 1234.5, 321.57, 35.0)],
        &tone_config(BLOCK_FS_HZ, BLOCK_IF_HZ, 2),
        0,
        n,
    )
    .unwrap();
    let prns = [3u8, 4, 7, 10, 11, 14, 19, 22, 23];
    let segments: Vec<[ReplicaSegment; 1]> = (0..prns.len())
        .map(|i| [replica(-3000.0 + 700.0 * i as f64, 100.0 * i as f64 + 0.3)])
        .collect();
    let combs: Vec<CodeComb> = prns
        .iter()
        .map(|&p| CodeComb::new(p, 0.24, 0.02).unwrap())
        .collect();
    let streams: [&[Complex32]; 2] = [&a, &b];
    let one_by_one = best_of(3, || {
        for (k, &prn) in prns.iter().enumerate() {
            black_box(
                correlate_periods(
                    &streams,
                    0,
                    BLOCK_FS_HZ,
                    BLOCK_IF_HZ,
                    prn,
                    &segments[k],
                    n as u64,
                    &combs[k],
                )
                .unwrap(),
            );
        }
    });
    let jobs: Vec<Job> = prns
        .iter()
        .enumerate()
        .map(|(k, &prn)| Job {
            prn,
            segments: &segments[k],
            end_sample: n as u64,
            streams: vec![0, 1],
            if_hz: BLOCK_IF_HZ,
        })
        .collect();
    let shifts: Vec<[usize; 2]> = combs.iter().map(|c| c.noise_shifts).collect();
    let together = best_of(3, || {
        black_box(correlate_jobs(&streams, 0, BLOCK_FS_HZ, &jobs, 0.02, 12, &shifts).unwrap());
    });
    let per = |s: f64| s / (prns.len() * n) as f64 * 1e9;
    println!(
        "block jobs: nine satellites, two streams: one by one {:.2} ns, together {:.2} ns per sample and satellite",
        per(one_by_one),
        per(together)
    );
}

fn synthesis_speed() {
    let fs = 5e6;
    let epochs = 1002;
    let paths: Vec<PathTrack> = (0..15)
        .map(|i| {
            let d = -4000.0 + 500.0 * i as f64;
            let t: Vec<f64> = (0..epochs).map(|k| k as f64 * 1e-3).collect();
            PathTrack {
                prn: (i % 32 + 1) as u8,
                t0_s: 0.0,
                dt_s: 1e-3,
                code_chips: t
                    .iter()
                    .map(|t| 1.023e6 * (1.0 + d / 1575.42e6) * t + 10.0 * i as f64)
                    .collect(),
                carrier_cycles: t.iter().map(|t| d * t + 3.0 * t * t).collect(),
                amplitude: vec![0.05; epochs],
                bits: vec![1; 60],
                bits_first_index: 0,
                bit_origin_chips: 0.0,
            }
        })
        .collect();
    // The noise with f64 sin/cos per sample (the alternative to the angle tables).
    let mut reference = vec![Complex32::new(0.0, 0.0); 500_000];
    let sin_cos = best_of(5, || {
        for _ in 0..10 {
            let mut rng = Rng::new(5);
            for value in reference.iter_mut() {
                let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
                let u2 = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                let radius = (-u1.ln()).sqrt();
                let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
                *value = Complex32::new((radius * c) as f32, (radius * s) as f32);
            }
            black_box(&reference);
        }
    });
    println!("synthesis: noise with f64 sin/cos: {sin_cos:.3} s per s of signal");
    let mut box_muller = Rng::new(5);
    let gaussian = best_of(5, || {
        for _ in 0..10 {
            for value in reference.iter_mut() {
                *value = Complex32::new(box_muller.gaussian() as f32, box_muller.gaussian() as f32);
            }
            black_box(&reference);
        }
    });
    println!(
        "synthesis: noise with Rng::gaussian (as the tone generator): {gaussian:.3} s per s of signal"
    );
    let front_end = |noise_sigma: f64| FrontEndConfig {
        fs_hz: fs,
        if_hz: 0.42e6,
        noise_sigma,
        seed: 1,
        stream_id: 0,
    };
    let samples = synthesize_paths(&paths, &front_end(1.0), 0, 500_000).unwrap();
    let mut quantized = Vec::new();
    let quantization = best_of(3, || {
        for _ in 0..10 {
            black_box(quantize_i16(&samples, 700.0, &mut quantized));
        }
    });
    println!("synthesis: int16 quantization: {quantization:.3} s per s of signal");
    for (noise, with_paths) in [(0.0, true), (1.0, false), (1.0, true)] {
        let config = front_end(noise);
        let p = if with_paths { &paths[..] } else { &[][..] };
        let seconds = best_of(5, || {
            for piece in 0..10 {
                black_box(synthesize_paths(p, &config, piece * 500_000, 500_000).unwrap());
            }
        });
        println!(
            "synthesis: noise {noise} paths {with_paths}: {seconds:.3} s per s of signal, {:.2} ns per path-sample",
            seconds / (5e6 * 15.0) * 1e9
        );
    }
}

fn main() {
    let benchmarks: [(&str, fn()); 5] = [
        ("decode", decode_speed),
        ("tracking", tracking_speed),
        ("block_bank", block_bank_speed),
        ("block_jobs", block_jobs_speed),
        ("synthesis", synthesis_speed),
    ];
    // `cargo bench` passes `--bench`; any other argument selects benchmarks by name.
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    for (name, run) in benchmarks {
        if filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str())) {
            run();
        }
    }
}
