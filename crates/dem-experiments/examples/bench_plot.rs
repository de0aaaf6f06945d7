//! `bench_plot`: the plot of throughput against particle count for us and the peers, from the
//! CSV table `benches/peer_comparison.sh` writes, or the `.throughput.csv` of `benches/peer_repeats.sh`
//! (`dem_experiments::bench_plot`; header
//! `code,n,threads,particle_steps_per_s,contacts_per_particle`). Writes DIR/throughput.png
//! and a report of the table's rows.

use clap::Parser;
use dem_experiments::bench_plot::{parse_throughput, throughput_plot};
use dem_experiments::prelude::*;
use std::path::PathBuf;

/// Plot throughput against N.
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// The CSV table of `benches/peer_comparison.sh`.
    #[arg(long)]
    table: PathBuf,
    /// The plot's title.
    #[arg(
        long,
        default_value = "Settled bed of 4 mm spheres: throughput against N"
    )]
    title: String,
}

fn main() {
    let cli: Cli = parse_or_exit();
    run_main("bench_plot", &cli.common, |exp| {
        let text = std::fs::read_to_string(&cli.table).map_err(|e| {
            ExperimentError::bad_flag("--table", cli.table.display(), e.to_string())
        })?;
        let rows = parse_throughput(&text).map_err(|e| {
            ExperimentError::bad_flag("--table", cli.table.display(), e.to_string())
        })?;
        exp.write_plot("throughput.png", &throughput_plot(&rows, &cli.title))?;
        let mut report = exp.report(3);
        let n_max = rows.iter().map(|r| r.n).max().unwrap_or(0);
        report
            .particles(n_max)
            .metric("rows", rows.len() as f64)
            .metric_array(
                "particle_steps_per_s",
                &rows
                    .iter()
                    .map(|r| r.particle_steps_per_s)
                    .collect::<Vec<_>>(),
            )
            .parameter("table", cli.table.display().to_string());
        Ok(report)
    })
}
