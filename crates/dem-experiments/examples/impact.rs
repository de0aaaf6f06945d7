//! `impact`: one collision of a particle with a fixed rigid wall or with a second identical free particle
//! (`shared/CONTRACT.md`, section `impact`). No gravity, no local damping.
//!
//! ```text
//! cargo run --release -p dem-experiments --example impact -- [FLAGS]
//! cargo run --release -p dem-experiments --example impact -- --target particle --model hertz --youngs 1e8
//! ```
//!
//! The scene, the flags and the measurement are in `dem_experiments::impact` (so that tests can run it without
//! the binary); this is the program's `main`.

use dem_experiments::impact::{run_impact, ImpactCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: ImpactCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_impact(exp, &cli))
}
