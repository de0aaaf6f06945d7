//! `calibrate`: the inverse calibration of Coetzee & Els 2009, section 3 (corn, 2D): particle density by the
//! ratio iteration, stiffness from the confined modulus, particle friction from the shear angle, wall
//! frictions from the wall shear tests, the angle of repose as the check; Table 1 as Markdown and CSV.
//!
//! ```text
//! cargo run --release -p dem-experiments --example calibrate -- --fidelity quick --out /tmp/cal
//! cargo run --release -p dem-experiments --example calibrate -- --fidelity quick --sweep-only
//! ```
//!
//! The logic is in `dem_experiments::calibrate`; this is the program's `main`.

use dem_experiments::calibrate::{run_calibrate, CalibrateCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: CalibrateCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_calibrate(exp, &cli))
}
