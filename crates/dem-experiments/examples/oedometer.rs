//! `oedometer`: the confined compression test of Coetzee & Els 2009, section 3.4 (corn, 2D): three load-unload
//! cycles to 80 kPa, confined modulus E_c = (s80 - s10) / (e80 - e10) of the stable cycles.
//!
//! ```text
//! cargo run --release -p dem-experiments --example oedometer -- --fidelity quick
//! ```
//!
//! The logic is in `dem_experiments::oedometer`; this is the program's `main`.

use dem_experiments::oedometer::{run_oedometer, OedometerCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: OedometerCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_oedometer(exp, &cli))
}
