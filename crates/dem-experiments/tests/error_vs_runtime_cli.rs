//! The `error_vs_runtime` program on the cheapest experiment, `impact` (one collision): its three
//! fidelities run in this process, and the table, the plot and the report are written.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::error_vs_runtime::{run_error_vs_runtime, ErrorVsRuntimeCli, NAME};
use dem_experiments::{run, Metric, Report};

mod common;

/// impact at quick, standard and paper: one table row per fidelity, the wall times positive, every
/// reference of impact's own report tabulated with its relative error (the values in the CSV equal those
/// of the per-fidelity `report.json` files); the finer the time step, the smaller the error of the
/// contact duration against the closed form (the resolution grows 100, 200, ... steps per contact).
#[test]
fn impact_over_the_fidelities() {
    let out = common::scratch("error-vs-runtime-cli");
    let _ = std::fs::remove_dir_all(&out);
    let o = out.display().to_string();
    let cli: ErrorVsRuntimeCli = try_parse_from([
        NAME,
        "--quiet",
        "--threads",
        "1",
        "--out",
        &o,
        "--experiment",
        "impact",
        "--args",
        "--restitution 0.8",
    ])
    .unwrap();
    let path = run(NAME, &cli.common, |exp| run_error_vs_runtime(exp, &cli)).unwrap();
    let r = Report::read(path).unwrap();
    match r.get_metric("wall_time_s") {
        Some(Metric::Array(v)) => assert!(v.len() == 3 && v.iter().all(|t| *t > 0.0), "{v:?}"),
        other => panic!("{other:?}"),
    }
    let md = std::fs::read_to_string(out.join("error_vs_runtime.md")).unwrap();
    assert_eq!(
        md.lines().filter(|l| l.starts_with("| quick")).count(),
        1,
        "{md}"
    );
    assert!(md.contains("| paper"), "{md}");
    let quick = Report::read(out.join("quick/report.json")).unwrap();
    let paper = Report::read(out.join("paper/report.json")).unwrap();
    assert!(!quick.references.is_empty());
    let csv = std::fs::read_to_string(out.join("error_vs_runtime.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * quick.references.len(), "{csv}");
    for x in &quick.references {
        let want = format!("{:.9e}", x.relative_error);
        assert!(
            csv.lines()
                .any(|l| l.starts_with("quick,") && l.ends_with(&want)),
            "{want} not in {csv}"
        );
    }
    let dur = |r: &Report| {
        r.references
            .iter()
            .find(|x| x.metric == "contact_duration_s")
            .map(|x| x.relative_error.abs())
    };
    if let (Some(q), Some(p)) = (dur(&quick), dur(&paper)) {
        assert!(p <= q, "paper {p} vs quick {q}");
    }
    assert!(out.join("error_vs_runtime.png").is_file());
}

/// Values wrong on their own exit with status 2.
#[test]
fn bad_flags_exit_2() {
    let e =
        try_parse_from::<ErrorVsRuntimeCli, _, _>([NAME, "--experiment", "teleport"]).unwrap_err();
    assert_eq!(clap_exit_code(&e), 2);
    assert!(e.to_string().contains("teleport"));
}
