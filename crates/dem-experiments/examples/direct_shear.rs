//! `direct_shear`: the shear box of Coetzee & Els 2009, section 3.3 (corn, 2D): friction angle from the mean
//! shear stress between 2.1 % and 4.8 % strain under a servo-held normal stress.
//!
//! ```text
//! cargo run --release -p dem-experiments --example direct_shear -- --fidelity quick
//! cargo run --release -p dem-experiments --example direct_shear -- --against steel --normal-stress-pa 2000
//! ```
//!
//! The logic is in `dem_experiments::direct_shear`; this is the program's `main`.

use dem_experiments::direct_shear::{run_direct_shear, DirectShearCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: DirectShearCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_direct_shear(exp, &cli))
}
