//! `angle_of_repose`: grains dropped onto a flat base (corn, 2D) or poured through a funnel (gravel, 3D), and
//! the angle fitted to both flanks of the heap (Coetzee & Els 2009, sections 3.5 and 6.1).
//!
//! ```text
//! cargo run --release -p dem-experiments --example angle_of_repose -- --fidelity quick
//! cargo run --release -p dem-experiments --example angle_of_repose -- --method funnel --fidelity quick
//! ```
//!
//! The scene and the fit are in `dem_experiments::angle_of_repose` and `dem_experiments::heap`.

use dem_experiments::angle_of_repose::{run_angle_of_repose_program, AngleOfReposeCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: AngleOfReposeCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_angle_of_repose_program(exp, &cli))
}
