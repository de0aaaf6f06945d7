//! `clump_gallery`: the built-in clump templates (corn, four gravel shapes) with their mass properties, and a
//! seeded gravel sample with its achieved-against-requested shape and size distributions.
//!
//! ```text
//! cargo run --release -p dem-experiments --example clump_gallery -- [FLAGS]
//! cargo run --release -p dem-experiments --example clump_gallery -- --count 500 --seed 7
//! ```
//!
//! The logic is in `dem_experiments::clump_gallery`; this is the program's `main`.

use dem_experiments::clump_gallery::{run_clump_gallery, ClumpGalleryCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: ClumpGalleryCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_clump_gallery(exp, &cli))
}
