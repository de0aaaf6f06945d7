//! `free_rotation`: a torque-free rigid body in 3D (`shared/CONTRACT.md`, section `free_rotation`), stepped by
//! the rigid-body integrator and compared with the analytic solution of Euler's equations.
//!
//! ```text
//! cargo run --release -p dem-experiments --example free_rotation -- [FLAGS]
//! cargo run --release -p dem-experiments --example free_rotation -- --inertia 1,2,3 --omega 0.01,2,0.01 --dt 1e-3
//! ```
//!
//! The scene and the measurement are in `dem_experiments::free_rotation`; this is the program's `main`.

use dem_experiments::free_rotation::{run_free_rotation, FreeRotationCli, NAME};
use dem_experiments::prelude::*;

fn main() {
    let cli: FreeRotationCli = parse_or_exit();
    let common = cli.common.clone();
    run_main(NAME, &common, |exp| run_free_rotation(exp, &cli))
}
