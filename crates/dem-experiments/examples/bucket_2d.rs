//! `bucket_2d`: the 2D bucket of Figure 12 dragged through a corn bed at constant speed, free to move
//! vertically under an effective weight (Coetzee & Els 2009, section 5): drag force, bucket vertical motion,
//! payload, free-surface and particle-displacement-ratio pictures.
//!
//! ```text
//! cargo run --release -p dem-experiments --example bucket_2d -- --fidelity quick --rig-angle-deg 0
//! cargo run --release -p dem-experiments --example bucket_2d -- --fidelity paper --rig-angle-deg 20
//! ```
//!
//! The logic is in `dem_experiments::bucket_2d`; this is the `main`.

use dem_experiments::bucket_2d::{run_bucket_2d, Bucket2dCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: Bucket2dCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_bucket_2d(exp, &cli))
}
