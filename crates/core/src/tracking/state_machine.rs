//! The channel's table-driven state machine, after FGI-GSRx (`track/gpsl1setTrackingTable.m` gives
//! each state a row of the functions to run and their rates; `track/gpsl1UpdateChannelState.m`
//! switches states on FLL/PLL lock-indicator thresholds and bit synchronization). Here each state is
//! one [`StateRow`]: which loops run with which order and bandwidth, which frequency discriminator,
//! whether the coherent integration may grow to the configured length once the bits are
//! synchronized, and the list of transitions: a target state and conditions on lock indicators or
//! durations that must all hold. Evaluation is in table order; the first transition that fires wins.

use super::TrackingConfig;

/// Channel state (numbers are the `state` column of the output).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum TrackState {
    /// Wide FLL (intra-epoch discriminator, range ±1/T) and wide DLL from the acquisition's estimate.
    PullIn = 0,
    /// FLL only (decision-directed cross-product discriminator, bit-insensitive).
    Fll = 1,
    /// FLL-assisted PLL.
    FllPll = 2,
    /// PLL only; after bit synchronization integrates coherently up to the configured length.
    Pll = 3,
    /// Lock lost: the NCOs coast at their last rates, no loop runs, until reacquisition.
    Lost = 4,
}

impl TrackState {
    pub fn name(self) -> &'static str {
        match self {
            TrackState::PullIn => "pull-in",
            TrackState::Fll => "fll",
            TrackState::FllPll => "fll+pll",
            TrackState::Pll => "pll",
            TrackState::Lost => "lost",
        }
    }
}

/// Frequency discriminator of a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FreqDiscriminator {
    /// No FLL.
    None,
    /// atan2 of the prompts of the two halves of one code period: range ±1/T, never straddles a bit edge.
    IntraEpochAtan2,
    /// atan(cross/dot) of successive prompts: range ±1/(4T), insensitive to bit changes.
    InterEpochAtan,
}

/// The quantity a condition looks at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Smoothed phase lock indicator cos 2φ (SNR-compensated).
    Pli,
    /// Smoothed frequency lock indicator cos 2Δφ (SNR-compensated).
    Fli,
    /// C/N0 estimate, dB-Hz.
    Cn0,
}

/// One condition of a transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Condition {
    /// The channel has been in the state at least this long, ms.
    Elapsed(u32),
    /// metric ≥ threshold continuously for at least `hold_ms`.
    AtLeast {
        metric: Metric,
        threshold: f64,
        hold_ms: u32,
    },
    /// metric < threshold continuously for at least `hold_ms`.
    Below {
        metric: Metric,
        threshold: f64,
        hold_ms: u32,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    pub to: TrackState,
    pub when: Vec<Condition>,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct StateRow {
    pub state: TrackState,
    /// FLL (order, noise bandwidth Hz); None: no FLL.
    pub fll: Option<(u8, f64)>,
    /// PLL (order, noise bandwidth Hz); None: no PLL.
    pub pll: Option<(u8, f64)>,
    /// DLL (order, noise bandwidth Hz); None: the code NCO coasts (carrier aiding only).
    pub dll: Option<(u8, f64)>,
    pub freq_discriminator: FreqDiscriminator,
    /// Integrate coherently up to `coherent_ms` once the bits are synchronized (else 1 ms).
    pub long_integration: bool,
    /// Count data-bit transitions for bit synchronization in this state.
    pub bit_sync: bool,
    pub transitions: Vec<Transition>,
}

/// The default table built from a configuration (see docs/tracking.md for the rationale).
pub fn default_table(c: &TrackingConfig) -> Vec<StateRow> {
    use Condition::*;
    use Metric::*;
    let lost_on_cn0 = Transition {
        to: TrackState::Lost,
        when: vec![Below {
            metric: Cn0,
            threshold: c.cn0_lost_dbhz,
            hold_ms: c.lost_hold_ms,
        }],
    };
    vec![
        StateRow {
            state: TrackState::PullIn,
            fll: Some((c.fll_order, c.pullin_fll_bandwidth_hz)),
            pll: None,
            dll: Some((c.dll_order, c.pullin_dll_bandwidth_hz)),
            freq_discriminator: FreqDiscriminator::IntraEpochAtan2,
            long_integration: false,
            bit_sync: false,
            transitions: vec![Transition {
                to: TrackState::Fll,
                when: vec![Elapsed(c.pullin_ms)],
            }],
        },
        StateRow {
            state: TrackState::Fll,
            fll: Some((c.fll_order, c.fll_bandwidth_hz)),
            pll: None,
            dll: Some((c.dll_order, c.dll_bandwidth_hz)),
            freq_discriminator: FreqDiscriminator::InterEpochAtan,
            long_integration: false,
            bit_sync: true,
            transitions: vec![
                Transition {
                    to: TrackState::FllPll,
                    when: vec![
                        Elapsed(c.fll_min_ms),
                        AtLeast {
                            metric: Fli,
                            threshold: c.fli_lock_threshold,
                            hold_ms: c.fll_lock_hold_ms,
                        },
                    ],
                },
                Transition {
                    to: TrackState::Lost,
                    when: vec![Elapsed(c.fll_timeout_ms)],
                },
                lost_on_cn0.clone(),
            ],
        },
        StateRow {
            state: TrackState::FllPll,
            fll: Some((c.fll_order, c.fll_assist_bandwidth_hz)),
            pll: Some((c.pll_order, c.pll_bandwidth_hz)),
            dll: Some((c.dll_order, c.dll_bandwidth_hz)),
            freq_discriminator: FreqDiscriminator::InterEpochAtan,
            long_integration: false,
            bit_sync: true,
            transitions: vec![
                Transition {
                    to: TrackState::Pll,
                    when: vec![AtLeast {
                        metric: Pli,
                        threshold: c.pli_lock_threshold,
                        hold_ms: c.pll_lock_hold_ms,
                    }],
                },
                Transition {
                    to: TrackState::Fll,
                    when: vec![Below {
                        metric: Fli,
                        threshold: c.fli_loss_threshold,
                        hold_ms: c.loss_hold_ms,
                    }],
                },
                Transition {
                    to: TrackState::Lost,
                    when: vec![Elapsed(c.fll_timeout_ms)],
                },
                lost_on_cn0.clone(),
            ],
        },
        StateRow {
            state: TrackState::Pll,
            fll: None,
            pll: Some((c.pll_order, c.pll_bandwidth_hz)),
            dll: Some((c.dll_order, c.dll_bandwidth_hz)),
            freq_discriminator: FreqDiscriminator::None,
            long_integration: true,
            bit_sync: true,
            transitions: vec![
                Transition {
                    to: TrackState::FllPll,
                    when: vec![Below {
                        metric: Pli,
                        threshold: c.pli_loss_threshold,
                        hold_ms: c.loss_hold_ms,
                    }],
                },
                lost_on_cn0,
            ],
        },
        StateRow {
            state: TrackState::Lost,
            fll: None,
            pll: None,
            dll: None,
            freq_discriminator: FreqDiscriminator::None,
            long_integration: false,
            bit_sync: false,
            transitions: vec![],
        },
    ]
}

/// Indicator values after one integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indicators {
    pub pli: f64,
    pub fli: f64,
    pub cn0_dbhz: f64,
}

impl Indicators {
    fn get(&self, m: Metric) -> f64 {
        match m {
            Metric::Pli => self.pli,
            Metric::Fli => self.fli,
            Metric::Cn0 => self.cn0_dbhz,
        }
    }
}

/// The running machine: the table, the current state, time in state and hold counters.
#[derive(Clone, Debug)]
pub struct StateMachine {
    table: Vec<StateRow>,
    current: usize,
    elapsed_ms: u32,
    /// One hold counter (ms) per condition of each transition of the current row.
    holds: Vec<Vec<u32>>,
}

impl StateMachine {
    pub fn new(table: Vec<StateRow>, start: TrackState) -> Self {
        let mut m = StateMachine {
            table,
            current: 0,
            elapsed_ms: 0,
            holds: vec![],
        };
        m.enter(start);
        m
    }

    pub fn row(&self) -> &StateRow {
        &self.table[self.current]
    }

    pub fn state(&self) -> TrackState {
        self.table[self.current].state
    }

    pub fn elapsed_ms(&self) -> u32 {
        self.elapsed_ms
    }

    pub fn enter(&mut self, state: TrackState) {
        self.current = self
            .table
            .iter()
            .position(|r| r.state == state)
            .expect("state missing from the table");
        self.elapsed_ms = 0;
        self.holds = self.table[self.current]
            .transitions
            .iter()
            .map(|t| vec![0; t.when.len()])
            .collect();
    }

    /// Account for an integration of `dt_ms` with indicators `ind`; switch state when a transition
    /// fires and return the new state.
    pub fn step(&mut self, ind: &Indicators, dt_ms: u32) -> Option<TrackState> {
        self.elapsed_ms += dt_ms;
        let elapsed = self.elapsed_ms;
        let mut fire = None;
        let row = &self.table[self.current];
        for (ti, tr) in row.transitions.iter().enumerate() {
            let mut all = true;
            for (ci, cond) in tr.when.iter().enumerate() {
                let hold = &mut self.holds[ti][ci];
                let ok = match *cond {
                    Condition::Elapsed(ms) => elapsed >= ms,
                    Condition::AtLeast {
                        metric,
                        threshold,
                        hold_ms,
                    } => {
                        let v = ind.get(metric);
                        *hold = if v >= threshold { *hold + dt_ms } else { 0 };
                        *hold >= hold_ms
                    }
                    Condition::Below {
                        metric,
                        threshold,
                        hold_ms,
                    } => {
                        let v = ind.get(metric);
                        *hold = if v < threshold { *hold + dt_ms } else { 0 };
                        *hold >= hold_ms
                    }
                };
                all &= ok;
            }
            if all && fire.is_none() {
                fire = Some(tr.to);
            }
        }
        if let Some(to) = fire {
            self.enter(to);
        }
        fire
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_every_state_and_the_thesis_loops() {
        let c = TrackingConfig::default();
        let t = default_table(&c);
        assert_eq!(t.len(), 5);
        let fll = t.iter().find(|r| r.state == TrackState::Fll).unwrap();
        assert_eq!(fll.fll, Some((2, 8.0)));
        let pll = t.iter().find(|r| r.state == TrackState::Pll).unwrap();
        assert_eq!(pll.pll, Some((3, 15.0)));
        assert!(pll.fll.is_none() && pll.long_integration);
    }

    #[test]
    fn transitions_follow_holds_and_durations() {
        let c = TrackingConfig::default();
        let mut m = StateMachine::new(default_table(&c), TrackState::PullIn);
        let good = Indicators {
            pli: 0.95,
            fli: 0.95,
            cn0_dbhz: 45.0,
        };
        let mut steps = 0;
        while m.state() == TrackState::PullIn {
            m.step(&good, 1);
            steps += 1;
        }
        assert_eq!(steps, c.pullin_ms);
        assert_eq!(m.state(), TrackState::Fll);
        while m.state() == TrackState::Fll {
            m.step(&good, 1);
        }
        assert_eq!(m.state(), TrackState::FllPll);
        let mut steps = 0;
        while m.state() == TrackState::FllPll {
            m.step(&good, 1);
            steps += 1;
        }
        assert_eq!(m.state(), TrackState::Pll);
        assert_eq!(steps, c.pll_lock_hold_ms);
        // A PLI drop shorter than the hold does nothing; the C/N0 falling for the hold loses lock.
        let bad_pli = Indicators { pli: 0.0, ..good };
        m.step(&bad_pli, 20);
        m.step(&good, 20);
        assert_eq!(m.state(), TrackState::Pll);
        let gone = Indicators {
            pli: 0.9,
            fli: 0.9,
            cn0_dbhz: 10.0,
        };
        let mut t = 0;
        while m.state() == TrackState::Pll {
            m.step(&gone, 20);
            t += 20;
        }
        assert_eq!(m.state(), TrackState::Lost);
        assert_eq!(t, c.lost_hold_ms.div_ceil(20) * 20);
    }
}
