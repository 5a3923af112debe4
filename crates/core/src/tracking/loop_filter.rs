//! Loop filters of the tracking channel, designed from order and noise bandwidth.
//!
//! The carrier filter is the FLL-assisted PLL of Kaplan & Hegarty (Understanding GPS, 2nd ed.,
//! Section 5.6 and Table 5.6; Ward et al. 1996, Figure 5-5): a PLL of order 1 to 3, optionally
//! assisted by an FLL of order 1 or 2, built from bilinear ("T/2·(1+z⁻¹)/(1−z⁻¹)") integrators, with
//! the natural frequencies from the noise bandwidth Bn:
//!
//! | order | ω0 | gains |
//! |---|---|---|
//! | 1 | Bn / 0.25 | ω0 |
//! | 2 | Bn / 0.53 | ω0², a2·ω0, a2 = 1.414 |
//! | 3 | Bn / 0.7845 | ω0³, a3·ω0², b3·ω0, a3 = 1.1, b3 = 2.4 |
//!
//! The same arrangement appears in gps-sdr (`aPLL.w0p = PLLBW/0.7845; aPLL.w0f = FLLBW/0.53`, quoted
//! in venik/phd_src `src/tests/pll/pll_gps-sdr.m`, which uses rectangular rather than bilinear
//! integrators); this is an independent implementation in physical units: the phase error in cycles, the frequency error in Hz,
//! the output the NCO frequency in Hz (the FLL/PLL) or the code-rate correction in chips/s (the DLL).
//! The integrator states are physical (Hz, Hz/s), so that the integration time T and the bandwidths
//! can change between updates (state transitions) without a jump.

/// Bilinear (trapezoidal) integrator: y_n = y_{n−1} + T/2·(u_n + u_{n−1}).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Integrator {
    value: f64,
    last_input: f64,
}

impl Integrator {
    fn update(&mut self, input: f64, t_s: f64) -> f64 {
        self.value += 0.5 * t_s * (input + self.last_input);
        self.last_input = input;
        self.value
    }
}

/// Natural frequency ω0 (rad/s) of a loop of `order` with noise bandwidth `bn_hz` (Kaplan Table 5.6).
pub fn natural_frequency(order: u8, bn_hz: f64) -> f64 {
    match order {
        1 => bn_hz / 0.25,
        2 => bn_hz / 0.53,
        _ => bn_hz / 0.7845,
    }
}

pub const A2: f64 = 1.414;
pub const A3: f64 = 1.1;
pub const B3: f64 = 2.4;

/// Gains of the carrier filter for one state (0 bandwidth switches a loop off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarrierLoopDesign {
    /// PLL order 1..=3.
    pub pll_order: u8,
    /// PLL noise bandwidth, Hz (0: no PLL).
    pub pll_bn_hz: f64,
    /// FLL order 1..=2.
    pub fll_order: u8,
    /// FLL noise bandwidth, Hz (0: no FLL).
    pub fll_bn_hz: f64,
}

/// FLL-assisted PLL carrier loop filter; output the carrier NCO Doppler, Hz.
///
/// With a phase error e_p (cycles, ×2π for rad) and a frequency error e_f (Hz, ×2π for rad/s) the
/// filter in angular units is Kaplan's Figure 5.5(c): for a 3rd-order PLL with a 2nd-order FLL
///   acceleration integrator input  ω0p³·e_p + ω0f²·e_f,
///   velocity integrator input      acc + a3·ω0p²·e_p + a2·ω0f·e_f,
///   output                         vel + b3·ω0p·e_p;
/// lower orders drop the outer integrators. In cycles and Hz the factor 2π cancels throughout.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CarrierLoopFilter {
    acceleration: Integrator,
    velocity: Integrator,
}

impl CarrierLoopFilter {
    /// A filter whose output starts at `doppler_hz` (the acquisition's Doppler).
    pub fn new(doppler_hz: f64) -> Self {
        CarrierLoopFilter {
            acceleration: Integrator::default(),
            velocity: Integrator {
                value: doppler_hz,
                last_input: 0.0,
            },
        }
    }

    /// The current frequency-rate state, Hz/s.
    pub fn rate_hz_per_s(&self) -> f64 {
        self.acceleration.value
    }

    /// One update with phase error `phase_error_cycles` and frequency error `freq_error_hz` over an
    /// integration of `t_s` seconds; returns the NCO Doppler, Hz, for the next integration.
    pub fn update(
        &mut self,
        design: &CarrierLoopDesign,
        phase_error_cycles: f64,
        freq_error_hz: f64,
        t_s: f64,
    ) -> f64 {
        let ep = if design.pll_bn_hz > 0.0 {
            phase_error_cycles
        } else {
            0.0
        };
        let ef = if design.fll_bn_hz > 0.0 {
            freq_error_hz
        } else {
            0.0
        };
        let wp = natural_frequency(design.pll_order, design.pll_bn_hz);
        let wf = natural_frequency(design.fll_order, design.fll_bn_hz);
        // Inputs of the acceleration integrator, the velocity integrator and the direct path.
        let (mut acc_in, mut vel_in, mut direct) = (0.0, 0.0, 0.0);
        match design.pll_order {
            1 => direct += wp * ep,
            2 => {
                vel_in += wp * wp * ep;
                direct += A2 * wp * ep;
            }
            _ => {
                acc_in += wp * wp * wp * ep;
                vel_in += A3 * wp * wp * ep;
                direct += B3 * wp * ep;
            }
        }
        match design.fll_order {
            1 => vel_in += wf * ef,
            _ => {
                acc_in += wf * wf * ef;
                vel_in += A2 * wf * ef;
            }
        }
        let uses_acceleration =
            design.pll_order >= 3 || (design.fll_bn_hz > 0.0 && design.fll_order >= 2);
        let acc = if uses_acceleration || acc_in != 0.0 {
            self.acceleration.update(acc_in, t_s)
        } else {
            self.acceleration.value
        };
        let vel = self
            .velocity
            .update(vel_in + if uses_acceleration { acc } else { 0.0 }, t_s);
        vel + direct
    }
}

/// Delay-lock-loop filter of order 1 or 2: input the code phase error (chips), output the code-rate
/// correction (chips/s) added to the carrier-aided code rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CodeLoopFilter {
    velocity: Integrator,
}

impl CodeLoopFilter {
    pub fn update(&mut self, order: u8, bn_hz: f64, error_chips: f64, t_s: f64) -> f64 {
        let w = natural_frequency(order, bn_hz);
        if order <= 1 {
            self.velocity.value + w * error_chips
        } else {
            self.velocity.update(w * w * error_chips, t_s) + A2 * w * error_chips
        }
    }
}

/// Impulse responses of the linearized closed carrier loop (PLL only, FLL off) as it runs in the
/// channel: the filter runs at the end of integration k on the error between the input phase and the
/// replica phase averaged over integration k, and its frequency is used during integration k+1.
///
/// Returns (h_phase, h_freq): the replica phase (cycles) response to a unit phase impulse (cycles) at
/// the discriminator input, and the NCO frequency × T (cycles per integration) response to the same
/// impulse applied as discriminator noise.
pub fn closed_loop_impulse(
    design: &CarrierLoopDesign,
    t_s: f64,
    steps: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut filter = CarrierLoopFilter::new(0.0);
    let mut start_phase = 0.0; // replica phase at the start of integration k
    let mut freq = 0.0; // NCO frequency during integration k
    let mut h_phase = Vec::with_capacity(steps);
    let mut h_freq = Vec::with_capacity(steps);
    for k in 0..steps {
        let input = if k == 0 { 1.0 } else { 0.0 };
        let replica = start_phase + freq * t_s / 2.0;
        h_phase.push(replica);
        let error = input - replica;
        let next = filter.update(design, error, 0.0, t_s);
        start_phase += freq * t_s;
        freq = next;
        h_freq.push(freq * t_s);
    }
    (h_phase, h_freq)
}

/// One-sided closed-loop noise bandwidth of the discrete loop, Hz: Bn = (1/2T)·Σ h_k² (Parseval
/// applied to ∫₀^{1/2T} |H(e^{j2πfT})|² df). Infinite when the loop is unstable.
pub fn noise_bandwidth(design: &CarrierLoopDesign, t_s: f64) -> f64 {
    let steps = (200.0 / (design.pll_bn_hz.max(0.1) * t_s))
        .ceil()
        .max(2000.0) as usize;
    let (h, _) = closed_loop_impulse(design, t_s, steps.min(2_000_000));
    let tail: f64 = h[h.len() * 9 / 10..]
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    if !tail.is_finite() || tail > 1e-6 {
        return f64::INFINITY;
    }
    h.iter().map(|x| x * x).sum::<f64>() / (2.0 * t_s)
}

/// Doppler bandwidth B_d of the loop (thesis Equation 3-6), Hz: B_d = ½∫_{−1/2T}^{1/2T}|H_nf|² df
/// = (1/2T)·Σ h_nf,k², with H_nf the transfer function from discriminator noise (cycles) to the NCO
/// frequency × T (cycles per integration). With it the Doppler jitter of a Costas PLL is Equation 3-5,
/// σ_f = (1/T)·√(B_d/(C/N0)·(1 + 1/(2T·C/N0))) rad/s (divide by 2π for Hz).
pub fn doppler_bandwidth(design: &CarrierLoopDesign, t_s: f64) -> f64 {
    let steps = (200.0 / (design.pll_bn_hz.max(0.1) * t_s))
        .ceil()
        .max(2000.0) as usize;
    let (_, hf) = closed_loop_impulse(design, t_s, steps.min(2_000_000));
    hf.iter().map(|x| x * x).sum::<f64>() / (2.0 * t_s)
}

/// Thesis Equation 3-5 in Hz: the Doppler standard deviation of a standard PLL receiver with Doppler
/// bandwidth `bd_hz`, integration time `t_s` and carrier-to-noise density `cn0_dbhz`.
pub fn doppler_std_eq_3_5_hz(bd_hz: f64, t_s: f64, cn0_dbhz: f64) -> f64 {
    let cn0 = 10f64.powf(cn0_dbhz / 10.0);
    (bd_hz / cn0 * (1.0 + 1.0 / (2.0 * t_s * cn0))).sqrt() / t_s / (2.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pll(order: u8, bn: f64) -> CarrierLoopDesign {
        CarrierLoopDesign {
            pll_order: order,
            pll_bn_hz: bn,
            fll_order: 2,
            fll_bn_hz: 0.0,
        }
    }

    #[test]
    fn discrete_noise_bandwidth_matches_design_for_small_bn_t() {
        // Bn·T = 0.015 (15 Hz at 1 ms) and below: the discrete loop's measured Bn is within 10 % of
        // the design value for every order.
        for order in 1..=3u8 {
            for &(bn, t) in &[(15.0, 1e-3), (5.0, 1e-3), (10.0, 1e-3), (2.0, 4e-3)] {
                let measured = noise_bandwidth(&pll(order, bn), t);
                let ratio = measured / bn;
                assert!(
                    (ratio - 1.0).abs() < 0.10,
                    "order {order} Bn {bn} T {t}: measured {measured:.3} Hz, ratio {ratio:.3}"
                );
            }
        }
    }

    #[test]
    fn noise_bandwidth_grows_with_bn_t() {
        // The delay of one integration widens the discrete loop as Bn·T grows (Kaplan's warning);
        // at 15 Hz and 20 ms (Bn·T = 0.3) the 3rd-order loop is still stable but wider.
        let narrow = noise_bandwidth(&pll(3, 15.0), 1e-3);
        let wide = noise_bandwidth(&pll(3, 15.0), 20e-3);
        assert!(wide.is_finite(), "3rd-order 15 Hz loop unstable at 20 ms");
        assert!(wide > narrow);
    }

    #[test]
    fn second_order_loop_tracks_a_frequency_step_without_phase_error() {
        // Constant frequency offset: a 2nd-order PLL settles to zero phase error and the right
        // frequency (a type-2 loop).
        let design = pll(2, 10.0);
        let t = 1e-3;
        let mut f = CarrierLoopFilter::new(0.0);
        let (mut theta_in, mut start, mut freq) = (0.0f64, 0.0f64, 0.0f64);
        let offset = 3.0; // Hz
        for _ in 0..5000 {
            let avg_in = theta_in + offset * t / 2.0;
            let replica = start + freq * t / 2.0;
            let next = f.update(&design, avg_in - replica, 0.0, t);
            theta_in += offset * t;
            start += freq * t;
            freq = next;
        }
        assert!((freq - offset).abs() < 1e-6, "{freq}");
        assert!((theta_in - start).abs() < 1e-6);
    }

    #[test]
    fn third_order_loop_tracks_a_frequency_ramp() {
        let design = pll(3, 15.0);
        let t = 1e-3;
        let mut f = CarrierLoopFilter::new(0.0);
        let (mut start, mut freq) = (0.0f64, 0.0f64);
        let rate = 50.0; // Hz/s
        let phase = |time: f64| 0.5 * rate * time * time;
        for k in 0..10000 {
            let t0 = k as f64 * t;
            // the input phase averaged over the interval, exactly for a quadratic
            let avg_in = 0.5 * rate * (t0 * t0 + t0 * t + t * t / 3.0);
            let _ = phase;
            let replica = start + freq * t / 2.0;
            let next = f.update(&design, avg_in - replica, 0.0, t);
            start += freq * t;
            freq = next;
        }
        let true_freq = rate * 10000.0 * t;
        assert!((freq - true_freq).abs() < 0.05, "{freq} vs {true_freq}");
        assert!((f.rate_hz_per_s() - rate).abs() < 0.5);
    }

    #[test]
    fn fll_alone_converges_to_the_frequency() {
        let design = CarrierLoopDesign {
            pll_order: 3,
            pll_bn_hz: 0.0,
            fll_order: 2,
            fll_bn_hz: 8.0,
        };
        let mut f = CarrierLoopFilter::new(100.0);
        let mut freq = 100.0;
        for _ in 0..3000 {
            freq = f.update(&design, 0.0, 40.0 - freq, 1e-3);
        }
        assert!((freq - 40.0).abs() < 1e-3, "{freq}");
    }

    #[test]
    fn first_order_dll_removes_a_code_error() {
        // 1st-order DLL: correction = 4·Bn·error; the error decays as exp(−4·Bn·t).
        let mut f = CodeLoopFilter::default();
        let mut err = 0.5f64;
        let t = 1e-3;
        for _ in 0..1000 {
            let rate = f.update(1, 2.0, err, t);
            err -= rate * t;
        }
        assert!((err - 0.5 * (-8.0f64).exp()).abs() < 1e-3, "{err}");
    }

    #[test]
    fn doppler_bandwidth_of_eq_3_6_is_positive_and_grows_with_bn() {
        let a = doppler_bandwidth(&pll(3, 5.0), 20e-3);
        let b = doppler_bandwidth(&pll(3, 15.0), 20e-3);
        assert!(a > 0.0 && b > a);
        // Eq 3-5 is monotone in C/N0.
        assert!(doppler_std_eq_3_5_hz(b, 0.02, 30.0) > doppler_std_eq_3_5_hz(b, 0.02, 40.0));
    }
}
