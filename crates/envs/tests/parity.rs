//! Parity of the lite port with the measured real game: every row of
//! `mead_envs::minihack::parity` (random-policy and expert rates of all eight tasks, the
//! bolt by direction and distance, reset statistics) within three standard errors.

use mead_envs::minihack::parity::{self, Effort};

#[test]
fn every_parity_row_is_within_three_standard_errors_of_the_real_game() {
    let rows = parity::rows(&Effort::default()).expect("the lite port runs");
    let table = parity::table(&rows);
    println!("{table}");
    let bad: Vec<_> = rows.iter().filter(|r| !r.ok()).collect();
    assert!(bad.is_empty(), "rows outside tolerance:\n{table}");
    assert!(rows.len() > 130, "{} rows", rows.len());
}
