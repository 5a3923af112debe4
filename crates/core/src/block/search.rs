//! Stage 2 of block processing: coherent blocks of per-period correlations on a grid of Doppler and
//! code-delay offsets, and the grid's maximum.

use num_complex::Complex32;

/// One block: periods `first_period .. first_period + periods` of the correlation rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockSpan {
    pub first_period: usize,
    pub periods: usize,
}

/// The coherent energy grids of `blocks`, each `doppler_offsets_hz.len() × codes` (row-major, one
/// row per Doppler offset), concatenated.
///
/// `values` holds `codes` correlations per period; `wipe` one phasor per period (the reference's unit
/// prompt, conjugated: it removes data bits and the common carrier phase); `times_s` each period's
/// mid time. Within a block the wiped correlations are summed over sub-blocks of `subblock_periods`
/// periods (a loss of sinc²(δf·T_sub) at Doppler offset δf, under 0.05 dB for the Table 5.2 grid with
/// 5-ms sub-blocks), and each grid cell is |Σ_b Z_b·exp(−j2π δf (t_b − t_mid))|² with t_mid the
/// block's mid time, so that the phase of the estimate refers to the block centre.
pub fn search_blocks(
    values: &[Complex32],
    codes: usize,
    wipe: &[Complex32],
    times_s: &[f64],
    blocks: &[BlockSpan],
    doppler_offsets_hz: &[f64],
    subblock_periods: usize,
) -> Result<Vec<f32>, String> {
    let periods = wipe.len();
    if codes == 0 || values.len() != periods * codes || times_s.len() != periods {
        return Err(format!(
            "search_blocks: {} values, {} phasors and {} times do not describe periods of {codes} correlations",
            values.len(),
            periods,
            times_s.len()
        ));
    }
    if subblock_periods == 0 {
        return Err("the sub-block length must be at least one period".into());
    }
    let cells = doppler_offsets_hz.len() * codes;
    let mut energies = vec![0f32; blocks.len() * cells];
    let mut sums: Vec<Complex32> = Vec::new();
    let mut sub_times: Vec<f64> = Vec::new();
    for (b, block) in blocks.iter().enumerate() {
        let end = block.first_period.saturating_add(block.periods);
        if block.periods == 0 || end > periods {
            return Err(format!(
                "block {b} (periods {}..{end}) is outside the {periods} periods",
                block.first_period
            ));
        }
        let t_mid = 0.5 * (times_s[block.first_period] + times_s[end - 1]);
        sums.clear();
        sub_times.clear();
        for start in (block.first_period..end).step_by(subblock_periods) {
            let stop = (start + subblock_periods).min(end);
            let mut row = vec![Complex32::new(0.0, 0.0); codes];
            for k in start..stop {
                let w = wipe[k];
                for (acc, v) in row.iter_mut().zip(&values[k * codes..(k + 1) * codes]) {
                    *acc += v * w;
                }
            }
            sums.extend_from_slice(&row);
            sub_times
                .push(times_s[start..stop].iter().sum::<f64>() / (stop - start) as f64 - t_mid);
        }
        let grid = &mut energies[b * cells..(b + 1) * cells];
        for (f, &offset) in doppler_offsets_hz.iter().enumerate() {
            let mut acc = vec![Complex32::new(0.0, 0.0); codes];
            for (s, &t) in sub_times.iter().enumerate() {
                let angle = -std::f64::consts::TAU * offset * t;
                let rot = Complex32::new(angle.cos() as f32, angle.sin() as f32);
                for (a, z) in acc.iter_mut().zip(&sums[s * codes..(s + 1) * codes]) {
                    *a += z * rot;
                }
            }
            for (cell, a) in grid[f * codes..(f + 1) * codes].iter_mut().zip(&acc) {
                *cell = a.norm_sqr();
            }
        }
    }
    Ok(energies)
}

/// The maximum of one energy grid (`dopplers × codes`, row-major) and its refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPeak {
    pub doppler_index: usize,
    pub code_index: usize,
    /// The grid cell's energy.
    pub energy: f64,
    /// Offsets of the vertex of a parabola through the peak cell and its two neighbours along each
    /// axis, in grid steps (within ±0.5; 0 on the grid's edge).
    pub doppler_fraction: f64,
    pub code_fraction: f64,
    /// Whether the maximum lies on the grid's border (the true peak may be outside the grid).
    pub on_edge: bool,
}

/// The vertex of the parabola through (−1, a), (0, b), (1, c), as an offset from 0 clamped to ±0.5.
fn parabola_vertex(a: f64, b: f64, c: f64) -> f64 {
    let denominator = a - 2.0 * b + c;
    if denominator < 0.0 {
        (0.5 * (a - c) / denominator).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// Find the maximum of `grid` and refine it between grid points.
pub fn find_peak(grid: &[f32], dopplers: usize, codes: usize) -> Result<GridPeak, String> {
    if dopplers == 0 || codes == 0 || grid.len() != dopplers * codes {
        return Err(format!(
            "a grid of {} cells is not {dopplers} × {codes}",
            grid.len()
        ));
    }
    let (index, &energy) = grid
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.partial_cmp(b.1).unwrap_or(std::cmp::Ordering::Equal))
        .unwrap();
    let (f, c) = (index / codes, index % codes);
    let at = |f: usize, c: usize| grid[f * codes + c] as f64;
    let doppler_fraction = if f > 0 && f + 1 < dopplers {
        parabola_vertex(at(f - 1, c), at(f, c), at(f + 1, c))
    } else {
        0.0
    };
    let code_fraction = if c > 0 && c + 1 < codes {
        parabola_vertex(at(f, c - 1), at(f, c), at(f, c + 1))
    } else {
        0.0
    };
    let on_edge = (dopplers > 1 && (f == 0 || f + 1 == dopplers))
        || (codes > 1 && (c == 0 || c + 1 == codes));
    Ok(GridPeak {
        doppler_index: f,
        code_index: c,
        energy: energy as f64,
        doppler_fraction,
        code_fraction,
        on_edge,
    })
}
