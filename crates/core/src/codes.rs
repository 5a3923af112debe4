//! GPS L1 C/A (Gold) codes, IS-GPS-200 Section 3.3.2.3 and Table 3-I.
//!
//! The code of PRN i is G1 XOR G2i, where G2i is the G2 sequence delayed by the PRN's G2 delay in
//! chips (Table 3-I, "Code Delay Chips C/A"). Chips are returned as ±1 with logic 0 -> +1 and
//! logic 1 -> -1 (the usual baseband mapping).

use crate::constants::CA_CODE_LENGTH;

/// Highest PRN with a C/A code in Table 3-I (33 to 37 are reserved for other uses).
pub const MAX_PRN: u8 = 37;

/// G2 delay in chips for PRN 1..=37 (IS-GPS-200 Table 3-I).
pub const G2_DELAY_CHIPS: [usize; 37] = [
    5, 6, 7, 8, 17, 18, 139, 140, 141, 251, 252, 254, 255, 256, 257, 258, 469, 470, 471, 472, 473,
    474, 509, 512, 513, 514, 515, 516, 859, 860, 861, 862, 863, 950, 947, 948, 950,
];

/// One period of a 10-stage LFSR sequence with feedback taps `taps` (1-based stages), all ones
/// initially, output from stage 10; logic values 0/1.
fn lfsr_sequence(taps: &[usize]) -> [u8; CA_CODE_LENGTH] {
    let mut register = [1u8; 10];
    let mut out = [0u8; CA_CODE_LENGTH];
    for chip in out.iter_mut() {
        *chip = register[9];
        let feedback = taps.iter().fold(0u8, |acc, &tap| acc ^ register[tap - 1]);
        register.rotate_right(1);
        register[0] = feedback;
    }
    out
}

/// The C/A code of `prn` as logic values 0/1 (chip 0 first).
///
/// Returns `None` for a PRN outside 1..=37.
pub fn ca_code_logic(prn: u8) -> Option<[u8; CA_CODE_LENGTH]> {
    if prn == 0 || prn > MAX_PRN {
        return None;
    }
    let g1 = lfsr_sequence(&[3, 10]);
    let g2 = lfsr_sequence(&[2, 3, 6, 8, 9, 10]);
    let delay = G2_DELAY_CHIPS[(prn - 1) as usize];
    let mut code = [0u8; CA_CODE_LENGTH];
    for (i, chip) in code.iter_mut().enumerate() {
        let g2_index = (i + CA_CODE_LENGTH - delay) % CA_CODE_LENGTH;
        *chip = g1[i] ^ g2[g2_index];
    }
    Some(code)
}

/// The C/A code of `prn` as ±1 chips (logic 0 -> +1, logic 1 -> -1).
pub fn ca_code(prn: u8) -> Option<[i8; CA_CODE_LENGTH]> {
    ca_code_logic(prn).map(|logic| logic.map(|bit| 1 - 2 * bit as i8))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// IS-GPS-200 Table 3-I, "First 10 Chips Octal C/A", PRN 1..=37.
    const FIRST_10_CHIPS_OCTAL: [u16; 37] = [
        0o1440, 0o1620, 0o1710, 0o1744, 0o1133, 0o1455, 0o1131, 0o1454, 0o1626, 0o1504, 0o1642,
        0o1750, 0o1764, 0o1772, 0o1775, 0o1776, 0o1156, 0o1467, 0o1633, 0o1715, 0o1746, 0o1763,
        0o1063, 0o1706, 0o1743, 0o1761, 0o1770, 0o1774, 0o1127, 0o1453, 0o1625, 0o1712, 0o1745,
        0o1713, 0o1134, 0o1456, 0o1713,
    ];

    /// Two-tap G2 selection of Table 3-I (an independent generator of the same codes).
    const G2_TAPS: [(usize, usize); 37] = [
        (2, 6),
        (3, 7),
        (4, 8),
        (5, 9),
        (1, 9),
        (2, 10),
        (1, 8),
        (2, 9),
        (3, 10),
        (2, 3),
        (3, 4),
        (5, 6),
        (6, 7),
        (7, 8),
        (8, 9),
        (9, 10),
        (1, 4),
        (2, 5),
        (3, 6),
        (4, 7),
        (5, 8),
        (6, 9),
        (1, 3),
        (4, 6),
        (5, 7),
        (6, 8),
        (7, 9),
        (8, 10),
        (1, 6),
        (2, 7),
        (3, 8),
        (4, 9),
        (5, 10),
        (4, 10),
        (1, 7),
        (2, 8),
        (4, 10),
    ];

    fn two_tap_code(prn: u8) -> Vec<u8> {
        let (a, b) = G2_TAPS[(prn - 1) as usize];
        let mut g1 = [1u8; 10];
        let mut g2 = [1u8; 10];
        let mut out = Vec::with_capacity(CA_CODE_LENGTH);
        for _ in 0..CA_CODE_LENGTH {
            out.push(g1[9] ^ g2[a - 1] ^ g2[b - 1]);
            let f1 = g1[2] ^ g1[9];
            let f2 = g2[1] ^ g2[2] ^ g2[5] ^ g2[7] ^ g2[8] ^ g2[9];
            g1.rotate_right(1);
            g1[0] = f1;
            g2.rotate_right(1);
            g2[0] = f2;
        }
        out
    }

    #[test]
    fn first_ten_chips_match_table_3_i() {
        for prn in 1..=MAX_PRN {
            let code = ca_code_logic(prn).unwrap();
            let first10 = code[..10]
                .iter()
                .fold(0u16, |acc, &bit| (acc << 1) | bit as u16);
            assert_eq!(
                first10,
                FIRST_10_CHIPS_OCTAL[(prn - 1) as usize],
                "PRN {prn}"
            );
        }
    }

    #[test]
    fn delay_generator_equals_two_tap_generator() {
        for prn in 1..=MAX_PRN {
            assert_eq!(
                ca_code_logic(prn).unwrap().to_vec(),
                two_tap_code(prn),
                "PRN {prn}"
            );
        }
    }

    #[test]
    fn gold_code_correlation_properties() {
        // Balanced: 512 ones and 511 zeros; autocorrelation off-peak and cross-correlation take
        // only the three Gold values {-65, -1, 63} (n = 10).
        let codes: Vec<[i8; CA_CODE_LENGTH]> = (1..=32).map(|p| ca_code(p).unwrap()).collect();
        for code in &codes {
            let sum: i32 = code.iter().map(|&c| c as i32).sum();
            assert_eq!(sum, -1);
        }
        let correlate = |a: &[i8], b: &[i8], lag: usize| -> i32 {
            (0..CA_CODE_LENGTH)
                .map(|i| a[i] as i32 * b[(i + lag) % CA_CODE_LENGTH] as i32)
                .sum()
        };
        for (i, a) in codes.iter().enumerate().take(6) {
            assert_eq!(correlate(a, a, 0), 1023);
            for lag in (1..CA_CODE_LENGTH).step_by(7) {
                assert!([-65, -1, 63].contains(&correlate(a, a, lag)));
            }
            for b in codes.iter().skip(i + 1).take(4) {
                for lag in (0..CA_CODE_LENGTH).step_by(11) {
                    assert!([-65, -1, 63].contains(&correlate(a, b, lag)));
                }
            }
        }
    }

    #[test]
    fn invalid_prn_has_no_code() {
        assert!(ca_code(0).is_none());
        assert!(ca_code(38).is_none());
    }
}
