//! Block processing against direct correlation and against signals with known offsets.

use num_complex::Complex32;

use super::bank::{correlate_periods, quiet_shifts};
use super::search::{find_peak, search_blocks, BlockSpan};
use super::{CodeComb, ReplicaSegment};
use crate::codes::ca_code;
use crate::constants::CA_CODE_LENGTH;
use crate::replica::code_rate_for_doppler;
use crate::synth::tone::{synthesize, ToneSatellite, ToneSignalConfig};

const FS: f64 = 5.0e6;
const IF: f64 = 0.42e6;

fn satellite(doppler_hz: f64, delay_chips: f64, cn0_dbhz: f64, phase_rad: f64) -> ToneSatellite {
    ToneSatellite {
        prn: 7,
        doppler_hz,
        code_phase_chips: delay_chips,
        cn0_dbhz,
        carrier_phase_rad: phase_rad,
        with_data: true,
    }
}

/// The replica of a signal with Doppler `doppler_hz` and code delay `delay_chips` at sample 0.
fn replica(doppler_hz: f64, delay_chips: f64) -> ReplicaSegment {
    ReplicaSegment {
        start_sample: 0,
        code_phase_chips: (-delay_chips).rem_euclid(CA_CODE_LENGTH as f64),
        code_rate_cps: code_rate_for_doppler(doppler_hz),
        carrier_cycles: 0.0,
        carrier_freq_hz: IF + doppler_hz,
    }
}

/// The phase (cycles) of the bank's two-stage carrier replica at sample i of a period whose code epoch
/// is at `epoch` (fractional sample): the IF mixing at the sample plus the residual carrier at the
/// centre of the sample's chip.
fn two_stage_cycles(segment: &ReplicaSegment, epoch: f64, i: usize) -> f64 {
    let step = segment.code_rate_cps / FS;
    let chip = ((i as f64 - epoch) * step).floor();
    let centre = epoch + (chip + 0.5) / step;
    IF * i as f64 / FS + segment.carrier_cycles + (segment.carrier_freq_hz - IF) * centre / FS
}

/// The correlation of samples `first..first + n` with the code delayed by `delta` chips, mixed down by
/// the carrier phase `cycles(i)`.
fn direct_correlation(
    x: &[Complex32],
    segment: &ReplicaSegment,
    epoch: f64,
    first: usize,
    n: usize,
    delta: f64,
    cycles: impl Fn(usize) -> f64,
) -> num_complex::Complex64 {
    let code = ca_code(7).unwrap();
    let step = segment.code_rate_cps / FS;
    let mut direct = num_complex::Complex64::new(0.0, 0.0);
    for (i, sample) in x.iter().enumerate().skip(first).take(n) {
        let phase = (i as f64 - epoch) * step - delta;
        let chip = phase.floor().rem_euclid(CA_CODE_LENGTH as f64) as usize;
        let y = num_complex::Complex64::new(sample.re as f64, sample.im as f64)
            * num_complex::Complex64::from_polar(1.0, -std::f64::consts::TAU * cycles(i));
        direct += y * code[chip] as f64;
    }
    direct
}

#[test]
fn comb_equals_direct_correlation_with_delayed_replicas() {
    let x = synthesize(
        &[satellite(1234.5, 321.37, 45.0, 0.3)],
        &ToneSignalConfig {
            fs_hz: FS,
            if_hz: IF,
            noise_sigma: 1.0,
            seed: 9,
        },
        0,
        20_000,
    )
    .unwrap();
    let segment = ReplicaSegment {
        start_sample: 0,
        code_phase_chips: 700.123,
        code_rate_cps: 1.023e6 * (1.0 + 3e-6),
        carrier_cycles: 0.25,
        carrier_freq_hz: IF + 1230.0,
    };
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let out = correlate_periods(&[&x], 0, FS, IF, 7, &[segment], x.len() as u64, &comb)
        .unwrap()
        .remove(0);
    assert_eq!(
        out.samples.len(),
        3,
        "whole periods in 4 ms that start at the first code epoch"
    );
    let offsets = comb.offsets_chips();
    for (k, &epoch) in out.epoch_sample.iter().enumerate() {
        let (first, n) = (epoch.ceil() as usize, out.samples[k] as usize);
        for (o, &delta) in offsets.iter().enumerate() {
            let direct = direct_correlation(&x, &segment, epoch, first, n, delta, |i| {
                two_stage_cycles(&segment, epoch, i)
            });
            let fast = out.values[k * comb.len() + o];
            let error =
                (num_complex::Complex64::new(fast.re as f64, fast.im as f64) - direct).norm();
            // f32 accumulation over 5000 samples of unit variance, and ties at chip boundaries.
            assert!(
                error < 0.05 + 1e-4 * direct.norm(),
                "period {k} offset {delta}: {fast} vs {direct}"
            );
        }
    }
}

#[test]
fn the_two_stage_carrier_loses_what_the_residual_turns_within_a_chip() {
    // A noise-free signal 20 kHz off the IF, correlated at its code delay: the residual carrier, held
    // at each chip's centre, is off by up to ±π·Δf·T_chip within the chip, so the correlation keeps
    // |mean exp(jε)| = sinc(Δf·T_chip) of its amplitude, a loss of (π·Δf·T_chip)²/6 (a second-order
    // effect: the phase errors average out), and its phase.
    let doppler = 20_000.0;
    let x = synthesize(
        &[satellite(doppler, 321.37, 80.0, 0.3)],
        &ToneSignalConfig {
            fs_hz: FS,
            if_hz: IF,
            noise_sigma: 0.0,
            seed: 9,
        },
        0,
        20_000,
    )
    .unwrap();
    let segment = replica(doppler, 321.37);
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let out = correlate_periods(&[&x], 0, FS, IF, 7, &[segment], x.len() as u64, &comb)
        .unwrap()
        .remove(0);
    let x_chip = doppler / segment.code_rate_cps;
    let theory = (std::f64::consts::PI * x_chip).powi(2) / 6.0;
    for (k, &epoch) in out.epoch_sample.iter().enumerate() {
        let (first, n) = (epoch.ceil() as usize, out.samples[k] as usize);
        let exact = direct_correlation(&x, &segment, epoch, first, n, 0.0, |i| {
            segment.carrier_cycles + segment.carrier_freq_hz * i as f64 / FS
        });
        let fast = out.values[k * comb.len() + comb.steps_per_side];
        let fast = num_complex::Complex64::new(fast.re as f64, fast.im as f64);
        let loss = 1.0 - fast.norm() / exact.norm();
        assert!(
            (loss - theory).abs() < 0.3 * theory,
            "period {k}: loss {loss:.3e}, theory {theory:.3e}"
        );
        assert!(
            (fast / exact).arg().abs() < 1e-3,
            "period {k}: phase {:.2e} rad",
            (fast / exact).arg()
        );
    }
}

#[test]
fn noise_shifts_see_no_signal() {
    let shifts = quiet_shifts(7).unwrap();
    assert!(shifts[0] > 100 && shifts[1] < 1000 && shifts[0] != shifts[1]);
    let x = synthesize(
        &[satellite(500.0, 100.2, 60.0, 0.0)],
        &ToneSignalConfig {
            fs_hz: FS,
            if_hz: IF,
            noise_sigma: 0.0,
            seed: 1,
        },
        0,
        50_000,
    )
    .unwrap();
    let comb = CodeComb::new(7, 0.1, 0.05).unwrap();
    let out = correlate_periods(
        &[&x],
        0,
        FS,
        IF,
        7,
        &[replica(500.0, 100.2)],
        x.len() as u64,
        &comb,
    )
    .unwrap()
    .remove(0);
    for k in 0..out.samples.len() {
        let prompt = out.values[k * comb.len() + comb.steps_per_side].norm_sqr();
        for z in &out.noise[2 * k..2 * k + 2] {
            assert!(z.norm_sqr() < 1e-5 * prompt, "{} vs {prompt}", z.norm_sqr());
        }
    }
}

#[test]
fn the_grid_maximum_finds_a_known_doppler_and_code_offset() {
    // Reference strong and exactly on the replica; the rover 3.7 Hz higher and 0.13 chip later,
    // with the same data bits.
    let (doppler, delay) = (-2100.0, 512.6);
    let cfg = |seed| ToneSignalConfig {
        fs_hz: FS,
        if_hz: IF,
        noise_sigma: 1.0,
        seed,
    };
    let count = (FS * 0.1) as usize + 10_000;
    let mut reference =
        synthesize(&[satellite(doppler, delay, 50.0, 1.0)], &cfg(5), 0, count).unwrap();
    let rover = synthesize(
        &[satellite(doppler + 3.7, delay + 0.13, 45.0, -2.0)],
        &cfg(5),
        0,
        count,
    )
    .unwrap();
    // Independent noise on the reference (the same seed gives the same bits and the same noise).
    let other = synthesize(&[], &cfg(77), 0, count).unwrap();
    let own = synthesize(&[], &cfg(5), 0, count).unwrap();
    for ((r, o), n) in reference.iter_mut().zip(&other).zip(&own) {
        *r = *r - n + o;
    }
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let segments = [replica(doppler, delay)];
    let ref_out = correlate_periods(&[&reference], 0, FS, IF, 7, &segments, count as u64, &comb)
        .unwrap()
        .remove(0);
    let rov_out = correlate_periods(&[&rover], 0, FS, IF, 7, &segments, count as u64, &comb)
        .unwrap()
        .remove(0);
    let periods = 100;
    let wipe: Vec<Complex32> = (0..periods)
        .map(|k| {
            let p = ref_out.values[k * comb.len() + comb.steps_per_side];
            p.conj() / p.norm()
        })
        .collect();
    let times: Vec<f64> = (0..periods)
        .map(|k| (rov_out.epoch_sample[k] + 0.5 * rov_out.samples[k] as f64) / FS)
        .collect();
    let dopplers: Vec<f64> = (-50..=50).map(|i| i as f64 * 0.2).collect();
    let energy = search_blocks(
        &rov_out.values[..periods * comb.len()],
        comb.len(),
        &wipe,
        &times,
        &[BlockSpan {
            first_period: 0,
            periods,
        }],
        &dopplers,
        5,
    )
    .unwrap();
    let peak = find_peak(&energy, dopplers.len(), comb.len()).unwrap();
    let doppler_estimate = (peak.doppler_index as f64 + peak.doppler_fraction) * 0.2 - 10.0;
    let code_estimate = (peak.code_index as f64 + peak.code_fraction) * 0.02 - 0.24;
    // Cramér-Rao at 45 dB-Hz over 100 ms (Eq 3-7): 0.07 Hz; four sigma, plus the reference's share.
    assert!((doppler_estimate - 3.7).abs() < 0.35, "{doppler_estimate}");
    assert!((code_estimate - 0.13).abs() < 0.02, "{code_estimate}");
    assert!(!peak.on_edge);
}

#[test]
fn bad_combs_and_grids_are_refused() {
    assert!(CodeComb::new(7, 1.0, 0.02).is_err());
    assert!(CodeComb::new(7, 0.2, 0.0).is_err());
    assert!(find_peak(&[1.0, 2.0, 3.0], 2, 2).is_err());
    assert!(search_blocks(
        &[Complex32::new(1.0, 0.0); 4],
        2,
        &[Complex32::new(1.0, 0.0)],
        &[0.0],
        &[],
        &[0.0],
        1
    )
    .is_err());
}

#[test]
fn the_parabola_vertex_is_exact_for_a_parabola() {
    let grid: Vec<f32> = (0..5).map(|i| 10.0 - (i as f32 - 2.3).powi(2)).collect();
    let peak = find_peak(&grid, 5, 1).unwrap();
    assert_eq!(peak.doppler_index, 2);
    assert!((peak.doppler_fraction - 0.3).abs() < 1e-5);
}

#[test]
fn streams_processed_together_equal_streams_processed_alone() {
    let cfg = |seed| ToneSignalConfig {
        fs_hz: FS,
        if_hz: IF,
        noise_sigma: 1.0,
        seed,
    };
    let a = synthesize(&[satellite(300.0, 12.3, 45.0, 0.0)], &cfg(1), 0, 30_000).unwrap();
    let b = synthesize(&[satellite(300.0, 12.5, 35.0, 1.0)], &cfg(2), 0, 30_000).unwrap();
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let seg = [replica(300.0, 12.3)];
    let both = correlate_periods(&[&a, &b], 0, FS, IF, 7, &seg, 30_000, &comb).unwrap();
    let alone_b = correlate_periods(&[&b], 0, FS, IF, 7, &seg, 30_000, &comb)
        .unwrap()
        .remove(0);
    assert_eq!(both.len(), 2);
    assert_eq!(both[1], alone_b);
    assert_eq!(both[0].epoch_sample, both[1].epoch_sample);
    assert!(correlate_periods(&[&a, &b[..100]], 0, FS, IF, 7, &seg, 30_000, &comb).is_err());
}

#[test]
fn streams_of_different_ifs_in_one_call_equal_each_stream_alone() {
    // Two front ends with different IFs on one clock: one job per stream with its own replica and IF.
    use super::bank::{correlate_jobs, Job};
    let other_if = IF + 200e3;
    let a = synthesize(
        &[satellite(300.0, 12.3, 45.0, 0.0)],
        &ToneSignalConfig {
            fs_hz: FS,
            if_hz: IF,
            noise_sigma: 1.0,
            seed: 1,
        },
        0,
        30_000,
    )
    .unwrap();
    let b = synthesize(
        &[satellite(300.0, 12.3, 45.0, 0.0)],
        &ToneSignalConfig {
            fs_hz: FS,
            if_hz: other_if,
            noise_sigma: 1.0,
            seed: 2,
        },
        0,
        30_000,
    )
    .unwrap();
    let comb = CodeComb::new(7, 0.24, 0.02).unwrap();
    let seg_a = [replica(300.0, 12.3)];
    let seg_b = [ReplicaSegment {
        carrier_freq_hz: other_if + 300.0,
        ..seg_a[0]
    }];
    let jobs = [
        Job {
            prn: 7,
            segments: &seg_a,
            end_sample: 30_000,
            streams: vec![0],
            if_hz: IF,
        },
        Job {
            prn: 7,
            segments: &seg_b,
            end_sample: 30_000,
            streams: vec![1],
            if_hz: other_if,
        },
    ];
    let together = correlate_jobs(
        &[&a, &b],
        0,
        FS,
        &jobs,
        comb.step_chips,
        comb.steps_per_side,
        &[comb.noise_shifts; 2],
    )
    .unwrap();
    let alone_a = correlate_periods(&[&a], 0, FS, IF, 7, &seg_a, 30_000, &comb)
        .unwrap()
        .remove(0);
    let alone_b = correlate_periods(&[&b], 0, FS, other_if, 7, &seg_b, 30_000, &comb)
        .unwrap()
        .remove(0);
    assert_eq!(together[0][0], alone_a);
    assert_eq!(together[1][0], alone_b);
    // Each stream's signal is found at its own IF: at 45 dB-Hz a period's prompt power is 2·31.6 times
    // the noise correlators' (off by 200 kHz it would be at the noise).
    for out in [&alone_a, &alone_b] {
        let periods = out.samples.len() as f32;
        let prompt: f32 = (0..out.samples.len())
            .map(|k| out.values[k * comb.len() + comb.steps_per_side].norm_sqr())
            .sum::<f32>()
            / periods;
        let noise: f32 = out.noise.iter().map(|z| z.norm_sqr()).sum::<f32>() / (2.0 * periods);
        assert!(
            prompt > 20.0 * noise,
            "prompt power {prompt}, noise {noise}"
        );
    }
    // A stream's IF must be one: two jobs on stream 0 with different IFs are refused.
    let clash = [
        Job {
            streams: vec![0],
            ..jobs[1].clone()
        },
        jobs[0].clone(),
    ];
    assert!(correlate_jobs(
        &[&a, &b],
        0,
        FS,
        &clash,
        comb.step_chips,
        comb.steps_per_side,
        &[comb.noise_shifts; 2]
    )
    .is_err());
    // A carrier far from the IF is refused.
    let far = [ReplicaSegment {
        carrier_freq_hz: IF + 60e3,
        ..seg_a[0]
    }];
    assert!(correlate_periods(&[&a], 0, FS, IF, 7, &far, 30_000, &comb).is_err());
}
