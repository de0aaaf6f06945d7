//! # dem-experiments: the shared part of the experiment programs
//!
//! Every laboratory, industrial and particle-level test of the workspace is an example program of this crate,
//! run as `cargo run --release -p dem-experiments --example NAME -- [FLAGS]`. Scripts and other programs read
//! what they write, so `shared/CONTRACT.md` fixes, for all of them:
//!
//! | what | fixed as | here |
//! | --- | --- | --- |
//! | common flags | `--fidelity quick\|standard\|paper`, `--out DIR`, `--threads N`, `--seed N`, `--dim 2\|3`, `--quiet`, `--checkpoint-every S`, `--resume FILE` | [`CommonArgs`], flattened into each program's clap parser |
//! | exit status 2 | a flag or value wrong on its own, the message naming the flag and the value | [`parse_or_exit`], the checks of [`validate`], [`ExperimentError::BadFlag`] |
//! | exit status 1 | inputs together impossible, or a failed run, the message naming the cause | [`ExperimentError::Impossible`], [`ExperimentError::RunFailed`], a panic |
//! | exit status 0 | the last stdout line is `report: DIR/report.json` | [`run_main`] |
//! | `report.json` | experiment, dim, fidelity, seed, threads, particles, steps, dt_s, simulated_s, wall_seconds, metrics, references, parameters, files, in that order | [`Report`] |
//! | metric names | snake_case with the unit as suffix (`_m`, `_s`, `_kg_per_s`, ...), none when dimensionless | [`metric::UNIT_SUFFIXES`], [`metric::debug_assert_metric_name`] |
//! | references | `relative_error = (metric - value) / value`, signed | [`Report::add_reference`] |
//!
//! Output files (CSV tables, PNG plots, `report.json`) are written atomically, temporary file then rename,
//! so a reader never sees a half-written file ([`output`]).
//!
//! ## A program
//!
//! ```no_run
//! use clap::Parser;
//! use dem_experiments::prelude::*;
//!
//! /// A ball dropped on a plane.
//! #[derive(Parser)]
//! struct Cli {
//!     #[command(flatten)]
//!     common: CommonArgs,
//!     /// Drop height, m.
//!     #[arg(long, default_value_t = 1.0, value_parser = parse_positive)]
//!     height: f64,
//!     /// Normal coefficient of restitution, 0 < E <= 1.
//!     #[arg(long, default_value_t = 0.9)]
//!     restitution: f64,
//! }
//!
//! fn main() {
//!     let cli: Cli = parse_or_exit(); // bad flags: exit 2; also starts the wall clock
//!     run_main("drop", &cli.common, |exp| {
//!         let e = in_range_open_closed("--restitution", cli.restitution, 0.0, 1.0)?; // exit 2
//!         let dim = exp.common().dim_or(3);
//!         let dt = 1e-5;
//!         let steps = exp.fidelity().choose(1_000, 10_000, 100_000);
//!         let progress = exp.progress(steps, "falling");
//!         let mut t = Vec::new();
//!         let mut z = Vec::new();
//!         for i in 0..steps {
//!             // ... step the simulation; a non-finite state returns Err(ExperimentError::run_failed(..))
//!             t.push(i as f64 * dt);
//!             z.push(cli.height - 0.5 * 9.81 * (i as f64 * dt).powi(2));
//!             progress.set_position(i + 1);
//!         }
//!         progress.finish();
//!         exp.write_csv_columns("height.csv", &["time_s", "height_m"], &[&t, &z])?;
//!         exp.write_plot("height.png", &LinePlot::new("Drop", "time (s)", "height (m)").series_xy("DEM", &t, &z))?;
//!         let mut report = exp.report(dim);
//!         report.particles(1).stepping(steps, dt);
//!         report.parameter("height_m", cli.height).parameter("restitution", e);
//!         report.metric("final_height_m", *z.last().unwrap());
//!         report.add_reference("final_height_m", cli.height - 0.5 * 9.81 * (steps as f64 * dt).powi(2), "analytic: free fall")?;
//!         Ok(report) // written to DIR/report.json; prints `report: DIR/report.json`; exit 0
//!     })
//! }
//! ```
//!
//! ## Modules
//! - [`cli`]: [`CommonArgs`], [`parse_or_exit`], [`init_thread_pool`];
//! - [`validate`]: checks of single values (`positive("--radius", r)?`, `spin_vector("--spin", s, dim)?`) and
//!   clap value parsers ([`parse_positive`]);
//! - [`report`]: [`Report`], [`Reference`]; [`metric`]: [`Metric`] and the naming rule;
//! - [`output`]: [`write_csv`], [`CsvWriter`], [`LinePlot`] (PNG, text drawn with an embedded font, so no system
//!   fonts are needed), [`Progress`], [`output::vtk`] and [`output::VtkSeries`] (ParaView frames, from `dem-io`);
//! - [`experiment`]: [`Experiment`], [`run_main`];
//! - [`impact`]: the scene of the `impact` program (one collision), shared by its example and its tests;
//! - [`clump_gallery`]: the `clump_gallery` program (built-in clump templates and a sampled gravel batch);
//! - [`bucket_2d`]: the `bucket_2d` program (section 5: a bucket dragged through a corn bed, drag force, payload,
//!   free surface and particle displacement ratio pictures);
//! - [`dragline_3d`]: the `dragline_3d` program (section 6: the 1:18 dragline bucket as a dynamic body pulled
//!   by two ropes through a gravel bed; pitch, drag force, payload); [`drag`]: what it shares with `bucket_2d`;
//! - [`silo_2d`], [`silo_2d_program`], [`silo_flow`]: the `silo_2d` program (section 4: silo discharge, flow rate,
//!   Beverloo fit);
//! - [`free_rotation`]: the `free_rotation` program (a torque-free rigid body against Euler's analytic solution);
//! - [`lab`]: shared laboratory primitives (corn 2D / gravel 3D scene, container, rain fill, settle, mass in a
//!   box); [`heap`]: heap surface and flank fit; [`bulk_density`], [`angle_of_repose`]: those programs;
//! - [`calibrate`]: the `calibrate` program (the inverse calibration of Table 1, the sweep of Figures 4
//!   and 7), [`calibration_journal`]: its checkpoints, one evaluation at a time; [`error_vs_runtime`]:
//!   relative error against wall time over the fidelities;
//! - [`bench_beds`]: the scenes of the speed benchmarks beyond the peer beds (a bed of any size, gravel
//!   clumps); [`bench_plot`]: the throughput table of `benches/peer_comparison.sh` and its plot;
//! - [`fidelity`]: [`Fidelity`]; [`clock`]: the program's wall clock; [`error`]: [`ExperimentError`].
#![warn(missing_docs)]

pub mod angle_of_repose;
pub mod bench_beds;
pub mod bench_plot;
pub mod bucket_2d;
pub mod bulk_density;
pub mod calibrate;
pub mod calibrate_gravel;
pub mod calibration_journal;
pub mod cli;
pub mod clock;
pub mod clump_gallery;
pub mod direct_shear;
pub mod drag;
pub mod dragline_3d;
pub mod error;
pub mod error_vs_runtime;
pub mod experiment;
pub mod fidelity;
pub mod free_rotation;
pub mod heap;
pub mod impact;
pub mod lab;
pub mod lab_scene;
pub mod materials;
pub mod metric;
pub mod oedometer;
pub mod ordered_map;
pub mod output;
pub mod report;
pub mod silo_2d;
pub mod silo_2d_program;
pub mod silo_flow;
pub mod silo_slab;
pub mod validate;

pub use cli::{init_thread_pool, parse_or_exit, CommonArgs};
pub use error::{ExperimentError, Result, ResultExt};
pub use experiment::{
    exit_with, run, run_inputs, run_main, CheckpointSchedule, Experiment, Resumed,
};
pub use fidelity::Fidelity;
pub use metric::Metric;
pub use ordered_map::OrderedMap;
pub use output::{write_csv, write_csv_columns, CsvWriter, LinePlot, Progress, Series};
pub use report::{Reference, Report};
pub use validate::{parse_finite, parse_non_negative, parse_positive};

/// Everything a program usually needs: `use dem_experiments::prelude::*;`.
pub mod prelude {
    pub use crate::cli::{init_thread_pool, parse_or_exit, CommonArgs};
    pub use crate::error::{ExperimentError, ResultExt};
    pub use crate::experiment::{run_main, Experiment};
    pub use crate::fidelity::Fidelity;
    pub use crate::metric::Metric;
    pub use crate::output::{write_csv, write_csv_columns, CsvWriter, LinePlot, Progress};
    pub use crate::report::{Reference, Report};
    pub use crate::validate::{
        dim_vector, finite, in_range_closed, in_range_open, in_range_open_closed, non_negative,
        parse_count, parse_finite, parse_non_negative, parse_positive, positive, positive_count,
        spin_vector, vector,
    };
}
