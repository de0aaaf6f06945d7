//! `bulk_density`: fill a container, settle, bulk density = grain mass inside / container volume, and the
//! particle-density ratio iteration of Coetzee & Els (2009), section 3.2.
//!
//! ```text
//! cargo run --release -p dem-experiments --example bulk_density -- --fidelity quick
//! cargo run --release -p dem-experiments --example bulk_density -- --material gravel --fidelity quick
//! ```
//!
//! The scene and the protocol are in `dem_experiments::bulk_density`; this is the program's `main`.

use dem_experiments::bulk_density::{run_bulk_density_program, BulkDensityCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: BulkDensityCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_bulk_density_program(exp, &cli))
}
