//! `error_vs_runtime`: runs an experiment program at each fidelity and tabulates (CSV, Markdown) and plots
//! (PNG) the relative error of each of its references against the wall time.
//!
//! ```text
//! cargo run --release -p dem-experiments --example error_vs_runtime -- --experiment impact
//! cargo run --release -p dem-experiments --example error_vs_runtime -- --experiment direct_shear \
//!     --fidelities quick,standard --args "--normal-stress-pa 2000"
//! ```
//!
//! The logic is in `dem_experiments::error_vs_runtime`; this is the program's `main`.

use dem_experiments::error_vs_runtime::{run_error_vs_runtime, ErrorVsRuntimeCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: ErrorVsRuntimeCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_error_vs_runtime(exp, &cli))
}
