//! `silo_2d`: corn discharged from a flat-bottomed 2D silo through a central opening (Coetzee & Els 2009,
//! section 4): flow rate by the mass and load methods, layer pictures, and a Beverloo sweep.
//!
//! ```text
//! cargo run --release -p dem-experiments --example silo_2d -- --fidelity quick --opening-mm 80
//! cargo run --release -p dem-experiments --example silo_2d -- --fidelity quick --sweep-openings
//! ```
//!
//! The logic is in `dem_experiments::silo_2d` and `dem_experiments::silo_2d_program`; this is the `main`.

use dem_experiments::prelude::*;
use dem_experiments::silo_2d::{run_silo_2d, Silo2dCli, NAME};

fn main() {
    let cli: Silo2dCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_silo_2d(exp, &cli))
}
