//! `dragline_3d`: the 1:18 dragline bucket of Coetzee & Els (2009), section 6, as a dynamic body pulled by
//! two drag ropes at constant rope speed through a shaped gravel bed from a flat start: pitch, drag force
//! and payload against drag distance (Figures 23-25).
//!
//! ```text
//! cargo run --release -p dem-experiments --example dragline_3d -- --fidelity quick
//! cargo run --release -p dem-experiments --example dragline_3d -- --fidelity paper
//! ```
//!
//! The logic is in `dem_experiments::dragline_3d`; this is the `main`.

use dem_experiments::dragline_3d::{run_dragline_3d, Dragline3dCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: Dragline3dCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_dragline_3d(exp, &cli))
}
