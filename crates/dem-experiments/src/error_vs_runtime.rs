//! The `error_vs_runtime` program (issue 5, item 6): runs an experiment program at each fidelity
//! (`--fidelities`, default quick, standard, paper) and writes, per run, the wall time and the relative
//! error of each of the program's references, as `error_vs_runtime.csv`, `error_vs_runtime.md` and
//! `error_vs_runtime.png` (|relative error| against wall time, one line per reference).
//!
//! The experiment runs in this process through its library body (as its example's `main` runs it), its
//! flags `--fidelity F --out DIR/F --seed S --threads T --quiet` plus `--args`; each run's output stays
//! in `DIR/F`. The wall time is measured here around each run (the report's own `wall_seconds` counts from
//! the start of this process). References are those of the experiment's `report.json`, matched by
//! metric and source.

use crate::cli::{try_parse_from, CommonArgs};
use crate::error::{ExperimentError, Result};
use crate::experiment::{run, Experiment};
use crate::fidelity::Fidelity;
use crate::output::LinePlot;
use crate::report::Report;
use std::io::Write;
use std::time::Instant;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "error_vs_runtime";

/// The experiments this program can run.
pub const EXPERIMENTS: [&str; 9] = [
    "impact",
    "free_rotation",
    "direct_shear",
    "oedometer",
    "bulk_density",
    "angle_of_repose",
    "silo_2d",
    "clump_gallery",
    "calibrate",
];

/// The flags of `error_vs_runtime`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "error_vs_runtime",
    version,
    about = "Relative error against wall time of an experiment over the fidelities",
    after_help = "Checkpoints: none of its own. It times whole runs of another program, and a resumed run would time only its rest: --checkpoint-every and --resume are refused (exit status 2); pass them in --args to checkpoint the timed program."
)]
pub struct ErrorVsRuntimeCli {
    /// The flags every program takes (`--fidelity` is not used: see `--fidelities`).
    #[command(flatten)]
    pub common: CommonArgs,
    /// The experiment program to run.
    #[arg(long, value_parser = EXPERIMENTS)]
    pub experiment: String,
    /// Fidelities to run, comma-separated.
    #[arg(long, default_value = "quick,standard,paper")]
    pub fidelities: String,
    /// More flags for the experiment, one string (`--args "--length 0.06"`).
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub args: String,
}

/// One run of the experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Its fidelity.
    pub fidelity: Fidelity,
    /// Wall time, s (measured around the run).
    pub wall_seconds: f64,
    /// Its report.
    pub report: Report,
}

/// Runs experiment `name` in this process with `args` (the program name first, as on a command line):
/// the path of its `report.json`.
pub fn run_experiment(name: &str, args: &[String]) -> Result<std::path::PathBuf> {
    macro_rules! go {
        ($cli:ty, $body:path) => {{
            let cli: $cli = try_parse_from(args)
                .map_err(|e| ExperimentError::bad_flag("--args", args.join(" "), e.to_string()))?;
            run(name, &cli.common, |exp| $body(exp, &cli))
        }};
    }
    match name {
        "impact" => go!(crate::impact::ImpactCli, crate::impact::run_impact),
        "free_rotation" => go!(
            crate::free_rotation::FreeRotationCli,
            crate::free_rotation::run_free_rotation
        ),
        "direct_shear" => go!(
            crate::direct_shear::DirectShearCli,
            crate::direct_shear::run_direct_shear
        ),
        "oedometer" => go!(
            crate::oedometer::OedometerCli,
            crate::oedometer::run_oedometer
        ),
        "bulk_density" => go!(
            crate::bulk_density::BulkDensityCli,
            crate::bulk_density::run_bulk_density_program
        ),
        "angle_of_repose" => go!(
            crate::angle_of_repose::AngleOfReposeCli,
            crate::angle_of_repose::run_angle_of_repose_program
        ),
        "silo_2d" => go!(
            crate::silo_2d_program::Silo2dCli,
            crate::silo_2d_program::run_silo_2d
        ),
        "clump_gallery" => go!(
            crate::clump_gallery::ClumpGalleryCli,
            crate::clump_gallery::run_clump_gallery
        ),
        "calibrate" => go!(
            crate::calibrate::CalibrateCli,
            crate::calibrate::run_calibrate
        ),
        other => Err(ExperimentError::bad_flag(
            "--experiment",
            other,
            "not one of the experiment programs",
        )),
    }
}

fn fidelities(s: &str) -> Result<Vec<Fidelity>> {
    s.split(',')
        .map(str::trim)
        .filter(|w| !w.is_empty())
        .map(|w| {
            w.parse::<Fidelity>()
                .map_err(|e| ExperimentError::bad_flag("--fidelities", s, e))
        })
        .collect::<Result<Vec<_>>>()
        .and_then(|v| {
            if v.is_empty() {
                Err(ExperimentError::bad_flag("--fidelities", s, "empty list"))
            } else {
                Ok(v)
            }
        })
}

/// The references of the runs, by (metric, source), in first-seen order.
pub fn reference_keys(runs: &[Run]) -> Vec<(String, String)> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in runs {
        for x in &r.report.references {
            let k = (x.metric.clone(), x.source.clone());
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    keys
}

fn relative_error(run: &Run, key: &(String, String)) -> Option<f64> {
    run.report
        .references
        .iter()
        .find(|x| x.metric == key.0 && x.source == key.1)
        .map(|x| x.relative_error)
}

fn write_text(exp: &mut Experiment, file: &str, text: &str) -> Result<()> {
    crate::output::write_atomic(&exp.path(file), |w| w.write_all(text.as_bytes()))?;
    exp.record_file(file);
    Ok(())
}

/// Runs the program: the body of `main`.
pub fn run_error_vs_runtime(exp: &mut Experiment, cli: &ErrorVsRuntimeCli) -> Result<Report> {
    exp.common().refuse_checkpoints(
        "error_vs_runtime times whole runs of another program, and a resumed run would time only its rest \
         (pass the flag in --args to checkpoint that program)",
    )?;
    let fids = fidelities(&cli.fidelities)?;
    if cli.experiment == NAME {
        return Err(ExperimentError::bad_flag(
            "--experiment",
            NAME,
            "not itself",
        ));
    }
    let extra: Vec<String> = cli.args.split_whitespace().map(str::to_string).collect();
    let mut runs = Vec::new();
    for f in fids {
        let dir = exp.out_dir().join(f.as_str());
        let mut args: Vec<String> = vec![
            cli.experiment.clone(),
            "--fidelity".into(),
            f.as_str().into(),
            "--out".into(),
            dir.display().to_string(),
            "--seed".into(),
            exp.seed().to_string(),
            "--threads".into(),
            exp.threads().to_string(),
            "--quiet".into(),
        ];
        args.extend(extra.iter().cloned());
        let clock = Instant::now();
        let path = run_experiment(&cli.experiment, &args)?;
        let wall = clock.elapsed().as_secs_f64();
        let report = Report::read(&path)?;
        runs.push(Run {
            fidelity: f,
            wall_seconds: wall,
            report,
        });
    }
    let keys = reference_keys(&runs);
    // CSV: one row per run and reference
    let mut csv = String::from(
        "fidelity,wall_seconds,particles,steps,metric,source,reference,value,relative_error\n",
    );
    let mut md = format!(
        "Relative error against wall time: `{}` {}\n\n| fidelity | wall (s) | particles | steps |",
        cli.experiment, cli.args
    );
    for k in &keys {
        md += &format!(" {} ({}) |", k.0, k.1);
    }
    md += "\n| --- | --- | --- | --- |";
    md += &" --- |".repeat(keys.len());
    md += "\n";
    for r in &runs {
        md += &format!(
            "| {} | {:.3} | {} | {} |",
            r.fidelity, r.wall_seconds, r.report.particles, r.report.steps
        );
        for k in &keys {
            let x = r
                .report
                .references
                .iter()
                .find(|x| x.metric == k.0 && x.source == k.1);
            match x {
                Some(x) => {
                    let v = r.report.metric_number(&x.metric).unwrap_or(f64::NAN);
                    csv += &format!(
                        "{},{:.6},{},{},{},\"{}\",{:.9e},{:.9e},{:.9e}\n",
                        r.fidelity,
                        r.wall_seconds,
                        r.report.particles,
                        r.report.steps,
                        x.metric,
                        x.source.replace('"', "'"),
                        x.value,
                        v,
                        x.relative_error
                    );
                    md += &format!(" {:+.3e} |", x.relative_error);
                }
                None => md += " - |",
            }
        }
        md += "\n";
    }
    write_text(exp, "error_vs_runtime.csv", &csv)?;
    write_text(exp, "error_vs_runtime.md", &md)?;
    let mut plot = LinePlot::new(
        format!("{}: |relative error| against wall time", cli.experiment),
        "wall time (s)",
        "|relative error|",
    );
    for k in &keys {
        plot = plot.series(
            format!("{} ({})", k.0, k.1),
            runs.iter()
                .filter_map(|r| relative_error(r, k).map(|e| (r.wall_seconds, e.abs()))),
        );
    }
    exp.write_plot("error_vs_runtime.png", &plot)?;
    let dim = runs.first().map_or(3, |r| r.report.dim);
    let mut rep = exp.report(dim);
    rep.metric_array(
        "wall_time_s",
        &runs.iter().map(|r| r.wall_seconds).collect::<Vec<_>>(),
    );
    for (i, k) in keys.iter().enumerate() {
        let v: Vec<f64> = runs
            .iter()
            .map(|r| relative_error(r, k).unwrap_or(f64::NAN))
            .collect();
        if v.iter().all(|x| x.is_finite()) {
            rep.metric_array(&format!("relative_error_{i}"), &v);
        }
    }
    rep.parameter("experiment", cli.experiment.as_str())
        .parameter("fidelities", cli.fidelities.as_str())
        .parameter("args", cli.args.as_str())
        .parameter_serialized(
            "references",
            &keys
                .iter()
                .map(|k| format!("{} ({})", k.0, k.1))
                .collect::<Vec<_>>(),
        )?;
    Ok(rep)
}
