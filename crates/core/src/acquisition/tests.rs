use super::*;
use crate::synth::{synthesize, ToneSatellite, ToneSignalConfig};

fn satellite(prn: u8, doppler_hz: f64, code_phase_chips: f64, cn0_dbhz: f64) -> ToneSatellite {
    ToneSatellite {
        prn,
        doppler_hz,
        code_phase_chips,
        cn0_dbhz,
        carrier_phase_rad: 0.7,
        with_data: true,
    }
}

fn signal(sats: &[ToneSatellite], fs_hz: f64, ms: usize, seed: u64) -> Vec<Complex32> {
    let config = ToneSignalConfig {
        fs_hz,
        if_hz: 0.42e6,
        noise_sigma: 1.0,
        seed,
    };
    synthesize(sats, &config, 0, (fs_hz * ms as f64 * 1e-3) as usize + 10).unwrap()
}

#[test]
fn finds_every_satellite_at_45_dbhz() {
    let sats = vec![
        satellite(3, -3210.0, 100.3, 45.0),
        satellite(11, 4470.0, 870.8, 45.0),
        satellite(24, 250.0, 3.6, 45.0),
        satellite(31, -8750.0, 512.0, 45.0),
    ];
    let fs = 5e6;
    let samples = signal(&sats, fs, 10, 1);
    let spaces: Vec<SearchSpace> = (1..=32).map(|p| SearchSpace::cold(p, 10_000.0)).collect();
    let config = AcquisitionConfig::default();
    let results = acquire(&samples, fs, 0.42e6, &spaces, &config).unwrap();
    for result in &results {
        match sats.iter().find(|s| s.prn == result.prn) {
            Some(truth) => {
                assert!(
                    result.detected,
                    "PRN {} not detected: {result:?}",
                    result.prn
                );
                assert!(
                    (result.doppler_hz - truth.doppler_hz).abs() < 250.0,
                    "{result:?}"
                );
                let chip_error = (result.code_phase_chips - truth.code_phase_chips + 511.5)
                    .rem_euclid(1023.0)
                    - 511.5;
                assert!(
                    chip_error.abs() * fs / 1.023e6 < 1.0,
                    "PRN {} code error {chip_error}",
                    truth.prn
                );
                assert!(
                    (result.cn0_dbhz - 45.0).abs() < 3.0,
                    "C/N0 {}",
                    result.cn0_dbhz
                );
            }
            None => assert!(!result.detected, "false detection {result:?}"),
        }
    }
}

#[test]
fn long_coherent_search_at_non_integer_rate_and_code_doppler() {
    // 4.092 MHz is an integer number of samples per ms; 3.9 MHz is not (3900 exactly, but try
    // 4.1e6 + 123 which is not an integer per ms) — both paths must find the signal.
    let sats = vec![satellite(7, 7321.0, 300.0, 38.0)];
    for &fs in &[4.092e6, 4.100123e6] {
        let mut sats = sats.clone();
        sats[0].with_data = false;
        let samples = signal(&sats, fs, 100, 5);
        let config = AcquisitionConfig {
            coherent_ms: 10,
            noncoherent: 10,
            ..Default::default()
        };
        let space = SearchSpace {
            prn: 7,
            doppler_center_hz: 7000.0,
            doppler_halfwidth_hz: 1000.0,
            code_center_chips: None,
            code_halfwidth_chips: 0.0,
        };
        let result = &acquire(&samples, fs, 0.42e6, &[space], &config).unwrap()[0];
        assert!(result.detected, "fs {fs}: {result:?}");
        assert!(
            (result.doppler_hz - 7321.0).abs() < 25.0,
            "fs {fs}: {}",
            result.doppler_hz
        );
        let chip_error = result.code_phase_chips - 300.0;
        assert!(
            chip_error.abs() < 1.023e6 / fs,
            "fs {fs}: code error {chip_error} chips"
        );
    }
}

#[test]
fn assisted_window_restricts_the_search() {
    let sats = vec![satellite(9, 1500.0, 200.0, 44.0)];
    let fs = 5e6;
    let samples = signal(&sats, fs, 10, 9);
    let config = AcquisitionConfig::default();
    let inside = SearchSpace {
        prn: 9,
        doppler_center_hz: 1400.0,
        doppler_halfwidth_hz: 500.0,
        code_center_chips: Some(195.0),
        code_halfwidth_chips: 10.0,
    };
    let outside = SearchSpace {
        code_center_chips: Some(600.0),
        ..inside.clone()
    };
    let results = acquire(&samples, fs, 0.42e6, &[inside.clone(), outside], &config).unwrap();
    assert!(results[0].detected);
    assert!((results[0].code_phase_chips - 200.0).abs() < 0.3);
    assert_eq!(results[0].doppler_bins_hz.len(), 3);
    // ±10 chips at 4.888 samples per chip: lags -48..=48.
    assert_eq!(results[0].cells, 3 * 97);
    assert!(!results[1].detected, "{:?}", results[1]);
}

#[test]
fn noise_metric_follows_the_gamma_law() {
    // Without signal, metric·K ~ Gamma(K, 1) in every cell: its mean over the surface is 1 by
    // construction and its variance 1/K. 20 runs of 41 × 5000 cells; the cells are correlated
    // (about 4.9 samples per chip), so the tolerance is loose (10 %) but still rejects K = 1 or
    // a missing non-coherent sum (variance 1 instead of 0.1).
    let fs = 5e6;
    let config = AcquisitionConfig {
        keep_surface: true,
        ..Default::default()
    };
    let mut variances = Vec::new();
    for seed in 0..4 {
        let samples = signal(&[], fs, 10, 100 + seed);
        let result = &acquire(
            &samples,
            fs,
            0.0,
            &[SearchSpace::cold(1, 10_000.0)],
            &config,
        )
        .unwrap()[0];
        let mean: f64 =
            result.surface.iter().map(|&v| v as f64).sum::<f64>() / result.surface.len() as f64;
        let var: f64 = result
            .surface
            .iter()
            .map(|&v| (v as f64 / mean - 1.0).powi(2))
            .sum::<f64>()
            / result.surface.len() as f64;
        variances.push(var);
        assert!(!result.detected || result.metric > result.threshold);
    }
    let mean_var = variances.iter().sum::<f64>() / variances.len() as f64;
    assert!(
        (mean_var - 0.1).abs() < 0.01,
        "variance of the normalized metric {mean_var}"
    );
}

#[test]
fn rejects_bad_configuration() {
    let samples = vec![Complex32::new(0.0, 0.0); 1000];
    let config = AcquisitionConfig::default();
    let err = acquire(&samples, 5e6, 0.0, &[SearchSpace::cold(1, 1000.0)], &config).unwrap_err();
    assert_eq!(
        err,
        AcquisitionError::NotEnoughSamples {
            needed: 50_000,
            available: 1000
        }
    );
    let bad = AcquisitionConfig {
        coherent_ms: 11,
        ..Default::default()
    };
    assert!(matches!(
        acquire(&samples, 5e6, 0.0, &[SearchSpace::cold(1, 1000.0)], &bad),
        Err(AcquisitionError::InvalidConfig(_))
    ));
    assert_eq!(
        acquire(
            &samples,
            5e6,
            0.0,
            &[SearchSpace::cold(40, 1000.0)],
            &config
        )
        .unwrap_err(),
        AcquisitionError::InvalidPrn(40)
    );
}
